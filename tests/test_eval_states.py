"""eval --states at scale: --quantity selects the outputs, -o FILE.npz / .npy and JSON are
streamed piece by piece; the contents equal Model.evaluate and Pinocchio."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym import Model
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism

N = 9000  # more than four pieces of 2048 states (robosym.evaluation.states.PIECE)


def _run(*args: str) -> tuple[int, str]:
    r = CliRunner().invoke(cli, list(args))
    return r.exit_code, r.output


@pytest.fixture(scope="module")
def puma(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, Path, dict[str, np.ndarray]]:
    """The PUMA 560 as formed, and N random states in a JSON file."""
    d = tmp_path_factory.mktemp("evalstates")
    db = str(d / "puma.db")
    with Model(db) as m:
        m.form(str(EXAMPLES / "puma560.yaml"))
    rng = np.random.default_rng(14)
    st = {"q": rng.uniform(-np.pi, np.pi, (N, 6)), "qd": rng.normal(size=(N, 6)),
          "qdd": rng.normal(size=(N, 6))}
    f = d / "states.json"
    f.write_text(json.dumps([{k: v[i].tolist() for k, v in st.items()} for i in range(N)]))
    return db, f, st


def _pinocchio(st: dict[str, np.ndarray], rows: range) -> dict[str, np.ndarray]:
    model = model_from_mechanism(load_mechanism(EXAMPLES / "puma560.yaml"))
    data = model.createData()
    out: dict[str, list[np.ndarray]] = {"H": [], "G": [], "P": [], "V": [], "Cm": []}
    for i in rows:
        q, qd, qdd = st["q"][i], st["qd"][i], st["qdd"][i]
        out["H"].append(pin.crba(model, data, q).copy())
        out["G"].append(pin.computeGeneralizedGravity(model, data, q).copy())
        out["P"].append(pin.rnea(model, data, q, qd, qdd).copy())
        out["V"].append(pin.nonLinearEffects(model, data, q, qd) - out["G"][-1])
        out["Cm"].append(pin.computeCoriolisMatrix(model, data, q, qd).copy())
    res = {k: np.array(v) for k, v in out.items()}
    for H in res["H"]:
        H[:] = np.triu(H) + np.triu(H, 1).T
    return res


def test_npz_holds_every_state_and_equals_pinocchio(puma, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    db, f, st = puma
    out = tmp_path / "out.npz"
    code, msg = _run("eval", "--db", db, "--states", str(f), "--quantity", "H,G",
                     "--quantity", "P", "--quantity", "v", "-o", str(out))
    assert code == 0, msg
    assert msg == f"wrote {N} states (H, G, V, P) to {out}\n"
    z = np.load(out)
    assert sorted(z.files) == ["G", "H", "P", "V", "joints"]
    assert list(z["joints"]) == ["q1", "q2", "q3", "q4", "q5", "q6"]
    assert z["H"].shape == (N, 6, 6) and z["G"].shape == (N, 6) and z["P"].shape == (N, 6)
    with Model(db) as m:
        ref = m.evaluate(st["q"], st["qd"], st["qdd"])
    for k in ("H", "G", "P", "V"):
        assert np.array_equal(z[k], ref[k]), k
    rows = range(0, N, 997)  # Pinocchio on a sample spread over every piece
    pinv = _pinocchio(st, rows)
    for k in ("H", "G", "P", "V"):
        np.testing.assert_allclose(z[k][list(rows)], pinv[k], atol=1e-9, rtol=1e-9)
    assert not [p for p in tmp_path.iterdir() if p.name != "out.npz"]  # no temporary left


@pytest.mark.slow
def test_npy_and_json_streams(puma, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    db, f, st = puma
    npy = tmp_path / "cm.npy"
    code, msg = _run("eval", "--db", db, "--states", str(f), "--quantity", "Cm", "-o", str(npy))
    assert code == 0, msg
    cm = np.load(npy)
    rows = range(5, N, 1499)
    np.testing.assert_allclose(cm[list(rows)], _pinocchio(st, rows)["Cm"], atol=1e-9)
    js = tmp_path / "out.json"
    code, msg = _run("eval", "--db", db, "--states", str(f), "--quantity", "G,C", "--json",
                     "-o", str(js))
    assert code == 0, msg
    samples = json.loads(js.read_text())["samples"]
    assert len(samples) == N
    assert set(samples[0]) == {"joints", "C", "G"}
    picked = [*range(20), *range(4090, 4110), N - 1]
    with Model(db) as m:
        ref = m.evaluate(st["q"][picked], st["qd"][picked], st["qdd"][picked],
                         quantities=["C", "G"])
        assert list(ref) == ["C", "G"]
        for n, i in enumerate(picked):
            assert np.array_equal(np.array(samples[i]["C"]), ref["C"][n])
            assert np.array_equal(np.array(samples[i]["G"]), ref["G"][n])
        one = m.evaluate(st["q"][4096], quantities=["G"])  # the one-state path (num_values)
    np.testing.assert_allclose(samples[4096]["G"], one["G"], rtol=1e-12, atol=1e-12)
    # all outputs, as before: the same JSON as the whole-batch evaluation
    small = tmp_path / "small.json"
    small.write_text(json.dumps(json.loads(f.read_text())[:3]))
    code, out = _run("eval", "--db", db, "--states", str(small), "--json")
    assert code == 0
    got = json.loads(out)["samples"]
    assert list(got[0]) == ["joints", "H", "C", "G", "V", "P", "Cm"]
    with Model(db) as m:
        whole = m.evaluate(st["q"][:3], st["qd"][:3], st["qdd"][:3])
    for i in range(3):
        for k in whole:
            assert np.array_equal(np.array(got[i][k]), whole[k][i])


def test_quantity_on_one_state_and_bad_combinations(puma, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    db, f, st = puma
    code, out = _run("eval", "--db", db, "--q", json.dumps(st["q"][0].tolist()), "--quantity",
                     "hG", "--json")
    assert code == 0
    one = json.loads(out)
    assert set(one) == {"joints", "G"}
    np.testing.assert_allclose(one["G"], _pinocchio(st, range(1))["G"][0], atol=1e-9)
    q_only = tmp_path / "q.json"
    q_only.write_text(json.dumps([{"q": [0.0] * 6}]))
    f = tmp_path / "few.json"
    f.write_text(json.dumps([{"q": [0.1] * 6, "qd": [0.2] * 6, "qdd": [0.3] * 6}] * 2))
    for args, says in (
        (["--states", str(f), "--quantity", "H[1,2]"], "whole quantities"),
        (["--states", str(f), "--quantity", "X"], "unknown quantity 'X'"),
        (["--states", str(f), "--quantity", "B"], "no closure"),
        (["--states", str(q_only), "--quantity", "P"], "needs qd and qdd"),
        (["--states", str(q_only), "--quantity", "V"], "needs qd"),
        (["--states", str(f), "--quantity", "T:link2"], "has no frame 'link2'"),
        (["--states", str(f), "-o", str(tmp_path / "x.npy")], "holds one quantity"),
        (["--states", str(f), "-o", str(tmp_path / "x.npz"), "--json"], "--json is for JSON"),
        (["--q", "[0,0,0,0,0,0]", "-o", str(tmp_path / "x.npz")], "give --states"),
        (["--states", str(f), "-o", str(tmp_path)], "is a directory"),
    ):
        code, out = _run("eval", "--db", db, *args)
        assert code == 2, (args, out)
        assert out.startswith("robosym: error: ") and out.count("\n") == 1 and says in out, \
            (args, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["few.json", "q.json"]  # no debris


def test_states_file_read_in_blocks_and_json_in_slices_equal_pinocchio(  # type: ignore[no-untyped-def]
        puma, tmp_path: Path, monkeypatch) -> None:
    """The states file parsed a few hundred bytes at a time (objects split across blocks,
    an indented file) and the JSON written 5 states at a time: 37 states (a multiple of
    neither) and 1 state give Pinocchio's values, and the same columns as the whole parse."""
    from robosym.interface import terminal

    db, _, st = puma
    n = 37
    states = [{k: st[k][i].tolist() for k in ("q", "qd", "qdd")} for i in range(n)]
    f = tmp_path / "s.json"
    f.write_text(json.dumps(states, indent=1))
    whole_n, whole = terminal.read_states(str(f))
    monkeypatch.setattr(terminal, "STATES_BLOCK", 300)
    monkeypatch.setattr(terminal, "JSON_STATES", 5)
    count, cols = terminal.read_states(str(f))
    assert count == whole_n == n
    for k in ("q", "qd", "qdd"):
        assert isinstance(cols[k], np.ndarray) and np.array_equal(cols[k], st[k][:n]), k
        assert np.array_equal(np.asarray(whole[k]), st[k][:n]), k
    assert cols["sigma"] is None and cols["tau"] is None
    ref = _pinocchio(st, range(n))
    code, out = _run("eval", "--db", db, "--states", str(f), "--json")
    assert code == 0, out
    got = json.loads(out)["samples"]
    assert len(got) == n and list(got[0]) == ["joints", "H", "C", "G", "V", "P", "Cm"]
    for k in ("H", "G", "P", "V", "Cm"):
        np.testing.assert_allclose(np.array([s[k] for s in got]), ref[k], atol=1e-9, rtol=1e-9)
    one = tmp_path / "one.json"
    one.write_text(json.dumps(states[:1]))
    code, out = _run("eval", "--db", db, "--states", str(one), "--json", "--quantity", "P")
    assert code == 0, out
    got = json.loads(out)["samples"]
    assert len(got) == 1 and set(got[0]) == {"joints", "P"}
    np.testing.assert_allclose(got[0]["P"], ref["P"][0], atol=1e-9, rtol=1e-9)


