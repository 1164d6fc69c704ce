"""base_parameter and base_relation: the base parameters of the identification model
(robosym base), keyed by calculating_graph.id with ON DELETE CASCADE

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-15 04:30:00.000000
"""
from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0004'
down_revision = '0003'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        'base_parameter',
        sa.Column('graph_id', sa.Integer(), nullable=False),
        sa.Column('position', sa.Integer(), nullable=False),
        sa.Column('name', sa.String(length=40), nullable=False),
        sa.Column('standard', sa.String(length=40), nullable=False),
        sa.ForeignKeyConstraint(['graph_id'], ['calculating_graph.id'],
                                name=op.f('fk_base_parameter_graph_id_calculating_graph'),
                                ondelete='CASCADE'),
        sa.PrimaryKeyConstraint('graph_id', 'position', name=op.f('pk_base_parameter')),
    )
    op.create_table(
        'base_relation',
        sa.Column('graph_id', sa.Integer(), nullable=False),
        sa.Column('position', sa.Integer(), nullable=False),
        sa.Column('standard', sa.String(length=40), nullable=False),
        sa.Column('coefficient', sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(['graph_id', 'position'],
                                ['base_parameter.graph_id', 'base_parameter.position'],
                                name='fk_base_relation_parameter', ondelete='CASCADE'),
        sa.ForeignKeyConstraint(['graph_id'], ['calculating_graph.id'],
                                name=op.f('fk_base_relation_graph_id_calculating_graph'),
                                ondelete='CASCADE'),
        sa.PrimaryKeyConstraint('graph_id', 'position', 'standard',
                                name=op.f('pk_base_relation')),
    )


def downgrade() -> None:
    op.drop_table('base_relation')
    op.drop_table('base_parameter')
