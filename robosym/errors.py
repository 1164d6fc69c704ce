"""The small error hierarchy of robosym.

Every error a user can cause is a :class:`RobosymError`; the CLI turns it into one readable
line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations


class RobosymError(Exception):
    """Base class of every error robosym reports to its user."""


class InputError(RobosymError):
    """A mechanism file (YAML, JSON or URDF) or a command-line value is invalid."""


class PhaseError(RobosymError):
    """A command was run in a phase of the state machine (Fig. 3) that does not allow it."""


class DatabaseError(RobosymError):
    """model.db is missing, not a robosym database, at another schema revision, or busy."""


class RobosymWarning(UserWarning):
    """Something robosym corrected in its input and says so (the CLI: one line on stderr)."""
