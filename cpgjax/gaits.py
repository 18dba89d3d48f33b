"""Built-in gaits as data: the seed's 3-oscillator hexapod table.

Oscillators 1, 2, 3 of the seed are ``middle``, ``left``, ``right``. The seed's
indices are 1-based and ``w_ij`` is the influence of j on i, so ``w_21`` is
``w[1][0]`` here (middle drives left).

Decisions where the seed is wrong or silent (see docs in the README):

* ``ccw``: the seed's table repeats cw's biases (pi/2, pi/2). Mirroring cw gives
  (-pi/2, -pi/2), which is what we use.
* ``counterphase``: the results section couples left and right in anti-phase
  (``phi_23 = phi_32 = pi``) and drives the middle from one side with
  ``w_12 = 0.5`` and "``w_12 = 0.0``"; the second must be ``w_21``. We take the
  left-right coupling to be the seed's default 0.5 and ``phi_12 = pi/2``.
* ``omega``: the seed gives none. We use 1 Hz (2 pi rad/s), well inside an
  SG90's speed at 40 degrees of amplitude (peak 4.4 rad/s of about 10).
* Initial phases sit on the gait's locked pattern, amplitudes and offsets start at
  rest: the robot starts still and ramps into the gait like the seed's, without
  waiting ~10 s for the weak (0.5/s) coupling to lock.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cpgjax.errors import InputError
from cpgjax.params import CPGConfig, CPGParams, CPGState, validate

HALF_PI = math.pi / 2

HEXAPOD_JOINTS = ("middle", "left", "right")
# The seed's amplitude limits, degrees (a person reads these; the params hold radians).
HEXAPOD_AMPLITUDE_DEG = (12.0, 40.0, 40.0)
DEFAULT_OMEGA = 2 * math.pi  # rad/s (1 Hz)
DEFAULT_GAIN = 2.0  # a_r = a_x, rad/s, as the seed
DEFAULT_T = 0.01  # s, the seed's Euler step
SEED_COUPLING = 0.5  # 1/s

# name -> (couplings {(i, j): (w_ij, phi_ij)} with the seed's 1-based indices,
#          locked phases of (middle, left, right), one-line description)
_HEXAPOD_TABLE: dict[str, tuple[dict[tuple[int, int], tuple[float, float]], tuple[float, float, float], str]] = {
    "forward": ({(2, 1): (0.5, HALF_PI), (3, 1): (0.5, -HALF_PI)}, (0.0, -HALF_PI, HALF_PI), "walk forward (seed table)"),
    "backward": ({(2, 1): (0.5, -HALF_PI), (3, 1): (0.5, HALF_PI)}, (0.0, HALF_PI, -HALF_PI), "walk backward (seed table)"),
    "cw": ({(2, 1): (0.5, HALF_PI), (3, 1): (0.5, HALF_PI)}, (0.0, -HALF_PI, -HALF_PI), "turn clockwise (seed table)"),
    "ccw": ({(2, 1): (0.5, -HALF_PI), (3, 1): (0.5, -HALF_PI)}, (0.0, HALF_PI, HALF_PI), "turn counter-clockwise (cw mirrored; the seed's row repeats cw)"),
    "counterphase": (
        {(2, 3): (0.5, math.pi), (3, 2): (0.5, math.pi), (1, 2): (0.5, HALF_PI)},
        (0.0, HALF_PI, HALF_PI + math.pi),
        "left and right in anti-phase, middle driven by left (seed results section)",
    ),
}

GAITS = tuple(_HEXAPOD_TABLE)  # the seed's table: three oscillators, no drive maps

# Tuned gaits shipped as params files (cpgjax/data/NAME.json): name -> description.
# ``drive``: one parameter set, four oscillators (one hidden) with drive maps; it turns
# clockwise in place at d = 1 and walks forward at d = 3 (docs/cpg.md, "The drive gait").
_FILED = {"drive": "turn clockwise at drive 1, walk forward at drive 3 (one parameter set, drive maps, one hidden oscillator)"}
BUILTIN = GAITS + tuple(_FILED)
DATA = Path(__file__).resolve().parent / "data"


def describe(name: str) -> str:
    if name in _FILED:
        return _FILED[name]
    return _HEXAPOD_TABLE[_check(name)][2]


def _check(name: str) -> str:
    if name not in _HEXAPOD_TABLE:
        raise InputError(f"unknown gait '{name}' (choose from {', '.join(BUILTIN)})")
    return name


def hexapod_params(name: str, omega: float = DEFAULT_OMEGA) -> CPGParams:
    """The seed's parameters for one gait."""
    couplings, _, _ = _HEXAPOD_TABLE[_check(name)]
    n = len(HEXAPOD_JOINTS)
    w = np.zeros((n, n))
    phi = np.zeros((n, n))
    for (i, j), (wij, pij) in couplings.items():
        w[i - 1, j - 1] = wij
        phi[i - 1, j - 1] = pij
    return CPGParams(
        omega=np.full(n, omega),
        w=w,
        phi=phi,
        R=np.radians(HEXAPOD_AMPLITUDE_DEG),
        X=np.zeros(n),
        a_r=np.float64(DEFAULT_GAIN),
        a_x=np.float64(DEFAULT_GAIN),
    )


