"""Gradient search vs CMA-ES vs random search on the same job, budget and machine (issue 4.5).

For each method and seed, the job runs with its budget of forward simulator steps. Then:

* target = 90 % of the best objective any method found (over all seeds); for an
  objective that is not positive, 90 % of the way from the start gait's value to it;
* for each run, the simulator steps and wall time at the first iteration whose
  best-so-far reaches the target (None if it never does);
* the gradient's cost factor: its wall time per counted (forward) step over CMA-ES's,
  from the median iteration time after the first (which includes compilation). Steps
  are counted as forward steps for every method; multiply the gradient's by the factor
  for a forward-step-equivalent cost;
* for the hexapod, both the start gait and each best gait are re-evaluated on held-out
  starts (another seed, more starts), so that a gain is not an artefact of the few
  starts the search averaged over.

Usage:
  python benchmarks/optim_compare.py optimize/hexapod-forward.toml [--seeds 0 1 2] [--out runs/bench]
      [--population 256 --sim-steps 30000000]     # e.g. on a GPU, where 8 members idle it
      [--methods gradient gradient:lr=0.05 cmaes:sigma=0.5 hybrid:lr=0.01:switch=0.3]   # variants: own rows
Appends one record per run and a summary record to benchmarks/results.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record

METHODS = ("gradient", "cmaes", "random")


def target_of(best_any: float, start_value: float, fraction: float = 0.9) -> float:
    """``fraction`` (90 %) of the best (a distance, > 0); for a cost-like objective (<= 0,
    e.g. the CPG-only ones) that share of the way from the start gait to the best instead."""
    return fraction * best_any if best_any > 0 else start_value + fraction * (best_any - start_value)


def to_target(history: list[dict], target: float) -> dict:
    """Forward steps and wall seconds until the best-so-far first reaches ``target``, with
    compilation excluded (the first iteration, which compiles or loads from the cache,
    counted at the median later iteration's time) and included (as it ran); the
    iteration; every value None where it never does."""
    rest = [line["seconds"] for line in history[1:]]
    first = statistics.median(rest) if rest else history[0]["seconds"] if history else 0.0
    excl = incl = 0.0
    for k, line in enumerate(history):
        excl += first if k == 0 else line["seconds"]
        incl += line["seconds"]
        if line["best"] >= target:
            return {"steps": line["sim_steps"], "wall_s_excl_compile": excl, "wall_s_incl_compile": incl, "iteration": line["iteration"]}
    return {"steps": None, "wall_s_excl_compile": None, "wall_s_incl_compile": None, "iteration": None}


# A method's settings a variant may change (``gradient:lr=0.05``): its job table's keys
# (cpgjax.jobs), the run's own budget (``sim_steps``: a small population's gradient gets
# many iterations from the same steps), and short names for the ones a sweep varies most.
ALIASES = {"lr": "learning_rate", "switch": "switch_fraction", "pop": "population", "steps": "sim_steps"}
BUDGET = "sim_steps"


def parse_variant(spec: str) -> tuple[str, dict]:
    """``METHOD[:KEY=VALUE...]`` -> (method, {key: value}); a value is an integer, a
    number or else a string (``optimizer=sgd``). Raises JobError for an unknown method
    or key (the job's own checks, :func:`variant_job`, judge the values)."""
    from cpgjax import jobs
    from cpgjax.errors import JobError

    method, *pairs = spec.split(":")
    if method not in jobs.METHODS:
        raise JobError(f"method '{spec}': '{method}' is not one of {', '.join(jobs.METHODS)}")
    allowed = {**jobs.METHOD_TABLES[method], BUDGET: int}
    settings = {}
    for pair in pairs:
        key, eq, text = pair.partition("=")
        key = ALIASES.get(key, key)
        if not eq or not text:
            raise JobError(f"method '{spec}': '{pair}' is not KEY=VALUE")
        if key not in allowed or key == "options":
            names = sorted({k for k in allowed if k != "options"} | {a for a, k in ALIASES.items() if k in allowed})
            raise JobError(f"method '{spec}': '{pair.partition('=')[0]}' is not a setting of {method} (choose from {', '.join(names)})")
        for kind in (int, float, str):
            try:
                settings[key] = kind(text)
                break
            except ValueError:
                continue
    return method, settings


def variant_job(base, spec: str):
    """(the job as variant ``spec`` runs it, the method, the settings its table ends up
    with): the variant's settings written into the method's table of ``job.raw`` and
    validated again, so they reach job.json, and a bad value is the job's one-line error."""
    import dataclasses

    from cpgjax import jobs

    method, settings = parse_variant(spec)
    raw = dict(base.raw)
    budget = settings.pop(BUDGET, None)
    if budget is not None:
        raw["budget"] = {BUDGET: budget}
    raw[method] = {**raw.get(method, {}), **settings}
    job = jobs.from_raw(raw, f"{base.source} ({spec})", base.folder)
    job = dataclasses.replace(job, source=base.source)  # error messages of the run name the file
    return job, method, raw[method] | ({BUDGET: budget} if budget is not None else {})


def check_variants(base, specs: list[str]) -> None:
    """Every variant valid on ``base`` and no name twice (records are keyed by it)."""
    from cpgjax.errors import JobError

    for spec in specs:
        variant_job(base, spec)
    twice = sorted({s for s in specs if specs.count(s) > 1})
    if twice:
        raise JobError(f"--methods names {', '.join(twice)} twice")


def variant_fields(base, spec: str) -> dict:
    """What a record says about the variant: the method and the settings its table had."""
    _, method, table = variant_job(base, spec)
    return {"base_method": method, "settings": table}


def run_folder(base, spec: str, seed: int) -> str:
    """A run's output folder name (a variant's ':' and '=' kept out of paths)."""
    return f"{base.name}-{spec.replace(':', '_').replace('=', '')}-s{seed}"


def run_one(base, method: str, seed: int, out: Path, plots: bool = True):
    """Run ``base`` with ``method`` (a variant: ``gradient:lr=0.05``) and ``seed`` into
    ``out``: (outcome, log lines, wall s)."""
    from cpgjax import jobs

    job, method, _ = variant_job(base, method)
    t0 = time.perf_counter()
    o = jobs.run_job(jobs.override(job, seed=seed), out, method=method, force=True, plots=plots)
    total = time.perf_counter() - t0
    return o, [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()], total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("job")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--methods", nargs="+", default=list(METHODS), metavar="METHOD[:KEY=VALUE...]",
                    help="methods, or variants with settings of the method's job table (gradient:lr=0.05, hybrid:switch=0.3)")
    ap.add_argument("--out", default="runs/bench")
    ap.add_argument("--population", type=int, help="override the job's population (e.g. larger on a GPU)")
    ap.add_argument("--sim-steps", type=int, help="override the job's budget (forward simulator steps per method)")
    ap.add_argument("--holdout-starts", type=int, default=16)
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)

    import jax

    from cpgjax import cache, jobs
    from cpgjax.errors import InputError

    try:  # every variant checked before the first compile
        base = jobs.load(a.job)
        # fixed budgets: a job's [early_stop] would end methods at different points
        base = jobs.override(base, population=a.population, sim_steps=a.sim_steps, early_stop=False)
        check_variants(base, a.methods)
    except InputError as err:
        print(f"optim_compare: {err}", file=sys.stderr)
        return 2
    cache.enable()
    runs = []
    for seed in a.seeds:
        for method in a.methods:
            out = Path(a.out) / run_folder(base, method, seed)
            o, history, total = run_one(base, method, seed, out)
            runs.append({"method": method, "seed": seed, "out": str(out), "outcome": o, "history": history, "total_s": total})
            print(f"{method} seed {seed}: best {o.best_value:.5g} (start {o.start_value:.5g}) in {total:.0f} s", file=sys.stderr)

    best_any = max(r["outcome"].best_value for r in runs)
    target = target_of(best_any, runs[0]["outcome"].start_value)
    iter_s = {m: [line["seconds"] for r in runs if r["method"] == m for line in r["history"][1:]] for m in a.methods}
    steps_per_iter = {r["method"]: r["history"][0]["sim_steps"] for r in runs}
    # Wall time per counted step; with each method's own population the step counts differ.
    per_step = {m: statistics.median(v) / steps_per_iter[m] for m, v in iter_s.items() if v}
    factor = per_step["gradient"] / per_step["cmaes"] if "gradient" in per_step and "cmaes" in per_step else None

    holdout = {}
    if base.robot != "cpg":
        from cpgjax import params, robots, sim

        robot = robots.get_robot(base.robot)
        start = jobs.start_config(base)
        warmup = base.options.get("warmup", sim.DEFAULT_WARMUP)
        ev = lambda cfg: sim.evaluate(robot, cfg, base.horizon, seed=1000, objective=base.objective, n_starts=a.holdout_starts,
                                      warmup=warmup, world=base.options.get("world"))["objective"]
        holdout["start"] = ev(start)
        for r in runs:
            holdout[f"{r['method']}-s{r['seed']}"] = ev(params.load(Path(r["out"]) / "best.json"))

    records = []
    for r in runs:
        reached = to_target(r["history"], target)
        steps, wall = reached["steps"], reached["wall_s_excl_compile"]
        o = r["outcome"]
        records.append({
            "benchmark": "optim_compare",
            "job": base.name,
            "method": r["method"],
            **variant_fields(base, r["method"]),
            "seed": r["seed"],
            "population": o.summary.get("population", base.population),
            "backend": jax.default_backend(),
            "budget_sim_steps": o.sim_steps,
            "best": o.best_value,
            "start_value": o.start_value,
            "target_90pct_of_best_any_method": target,
            "steps_to_target": steps,
            "wall_s_to_target_excl_compile": wall,
            "total_wall_s_incl_compile": r["total_s"],
            "first_iteration_s_incl_compile": r["history"][0]["seconds"],
            "median_iteration_s": statistics.median(line["seconds"] for line in r["history"][1:]) if len(r["history"]) > 1 else None,
            "holdout_best": holdout.get(f"{r['method']}-s{r['seed']}"),
            "holdout_start": holdout.get("start"),
            "step_convention": "forward simulator steps for every method",
        })
    summary = {
        "benchmark": "optim_compare_summary",
        "job": base.name,
        "seeds": a.seeds,
        "target": target,
        "gradient_cost_factor_wall_per_forward_step_vs_cmaes": factor,
        "steps_to_target": {f"{r['method']}-s{r['seed']}": rec["steps_to_target"] for r, rec in zip(runs, records)},
        "backend": jax.default_backend(),
    }
    g = [rec["steps_to_target"] for rec in records if rec["method"] == "gradient"]
    c = [rec["steps_to_target"] for rec in records if rec["method"] == "cmaes"]
    if g and c and None not in g and None not in c:
        summary["gradient_over_cmaes_steps"] = statistics.mean(g) / statistics.mean(c)
        if factor:
            summary["gradient_over_cmaes_steps_with_backward"] = statistics.mean(g) * factor / statistics.mean(c)
    records.append(summary)
    print(json.dumps(records, indent=1, default=str))
    if not a.no_record:
        record(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
