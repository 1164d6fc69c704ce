"""The mechanism that a model's formation options make of the loaded one (numeric, mimic
joints, floating base).  The options themselves are :class:`robosym.core.options.FormOptions`.

Pure module (no database).
"""

from __future__ import annotations

from robosym.core.mechanism import Mechanism
from robosym.core.options import FormOptions


def prepare_mechanism(mechanism: str | Mechanism, options: FormOptions) -> Mechanism:
    """The mechanism to form: loaded (a mechanism file's path) unless given, its symbolic
    parameters replaced by their nominal values when ``options.numeric``, each mimic joint its
    own coordinate when ``options.mimic`` is "independent"
    (:mod:`robosym.formation.mimic`), the root floating when ``options.floating``
    (:mod:`robosym.formation.floating`).  InputError for a bad file."""
    from robosym.formation.floating import floating as with_floating_base
    from robosym.formation.mimic import independent
    from robosym.loaders import load_mechanism

    mech = mechanism if isinstance(mechanism, Mechanism) else load_mechanism(mechanism)
    if options.numeric:
        mech = mech.numeric()
    if options.mimic == "independent":
        mech = independent(mech)
    return with_floating_base(mech) if options.floating else mech