def locked_phases(name: str) -> np.ndarray:
    """The phases (rad) of the gait's locked pattern, middle at 0."""
    return np.array(_HEXAPOD_TABLE[_check(name)][1])


def hexapod_gait(name: str, omega: float = DEFAULT_OMEGA, T: float = DEFAULT_T, model: str = "phase") -> CPGConfig:
    """A whole params file for a built-in gait: params, locked phases, robot at rest.
    A filed gait (``drive``) is its file as tuned: ``omega`` and ``T`` must stay default.
    ``model`` "hopf" gives a seed gait as Hopf oscillators (:func:`as_hopf`)."""
    if name in _FILED:
        from cpgjax import params

        if omega != DEFAULT_OMEGA or T != DEFAULT_T:
            raise InputError(f"gait '{name}' is a tuned params file: its frequencies and step are its own")
        if model != "phase":
            raise InputError(f"gait '{name}' is a tuned phase-model file (drive maps): it has no '{model}' form")
        return params.load(DATA / f"{name}.json")
    n = len(HEXAPOD_JOINTS)
    z = np.zeros(n)
    init = CPGState(phi=locked_phases(name), r=z, dr=z, x=z, dx=z)
    config = validate(CPGConfig(HEXAPOD_JOINTS, hexapod_params(name, omega), init, T, name=name), f"gait '{name}'")
    if model == "phase":
        return config
    if model == "hopf":
        return as_hopf(config)
    raise InputError(f"built-in gaits exist for models {', '.join(GAIT_MODELS)}, not '{model}': start from a params file")


GAIT_MODELS = ("phase", "hopf")
HOPF_GAMMA = 50.0  # 1/(rad^2 s): radial rate 2 gamma mu is 4.4/s at the middle's 12 deg, 49/s at 40 deg
HOPF_START_RADIUS = 0.01  # rad: the origin is a fixed point, so the ramp starts just off it


def as_hopf(config: CPGConfig, gamma: float = HOPF_GAMMA, radius: float = HOPF_START_RADIUS) -> CPGConfig:
    """A phase-model network without offsets as Hopf oscillators: mu = R^2, the same
    omega, couplings and biases (in phase terms Hopf's coupling is scaled by r_j / r_i,
    the phase model's by r_j), starting at ``radius`` on the initial phases."""
    p = config.params
    if getattr(p, "drive", None) is not None or np.any(np.asarray(p.X) != 0):
        raise InputError("only a phase network without drive maps or offsets (X = 0) has a Hopf equivalent")
    from cpgjax.oscillators import hopf

    params = hopf.Params(mu=np.square(np.asarray(p.R, float)), omega=np.asarray(p.omega, float), gamma=np.float64(gamma),
                         w=np.asarray(p.w, float), phi=np.asarray(p.phi, float))
    phi0 = np.asarray(config.init.phi, float)
    init = hopf.State(x=radius * np.cos(phi0), y=radius * np.sin(phi0))
    return validate(config.replace(params=params, init=init, model="hopf", name=f"{config.name}_hopf" if config.name else None),
                    f"gait '{config.name}' as hopf")
