"""The formation options a model is stored with (``mechanism.options``, JSON), which of them
make another model when they differ (``run`` resumes a model only if they agree), and the
mechanism they make of the loaded one (numeric, mimic joints, floating base).

Pure module (no database).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from robosym.core.mechanism import Mechanism
from robosym.errors import InputError


def form_options(*, numeric: bool = False, symbolic_inertia: bool = False,
                 identification: bool = False, mimic: str = "coupled",
                 frames: Sequence[str | int] = (), floating: bool = False,
                 coriolis_matrix: bool = False, forward_dynamics: bool = False,
                 centroidal: bool = False) -> dict[str, Any]:
    """The formation choices as stored in ``mechanism.options`` (the on-request ones only
    when chosen)."""
    return {"numeric": numeric, "symbolic_inertia": symbolic_inertia or identification,
            "mimic": mimic, **({"identification": True} if identification else {}),
            **({"frames": [str(f) for f in frames]} if frames else {}),
            **({"floating": True} if floating else {}),
            **({"coriolis_matrix": True} if coriolis_matrix else {}),
            **({"forward_dynamics": True} if forward_dynamics else {}),
            **({"centroidal": True} if centroidal else {})}


def form_choices(options: Mapping[str, Any]) -> tuple[Any, ...]:
    """The choices of stored options that make another model when they differ."""
    return (bool(options.get("numeric")), bool(options.get("symbolic_inertia")),
            bool(options.get("identification")), options.get("mimic", "coupled"),
            list(options.get("frames", [])), bool(options.get("floating")),
            bool(options.get("coriolis_matrix")), bool(options.get("forward_dynamics")),
            bool(options.get("centroidal")))


def prepare_mechanism(mechanism: str | Mechanism, numeric: bool = False,
                      mimic: str = "coupled", floating: bool = False) -> Mechanism:
    """The mechanism to form: loaded (a YAML, JSON or URDF path) unless given, its symbolic
    parameters replaced by their nominal values when ``numeric``, each mimic joint its own
    coordinate when ``mimic`` is "independent" (:mod:`robosym.formation.mimic`), the root floating
    when ``floating`` (:mod:`robosym.formation.floating`).  InputError for a bad file or choice."""
    from robosym.formation.floating import floating as with_floating_base
    from robosym.formation.mimic import MIMIC_MODES, independent
    from robosym.loaders import load_mechanism

    mech = mechanism if isinstance(mechanism, Mechanism) else load_mechanism(mechanism)
    if numeric:
        mech = mech.numeric()
    if mimic not in MIMIC_MODES:
        raise InputError(f"--mimic must be one of {', '.join(MIMIC_MODES)}, not {mimic!r}")
    if mimic == "independent":
        mech = independent(mech)
    return with_floating_base(mech) if floating else mech
