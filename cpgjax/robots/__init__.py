"""The robot registry: one module per robot, as mujoco_playground keeps a folder per robot.

* :mod:`cpgjax.robots.registry`: what a robot is (:class:`Robot`, :class:`JointMap`) and
  how its maps resolve against a MuJoCo model (:func:`resolve`);
* :mod:`cpgjax.robots.hexapod3`, :mod:`~cpgjax.robots.salamander`,
  :mod:`~cpgjax.robots.fish3`: one robot each, with its joint map, signs, gaits and
  constants (its model is a file in ``mjcf/``, which it names).

A new robot is a new module here and one entry in :data:`ROBOTS`.
"""

from __future__ import annotations

from cpgjax.errors import InputError
from cpgjax.robots import fish3, hexapod3, salamander
from cpgjax.robots.registry import SOURCES, JointMap, Resolved, Robot, load_model, mjcf_path, resolve, resolve_robot

__all__ = ["HEXAPOD3", "ROBOTS", "SOURCES", "JointMap", "Resolved", "Robot", "get_robot", "load_model", "mjcf_path",
           "resolve", "resolve_robot"]

HEXAPOD3 = hexapod3.HEXAPOD3  # the default robot of every command
ROBOTS: dict[str, Robot] = {r.name: r for r in (HEXAPOD3, fish3.FISH3, salamander.SALAMANDER)}


def get_robot(name: str) -> Robot:
    try:
        return ROBOTS[name]
    except KeyError:
        raise InputError(f"unknown robot '{name}' (choose from {', '.join(ROBOTS)})") from None
