"""The formers of the on-request quantities: one registry, one interface.

Pure module.  :func:`robosym.formation.newton_euler.form_graph` forms the dynamic model
(H, C, G, B, P and F) and then, for each :class:`Former` of :data:`FORMERS` in order whose
formation option is chosen, calls its ``form`` with the :class:`Formation` so far.  A former
declares

* ``option``: the :class:`~robosym.core.options.FormOptions` field that asks for it; the
  quantities it adds are those whose :class:`~robosym.core.quantities.QuantitySpec` names that
  option (:func:`adds`);
* ``needs``: what it cannot be formed without, as a check of the mechanism and the options
  that returns the one-line reason it refuses (or None); every chosen former is checked before
  anything is formed;
* ``form``: what it adds: elements appended to ``formation.elements``, through the builder.

The order of :data:`FORMERS` is the order of formation (it fixes the variables' codes, so the
printed code of a model does not change when a former is added at the end).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from robosym.core import quantities as qty
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.core.options import FormOptions
from robosym.formation import coriolis_form
from robosym.formation.centroidal import form_centroidal
from robosym.formation.derivatives import form_derivatives
from robosym.formation.forward_dynamics import check_forward_dynamics, form_FD
from robosym.formation.frame_kinematics import form_frames
from robosym.formation.graph_builder import GraphBuilder
from robosym.formation.kinematics import JointInputs, Kinematics, joint_kinematics
from robosym.formation.regressor import check_identifiable, form_Y


@dataclass
class Formation:
    """What the formation of the dynamic model leaves for the formers.

    ``mech``: the mechanism as formed (Khalil's customised frames when numeric), ``given``:
    as loaded (the frames' poses are formed in its frames); ``kin``: the joint kinematics of
    ``mech``; ``grav``: −gravity in base axes; ``B_code``: the closure matrix's element codes
    ((i, l) → code); ``F_code``: the friction elements' codes (coordinate → code)."""

    b: GraphBuilder
    mech: Mechanism
    given: Mechanism
    kin: Kinematics
    inputs: JointInputs
    grav: np.ndarray
    options: FormOptions
    elements: list[Element]
    B_code: Mapping[tuple[int, int], int] = field(default_factory=dict)
    F_code: Mapping[int, int] = field(default_factory=dict)

    def given_kinematics(self) -> Kinematics:
        """The joint kinematics in the given frames (the formed ones when they are the same)."""
        if self.given is self.mech:
            return self.kin
        return joint_kinematics(self.b, self.given, self.inputs.sc)


@dataclass(frozen=True)
class Former:
    """One on-request quantity's formation (module docstring)."""

    option: str
    form: Callable[[Formation], None]
    needs: Callable[[Mechanism, FormOptions], str | None] = lambda mech, options: None

    def wanted(self, options: FormOptions) -> bool:
        return bool(getattr(options, self.option))


def adds(former: Former) -> tuple[str, ...]:
    """The quantity kinds a former adds: those whose spec names its option."""
    return tuple(k for k in qty.ORDER if qty.SPECS[k].option == former.option)


def _regressor_needs(mech: Mechanism, options: FormOptions) -> str | None:
    check_identifiable(mech)  # its own one-line refusals (closures, coupled mimics)
    return None


def _no_coupled_mimic(what: str, also: Callable[[Mechanism, FormOptions], str | None]
                      ) -> Callable[[Mechanism, FormOptions], str | None]:
    def needs(mech: Mechanism, options: FormOptions) -> str | None:
        if mech.mimics:
            return (f"{what} not formed for a mechanism with coupled mimic joints yet; use "
                    "--mimic independent")
        return also(mech, options)
    return needs


def _form_Y(f: Formation) -> None:
    form_Y(f.b, f.mech, f.elements)


def _form_Cm(f: Formation) -> None:
    coriolis_form.form_Cm(f.b, f.mech, f.kin, f.inputs, f.options.symbolic_inertia, f.elements)


def _form_frames(f: Formation) -> None:
    form_frames(f.b, f.given, f.given_kinematics(), f.options.frames, f.elements,
                f.inputs.root)


def _form_centroidal(f: Formation) -> None:
    form_centroidal(f.b, f.mech, f.kin, f.inputs.root, f.options.symbolic_inertia, f.elements)


def _form_FD(f: Formation) -> None:
    form_FD(f.b, f.mech, f.kin, f.inputs, f.grav, f.options.symbolic_inertia, f.elements,
            f.B_code, f.F_code)


def _form_derivatives(f: Formation) -> None:
    form_derivatives(f.b, f.mech, f.inputs, f.elements, f.options.forward_dynamics,
                     (f.kin, f.grav, f.options.symbolic_inertia))


FORMERS: tuple[Former, ...] = (
    Former("identification", _form_Y, _regressor_needs),
    Former("coriolis_matrix", _form_Cm,
           _no_coupled_mimic("the Coriolis matrix is", lambda m, o: None)),
    Former("frames", _form_frames,
           _no_coupled_mimic("frame poses/Jacobians are", lambda m, o: None)),
    Former("forward_dynamics", _form_FD, lambda m, o: check_forward_dynamics(m)),
    Former("derivatives", _form_derivatives),
    Former("centroidal", _form_centroidal,
           _no_coupled_mimic("the centroidal quantities are", lambda m, o: None)),
)


def chosen(mech: Mechanism, options: FormOptions) -> list[Former]:
    """The formers ``options`` asks for, each checked against ``mech`` (InputError naming what
    is not formed, before anything is)."""
    from robosym.errors import InputError

    out = []
    for former in FORMERS:
        if former.wanted(options):
            reason = former.needs(mech, options)
            if reason is not None:
                raise InputError(reason)
            out.append(former)
    return out
