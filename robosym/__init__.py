"""robosym: symbolic dynamic models of robotic mechanisms, formed by Newton–Euler into a
database (the calculating graph), reduced, evaluated and printed.

    with robosym.Model("puma.db") as m:
        m.form("examples/puma560.yaml")
        m.reduce()
        H = m.evaluate(q=[0, 0.5, 0, 0, 0, 0])["H"]

See :mod:`robosym.app.model` and docs/DESIGN.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from robosym.app.model import Model
    from robosym.app.results import Status, StepResult
    from robosym.errors import DatabaseError, InputError, PhaseError, RobosymError

__all__ = ["DatabaseError", "InputError", "Model", "PhaseError", "RobosymError", "Status",
           "StepResult"]


def __getattr__(name: str) -> Any:
    # Imported on first use: `robosym --help` and Ctrl-C handling stay fast.
    if name == "Model":
        from robosym.app.model import Model

        return Model
    if name in ("Status", "StepResult", "FormResult", "RunResult"):
        from robosym.app import results

        return getattr(results, name)
    if name in ("DatabaseError", "InputError", "PhaseError", "RobosymError"):
        from robosym import errors

        return getattr(errors, name)
    raise AttributeError(f"module 'robosym' has no attribute {name!r}")
