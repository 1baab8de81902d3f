"""A report view: what one experiment's records become in the report.

Each experiment's report module (``tooluse/report/experiments/<name>.py``, named by its
:class:`~tooluse.bench.catalogue.Entry`) defines ``VIEW``, a :class:`View`: its aggregation
from its own records (typed rows), its tables (:class:`~tooluse.report.table.Table`), its
figures (:class:`Chart`: a key, a title and a function drawing a matplotlib figure), the numbers
a comparison of two stores looks at (:meth:`View.quantities`), a JSON summary (``--json``) and
the tables a command prints (``tooluse bench <name>``, ``tooluse report``). :func:`views` gives
them in catalogue order, which is the report's order.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from tooluse.bench.catalogue import entries
from tooluse.bench.record import TrialRecord
from tooluse.errors import ToolUseError
from tooluse.report.rows import MeanStd, Rate, Spread
from tooluse.report.table import Table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Chart", "Quantity", "View", "view", "views"]


@dataclass(frozen=True)
class Chart:
    """A figure of the report: ``key`` names its PNG, ``draw(data)`` makes it from ``data``
    alone (so that the same data and drawing code give the same figure, which the report
    then need not draw again)."""

    key: str
    title: str
    draw: Callable[[Any], Figure]
    data: Any


@dataclass(frozen=True)
class Quantity:
    """One number of the tables for a comparison: its leaf and unit (``scale`` converts it for
    display)."""

    leaf: Rate | Spread | MeanStd
    unit: str = ""
    scale: float = 1.0


class View:
    """One experiment's part of the report; subclasses define :meth:`aggregate` and
    :meth:`tables` and may define the rest. ``title`` names its section in a comparison;
    ``headline``: ``tooluse report`` prints its :meth:`console` tables."""

    experiment: ClassVar[str]
    title: ClassVar[str]
    headline: ClassVar[bool] = False

    def aggregate(self, records: Sequence[TrialRecord]) -> Any:  # pragma: no cover
        """The typed rows of this experiment's ``records`` (only its own)."""
        raise NotImplementedError

    def tables(self, agg: Any) -> list[Table]:  # pragma: no cover - abstract
        raise NotImplementedError

    def figures(self, agg: Any) -> list[Chart]:
        return []

    def quantities(self, agg: Any) -> dict[tuple[str, str], Quantity]:
        """Every number a comparison looks at, by (row, quantity): by default the rates,
        spreads and means of the tables made from columns (:func:`~tooluse.report.fmt.tabulate`),
        the numbers the report shows."""
        return {(row, q): Quantity(leaf, unit, scale) for t in self.tables(agg)
                for row, q, leaf, unit, scale in t.numbers}

    def summary(self, agg: Any) -> dict[str, dict[str, Any]]:
        """Every compared number as JSON (``--json`` of ``bench <name>``, ``bench all`` and
        ``report``): ``{row: {quantity: value}}``, a rate as ``{"k", "n"}``, a spread as
        ``{"median", "n"}``, a mean as ``{"mean", "n"}``, with the ``unit`` when it has one."""
        out: dict[str, dict[str, Any]] = {}
        for (row, quantity), q in self.quantities(agg).items():
            leaf = q.leaf
            value: dict[str, Any] = (
                {"k": leaf.k, "n": leaf.n} if isinstance(leaf, Rate) else
                {"median": None if leaf.median is None else leaf.median * q.scale, "n": leaf.n}
                if isinstance(leaf, Spread) else
                {"mean": None if leaf.mean is None else leaf.mean * q.scale, "n": leaf.n})
            out.setdefault(row, {})[quantity] = value | ({"unit": q.unit} if q.unit else {})
        return out

    def console(self, agg: Any) -> list[Table]:
        """What a command prints for people: the first table by default."""
        return self.tables(agg)[:1]

    def expected(self, records: Sequence[TrialRecord]) -> int | None:
        """How many trial indices per task the records' params ask for, where they say it
        (the status table counts the missing ones); None when they do not."""
        return None


_LOADED: dict[str, View] = {}


def views() -> list[View]:
    """The view of every experiment of the catalogue, in its order."""
    out = []
    for e in entries():
        if e.report not in _LOADED:
            v = importlib.import_module(e.report).VIEW
            if v.experiment != e.name:
                raise ToolUseError(f"{e.report}: VIEW is of experiment {v.experiment!r}, its "
                                   f"catalogue entry {e.name!r}")
            _LOADED[e.report] = v
        out.append(_LOADED[e.report])
    return out


def view(experiment: str) -> View:
    """The view of ``experiment`` (a catalogue name)."""
    for v in views():
        if v.experiment == experiment:
            return v
    raise ToolUseError(f"no report view of experiment {experiment!r}")
