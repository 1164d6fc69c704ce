"""What the library's methods return (:class:`robosym.app.model.Model`): plain dataclasses that
the CLI formats and a notebook reads."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from robosym.core.opcount import OpCount


@dataclass
class FormResult:
    """graph_form's outcome: the model's name and joints, the graph's size, the time and the
    operation count of the formed graph, and the loader's warnings."""

    name: str
    joints: list[str]
    variables: int
    addends: int
    factors: int
    seconds: float
    warnings: list[str] = field(default_factory=list)
    cost: OpCount = field(default_factory=OpCount)
    floating: bool = False  # the root link is a free body (robosym.formation.floating)
    friction_joints: int = 0  # joints whose friction the file gives (kept or not) ...
    file_joints: int = 0  # ... of this many moving joints (mimic joints included)
    friction: bool = True  # that friction is in the model (False: form --no-friction)


@dataclass
class StepResult:
    """One reduction step's outcome, as written to the pass log."""

    command: str
    method: str
    phase_from: str
    phase_to: str
    before: OpCount
    after: OpCount
    seconds: float
    note: str
    cannot_pay: tuple[str, ...] = ()  # quantities a further round cannot pay for (extract)
    skipped: tuple[tuple[str, str], ...] = ()  # (quantity, the steps skipped for it and why)


@dataclass
class Status:
    """What ``robosym status`` shows: phase, counts per table, variables by type and level,
    operation count and the model's pass log (the rows per table are the model's).  ``model``
    (the model's name) is None when the database holds no such model (then only
    ``database``, ``tables``, ``phase`` and ``next`` are meaningful)."""

    database: str
    tables: dict[str, int]
    phase: dict[str, Any]
    next: str
    pass_log: list[dict[str, Any]] = field(default_factory=list)
    model: str | None = None
    joints: list[str] = field(default_factory=list)
    joint_kinds: list[str] = field(default_factory=list)
    n_constraints: int = 0
    reduced: bool = False
    variables_by_type_level: dict[str, dict[str, int]] = field(default_factory=dict)
    max_level: int = 0
    elements: dict[str, dict[str, int]] = field(default_factory=dict)
    forms: dict[str, str] = field(default_factory=dict)
    operations: dict[str, int] = field(default_factory=dict)
    # each quantity's count alone (shared variables in each), when there are no expressions
    operations_by_quantity: dict[str, dict[str, int]] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    parameters: dict[str, float] = field(default_factory=dict)
    identification: dict[str, Any] | None = None  # standard parameters, b, relations
    mechanism: str | None = None

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if self.model is None:
            return {k: d[k] for k in ("database", "tables", "pass_log", "phase", "next")}
        return d


@dataclass
class ModelSummary:
    """One line of ``robosym list``: a model's name, mechanism, joints, phase, operation
    count after its last step (from the pass log) and that step."""

    name: str
    mechanism: str
    joints: int
    phase: str
    operations: int | None
    last_step: str | None
    last_finished: str | None
    # the quantities of a whole-model reduce's second round still to run (steps.PENDING_ROUND)
    second_round: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class RunResult:
    """The main job's outcome: how the model got there (formed anew or resumed), the steps
    run, the printed code and the quantities the operation counts cover."""

    form: FormResult | None
    resumed_from: str | None
    steps: list[StepResult]
    code: str
    quantities: list[str]
    start_cost: OpCount


@dataclass
class BaseResult:
    """``robosym base``: the standard parameters π (order of Y's columns), the base
    parameters' names, their relations β = π_b + K π_d as [(standard, coefficient)] (the own
    standard parameter first, coefficient 1), the states stacked and the time."""

    standard: list[str]
    names: list[str]
    relations: list[list[tuple[str, float]]]
    states: int
    seconds: float

    @property
    def b(self) -> int:
        return len(self.names)

    def lines(self) -> list[str]:
        from robosym.formation.base_parameters import relation_text

        return [f"{n} = {relation_text(r)}"
                for n, r in zip(self.names, self.relations, strict=True)]

    def as_dict(self) -> dict[str, Any]:
        return {"standard_parameters": self.standard, "b": self.b, "states": self.states,
                "base_parameters": [
                    {"name": n, "terms": [{"parameter": p, "coefficient": k} for p, k in r]}
                    for n, r in zip(self.names, self.relations, strict=True)]}


__all__ = ["BaseResult", "FormResult", "ModelSummary", "RunResult", "Status", "StepResult"]
