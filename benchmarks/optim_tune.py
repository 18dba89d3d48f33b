"""Equal-effort tuning of the gradient search and CMA-ES before optim_compare (issue 4.5).

Each method gets the same number of configurations (its own learning rate / sigma,
population, ...). Every configuration runs on the tuning seeds (not the seeds of the
final comparison) until its best-so-far reaches a fixed threshold or a step cap; the
score is the mean forward simulator steps to the threshold (a run that never reaches
it counts as twice the cap). Each method's best configuration by that one rule goes
to ``optim_compare.py`` on fresh seeds. The iterations run are a prefix of the full
job's (the schedule still spans the job's budget), so stopping early changes nothing
that happened before.

Usage:
  python benchmarks/optim_tune.py optimize/hexapod-forward.toml --threshold 0.129 --seeds 10 11 12
Appends one record per configuration and a summary to benchmarks/results.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402

# (method, population, table overrides, options overrides): 4 each.
CONFIGS = [
    ("gradient", 8, {"learning_rate": 0.05}, {}),  # shipped
    ("gradient", 8, {"learning_rate": 0.15}, {}),
    ("gradient", 4, {"learning_rate": 0.15}, {}),
    ("gradient", 4, {"learning_rate": 0.3}, {}),
    ("cmaes", 8, {"sigma": 1.0}, {}),  # shipped
    ("cmaes", 8, {"sigma": 0.5}, {}),
    ("cmaes", 8, {"sigma": 2.0}, {}),
    ("cmaes", 4, {"sigma": 1.0}, {}),
    # second round, two more each, after the first round's results
    ("gradient", 2, {"learning_rate": 0.3}, {}),
    ("gradient", 4, {"learning_rate": 0.5}, {}),
    ("cmaes", 16, {"sigma": 1.0}, {}),
    ("cmaes", 8, {"sigma": 1.5}, {}),
]


class _Reached(Exception):
    pass


def run_one(base, method, population, table, options, seed, threshold, cap):
    from cpgjax import jobs
    from cpgjax.optim import harness
    from cpgjax.optim.space import encode

    job = dataclasses.replace(
        base, method=method, seed=seed, population=population,
        options={**base.options, **options},
        **{method: {**getattr(base, method), **table}},
    )
    start, space, objective = jobs.build(job)
    planned = jobs.budget_iterations(job, objective.steps_per_eval)
    m = jobs.make_method(job, space, planned)
    per_iter = population * objective.steps_per_eval
    lines = []

    def cb(p):
        lines.append({"sim_steps": p.sim_steps, "best": p.best, "seconds": p.seconds})
        if p.best >= threshold:
            raise _Reached

    try:
        harness.search(m, space, objective, encode(space, start.params), population=population,
                       iterations=min(planned, max(1, cap // per_iter)), seed=seed, mesh=harness.device_mesh(), callback=cb)
    except _Reached:
        pass
    reached = lines[-1]["sim_steps"] if lines and lines[-1]["best"] >= threshold else None
    return {"seed": seed, "steps_to_threshold": reached, "best": lines[-1]["best"], "iterations": len(lines),
            "first_iteration_s": lines[0]["seconds"],
            "median_iteration_s": statistics.median(x["seconds"] for x in lines[1:]) if len(lines) > 1 else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("job")
    ap.add_argument("--seeds", type=int, nargs="+", default=[10, 11, 12])
    ap.add_argument("--threshold", type=float, required=True)
    ap.add_argument("--cap", type=int, default=400_000, help="forward steps at most per tuning run")
    ap.add_argument("--only", type=int, nargs="*", help="indices into CONFIGS")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)

    import jax

    from cpgjax import cache, jobs

    cache.enable()
    base = jobs.override(jobs.load(a.job), early_stop=False)  # runs stop at the threshold instead
    records = []
    for k, (method, pop, table, options) in enumerate(CONFIGS):
        if a.only is not None and k not in a.only:
            continue
        t0 = time.perf_counter()
        runs = [run_one(base, method, pop, table, options, s, a.threshold, a.cap) for s in a.seeds]
        steps = [r["steps_to_threshold"] if r["steps_to_threshold"] is not None else 2 * a.cap for r in runs]
        rec = {"benchmark": "optim_tune", "job": base.name, "config": k, "method": method, "population": pop,
               "settings": {**table, **options}, "threshold": a.threshold, "cap": a.cap, "seeds": a.seeds,
               "score_mean_steps": statistics.mean(steps), "runs": runs, "wall_s": time.perf_counter() - t0,
               "backend": jax.default_backend(),
               "rule": "mean forward steps to threshold over the tuning seeds, never reached = 2 x cap"}
        records.append(rec)
        print(json.dumps({k: v for k, v in rec.items() if k != "runs"}), [r["steps_to_threshold"] for r in runs], file=sys.stderr, flush=True)
    best = {}
    for rec in records:
        if rec["method"] not in best or rec["score_mean_steps"] < best[rec["method"]]["score_mean_steps"]:
            best[rec["method"]] = rec
    records.append({"benchmark": "optim_tune_summary", "job": base.name, "seeds": a.seeds, "threshold": a.threshold,
                    "best": {m: {"config": r["config"], "population": r["population"], "settings": r["settings"],
                                 "score_mean_steps": r["score_mean_steps"]} for m, r in best.items()},
                    "backend": jax.default_backend()})
    print(json.dumps(records[-1], indent=1))
    if not a.no_record:
        record(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
