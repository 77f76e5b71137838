"""The report's figure: grasp success per object and per method, as grouped bars with 95% Wilson
error bars, drawn with matplotlib and written as PNG, SVG and PDF.

One group per compared object and one for all objects; one bar per session, its height the
success rate of its finished trials, its error bar the Wilson interval that the report prints
(:attr:`rtgrasp_robot.reports.comparison.Tally.interval`) and its count (successes/trials) above it. A session that never finished a trial of an
object has no bar there. The figure's width follows the number of bars.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rtgrasp_robot.errors import MissingExtraError
from rtgrasp_robot.reports.comparison import ALL_OBJECTS, Comparison, Tally

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# Okabe and Ito's colour-blind-safe palette
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
BAR_W_IN = 0.28
GROUP_GAP_IN = 0.35
MARGIN_W_IN = 1.1
MIN_W_IN = 3.5
HEIGHT_IN = 3.0
PNG_DPI = 200
FONT_PT = 8
COUNT_PT = 6  # the successes/trials above each bar
COUNT_GAP_PCT = 1.5
Y_MAX_PCT = 112  # room above 100% for the counts
ROTATE_LABELS_OVER = 4  # groups; more and the object names are set at an angle
FORMATS = ("png", "svg", "pdf")
CHAR_W_EM = 0.6  # a label's average glyph width [em], to lay the legend out
LEGEND_KEY_IN = 0.45  # a legend entry's colour key and gaps [in]


def require_matplotlib() -> None:
    """Check that matplotlib can be imported.

    Raises:
        MissingExtraError: It is not installed (the ``figures`` extra).
    """
    try:
        import matplotlib  # noqa: F401 - only checks that the figures extra is installed
    except ImportError:
        raise MissingExtraError("matplotlib", "figures") from None


@dataclass(frozen=True)
class BarSeries:
    """One method's bars.

    Attributes:
        label: Its legend entry.
        tallies: One per group, in the groups' order.
    """

    label: str
    tallies: list[Tally]


def comparison_series(comparison: Comparison) -> tuple[list[str], list[BarSeries]]:
    """The groups (the objects, then all objects) and each session's tallies over them."""
    groups = comparison.object_names()
    series = [
        BarSeries(column.label, [comparison.per_object(column, name) for name in groups] + [comparison.overall(column)])
        for column in comparison.columns
    ]
    return groups + [ALL_OBJECTS], series


def _draw_series(ax, series: BarSeries, offset: float, width: float, colour: str) -> None:
    """One method's bars at ``offset`` from each group's centre, with Wilson error bars and counts [%]."""
    drawn = [
        (g + offset, t, rate, interval)
        for g, t in enumerate(series.tallies)
        if (rate := t.rate) is not None and (interval := t.interval) is not None
    ]
    xs = [x for x, _, _, _ in drawn]
    heights = [100 * rate for _, _, rate, _ in drawn]
    low = [100 * (rate - interval[0]) for _, _, rate, interval in drawn]
    high = [100 * (interval[1] - rate) for _, _, rate, interval in drawn]
    ax.bar(xs, heights, width=width, color=colour, label=series.label, zorder=2)
    ax.errorbar(xs, heights, yerr=[low, high], fmt="none", ecolor="#333333", elinewidth=0.8, capsize=2, zorder=3)
    for x, top, (_, t, _, _) in zip(xs, (h + up for h, up in zip(heights, high)), drawn):
        ax.text(x, top + COUNT_GAP_PCT, f"{t.successes}/{t.trials}", ha="center", va="bottom", fontsize=COUNT_PT, color="#333333")


def success_figure(groups: list[str], series: list[BarSeries]) -> Figure:
    """Draw grouped success bars with Wilson error bars.

    Args:
        groups: The x axis' groups (objects).
        series: One per method, each with a tally per group.

    Returns:
        The figure (not attached to any window).

    Raises:
        MissingExtraError: matplotlib is not installed.
    """
    require_matplotlib()
    from matplotlib.figure import Figure

    n = max(1, len(series))
    label_w_in = [LEGEND_KEY_IN + CHAR_W_EM * FONT_PT / 72 * len(s.label) for s in series]
    width_in = max(MIN_W_IN, MARGIN_W_IN + len(groups) * (n * BAR_W_IN + GROUP_GAP_IN), max(label_w_in, default=0.0) + 0.2)
    legend_columns = n if sum(label_w_in) + 0.2 <= width_in else 1
    figure = Figure(figsize=(width_in, HEIGHT_IN), layout="constrained")
    ax = figure.add_subplot()
    slot = 1.0 / (n + 1)
    for k, s in enumerate(series):
        _draw_series(ax, s, (k - (n - 1) / 2) * slot, slot * 0.92, PALETTE[k % len(PALETTE)])
    ax.set_xticks(range(len(groups)), groups, fontsize=FONT_PT)
    if len(groups) > ROTATE_LABELS_OVER:
        ax.tick_params(axis="x", labelrotation=35)
        for label in ax.get_xticklabels():
            label.set_horizontalalignment("right")
    ax.set_xlim(-0.5, len(groups) - 0.5)
    ax.set_ylim(0, Y_MAX_PCT)
    ax.set_yticks(range(0, 101, 20))
    ax.set_ylabel("grasp success [%] (95% Wilson CI)", fontsize=FONT_PT)
    ax.set_xlabel("object", fontsize=FONT_PT)
    ax.tick_params(axis="y", labelsize=FONT_PT)
    ax.grid(axis="y", color="#dddddd", linewidth=0.6, zorder=0)
    ax.spines[["top", "right"]].set_visible(False)
    if series:
        figure.legend(loc="outside upper center", ncols=legend_columns, fontsize=FONT_PT, frameon=False)
    return figure


def comparison_figure(comparison: Comparison) -> Figure:
    """The report's figure of a comparison."""
    groups, series = comparison_series(comparison)
    return success_figure(groups, series)


def write_figure(figure: Figure, paths: dict[str, Path]) -> dict[str, Path]:
    """Write the figure in each format.

    Args:
        figure: What :func:`success_figure` drew.
        paths: Format (``png``, ``svg``, ``pdf``) to file; the file's name need not end in it.

    Returns:
        ``paths``.

    Raises:
        OSError: A file cannot be written.
    """
    import matplotlib

    metadata = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}
    with matplotlib.rc_context({"svg.hashsalt": "rtgrasp-robot", "svg.fonttype": "none"}):
        for fmt, path in paths.items():
            figure.savefig(path, format=fmt, dpi=PNG_DPI, metadata=metadata[fmt])
    return paths
