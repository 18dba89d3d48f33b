"""cpgjax: tune Central Pattern Generators in differentiable physics, and ship them to firmware."""

from cpgjax import gaits, integrate, network, params
from cpgjax.network import Perturbation, Schedule, Switch, Trajectory, rollout, simulate, step
from cpgjax.errors import InputError, ParamsError
from cpgjax.params import CPGConfig, CPGParams, CPGState

__version__ = "0.1.0"

__all__ = [
    "CPGConfig",
    "CPGParams",
    "CPGState",
    "InputError",
    "ParamsError",
    "Perturbation",
    "Schedule",
    "Switch",
    "Trajectory",
    "gaits",
    "integrate",
    "network",
    "params",
    "rollout",
    "simulate",
    "step",
]
