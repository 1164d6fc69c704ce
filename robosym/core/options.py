"""The formation options of a model, declared once.

Pure module.  :class:`FormOptions` is the one object that carries a model's formation choices
through the layers: the CLI derives its flags from the fields' metadata
(:func:`robosym.interface.cli.formation_options`), :class:`robosym.Model` takes it (or the same
choices as keywords) in ``form`` and ``run``, formation reads it
(:func:`robosym.formation.newton_euler.form_graph` and the formers of
:mod:`robosym.formation.formers`), and the database keeps it as ``mechanism.options`` (JSON,
:meth:`FormOptions.stored`).  Two models whose options differ are two models: ``run`` resumes
a stored model only when :meth:`FormOptions.choices` agree.

Adding an option is adding a field here with its :func:`option` metadata (docs/DESIGN.md,
"Adding a quantity").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

from robosym.errors import InputError

#: the commands a formation option can be given to
FORM, RUN, RUN_MANY = "form", "run", "run-many"
ALL_COMMANDS = (FORM, RUN, RUN_MANY)
MIMIC_MODES = ("coupled", "independent")


def option(flag: str, help: str, *, commands: Sequence[str] = ALL_COMMANDS,
           stored_always: bool = False, another_model: bool = True,
           **extra: Any) -> dict[str, Any]:
    """The metadata of one formation option: its CLI ``flag`` (``--x`` for a switch,
    ``--x/--no-x`` for a default-on switch, a ``choices`` tuple or ``multiple`` for the others),
    its ``help``, the ``commands`` that offer it, and whether it is always written into the
    stored options (``stored_always``; the others only when they differ from the default, so
    that the options of older models read the same), and whether a model formed with
    another value is another model (``another_model``: False for how a file is read)."""
    return {"flag": flag, "help": help, "commands": tuple(commands),
            "stored_always": stored_always, "another_model": another_model, **extra}


@dataclass(frozen=True)
class FormOptions:
    """The formation choices of one model.  Each field's metadata is its CLI flag and help."""

    numeric: bool = field(default=False, metadata=option(
        "--numeric", "substitute nominal values for named parameters", commands=(FORM,),
        stored_always=True))
    symbolic_inertia: bool = field(default=False, metadata=option(
        "--symbolic-inertia", "make every link's M, MX.., XX.. symbolic (model linear in them)",
        commands=(FORM,), stored_always=True))
    mimic: str = field(default="coupled", metadata=option(
        "--mimic", "URDF mimic joints: follow their source (model in the independent "
        "coordinates) or each its own coordinate", choices=MIMIC_MODES, stored_always=True))
    identification: bool = field(default=False, metadata=option(
        "--identification", "the ten inertial parameters of every link and Ia, Fv, Fc, Fo of "
        "every joint symbolic, and the regressor Y (P = Y pi); then 'robosym base'",
        commands=(FORM,)))
    frames: tuple[str, ...] = field(default=(), metadata=option(
        "--frame", "also form the pose T:LINK and Jacobian J:LINK of this link (body name or "
        "1-based number; repeatable)", multiple=True))
    floating: bool = field(default=False, metadata=option(
        "--floating", "the root link floats (Pinocchio's free-flyer joint): q = base position, "
        "quaternion x y z w, joints; v = base twist in the base frame (linear, angular), joint "
        "rates"))
    coriolis_matrix: bool = field(default=False, metadata=option(
        "--coriolis-matrix", "also form the Coriolis matrix Cm (Cm q̇ = q̇ᵀCq̇); eval gives Cm "
        "from C without it"))
    forward_dynamics: bool = field(default=False, metadata=option(
        "--forward-dynamics", "also form the forward dynamics FD (qdd from tau; eval --tau, "
        "print FD)"))
    derivatives: bool = field(default=False, metadata=option(
        "--derivatives", "also form dP_dq, dP_dqd (and with --forward-dynamics dFD_dq, "
        "dFD_dqd, dFD_dtau): the derivatives of the dynamics, Pinocchio's "
        "computeRNEADerivatives/computeABADerivatives"))
    centroidal: bool = field(default=False, metadata=option(
        "--centroidal", "also form the centre of mass com, its Jacobian Jcom and the "
        "centroidal momentum map Ag (Pinocchio's centerOfMass, jacobianCenterOfMass, "
        "computeCentroidalMap)"))
    friction: bool = field(default=True, metadata=option(
        "--no-friction", "leave the joint friction of the file out (URDF <dynamics damping "
        "friction>, YAML friction): P is the textbook rigid-body model, Pinocchio's rnea; the "
        "armature (rotor inertia, in H) is no friction and stays [default: the file's "
        "friction is in P and F]"))
    accept_invalid_inertia: bool = field(default=False, metadata=option(
        "--accept-invalid-inertia", "load inertia tensors that are not positive "
        "semi-definite as given (as Pinocchio does), with one warning, instead of refusing "
        "the file", another_model=False))

    def __post_init__(self) -> None:
        if self.mimic not in MIMIC_MODES:
            raise InputError(f"--mimic must be one of {', '.join(MIMIC_MODES)}, "
                             f"not {self.mimic!r}")
        object.__setattr__(self, "frames", tuple(str(f) for f in self.frames))
        if self.identification and not self.symbolic_inertia:
            object.__setattr__(self, "symbolic_inertia", True)  # its inertial half

    @classmethod
    def of(cls, options: FormOptions | None = None, **choices: Any) -> FormOptions:
        """``options`` with ``choices`` (keywords named as the fields) put over it; an unknown
        keyword is an InputError."""
        base = options or cls()
        unknown = set(choices) - {f.name for f in fields(cls)}
        if unknown:
            raise InputError(f"unknown formation option(s): {', '.join(sorted(unknown))}")
        return replace(base, **choices) if choices else base

    @classmethod
    def from_stored(cls, stored: Mapping[str, Any]) -> FormOptions:
        """The options of a stored model (``mechanism.options``); keys that are no option
        (the source path, the parameters) are ignored."""
        names = {f.name for f in fields(cls)}
        given: dict[str, Any] = {k: (tuple(v) if k == "frames" else v)
                                 for k, v in stored.items() if k in names}
        return cls(**given)

    def stored(self) -> dict[str, Any]:
        """The JSON object stored as ``mechanism.options``: the options marked
        ``stored_always`` and every other one that differs from its default."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.metadata["stored_always"] or value != f.default:
                out[f.name] = list(value) if isinstance(value, tuple) else value
        return out

    def choices(self) -> tuple[Any, ...]:
        """What makes another model when it differs: every option but how the file is read
        (``another_model=False``)."""
        return tuple(getattr(self, f.name) for f in fields(self)
                     if f.metadata["another_model"])

    def on(self, command: str) -> dict[str, Any]:
        """The options that ``command`` offers, as keywords (for a model that command
        resumes: the others keep their defaults)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if command in f.metadata["commands"]}


def option_fields(command: str) -> list[Any]:
    """The fields of :class:`FormOptions` that ``command`` offers, in declaration order."""
    return [f for f in fields(FormOptions) if command in f.metadata["commands"]]
