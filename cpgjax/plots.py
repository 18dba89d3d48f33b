"""Figures and tables a person reads: joint angles in degrees, always labelled."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np

from cpgjax._io import atomic_write_bytes, atomic_write_text
from cpgjax.network import Trajectory
from cpgjax.params import CPGConfig


def joint_csv(joints: Sequence[str], traj: Trajectory) -> str:
    """CSV text: ``t`` in s, then one column per joint in degrees."""
    buf = io.StringIO()
    buf.write(",".join(["t"] + list(joints)) + "\n")
    table = np.column_stack([traj.t, np.degrees(traj.theta)])
    np.savetxt(buf, table, delimiter=",", fmt="%.6f")
    return buf.getvalue()


def write_joint_csv(path: str | Path, joints: Sequence[str], traj: Trajectory) -> None:
    atomic_write_text(Path(path), joint_csv(joints, traj))


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _figure().close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())


def plot_cpg(path: str | Path, config: CPGConfig, traj: Trajectory, events: Sequence[float] = (), focus: int = 0) -> None:
    """The seed's figure layout: joint angles on top, one oscillator's state below.

    Args:
      focus: index of the oscillator whose phase, amplitude and offset are shown
        (the seed shows the middle joint).
    """
    plt = _figure()
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(10, 7), sharex=True, height_ratios=[2, 1, 1])
    for i, name in enumerate(config.joints):
        ax1.plot(traj.t, np.degrees(traj.theta[:, i]), label=name)
    ax1.set_ylabel("joint angle θ (deg)")
    ax1.legend(loc="upper right", ncol=len(config.joints))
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
