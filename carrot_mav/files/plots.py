"""Plots (matplotlib, the ``plot`` extra): a flown track against the planned path.

``plot_track`` draws the track over the mission's lines and circles with the VTPs, and
the cross-track error over time beneath it. Works from a trace mapping of arrays
(``time_s``, ``north_m``, ``east_m``, ``xtrack_m``, optional ``vtp_north_m``/``vtp_east_m``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from carrot_mav.core.errors import CarrotMavError
from carrot_mav.core.shapes import Line, Orbit


def pyplot():
    """matplotlib's ``pyplot`` on the file-only Agg backend; a CarrotMavError naming the
    ``plot`` extra when matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise CarrotMavError("plotting needs matplotlib: pip install 'carrot-mav[plot]'") from None
    return plt


def draw_shapes(ax, shapes: Sequence[Line | Orbit]) -> None:
    """Planned path in east (x) / north (y) axes."""
    first = True
    for shape in shapes:
        label = "planned path" if first else None
        first = False
        if isinstance(shape, Line):
            ax.plot([shape.start.east_m, shape.end.east_m], [shape.start.north_m, shape.end.north_m],
                    "-", color="0.55", lw=1.5, label=label, zorder=1)
            ax.plot([shape.end.east_m], [shape.end.north_m], "d", color="0.35", ms=5, zorder=2)
        else:
            angle = np.linspace(0.0, 2.0 * np.pi, 181)
            ax.plot(shape.centre.east_m + shape.radius_m * np.sin(angle),
                    shape.centre.north_m + shape.radius_m * np.cos(angle),
                    "--", color="0.55", lw=1.2, label=label, zorder=1)


def plot_track(trace: Mapping[str, np.ndarray], shapes: Sequence[Line | Orbit], path: str | Path, *,
               title: str = "", vtp_every: int = 20) -> Path:
    """Write a PNG: track over the planned path (with VTPs), and cross-track error vs time."""
    plt = pyplot()
    fig, (ax_map, ax_err) = plt.subplots(2, 1, figsize=(8, 9), gridspec_kw={"height_ratios": [3, 1]})
    draw_shapes(ax_map, shapes)
    ax_map.plot(trace["east_m"], trace["north_m"], "-", color="tab:blue", lw=1.3, label="flown track", zorder=3)
    ax_map.plot(trace["east_m"][:1], trace["north_m"][:1], "o", color="tab:green", label="start", zorder=4)
    if "vtp_north_m" in trace and len(trace["vtp_north_m"]):
        step = max(1, vtp_every)
        ax_map.plot(trace["vtp_east_m"][::step], trace["vtp_north_m"][::step], "^", color="tab:orange",
                    ms=4, label="VTP", zorder=2)
    ax_map.set_xlabel("east [m]")
    ax_map.set_ylabel("north [m]")
    ax_map.set_aspect("equal", adjustable="datalim")
    ax_map.grid(True, alpha=0.3)
    ax_map.legend(loc="best", fontsize=8)
    if title:
        ax_map.set_title(title)
    ax_err.plot(trace["time_s"], trace["xtrack_m"], color="tab:red", lw=1.0, label="cross-track (active leg)")
    if "path_m" in trace:
        ax_err.plot(trace["time_s"], trace["path_m"], color="tab:purple", lw=0.8, alpha=0.7,
                    label="distance to planned path")
    ax_err.axhline(0.0, color="0.5", lw=0.8)
    ax_err.set_xlabel("time [s]")
    ax_err.set_ylabel("error [m]")
    ax_err.grid(True, alpha=0.3)
    ax_err.legend(loc="best", fontsize=8)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
