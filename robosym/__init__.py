"""robosym: symbolic dynamic models of robotic mechanisms, formed by Newton–Euler into a
database (the calculating graph), reduced, evaluated and printed."""

__version__ = "0.1.0"
