"""What the built-in ``drive`` gait does in physics (issue 12 item 5, small): at drive 1 it
turns clockwise in place, at drive 3 it walks forward, and after a ramp from 1 to 3 (and
back) it has changed gait. Item 5's ratios, over 2 s and 2 starts; the full figures (16
starts, 5 s) are benchmarks/drive_gait.py's.

One compiled program: the seed's cw and forward gaits run as four-oscillator networks
whose fourth oscillator is uncoupled and drives nothing (so they are the seed's gaits),
with constant drive maps, batched with the drive gait's runs."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import render

render.configure_gl()  # before MuJoCo is imported (test_render renders offscreen later)
from cpgjax import drive, gaits, params, robots, sim
from cpgjax.params import CPGConfig, CPGParams, CPGState

ROBOT = robots.get_robot("hexapod3")
SECONDS, STARTS, RAMP = 2.5, 2, 1.0  # the ramps take the first 1 s (as the job's); 1.5 s scored after
LOW, HIGH = 1.0, 3.0


def padded(name: str) -> CPGConfig:
    """A seed gait with a fourth, uncoupled oscillator that drives nothing, and constant
    drive maps: the seed's gait in the drive gait's shapes."""
    g = gaits.hexapod_gait(name)
    n = 4
    w, phi = np.zeros((n, n)), np.zeros((n, n))
    w[:3, :3], phi[:3, :3] = g.params.w, g.params.phi
    p = g.params

    def pad(a, v=0.0):
        return np.concatenate([a, [v]])

    cfg = CPGConfig(("middle", "left", "right", "q"), CPGParams(pad(p.omega, p.omega[0]), w, phi, pad(p.R), pad(p.X), p.a_r, p.a_x),
                    CPGState(*(pad(a) for a in g.init)), g.T, name=name)
    return drive.with_constant_maps(params.validate(cfg), LOW)


@pytest.fixture(scope="module")
def runs():
    """Metrics of each (config, drive command): over the whole run and after the ramp."""
    plant = sim.load_plant(ROBOT)
    n_steps, n_warm, k0 = plant.steps(SECONDS), plant.steps(sim.DEFAULT_WARMUP), plant.steps(RAMP)
    gait = ROBOT.gait("drive")
    cases = {
        "seed cw": (padded("cw"), f"{LOW:g}"), "seed forward": (padded("forward"), f"{LOW:g}"),
        "low": (gait, f"{LOW:g}"), "high": (gait, f"{HIGH:g}"),
        "up": (gait, f"0={LOW:g},{RAMP:g}={HIGH:g}"), "down": (gait, f"0={HIGH:g},{RAMP:g}={LOW:g}"),
    }

    def stack(xs):
        return jax.tree.map(lambda *a: jnp.asarray(np.stack(a), jnp.float32), *xs)

    P = stack([c.params for c, _ in cases.values()])
    init = stack([c.init for c, _ in cases.values()])
    events = stack([sim.build_events(plant, n_steps, n_osc=4, drive=drive.per_step(drive.parse(cmd), n_steps, plant.T))
                    for _, cmd in cases.values()])
    shifts = sim.phase_shifts(0, STARTS)
    outs = jax.jit(jax.vmap(lambda p, i, e: sim.run_starts(plant, p, i, shifts, n_steps, n_warm, e, remat=False)))(P, init, events)
    result = {}
    for k, name in enumerate(cases):
        one = jax.tree.map(lambda a, k=k: a[k], outs)
        whole = {m: np.asarray(v) for m, v in sim.batch_metrics(plant, one).items()}
        after = {m: np.asarray(v) for m, v in sim.batch_metrics(plant, sim.window(one, k0)).items()}
        result[name] = {**{m: float(np.mean(v)) for m, v in whole.items() if m != "fell"}, "fell": bool(np.any(whole["fell"])),
                        **{f"after_{m}": float(np.mean(v)) for m, v in after.items() if m != "fell"}}
    return result


def test_padded_seed_gaits_are_the_seeds(runs):
    """The fourth oscillator changes nothing: the padded gaits do what the seed's do."""
    assert runs["seed cw"]["yaw_rad"] < -0.5 and abs(runs["seed cw"]["forward_m"]) < 0.02
    assert runs["seed forward"]["forward_m"] > 0.04 and abs(runs["seed forward"]["yaw_rad"]) < 0.15


def test_low_drive_turns_in_place(runs):
    low, cw = runs["low"], runs["seed cw"]
    assert low["yaw_rad"] <= 0.8 * cw["yaw_rad"], (low, cw)  # clockwise: negative
    assert abs(low["forward_m"]) <= 0.02 and not low["fell"]


def test_high_drive_walks_forward(runs):
    high, fwd = runs["high"], runs["seed forward"]
    assert high["forward_m"] >= 0.8 * fwd["forward_m"], (high, fwd)
    assert abs(high["yaw_rad"]) <= 0.3 * SECONDS / 5 and not high["fell"]


def test_ramp_up_changes_to_the_walk(runs):
    """After the ramp from 1 to 3, it walks at >= 70 % of the steady high drive's pace
    (measured 95 %)."""
    up, high = runs["up"], runs["high"]
    assert up["after_forward_m"] >= 0.7 * high["after_forward_m"], (up, high)
    assert not up["fell"]


def test_ramp_down_changes_to_the_turn(runs):
    """After the ramp from 3 back to 1 it turns again. Later than it walks on the way up:
    q comes back only below d_hi = 1.2, at the end of the ramp, so over 1.5 s this asks
    for half the steady turn (measured 55 %; over 5 s after a 2 s ramp, 84 %:
    benchmarks/drive_gait.py). It still walks at first (0.05 m of the 1.5 s), so no bound
    on forward here."""
    down, low = runs["down"], runs["low"]
    assert down["after_yaw_rad"] <= 0.5 * low["after_yaw_rad"], (down, low)
    assert not down["fell"]
