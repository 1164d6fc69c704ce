"""The database: the tables (:mod:`~robosym.db.schema`, the one module that knows them),
engines and transactions (:mod:`~robosym.db.database`), bulk reads and writes of the
in-memory containers (:mod:`~robosym.db.store`, :mod:`~robosym.db.bulk`,
:mod:`~robosym.db.edits`), the pass log and base parameters (:mod:`~robosym.db.records`).
Library functions here take a session and never commit: the caller owns the transaction.
"""
