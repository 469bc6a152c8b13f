"""The look of the paper's panels: small single panels, open axes, sans-serif 8 pt, the outcome colours of
Fig. 2f (collision red, left arena blue, time over magenta). Written with matplotlib's object API (no pyplot)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cosim.rundir import write_atomic

OUTCOME_COLOURS = {"collided": "red", "left_arena": "blue", "timed_out": "magenta"}
OUTCOME_LABELS = {"collided": "collision", "left_arena": "left arena", "timed_out": "time over"}
RC = {"font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7, "xtick.labelsize": 7,
      "ytick.labelsize": 7}


def panel(width_in: float = 3.3, height_in: float = 2.4, ncols: int = 1, nrows: int = 1) -> tuple[Figure, list[Axes]]:
    """A figure of nrows x ncols panels of the given size each; the axes row by row."""
    fig = Figure(figsize=(width_in * ncols, height_in * nrows), dpi=150, layout="constrained")
    axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(nrows * ncols)]
    for ax in axes:
        ax.spines["top"].set_visible(False)
        ax.spines["right"].set_visible(False)
    return fig, axes


def save(fig: Figure, path: Path) -> Path:
    """PNG written atomically (rendered to memory, then os.replace)."""
    import io

    for ax in fig.axes:   # sizes applied last: set_title / set_xlabel after panel() use matplotlib's defaults
        ax.title.set_fontsize(RC["axes.titlesize"])
        ax.xaxis.label.set_fontsize(RC["axes.labelsize"])
        ax.yaxis.label.set_fontsize(RC["axes.labelsize"])
        ax.tick_params(labelsize=RC["xtick.labelsize"])
        if ax.get_legend() is not None:
            for text in ax.get_legend().get_texts():
                text.set_fontsize(RC["legend.fontsize"])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    write_atomic(Path(path), buffer.getvalue())
    return Path(path)
