"""Formation (the paper's graph_form): a :class:`~robosym.core.mechanism.Mechanism` into a
calculating graph.

Pure: no database.  :func:`~robosym.formation.newton_euler.form_graph` is the entry; each
quantity's former is a module of its own (CRBA, Coriolis matrix, forward dynamics, frames,
regressor, friction, mimic coupling, floating base, closure).
"""
