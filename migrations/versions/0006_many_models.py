"""Many models in one database: calculating_graph.name, unique; server sequences for the
addend ids, so that writers of different models insert at the same time

Every model is a calculating_graph row with a name (by default its mechanism's name).  A
database made before this revision holds one model: it is named after its mechanism, in
place, nothing else changes.  (Should an odd file hold two graphs of one mechanism name,
the later ones get "-<id>" appended.)

The column is added in place (ALTER TABLE ADD COLUMN, NOT NULL DEFAULT ''): rebuilding
calculating_graph the batch way would, with SQLite's foreign keys on, cascade the DROP of the
old table to every graph_variable, model_element, ... row.

On PostgreSQL graph_addend.id and analytic_addend.id are now drawn from their sequences
(robosym.db.store.new_ids) instead of max(id) + 1, which two concurrent writers would both
take; the sequences are moved past the ids already used.

Revision ID: 0006
Revises: 0004
Create Date: 2026-12-15 04:20:00.000000
"""
from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0006'
down_revision = '0004'
branch_labels = None
depends_on = None

SEQUENCE_TABLES = ('graph_addend', 'analytic_addend')


def upgrade() -> None:
    op.add_column('calculating_graph',
                  sa.Column('name', sa.String(length=200), nullable=False, server_default=''))
    op.execute("UPDATE calculating_graph SET name = (SELECT m.name FROM mechanism m "
               "WHERE m.id = calculating_graph.mechanism_id)")
    op.execute("UPDATE calculating_graph SET name = substr(name, 1, 180) || '-' || "
               "CAST(id AS VARCHAR(12)) WHERE id NOT IN "
               "(SELECT min(id) FROM calculating_graph GROUP BY name)")
    op.create_index('uq_calculating_graph_name', 'calculating_graph', ['name'], unique=True)
    if op.get_bind().dialect.name == 'postgresql':
        for table in SEQUENCE_TABLES:
            op.execute(f"SELECT setval(pg_get_serial_sequence('{table}', 'id'), "
                       f"coalesce((SELECT max(id) FROM {table}), 0) + 1, false)")


def downgrade() -> None:
    n = op.get_bind().execute(sa.text("SELECT count(*) FROM calculating_graph")).scalar() or 0
    if n > 1:
        raise RuntimeError(f"the database holds {n} models; a revision before 0006 holds "
                           "one: destroy all but one first")
    op.drop_index('uq_calculating_graph_name', table_name='calculating_graph')
    op.drop_column('calculating_graph', 'name')
