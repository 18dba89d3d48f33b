"""Early stopping: a run ends when its best has not improved by more than ``tolerance``
for ``patience`` iterations in a row.

Host-side and tiny on purpose: the counter is two numbers, which the harness keeps
in the checkpoint's metadata, so a resumed run stops at the same iteration as one
that was never interrupted.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class EarlyStop(NamedTuple):
    """Attributes:
    patience: iterations without an improvement before the run stops (>= 1).
    tolerance: an improvement counts only if the best rises by more than this, in
      the objective's units (0: any rise counts).
    """

    patience: int
    tolerance: float = 0.0


class StopState(NamedTuple):
    ref: float  # the best at the last improvement that counted (-inf before any)
    stale: int  # iterations since then


START = StopState(-math.inf, 0)


def update(rule: EarlyStop, state: StopState, best: float) -> StopState:
    """The counter after an iteration whose best-so-far is ``best``."""
    if best > state.ref + rule.tolerance:
        return StopState(float(best), 0)
    return StopState(state.ref, state.stale + 1)


def stopped(rule: EarlyStop, state: StopState) -> bool:
    return state.stale >= rule.patience


def message(rule: EarlyStop, iteration: int) -> str:
    return f"stopped early at iteration {iteration}: no improvement for {rule.patience} iterations"


def to_meta(state: StopState) -> dict:
    # JSON keeps Python floats exactly (repr round-trips); -inf is written as a string.
    return {"ref": repr(state.ref), "stale": state.stale}


def from_meta(meta: dict | None) -> StopState:
    if not meta:
        return START
    return StopState(float(meta["ref"]), int(meta["stale"]))