def test_states_files_the_blocks_cannot_split_parse_whole_or_fail_in_one_line(  # type: ignore[no-untyped-def]
        puma, tmp_path: Path, monkeypatch) -> None:
    """A file with a nested object or a brace in a string is parsed whole (the same values
    as Pinocchio); an empty file, an empty list, NaN, a ragged or partial input: exit 2, one
    line, nothing written."""
    from robosym.interface import terminal

    db, _, st = puma
    monkeypatch.setattr(terminal, "STATES_BLOCK", 64)
    ref = _pinocchio(st, range(3))
    odd = [{"q": st["q"][i].tolist(), "qd": st["qd"][i].tolist(), "qdd": st["qdd"][i].tolist(),
            "note": {"who": "a}b{"}} for i in range(3)]
    f = tmp_path / "odd.json"
    f.write_text(json.dumps(odd))
    code, out = _run("eval", "--db", db, "--states", str(f), "--json", "--quantity", "P,H")
    assert code == 0, out
    got = json.loads(out)["samples"]
    np.testing.assert_allclose(np.array([s["P"] for s in got]), ref["P"], atol=1e-9)
    np.testing.assert_allclose(np.array([s["H"] for s in got]), ref["H"], atol=1e-9)
    good = {"q": [0.1] * 6, "qd": [0.2] * 6, "qdd": [0.3] * 6}
    for name, text, says in (
        ("empty", "", "cannot read"),
        ("nothing", "[]", "non-empty list"),
        ("nan", '[{"q": [NaN, 0, 0, 0, 0, 0]}]', "cannot read"),
        ("ragged", json.dumps([good, {**good, "q": [0.1] * 5}]), "q must be a list of numbers"),
        ("narrow", json.dumps([{**good, "q": [0.1] * 5}] * 30), "6 entries per state"),
        ("partial", json.dumps([good] * 40 + [{"q": [0.1] * 6}]), "'qd' is given for some"),
        ("text", json.dumps([{**good, "q": ["a"] * 6}]), "list of numbers"),
        ("unclosed", json.dumps([good] * 3)[:-1], "cannot read"),
        ("trailing comma", json.dumps([good] * 3)[:-1] + ",]", "cannot read"),
    ):
        p = tmp_path / f"{name}.json"
        p.write_text(text)
        out_file = tmp_path / f"{name}.out.json"
        code, out = _run("eval", "--db", db, "--states", str(p), "--json", "-o", str(out_file))
        assert code == 2, (name, out)
        assert out.startswith("robosym: error: ") and out.count("\n") == 1 and says in out, \
            (name, out)
        assert not out_file.exists()
