"""model_element.quantity holds the centroidal quantities: com (centre of mass), Jcom (its
Jacobian) and Ag (the centroidal momentum map)

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-22 05:00:00.000000
"""
from __future__ import annotations

from alembic import op


revision = '0007'
down_revision = '0006'
branch_labels = None
depends_on = None

OLD_CHECK = ("quantity IN ('H','C','G','B','P','Cm','F','Y','Yb','FD','FDsigma','gamma') "
             "OR quantity LIKE 'T:_%' OR quantity LIKE 'J:_%'")
NEW_CHECK = ("quantity IN ('H','C','G','B','P','Cm','F','Y','Yb','FD','FDsigma','gamma',"
             "'com','Jcom','Ag') OR quantity LIKE 'T:_%' OR quantity LIKE 'J:_%'")


def upgrade() -> None:
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), NEW_CHECK)


def downgrade() -> None:
    op.execute("DELETE FROM model_element WHERE quantity IN ('com','Jcom','Ag')")
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), OLD_CHECK)
