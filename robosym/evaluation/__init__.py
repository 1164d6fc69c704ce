"""Numerical evaluation of a calculating graph in memory (NumPy), no database: the inputs of
an evaluation (:mod:`~robosym.evaluation.states`) and the compiled batch plan
(:mod:`~robosym.evaluation.evaluate`).  The database's level-ordered evaluation, the paper's
num_values, is :mod:`robosym.app.num_values`.
"""
