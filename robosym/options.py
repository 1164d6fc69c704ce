"""The formation options a model is stored with (``mechanism.options``, JSON), and which of
them make another model when they differ (``run`` resumes a model only if they agree).

Pure module.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


def form_options(*, numeric: bool = False, symbolic_inertia: bool = False,
                 identification: bool = False, mimic: str = "coupled",
                 frames: Sequence[str | int] = (), floating: bool = False,
                 coriolis_matrix: bool = False, forward_dynamics: bool = False
                 ) -> dict[str, Any]:
    """The formation choices as stored in ``mechanism.options`` (the on-request ones only
    when chosen)."""
    return {"numeric": numeric, "symbolic_inertia": symbolic_inertia or identification,
            "mimic": mimic, **({"identification": True} if identification else {}),
            **({"frames": [str(f) for f in frames]} if frames else {}),
            **({"floating": True} if floating else {}),
            **({"coriolis_matrix": True} if coriolis_matrix else {}),
            **({"forward_dynamics": True} if forward_dynamics else {})}


def form_choices(options: Mapping[str, Any]) -> tuple[Any, ...]:
    """The choices of stored options that make another model when they differ."""
    return (bool(options.get("numeric")), bool(options.get("symbolic_inertia")),
            bool(options.get("identification")), options.get("mimic", "coupled"),
            list(options.get("frames", [])), bool(options.get("floating")),
            bool(options.get("coriolis_matrix")), bool(options.get("forward_dynamics")))
