"""Figures and tables a person reads: joint angles in degrees, always labelled."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np

from cpgjax._io import atomic_write_bytes, atomic_write_text
from cpgjax.network import Trajectory
from cpgjax.params import CPGConfig

LEGEND_COLUMNS = 6  # a 20-oscillator network (the salamander) wraps its legend instead of widening the figure


def joint_csv(joints: Sequence[str], traj: Trajectory) -> str:
    """CSV text: ``t`` in s, then one column per joint in degrees."""
    buf = io.StringIO()
    buf.write(",".join(["t"] + list(joints)) + "\n")
    table = np.column_stack([traj.t, np.degrees(traj.theta)])
    np.savetxt(buf, table, delimiter=",", fmt="%.6f")
    return buf.getvalue()


def write_joint_csv(path: str | Path, joints: Sequence[str], traj: Trajectory) -> None:
    atomic_write_text(Path(path), joint_csv(joints, traj))


def subplots(*args, figsize, **kwargs):
    """A figure and its axes without pyplot: no global backend switch, so a notebook's
    inline figures keep working after the library draws one."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def save_figure(fig, path: str | Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    atomic_write_bytes(Path(path), buf.getvalue())


def plot_cpg(path: str | Path, config: CPGConfig, traj: Trajectory, events: Sequence[float] = (), focus: int = 0) -> None:
    """The seed's figure layout: joint angles on top, one oscillator's state below.

    Args:
      focus: index of the oscillator whose phase, amplitude and offset are shown
        (the seed shows the middle joint).
    """
    if getattr(config, "model", "phase") != "phase":
        return _plot_model(path, config, traj, events, focus)
    fig, (ax1, ax2, ax3) = subplots(3, 1, figsize=(10, 7), sharex=True, height_ratios=[2, 1, 1])
    for i, name in enumerate(config.joints):
        ax1.plot(traj.t, np.degrees(traj.theta[:, i]), label=name)
    ax1.set_ylabel("joint angle θ (deg)")
    ax1.legend(loc="upper right", ncol=min(len(config.joints), LEGEND_COLUMNS))
    title = config.name or "CPG"
    ax1.set_title(f"{title}: CPG output")
    s = traj.state
    name = config.joints[focus]
    ax2.plot(traj.t, np.mod(s.phi[:, focus], 2 * np.pi), color="C3", lw=0.8, label=f"phase φ ({name})")
    ax2.set_ylabel("phase φ mod 2π (rad)")
    ax2.legend(loc="upper right")
    ax3.plot(traj.t, np.degrees(s.r[:, focus]), label=f"amplitude r ({name})")
    ax3.plot(traj.t, np.degrees(s.x[:, focus]), label=f"offset x ({name})")
    ax3.set_ylabel("r, x (deg)")
    ax3.set_xlabel("time t (s)")
    ax3.legend(loc="upper right")
    for ax in (ax1, ax2, ax3):
        for t in events:
            ax.axvline(t, color="k", ls="--", lw=0.8)
        ax.grid(alpha=0.3)
    save_figure(fig, path)


def _plot_model(path, config: CPGConfig, traj: Trajectory, events, focus: int) -> None:
    """Any other model: its outputs on top, every state variable of one unit below, in the
    model's own units (rad for hopf and kuramoto; dimensionless for the neuron models)."""
    fig, (ax1, ax2) = subplots(2, 1, figsize=(10, 6), sharex=True, height_ratios=[2, 1])
    for i, name in enumerate(config.joints):
        ax1.plot(traj.t, traj.theta[:, i], label=name)
    ax1.set_ylabel(f"output ({config.model})")
    ax1.legend(loc="upper right", ncol=min(len(config.joints), LEGEND_COLUMNS))
    ax1.set_title(f"{config.name or 'CPG'}: {config.model} model output")
    name = config.joints[focus]
    for field, values in zip(traj.state._fields, traj.state):
        ax2.plot(traj.t, values[:, focus], lw=0.8, label=f"{field} ({name})")
    ax2.set_ylabel("state")
    ax2.set_xlabel("time t (s)")
    ax2.legend(loc="upper right")
    for ax in (ax1, ax2):
        for t in events:
            ax.axvline(t, color="k", ls="--", lw=0.8)
        ax.grid(alpha=0.3)
    save_figure(fig, path)


def plot_run(path: str | Path, run) -> None:
    """`cpgjax plot`: gait diagram (if contacts), joint traces, phase differences, path (if any).

    Phase differences are relative to the first joint and wrapped to (-pi, pi], in rad.
    """
    drive = getattr(run, "drive", None)
    panels = (["joints", "phase"] + (["drive"] if drive is not None else []) + (["gait"] if run.contact is not None else [])
              + (["path"] if run.torso_xy is not None else []))
    heights = {"joints": 2, "phase": 1.2, "drive": 0.8, "gait": 0.25 * max(len(run.feet), 2), "path": 2.5}
    fig, axes = subplots(len(panels), 1, figsize=(10, sum(heights[p] for p in panels) * 1.4 + 0.6),
                             height_ratios=[heights[p] for p in panels])
    axes = dict(zip(panels, np.atleast_1d(axes)))
    ax = axes["joints"]
    for i, name in enumerate(run.joints):
        ax.plot(run.t, np.degrees(run.theta[:, i]), label=name)
    ax.set_ylabel("joint angle (deg)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper right", ncol=min(len(run.joints), LEGEND_COLUMNS))
    ax.set_title(f"{run.name or 'run'}: joint traces")
    ax = axes["phase"]
    ref = run.phase[:, 0]
    for i, name in enumerate(run.joints[1:], start=1):
        ax.plot(run.t, np.angle(np.exp(1j * (run.phase[:, i] - ref))), label=f"φ_{name} − φ_{run.joints[0]}")
    ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
    ax.set_yticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi], ["−π", "−π/2", "0", "π/2", "π"])
    ax.set_ylabel("phase difference (rad)")
    ax.set_xlabel("time (s)")
    if len(run.joints) > 1:  # a lone oscillator has no phase differences to label
        ax.legend(loc="upper right", ncol=min(len(run.joints) - 1, LEGEND_COLUMNS))
    if "drive" in axes:
        ax = axes["drive"]
        ax.plot(run.t, drive, color="k")
        ax.set_ylabel("drive d")
        ax.set_xlabel("time (s)")
    if "gait" in axes:
        ax = axes["gait"]
        dt = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 1.0
        for k, foot in enumerate(run.feet):
            on = np.asarray(run.contact[:, k], bool)
            starts = np.flatnonzero(on & ~np.r_[False, on[:-1]])
            ends = np.flatnonzero(on & ~np.r_[on[1:], False])
            ax.broken_barh([(run.t[s], run.t[e] - run.t[s] + dt) for s, e in zip(starts, ends)], (k - 0.4, 0.8), color="k")
        ax.set_yticks(range(len(run.feet)), run.feet)
        ax.set_xlim(run.t[0], run.t[-1])
        ax.set_xlabel("time (s)")
        ax.set_title("gait diagram: black = foot on the ground")
    if "path" in axes:
        ax = axes["path"]
        xy = run.torso_xy
        ax.plot(xy[:, 0], xy[:, 1])
        ax.plot(xy[0, 0], xy[0, 1], "go", label="start")
        ax.plot(xy[-1, 0], xy[-1, 1], "rs", label="end")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="best")
        ax.set_title("torso path (top view)")
    for a in axes.values():
        a.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
