"""The core: what every layer shares and nothing of the database or of a method.

The mechanism description (:mod:`~robosym.core.mechanism`), polynomials
(:mod:`~robosym.core.poly`), the calculating graph and the analytic expressions
(:mod:`~robosym.core.graph`, :mod:`~robosym.core.analytic`), the table of quantities
(:mod:`~robosym.core.quantities`), the operation count (:mod:`~robosym.core.opcount`), the
phases of the paper's state machine (:mod:`~robosym.core.phases`) and the record of a stored
model (:mod:`~robosym.core.model_info`).  Imports nothing of robosym but :mod:`robosym.errors`.
"""
