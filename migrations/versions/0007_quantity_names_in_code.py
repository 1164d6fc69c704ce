"""model_element.quantity is no longer a CHECK list: the names a model may hold are those of
the table of quantities (robosym.core.quantities.SPECS), checked when a model is written
(robosym.db.store.write_elements), so that a new quantity needs no migration

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-22 05:30:00.000000
"""
from __future__ import annotations

from alembic import op

revision = '0007'
down_revision = '0006'
branch_labels = None
depends_on = None

NAMED_CHECK = "length(quantity) > 0"
OLD_CHECK = ("quantity IN ('H','C','G','B','P','Cm','F','Y','Yb','FD','FDsigma','gamma') "
             "OR quantity LIKE 'T:_%' OR quantity LIKE 'J:_%'")


def upgrade() -> None:
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), NAMED_CHECK)


def downgrade() -> None:
    op.execute("DELETE FROM model_element WHERE NOT (" + OLD_CHECK + ")")
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), OLD_CHECK)
