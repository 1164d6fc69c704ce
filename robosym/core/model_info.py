"""The record of a stored model that every command needs: which graph, its phase, the joints
and the formation options (``mechanism.options``).  Pure: the database layer fills it
(:func:`robosym.db.store.model_info`), everything above reads it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class ModelInfo:
    """What every command needs to know of the stored model."""

    mechanism_id: int
    graph_id: int
    name: str
    joint_names: list[str]
    joint_kinds: list[str]
    n: int
    n_constraints: int
    graph_phase: int
    expressions_id: int | None
    expr_phase: int
    options: dict[str, Any]
    model: str = ""  # the model's name (calculating_graph.name); ``name`` is the mechanism's

    @property
    def floating(self) -> bool:
        """The base floats (robosym.formation.floating): q has n + 1 entries (the quaternion)."""
        return bool(self.options.get("floating"))

    @property
    def nq(self) -> int:
        return self.n + 1 if self.floating else self.n
