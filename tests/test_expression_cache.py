"""The expressions a Model keeps in memory between its steps (robosym.db.expression_cache) are
the stored ones: after every step of a whole reduce they equal what store.load_expressions
reads back (content and order), and rows changed behind the cache are read again."""

from __future__ import annotations

from pathlib import Path

from sqlalchemy import update

from robosym import Model
from robosym.db import schema as t
from robosym.db import store
from robosym.db.expression_cache import ExpressionCache
from robosym.samples import random_mechanism

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _same(a, b) -> None:
    assert list(a.variables) == list(b.variables)
    assert [(v.kind, v.name, v.graph_code) for v in a.variables.values()] == \
        [(v.kind, v.name, v.graph_code) for v in b.variables.values()]
    assert list(a.expressions) == list(b.expressions)
    for c in a.expressions:
        assert list(a.expressions[c].items()) == list(b.expressions[c].items())


def test_cached_expressions_are_the_stored_ones(tmp_path: Path) -> None:
    for i, mech in enumerate((str(EXAMPLES / "scara.yaml"), random_mechanism(3, 3, tree=False))):
        with Model(str(tmp_path / f"m{i}.db")) as m:
            m.form(mech, replace=True)
            m.redundant()
            m.choose()
            for cmd in ("expand", "trig", "dedupe", "divide"):
                m.step(cmd)
                cache = m._expressions
                assert cache._value is not None
                with m.session() as s:
                    info = store.require_model(s)
                    assert info.expressions_id is not None
                    _same(cache._value, store.load_expressions(s, info.expressions_id))
            m.step("extract")
        assert m._expressions.hits >= 3  # trig, dedupe, divide, extract read no rows back


def test_rows_changed_behind_the_cache_are_read_again(tmp_path: Path) -> None:
    with Model(str(tmp_path / "m.db")) as m:
        m.form(str(EXAMPLES / "scara.yaml"))
        for cmd in ("redundant", "choose", "expand"):
            m.step(cmd)
        with m.session(write=True) as s:
            info = store.require_model(s)
            eid = info.expressions_id
            assert eid is not None
            cache = ExpressionCache()
            first = cache.load(s, eid)
            assert cache.load(s, eid) is first
            code = next(c for c, e in first.expressions.items() if e)
            s.execute(update(t.AnalyticAddend).where(t.AnalyticAddend.expressions_id == eid,
                                                     t.AnalyticAddend.code == code)
                      .values(value=t.AnalyticAddend.value * 2.0))
            again = cache.load(s, eid)
            assert again is not first
            mono, k = next(iter(first.expressions[code].items()))
            assert again.expressions[code][mono] == 2.0 * k
