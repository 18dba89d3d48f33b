"""What a finished job leaves for a person: figures of the objective curve, the best gait's
joint traces, and (when the simulator gives one) the body's path."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from cpgjax.plots import save_figure, subplots


def plot_objective(path: str | Path, curves: Mapping[str, Sequence[dict]], title: str = "", unit: str = "") -> None:
    """Objective against simulator steps: the best so far (solid) and each iteration's best
    (faint), one colour per run (e.g. per method).

    Args:
      curves: label -> the run's log lines (``sim_steps``, ``best``, ``f_max``).
    """
    fig, ax = subplots(figsize=(8, 4.5))
    for k, (label, lines) in enumerate(curves.items()):
        lines = [line for line in lines if np.isfinite(line.get("best", np.nan))]
        if not lines:
            continue
        steps = np.array([line["sim_steps"] for line in lines], float)
        ax.plot(steps, [line["best"] for line in lines], color=f"C{k}", label=f"{label}: best so far")
        f_max = np.array([line["f_max"] for line in lines], float)
        ax.plot(steps, np.where(np.isfinite(f_max), f_max, np.nan), color=f"C{k}", alpha=0.3, lw=0.8, label=f"{label}: iteration's best")
    ax.set_xlabel("simulator steps (forward)")
    ax.set_ylabel(f"objective ({unit})" if unit else "objective")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    save_figure(fig, path)


def plot_trajectory(path: str | Path, paths: Mapping[str, np.ndarray], title: str = "") -> None:
    """Body paths seen from above, metres.

    Args:
      paths: label -> (n, 2) xy positions (e.g. ``{"start gait": xy0, "best": xy}``).
    """
    fig, ax = subplots(figsize=(6, 6))
    for k, (label, xy) in enumerate(paths.items()):
        xy = np.asarray(xy, float)
        ax.plot(xy[:, 0], xy[:, 1], color=f"C{k}", label=label)
        ax.plot(xy[0, 0], xy[0, 1], "o", color=f"C{k}", ms=4)
        ax.plot(xy[-1, 0], xy[-1, 1], "s", color=f"C{k}", ms=4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title or "body path (o start, □ end)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    save_figure(fig, path)
