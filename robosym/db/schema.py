"""The tables of model.db: one per class of the paper's class diagram (Fig. 1), and beside them
the mechanism, the model's elements and the pass log.

This is the one module that knows the table shapes.  SQLAlchemy 2 typed ORM models; the heavy
passes use the ``__table__`` objects with Core statements.

| paper class                      | table                 |
|----------------------------------|-----------------------|
| Calculating graph                | calculating_graph     |
| Graph variable                   | graph_variable        |
| Graph addends                    | graph_addend          |
| (aggregation addend → variable)  | graph_factor          |
| Analytic expressions             | analytic_expressions  |
| Analytic variable (Main analytic variable / Elementary variable) | analytic_variable (kind) |
| Analytic addends                 | analytic_addend       |
| Factor (association class)       | factor                |

A graph variable is identified by (graph, code), as the paper's *code* attribute identifies
it uniquely in its graph; a graph addend's ``code`` is its left-hand-side variable.
"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from sqlalchemy import (
    CheckConstraint,
    Float,
    ForeignKey,
    ForeignKeyConstraint,
    Index,
    Integer,
    MetaData,
    String,
    Text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, configure_mappers, mapped_column

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}

intpk = Annotated[int, mapped_column(Integer, primary_key=True)]
name_str = Annotated[str, mapped_column(String(200))]


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)


class Mechanism(Base):
    """The mechanism the model is of: its source document, joint names and order."""

    __tablename__ = "mechanism"

    id: Mapped[intpk]
    name: Mapped[name_str]
    source_format: Mapped[str] = mapped_column(String(10))
    source_document: Mapped[str] = mapped_column(Text)
    joint_names: Mapped[str] = mapped_column(Text)  # JSON list, joint 1 first
    joint_kinds: Mapped[str] = mapped_column(Text)  # JSON list: "revolute" | "prismatic"
    n_joints: Mapped[int] = mapped_column(Integer)
    n_constraints: Mapped[int] = mapped_column(Integer, default=0)
    options: Mapped[str] = mapped_column(Text, default="{}")  # JSON: numeric, symbolic_inertia
    created_at: Mapped[datetime]


class CalculatingGraph(Base):
    """The paper's *Calculating graph*: the model as a graph of polynomial expressions.  A
    database holds any number of them, each a model with a unique ``name`` (by default its
    mechanism's name; revision 0006)."""

    __tablename__ = "calculating_graph"
    __table_args__ = (Index("uq_calculating_graph_name", "name", unique=True),)

    id: Mapped[intpk]
    # NOT NULL DEFAULT '': SQLite adds a NOT NULL column in place only with a default, and a
    # rebuilt calculating_graph would cascade its DROP to every model (revision 0006).
    name: Mapped[str] = mapped_column(String(200), server_default="")
    mechanism_id: Mapped[int] = mapped_column(ForeignKey("mechanism.id", ondelete="CASCADE"))
    phase: Mapped[int] = mapped_column(Integer)
    updated_at: Mapped[datetime]


class GraphVariable(Base):
    """The paper's *Graph variable*: code, value, type (0 constant, 1 parameter,
    2 generalized-coordinate quantity, 3 computed) and level."""

    __tablename__ = "graph_variable"
    __table_args__ = (
        CheckConstraint("type BETWEEN 0 AND 3", name="type_range"),
        CheckConstraint("level >= 0", name="level_nonneg"),
        CheckConstraint("(type = 3) = (level > 0)", name="level_matches_type"),
        Index("ix_graph_variable_level", "graph_id", "level"),
    )

    graph_id: Mapped[int] = mapped_column(
        ForeignKey("calculating_graph.id", ondelete="CASCADE"), primary_key=True
    )
    code: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[name_str]
    type: Mapped[int] = mapped_column(Integer)
    level: Mapped[int] = mapped_column(Integer)
    value: Mapped[float | None] = mapped_column(Float)
    input_kind: Mapped[str | None] = mapped_column(String(8))
    input_index: Mapped[int | None] = mapped_column(Integer)
    marked: Mapped[int] = mapped_column(Integer, default=0)


class GraphAddend(Base):
    """The paper's *Graph addends*: ``code`` is the left-hand-side variable, ``value`` the
    constant coefficient."""

    __tablename__ = "graph_addend"
    __table_args__ = (
        ForeignKeyConstraint(
            ["graph_id", "code"],
            ["graph_variable.graph_id", "graph_variable.code"],
            ondelete="CASCADE",
            name="fk_graph_addend_lhs",
        ),
        Index("ix_graph_addend_lhs", "graph_id", "code"),
    )

    id: Mapped[intpk]
    graph_id: Mapped[int] = mapped_column(Integer)
    code: Mapped[int] = mapped_column(Integer)
    value: Mapped[float] = mapped_column(Float)


class GraphFactor(Base):
    """Aggregation of a graph addend with its factors (degree one: a repeated factor is a
    repeated row, told apart by ``position``)."""

    __tablename__ = "graph_factor"
    __table_args__ = (
        ForeignKeyConstraint(
            ["graph_id", "variable_code"],
            ["graph_variable.graph_id", "graph_variable.code"],
            name="fk_graph_factor_variable",
        ),
        Index("ix_graph_factor_variable", "graph_id", "variable_code"),
    )

    addend_id: Mapped[int] = mapped_column(
        ForeignKey("graph_addend.id", ondelete="CASCADE"), primary_key=True
    )
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    graph_id: Mapped[int] = mapped_column(Integer)
    variable_code: Mapped[int] = mapped_column(Integer)


# model_element.quantity: a name of the table of quantities (robosym.core.quantities: H, C,
# G, B, P, Cm, F, Y, Yb, FD, …, or a frame's "T:<link>" / "J:<link>"; a link name has at
# most 200 characters), checked when elements are written (store.write_elements), not by a
# CHECK list, so that a new quantity needs no migration (revision 0007).
QUANTITY_WIDTH = 210
QUANTITY_CHECK = "length(quantity) > 0"


class ModelElement(Base):
    """Which graph variable holds element (i, j, k) of quantity H, C, G, B, P, Cm, T:<link>
    or J:<link> (0-based; H stored for i <= j, C for j <= k; a frame's k is its body index;
    :mod:`robosym.core.quantities`).  Identically zero elements have no row."""

    __tablename__ = "model_element"
    __table_args__ = (
        CheckConstraint(QUANTITY_CHECK, name="quantity_name"),
        ForeignKeyConstraint(
            ["graph_id", "variable_code"],
            ["graph_variable.graph_id", "graph_variable.code"],
            name="fk_model_element_variable",
        ),
    )

    graph_id: Mapped[int] = mapped_column(
        ForeignKey("calculating_graph.id", ondelete="CASCADE"), primary_key=True
    )
    quantity: Mapped[str] = mapped_column(String(QUANTITY_WIDTH), primary_key=True)
    i: Mapped[int] = mapped_column(Integer, primary_key=True)
    j: Mapped[int] = mapped_column(Integer, primary_key=True)
    k: Mapped[int] = mapped_column(Integer, primary_key=True)
    variable_code: Mapped[int] = mapped_column(Integer)
    form: Mapped[str] = mapped_column(String(10), default="recursive")


class AnalyticExpressions(Base):
    """The paper's *Analytic expressions*: the fully developed expressions of the marked
    subgraph."""

    __tablename__ = "analytic_expressions"

    id: Mapped[intpk]
    graph_id: Mapped[int] = mapped_column(ForeignKey("calculating_graph.id", ondelete="CASCADE"))
    phase: Mapped[int] = mapped_column(Integer)


class AnalyticVariable(Base):
    """The paper's *Analytic variable*, specialised by ``kind`` into *Main analytic variable*
    (left-hand side of an expression) and *Elementary variable* (a basic robotic quantity, or
    an opaque graph variable kept by the expansion budget).  ``graph_code`` is the graph
    variable it stands for."""

    __tablename__ = "analytic_variable"
    __table_args__ = (CheckConstraint("kind IN ('main','elementary')", name="kind_name"),)

    expressions_id: Mapped[int] = mapped_column(
        ForeignKey("analytic_expressions.id", ondelete="CASCADE"), primary_key=True
    )
    code: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(10))
    name: Mapped[name_str]
    value: Mapped[float | None] = mapped_column(Float)
    graph_code: Mapped[int | None] = mapped_column(Integer)

    __mapper_args__ = {"polymorphic_on": "kind"}  # noqa: RUF012 (SQLAlchemy's convention)


