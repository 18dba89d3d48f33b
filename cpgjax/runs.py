"""A run on disk: what `simulate` or `evaluate` produced, for `cpgjax plot` to draw.

An ``.npz`` file with ``format = "cpgjax.run/1"``; radians and seconds. Physics runs add
foot contacts and the torso's path; a CPG-only run has neither.
"""

from __future__ import annotations

import dataclasses
import io
import zipfile
import zlib
from pathlib import Path
from typing import Sequence

import numpy as np

from cpgjax._io import atomic_write_bytes
from cpgjax.errors import InputError

FORMAT = "cpgjax.run/1"


@dataclasses.dataclass(frozen=True)
class Run:
    """Samples of one rollout.

    Attributes:
      joints: oscillator / joint names.
      t: (n,) s.
      theta: (n, N) joint set-points, rad.
      phase: (n, N) CPG phases, rad.
      feet: foot names, if contacts were recorded.
      contact: (n, F) bool, foot touching the floor.
      torso_xy: (n, 2) m, the torso's path in the world frame.
      name: label for titles.
      drive: (n,) the drive each sample ran at (params with drive maps), if recorded.
    """

    joints: tuple[str, ...]
    t: np.ndarray
    theta: np.ndarray
    phase: np.ndarray
    feet: tuple[str, ...] = ()
    contact: np.ndarray | None = None
    torso_xy: np.ndarray | None = None
    name: str = ""
    drive: np.ndarray | None = None


def require_phase(model: str) -> None:
    """A run file holds phases: InputError, in one line, for a model without them."""
    from cpgjax.oscillators import MODELS

    if getattr(MODELS.get(model), "phase", None) is None:
        raise InputError(f"model '{model}' has no phase variable, which a run file holds; write a CSV instead")


def from_trajectory(joints: Sequence[str], traj, name: str = "", model: str = "phase") -> Run:
    """A CPG-only run from a :class:`cpgjax.network.Trajectory` of ``model``.

    Raises:
      InputError: the model has no phase variable (a run holds phases).
    """
    from cpgjax.oscillators import MODELS

    require_phase(model)
    phase = MODELS[model].phase
    drive = None if getattr(traj, "drive", None) is None else np.asarray(traj.drive)
    return Run(tuple(joints), np.asarray(traj.t), np.asarray(traj.theta), np.asarray(phase(traj.state)), name=name, drive=drive)


def save(run: Run, path: str | Path) -> None:
    arrays = {
        "format": np.array(FORMAT),
        "name": np.array(run.name),
        "joints": np.array(run.joints),
        "t": run.t,
        "theta": run.theta,
        "phase": run.phase,
        "feet": np.array(run.feet, dtype=str),
    }
    if run.contact is not None:
        arrays["contact"] = np.asarray(run.contact, bool)
    if run.torso_xy is not None:
        arrays["torso_xy"] = np.asarray(run.torso_xy)
    if run.drive is not None:
        arrays["drive"] = np.asarray(run.drive, float)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(Path(path), buf.getvalue())


def load(path: str | Path) -> Run:
    """Read a run file; InputError names the file and what is wrong."""
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise TypeError("a single array, not an .npz archive")
        with data:
            return _from_npz(path, data)
    except (OSError, ValueError, TypeError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as err:
        # np.load reads members lazily, so a damaged archive fails on first access
        raise InputError(f"{path}: not a cpgjax run file ({' '.join(str(err).split())})") from None


def _from_npz(path: Path, data) -> Run:
    """The run in an open archive (InputError for a missing or malformed field)."""
    if "format" not in data or str(data["format"]) != FORMAT:
        raise InputError(f"{path}: not a cpgjax run file (format must be '{FORMAT}')")
    joints = tuple(str(j) for j in data["joints"])
    t, theta, phase = data["t"], data["theta"], data["phase"]
    n = len(t)
    for key, arr in (("theta", theta), ("phase", phase)):
        if arr.shape != (n, len(joints)) or not np.all(np.isfinite(arr)):
            raise InputError(f"{path}: field '{key}' must be {n}x{len(joints)} finite numbers")
    feet = tuple(str(f) for f in data["feet"])
    contact = data["contact"] if "contact" in data else None
    if contact is not None and contact.shape != (n, len(feet)):
        raise InputError(f"{path}: field 'contact' must be {n}x{len(feet)}")
    torso = data["torso_xy"] if "torso_xy" in data else None
    drive = data["drive"] if "drive" in data else None
    if drive is not None and (drive.shape != (n,) or not np.all(np.isfinite(drive))):
        raise InputError(f"{path}: field 'drive' must be {n} finite numbers")
    return Run(joints, t, theta, phase, feet, contact, torso, str(data["name"]), drive)
