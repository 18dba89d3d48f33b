"""Fixed-step integrators over pytrees.

``euler`` is the seed's update: every component advances from the old state (the
listing's ``new_*`` arrays), so ``r`` moves with the old ``dr``. ``rk4`` is the
classical fourth-order Runge-Kutta step. Both take ``f(y) -> dy/dt``.
"""

from __future__ import annotations

from typing import Callable

import jax

from cpgjax.errors import InputError


def _axpy(y, dt, k):
    return jax.tree.map(lambda a, b: a + dt * b, y, k)


def euler(f: Callable, y, dt):
    return _axpy(y, dt, f(y))


def rk4(f: Callable, y, dt):
    k1 = f(y)
    k2 = f(_axpy(y, dt / 2, k1))
    k3 = f(_axpy(y, dt / 2, k2))
    k4 = f(_axpy(y, dt, k3))
    k = jax.tree.map(lambda a, b, c, d: (a + 2 * b + 2 * c + d) / 6, k1, k2, k3, k4)
    return _axpy(y, dt, k)


METHODS: dict[str, Callable] = {"euler": euler, "rk4": rk4}


def get(method: str) -> Callable:
    try:
        return METHODS[method]
    except KeyError:
        raise InputError(f"unknown integration method '{method}' (choose from {', '.join(METHODS)})") from None
