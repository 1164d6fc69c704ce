"""model_element.quantity holds the new quantities: Cm, T:<link>, J:<link>

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-20 12:00:00.000000
"""
from __future__ import annotations

import sqlalchemy as sa
from alembic import op


revision = '0002'
down_revision = '0001'
branch_labels = None
depends_on = None

OLD_CHECK = "quantity IN ('H','C','G','B','P')"
NEW_CHECK = ("quantity IN ('H','C','G','B','P','Cm') OR quantity LIKE 'T:_%' "
             "OR quantity LIKE 'J:_%'")


def upgrade() -> None:
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.alter_column('quantity', existing_type=sa.String(length=1),
                              type_=sa.String(length=210), existing_nullable=False)
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), NEW_CHECK)


def downgrade() -> None:
    op.execute("DELETE FROM model_element WHERE quantity NOT IN ('H','C','G','B','P')")
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.alter_column('quantity', existing_type=sa.String(length=210),
                              type_=sa.String(length=1), existing_nullable=False)
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), OLD_CHECK)
