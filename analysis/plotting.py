"""Matplotlib, headless (Agg), with the colours and conventions shared by every figure.

Groups: A blue, B orange, C green; zones: 1 green, 2 orange, 3 red; ruptured cases are
drawn as grey crosses where the figure is about intact stems.  :func:`save` writes small
files (100 dpi PNG) and closes the figure.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)

GROUP_COLOURS = {"A": "#1f77b4", "B": "#ff7f0e", "C": "#2ca02c"}
GROUP_MARKERS = {"A": "o", "B": "^", "C": "s"}
ZONE_COLOURS = {1: "#4daf4a", 2: "#ff9f1c", 3: "#d62728"}
ZONE_LABELS = {1: "zone 1: elastic (M_max < M_Elast)",
               2: "zone 2: non-linear (M_Elast <= M_max < M_Rupt)",
               3: "zone 3: rupture"}
RUPTURED_STYLE = dict(marker="x", color="0.6", s=14, linewidths=0.8)
DPI = 100

plt.rcParams.update({"font.size": 9, "axes.titlesize": 10, "legend.fontsize": 8,
                     "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": DPI})


def figure(width: float = 7.0, height: float = 4.2, **kw):
    kw.setdefault("layout", "constrained")
    return plt.subplots(figsize=(width, height), **kw)


def save(fig, path: Path) -> str:
    path = Path(path)
    extra = {"pil_kwargs": {"optimize": True}} if path.suffix.lower() == ".png" else {}
    fig.savefig(path, dpi=DPI, bbox_inches="tight", **extra)
    plt.close(fig)
    return str(path)


def sibling(path: Path, tag: str) -> Path:
    """FILE.png -> FILE-tag.png (for a second figure of the same command)."""
    return path.with_name(f"{path.stem}-{tag}{path.suffix}")


def velocity_colours(v_values):
    """A colour per velocity, from a sequential map (slow light, fast dark)."""
    cmap = plt.get_cmap("viridis")
    n = len(v_values)
    return {float(v): cmap(0.9 * (1 - k / max(n - 1, 1))) for k, v in enumerate(v_values)}


def stop_rebound_lines(ax) -> None:
    """The study's two references of dp_norm: 1 block stopped, 2 full-speed rebound."""
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.axhline(2.0, color="k", lw=0.8, ls=":")
    x = ax.get_xlim()[0]
    ax.text(x, 1.0, " 1: block stopped", va="bottom", ha="left", fontsize=7)
    ax.text(x, 2.0, " 2: full-speed rebound", va="top", ha="left", fontsize=7)
