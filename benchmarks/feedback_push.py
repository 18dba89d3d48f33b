"""Does contact feedback help the hexapod keep walking when it is shoved?

    python benchmarks/feedback_push.py [--starts 16] [--gains -4,-2,-1,0,1,2,4]
                                       [--family job] [--push-scale 1] [--no-record]

The forward gait walks the job's horizon (optimize/hexapod-forward-tegotae.toml: 8 s,
its warm-up, pushes and feedback terms) from ``starts`` starts (the evaluation
protocol of cpgjax.sim), with and without the job's shoves, for each Tegotae gain of
``--gains`` (one tied gain; 0 is the open loop, bit for bit).
Tuning: the gain with the most forward distance under the pushes over the tuning starts
(seed 0); the report: open loop against that gain on held-out starts (seed 1), with
and without pushes. Appends one record to benchmarks/results.json. CPU or GPU.

Families of feedback (:func:`specs`): ``job``: the job's terms (each side oscillator's
phase fed its two feet's normal force, Owaki's Tegotae); ``middle``: the middle
oscillator fed left minus right middle foot; ``both``: sides and middle; ``tripod``: the
middle oscillator fed the load difference of its two stance tripods.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax
import jax.numpy as jnp
import numpy as np

from cpgjax import cache, feedback, jobs, robots, sim
from cpgjax.optim import objective

JOB = Path(__file__).resolve().parents[1] / "optimize" / "hexapod-forward-tegotae.toml"
FAMILIES = ("job", "middle", "both", "tripod")


def job_setup():
    """The job's start (with its feedback terms), pushes, horizon and warm-up."""
    job = jobs.load(JOB)
    opts = objective._sim_options(job.options, job.source)
    return jobs.start_config(job), opts["pushes"], job.horizon, opts.get("warmup", sim.DEFAULT_WARMUP)


def specs(family: str) -> tuple[feedback.Spec, ...]:
    """The feedback terms of a family (oscillators: 0 middle, 1 left, 2 right)."""
    sides = job_setup()[0].params.feedback.specs
    middle = (feedback.Spec("teg_middle", "contact", ("foot_ml", "-foot_mr"), 0, "tegotae"),)
    # The middle servo picks the stance tripod: {rf, rb, ml} for a positive set-point,
    # {lf, lb, mr} for a negative one; its phase is fed their load difference.
    tripod = (feedback.Spec("teg_tripod", "contact", ("foot_rf", "foot_rb", "foot_ml", "-foot_lf", "-foot_lb", "-foot_mr"),
                            0, "tegotae"),)
    return {"job": sides, "middle": middle, "both": sides + middle, "tripod": tripod}[family]


def with_gain(params, family: str, g):
    fam = specs(family)
    return params._replace(feedback=feedback.Feedback(fam, jnp.full(len(fam), g, jnp.asarray(g).dtype)))


def distances(family: str, gains, seconds: float, starts: int, seed: int, pushes, warmup: float):
    """forward_m (mean over starts) for each gain, one compiled program."""
    robot = robots.HEXAPOD3
    cfg = job_setup()[0]
    f = sim.make_objective(robot, seconds, "forward", starts, seed, init=cfg.init, warmup=warmup, pushes=pushes,
                           remat=False)
    p = jax.tree.map(jnp.asarray, cfg.params)
    run = jax.jit(jax.vmap(lambda g, shifts: f.with_shifts(with_gain(p, family, g), shifts), in_axes=(0, None)))
    return np.asarray(run(jnp.asarray(gains, jnp.float32), f.shifts), float)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--gains", default="-4,-2,-1,-0.5,0,0.5,1,2,4")
    ap.add_argument("--family", choices=FAMILIES, default="job")
    ap.add_argument("--push-scale", type=float, default=1.0, help="multiply every push force")
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args(argv)
    cache.enable()
    gains = [float(g) for g in args.gains.split(",")]
    _, job_pushes, seconds, warmup = job_setup()
    pushes = tuple(p._replace(force=tuple(args.push_scale * f for f in p.force)) for p in job_pushes)
    if 0.0 not in gains:
        gains.append(0.0)
    t0 = time.perf_counter()
    tune = distances(args.family, gains, seconds, args.starts, 0, pushes, warmup)
    best = gains[int(np.argmax(tune))]
    pair = [0.0, best]
    held_push = distances(args.family, pair, seconds, args.starts, 1, pushes, warmup)
    held_free = distances(args.family, pair, seconds, args.starts, 1, (), warmup)
    wall = time.perf_counter() - t0
    rec = {
        "benchmark": "feedback_push",
        "family": args.family,
        "seconds": seconds,
        "push_scale": args.push_scale,
        "starts": args.starts,
        "pushes": [p._asdict() for p in pushes],
        "tuning_seed": 0,
        "tuning": {f"{g:g}": float(d) for g, d in zip(gains, tune)},
        "tuned_gain": best,
        "held_out_seed": 1,
        "open_loop_pushed_m": float(held_push[0]),
        "closed_loop_pushed_m": float(held_push[1]),
        "open_loop_free_m": float(held_free[0]),
        "closed_loop_free_m": float(held_free[1]),
        "open_loop_kept": float(held_push[0] / held_free[0]),
        "closed_loop_kept": float(held_push[1] / held_free[1]),
        "wall_s": wall,
    }
    print("gain  forward under pushes (tuning starts), m")
    for g, d in zip(gains, tune):
        print(f"{g:6g}  {d:.4f}")
    print(f"tuned gain {best:g}; held-out starts: open loop {held_push[0]:.4f} m pushed / {held_free[0]:.4f} m free "
          f"(kept {rec['open_loop_kept']:.2f}), closed loop {held_push[1]:.4f} / {held_free[1]:.4f} m "
          f"(kept {rec['closed_loop_kept']:.2f}); {wall:.0f} s")
    if not args.no_record:
        import _results

        _results.record([rec])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