class MainAnalyticVariable(AnalyticVariable):
    __mapper_args__ = {"polymorphic_identity": "main"}  # noqa: RUF012


class ElementaryVariable(AnalyticVariable):
    __mapper_args__ = {"polymorphic_identity": "elementary"}  # noqa: RUF012


class AnalyticAddend(Base):
    """The paper's *Analytic addends*: ``code`` is the main analytic variable, ``value`` the
    coefficient."""

    __tablename__ = "analytic_addend"
    __table_args__ = (
        ForeignKeyConstraint(
            ["expressions_id", "code"],
            ["analytic_variable.expressions_id", "analytic_variable.code"],
            ondelete="CASCADE",
            name="fk_analytic_addend_main",
        ),
        Index("ix_analytic_addend_main", "expressions_id", "code"),
    )

    id: Mapped[intpk]
    expressions_id: Mapped[int] = mapped_column(Integer)
    code: Mapped[int] = mapped_column(Integer)
    value: Mapped[float] = mapped_column(Float)


class Factor(Base):
    """The association class *Factor*: an analytic addend's factor and its *degree*."""

    __tablename__ = "factor"
    __table_args__ = (
        CheckConstraint("degree >= 1", name="degree_positive"),
        ForeignKeyConstraint(
            ["expressions_id", "variable_code"],
            ["analytic_variable.expressions_id", "analytic_variable.code"],
            name="fk_factor_variable",
        ),
        Index("ix_factor_variable", "expressions_id", "variable_code"),
    )

    addend_id: Mapped[int] = mapped_column(
        ForeignKey("analytic_addend.id", ondelete="CASCADE"), primary_key=True
    )
    variable_code: Mapped[int] = mapped_column(Integer, primary_key=True)
    expressions_id: Mapped[int] = mapped_column(Integer)
    degree: Mapped[int] = mapped_column(Integer)


