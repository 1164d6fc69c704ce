"""The three recipes of docs/DESIGN.md §10, each tried by adding what it adds in the test.

* Adding a quantity: the kinetic energy KE = ½ q̇ᵀHq̇ as a quantity of its own (a spec, a
  formation option, a former), formed, stored (no migration), evaluated and printed by the
  same machinery, and equal to ½ q̇ᵀ M(q) q̇ of Pinocchio's crba.
* Adding a printer language: a printer subclass in the table of languages prints a model.
* Adding a pass: a step in the registry runs in its transaction and logs itself.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from robosym import printing
from robosym.app import steps
from robosym.app.model import Model
from robosym.app.step_context import StepOutcome
from robosym.core import phases as ph
from robosym.core import quantities as qty
from robosym.core.options import FormOptions, option
from robosym.formation import formers
from robosym.printing.languages import TextPrinter
from tests.conftest import EXAMPLES


def _kinetic_energy(f: formers.Formation) -> None:
    """KE = ½ Σᵢⱼ q̇ᵢ Hᵢⱼ q̇ⱼ over H's stored elements (i ≤ j)."""
    qd = f.inputs.qd
    poly: dict[tuple[int, ...], float] = {}
    for e in f.elements:
        if e.quantity == "H":
            mono = tuple(sorted((e.code, qd[e.i], qd[e.j])))
            poly[mono] = poly.get(mono, 0.0) + (0.5 if e.i == e.j else 1.0)
    f.b.element(f.elements, "KE", (0, 0, 0), poly, "KE")


@dataclasses.dataclass(frozen=True)
class KEOptions(FormOptions):
    kinetic_energy: bool = dataclasses.field(default=False, metadata=option(
        "--kinetic-energy", "also form the kinetic energy KE = qd'H qd / 2"))


@pytest.fixture
def with_ke(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = qty.QuantitySpec("KE", lambda n, k, w: (1,), "", "KE[1]", "kinetic energy",
                            default=False, expand=False, option="kinetic_energy")
    monkeypatch.setitem(qty.SPECS, "KE", spec)
    monkeypatch.setattr(qty, "ORDER", (*qty.ORDER, "KE"))
    monkeypatch.setattr(formers, "FORMERS",
                        (*formers.FORMERS, formers.Former("kinetic_energy", _kinetic_energy)))


def test_adding_a_quantity_kinetic_energy(with_ke: None, tmp_path: Path) -> None:
    urdf = str(EXAMPLES / "arm7.urdf")
    with Model(str(tmp_path / "m.db")) as m:
        m.form(urdf, options=KEOptions(kinetic_energy=True))
        assert "KE" in m.quantities()
        model = pin.buildModelFromUrdf(urdf)
        data = model.createData()
        rng = np.random.default_rng(3)
        q, qd = rng.uniform(-2, 2, model.nq), rng.uniform(-2, 2, model.nv)
        ref = 0.5 * qd @ pin.crba(model, data, q) @ qd
        assert abs(m.evaluate(q, qd, quantities=["KE"])["KE"][0] - ref) <= 1e-9 * abs(ref)
        m.reduce()
        assert abs(m.evaluate(q, qd, quantities=["KE"])["KE"][0] - ref) <= 1e-9 * abs(ref)
        code = m.print("python", ["KE"])
        scope: dict[str, Any] = {}
        exec(compile(code, "ke.py", "exec"), scope)
        fn = next(v for k, v in scope.items() if callable(v) and not k.startswith("_")
                  and getattr(v, "__module__", None) is None)
        assert abs(float(np.ravel(fn(q, qd)["KE"])[0]) - ref) <= 1e-9 * abs(ref)


class UpperTextPrinter(TextPrinter):
    lang = "upper"
    suffix = ".up"

    def print(self) -> str:
        return super().print().upper()


def test_adding_a_printer_language(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(printing.PRINTERS, "upper", UpperTextPrinter)
    with Model(str(tmp_path / "m.db")) as m:
        m.form(str(EXAMPLES / "planar_2r.yaml"))
        text = m.print("text")
        assert m.print("upper") == text.upper()
    assert printing.suffix("upper") == ".up"


def test_adding_a_pass(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A step from Reduced graph to itself that only counts the graph's variables."""
    seen: list[int] = []

    def count_variables(c: steps.StepContext) -> StepOutcome:
        from robosym.db import store

        g = store.load_graph(c.session, c.info.graph_id)
        seen.append(len(g.variables))
        return StepOutcome(f"{len(g.variables)} variables", after=c.before)

    step = steps.Step("count", "count_variables",
                      ph.Transition(ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS, ph.REDUCED_GRAPH,
                                    ph.NO_EXPRESSIONS),
                      "count the graph's variables.", run=count_variables)
    monkeypatch.setitem(steps.BY_COMMAND, "count", step)
    with Model(str(tmp_path / "m.db")) as m:
        m.form(str(EXAMPLES / "planar_2r.yaml"))
        m.step("redundant")
        result = m.step("count")
        log = m.status().pass_log
    assert seen and result.note == f"{seen[0]} variables"
    assert log[-1]["pass"] == "count_variables"
