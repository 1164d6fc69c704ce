"""model_element.quantity holds the quantities of friction, identification and forward
dynamics: F (friction torques), Y (regressor), Yb (base regressor), FD (forward dynamics
q̈), FDsigma (constraint forces σ of the constrained forward dynamics), gamma (γ = (d/dt Bᵀ) q̇)

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15 04:10:00.000000
"""
from __future__ import annotations

from alembic import op


revision = '0003'
down_revision = '0002'
branch_labels = None
depends_on = None

OLD_CHECK = ("quantity IN ('H','C','G','B','P','Cm') OR quantity LIKE 'T:_%' "
             "OR quantity LIKE 'J:_%'")
NEW_CHECK = ("quantity IN ('H','C','G','B','P','Cm','F','Y','Yb','FD','FDsigma','gamma') "
             "OR quantity LIKE 'T:_%' OR quantity LIKE 'J:_%'")


def upgrade() -> None:
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), NEW_CHECK)


def downgrade() -> None:
    op.execute("DELETE FROM model_element WHERE quantity IN "
               "('F','Y','Yb','FD','FDsigma','gamma')")
    with op.batch_alter_table('model_element', schema=None) as batch_op:
        batch_op.drop_constraint(op.f('ck_model_element_quantity_name'), type_='check')
        batch_op.create_check_constraint(op.f('ck_model_element_quantity_name'), OLD_CHECK)
