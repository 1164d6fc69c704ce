"""The application: :class:`~robosym.app.model.Model` (the library API), the registry of
reduction steps (:mod:`~robosym.app.steps`) and the runner that applies one in its
transactions (:mod:`~robosym.app.runner`), the formation options, the database evaluation
(num_values) and the results the Model returns.
"""