class PassLog(Base):
    """One row per pass run: what ran, when, how long, rows and operation counts before and
    after (mul, add, fn), and a note (e.g. which form the cost gate kept)."""

    __tablename__ = "pass_log"

    id: Mapped[intpk]
    graph_id: Mapped[int | None] = mapped_column(Integer)
    pass_name: Mapped[str] = mapped_column(String(40))
    started_at: Mapped[datetime]
    finished_at: Mapped[datetime]
    seconds: Mapped[float] = mapped_column(Float)
    phase_from: Mapped[str] = mapped_column(String(40))
    phase_to: Mapped[str] = mapped_column(String(40))
    rows_before: Mapped[int] = mapped_column(Integer)
    rows_after: Mapped[int] = mapped_column(Integer)
    mul_before: Mapped[int] = mapped_column(Integer)
    add_before: Mapped[int] = mapped_column(Integer)
    fn_before: Mapped[int] = mapped_column(Integer)
    mul_after: Mapped[int] = mapped_column(Integer)
    add_after: Mapped[int] = mapped_column(Integer)
    fn_after: Mapped[int] = mapped_column(Integer)
    note: Mapped[str] = mapped_column(Text, default="")


class PassCheckpoint(Base):
    """Progress of a pass that writes in batches, so that an interrupted run resumes."""

    __tablename__ = "pass_checkpoint"

    graph_id: Mapped[int] = mapped_column(
        ForeignKey("calculating_graph.id", ondelete="CASCADE"), primary_key=True
    )
    pass_name: Mapped[str] = mapped_column(String(40), primary_key=True)
    state: Mapped[str] = mapped_column(Text)


class BaseParameter(Base):
    """A base parameter β_position of the model's identification (``robosym base``,
    :mod:`robosym.formation.base_parameters`): its name (ZZ1R, XY2, …) and the standard parameter it
    is built on; the model's b is the number of its rows."""

    __tablename__ = "base_parameter"

    graph_id: Mapped[int] = mapped_column(
        ForeignKey("calculating_graph.id", ondelete="CASCADE"), primary_key=True
    )
    position: Mapped[int] = mapped_column(Integer, primary_key=True)  # 0-based, order of β
    name: Mapped[str] = mapped_column(String(40))
    standard: Mapped[str] = mapped_column(String(40))


class BaseRelation(Base):
    """β_position = Σ coefficient · π_standard: the standard parameters one base parameter
    regroups (its own with coefficient 1, then K's nonzero entries)."""

    __tablename__ = "base_relation"
    __table_args__ = (
        ForeignKeyConstraint(
            ["graph_id", "position"],
            ["base_parameter.graph_id", "base_parameter.position"],
            ondelete="CASCADE",
            name="fk_base_relation_parameter",
        ),
    )

    graph_id: Mapped[int] = mapped_column(
        ForeignKey("calculating_graph.id", ondelete="CASCADE"), primary_key=True
    )
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    standard: Mapped[str] = mapped_column(String(40), primary_key=True)
    coefficient: Mapped[float] = mapped_column(Float)


# The mappers are configured here, at import, rather than by SQLAlchemy on the first ORM query.
# That first query runs inside a write transaction.  A Ctrl-C (KeyboardInterrupt) landing in
# SQLAlchemy's lazy configuration there leaves a property half-initialised ("AttributeError:
# strategy" on every later query of the process), so the interrupted command could not read
# the model to say where it stands.
configure_mappers()
