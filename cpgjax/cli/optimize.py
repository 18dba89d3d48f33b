"""cpgjax optimize JOB.toml: run an optimisation job, write best.json, a log and figures."""

from __future__ import annotations

import os
import sys

from cpgjax.errors import InputError

EXAMPLE = "cpgjax optimize optimize/hexapod-forward.toml"


def _positive_int(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def add_parser(sub):
    p = sub.add_parser("optimize", help="run an optimisation job (optimize/*.toml)")
    p.add_argument("job", metavar="JOB.toml", help="the job file")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the job's 'output')")
    p.add_argument("--iterations", type=_positive_int, metavar="N", help="run N iterations instead of what the budget buys")
    p.add_argument("--method", choices=("gradient", "cmaes", "random", "hybrid", "sep_cmaes", "auto"),
                   help="override the job's method (same budget)")
    p.add_argument("--population", type=_positive_int, metavar="N",
                   help="override the members searched in parallel, every method's (e.g. hundreds on a GPU)")
    p.add_argument("--sim-steps", type=_positive_int, metavar="N", help="override the budget: N simulator steps")
    p.add_argument("--seed", type=int, metavar="N", help="override the job's seed")
    p.add_argument("--no-early-stop", action="store_true", help="run the whole budget even if the job has [early_stop]")
    p.add_argument("--resume", action="store_true", help="continue the run in DIR from its last checkpoint")
    p.add_argument("--force", action="store_true", help="overwrite the run in DIR")
    p.add_argument("--cache-dir", metavar="DIR", help="JAX compilation cache folder (default: the job's cache_dir, else $CPGJAX_CACHE_DIR or ~/.cache/cpgjax/jax)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _distributed(job) -> None:
    """Several hosts: jax.distributed reads the coordinator from the environment (or a cluster manager)."""
    if job.distributed or os.environ.get("CPGJAX_DISTRIBUTED") == "1":
        import jax

        try:
            jax.distributed.initialize()
        except (RuntimeError, ValueError) as err:
            raise InputError(f"{job.source}: key 'distributed': jax.distributed.initialize failed ({err})") from None


def run(args) -> int:
    from cpgjax import cache, jobs

    if args.resume and args.force:
        raise InputError("--resume and --force contradict each other")
    job = jobs.override(jobs.load(args.job), population=args.population, sim_steps=args.sim_steps, seed=args.seed,
                        early_stop=False if args.no_early_stop else None)
    if args.cache_dir or job.cache_dir:
        cache.enable(args.cache_dir or job.cache_dir)
    _distributed(job)
    bar = None
    callback = None
    if not args.no_progress:
        from tqdm import tqdm

        def callback(p):
            nonlocal bar
            if bar is None:
                bar = tqdm(total=p.iterations, initial=p.iteration - 1, desc=job.name, unit="it", file=sys.stderr, dynamic_ncols=True)
            bar.set_postfix_str(f"best {p.best:.4g}  {p.steps_per_s:,.0f} steps/s" + (f"  restarted {p.n_bad}" if p.n_bad else ""), refresh=False)
            bar.update(1)

    try:
        outcome = jobs.run_job(job, args.out, iterations=args.iterations, resume=args.resume, force=args.force, method=args.method, callback=callback)
    finally:
        if bar is not None:
            bar.close()
    s = outcome.summary
    ratio = f" ({s['best_over_start']:.3g} x the start gait's {s['start_value']:.4g})" if s.get("best_over_start") is not None else ""
    chosen = f" (auto chose {s['method']}: {s['auto']['reason']})" if "auto" in s else ""
    stopped = f" ({s['stopped_early']})" if s.get("stopped_early") else ""
    print(f"{job.name}: best {s['objective']} = {outcome.best_value:.6g}{ratio} after {outcome.iterations} iterations, "
          f"{outcome.sim_steps:,} simulator steps{stopped}{chosen} -> {outcome.out / 'best.json'}", file=args.stdout)
    return 0
