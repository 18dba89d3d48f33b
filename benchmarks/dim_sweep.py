"""Methods against the number of free variables: the same robot and objective, more of
the network searched (issue 15, item 2).

A level is a job file; every level must name the same robot, objective, horizon and
options (the objective is the same, only ``[[vary]]`` differs). Shipped levels:

* ``optimize/hexapod-forward-physical.toml``: the shipped job's structure, 8 variables;
* ``optimize/hexapod-full-physical.toml``: the whole 3-oscillator network, 21 variables;
* ``optimize/hexapod-hidden-53.toml``, ``optimize/hexapod-hidden-131.toml``: 2 and 5 hidden
  oscillators added by ``[hidden]`` (they couple, drive no servo), 53 and 131 variables.

Any other level is one more job file on the command line (the salamander's hundreds are
another robot, so another sweep: ``check_levels`` keeps one sweep one problem).

For each level, method and seed the job runs its budget of forward simulator steps.
Then, per level, targets at 90, 95 and 99 % of the best any run found at that level
(for an objective <= 0, that share of the way from the start gait to the best:
optim_compare.target_of), and per run the forward steps and wall time until its
best-so-far first reaches each, with compilation excluded (the first iteration counted
at the median iteration's time) and included (the first iteration as it ran). The
gradient and the hybrid are counted at their forward steps; their backward passes are
in the wall times. MJX robots are also scored on held-out starts (another seed, more
starts). One record per run (``dim_sweep_run``, with its best-so-far history), appended to
benchmarks/results.json as soon as the run ends; targets are placed when the table or
figure is drawn, from every run of the level with that label, so levels and seeds may
run in separate calls. A figure of steps
and wall time to target against dimension.

Usage:
  python benchmarks/dim_sweep.py optimize/hexapod-forward-physical.toml optimize/hexapod-full-physical.toml
      [--methods gradient cmaes hybrid sep_cmaes gradient:lr=0.05 cmaes:steps=100000000] [--seeds 0 1 2]
      [--population 256 --sim-steps 4000000] [--holdout-starts 16]
      [--label H100] [--out runs/dim_sweep] [--figure FILE] [--no-record] [--results FILE]
  python benchmarks/dim_sweep.py --plot-only H100 [RECORDS.json ...] --figure FILE
      # the figure from recorded runs with that label (e.g. levels run one command each)
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import RESULTS, record
from optim_compare import check_variants, run_folder, run_one, target_of, to_target, variant_fields

METHODS = ("gradient", "cmaes", "hybrid", "sep_cmaes")
FRACTIONS = (0.90, 0.95, 0.99)
# What makes two levels the same problem.
_SAME = ("robot", "objective", "horizon", "options", "start")


RUN = "dim_sweep_run"  # one record per run; targets are derived from all runs of a level


def run_record(label, base, method, seed, o, history, total, backend, holdout_best, holdout_start) -> dict:
    """What one run measured, with its best-so-far history (enough to place any target later)."""
    rest = [line["seconds"] for line in history[1:]]
    return {
        "benchmark": RUN,
        "label": label,
        "level": base.name,
        "robot": base.robot,
        "objective": base.objective,
        "dim": len(o.summary["variables"]),
        "method": method,  # the variant as named on the command line: its own row
        **variant_fields(base, method),
        "seed": seed,
        "population": o.summary["population"],
        "iterations": o.iterations,
        "budget_sim_steps": o.sim_steps,
        "backend": backend,
        "best": o.best_value,
        "start_value": o.start_value,
        "holdout_best": holdout_best,
        "holdout_start": holdout_start,
        "total_wall_s_incl_compile": total,
        "first_iteration_s_incl_compile": history[0]["seconds"],
        "median_iteration_s": statistics.median(rest) if rest else None,
        "history": [{k: line[k] for k in ("iteration", "sim_steps", "seconds", "best")} for line in history],
        "step_convention": "forward simulator steps for every method; gradient and hybrid backward passes are in the wall times only",
    }


def level_records(runs: list[dict]) -> list[dict]:
    """Per run, the targets of its level (90/95/99 % of the best any run of that level and
    label found) and when the run reached each; the history is left out."""
    out = []
    for key in sorted({(r["label"], r["level"]) for r in runs}):
        mine = [r for r in runs if (r["label"], r["level"]) == key]
        best_any = max(r["best"] for r in mine)
        targets = {f"{round(f * 100)}pct": target_of(best_any, mine[0]["start_value"], f) for f in FRACTIONS}
        for r in mine:
            row = {k: v for k, v in r.items() if k != "history"}
            row.update(best_any_method=best_any, targets=targets,
                       to_target={k: to_target(r["history"], t) for k, t in targets.items()})
            out.append(row)
    return out


def print_table(records: list[dict]) -> None:
    for r in records:
        cells = "  ".join(f"{k}: {v['steps']} steps / {v['wall_s_excl_compile']:.2f} s" if v["steps"] is not None else f"{k}: never"
                          for k, v in r["to_target"].items())
        held = None if r["holdout_best"] is None else round(r["holdout_best"], 5)
        print(f"{r['dim']:>4} {r['method']:<24} s{r['seed']}  best {r['best']:.5g}  held-out {held}  {cells}")


def check_levels(levels) -> None:
    from cpgjax.errors import JobError

    first = levels[0]
    for job in levels[1:]:
        for key in _SAME:
            if job.raw.get(key) != first.raw.get(key):
                raise JobError(f"{job.source}: key '{key}' differs from {first.source}'s: every level must be the same problem")


def holdout_fn(base, n_starts: int):
    """Held-out score of a params file (MJX robots; None for the CPG-only ones, and with
    ``n_starts`` 0: no held-out evaluation, one compile fewer)."""
    if base.robot == "cpg" or n_starts == 0:
        return None
    from cpgjax import params, robots, sim

    robot = robots.get_robot(base.robot)
    warmup = base.options.get("warmup", sim.DEFAULT_WARMUP)

    def ev(cfg):
        cfg = params.load(cfg) if isinstance(cfg, (str, Path)) else cfg
        return sim.evaluate(robot, cfg, base.horizon, seed=1000, objective=base.objective, n_starts=n_starts, warmup=warmup,
                            world=base.options.get("world"))["objective"]  # the job's world (the salamander's water)

    return ev


def _method_order(spec: str):
    """Methods in METHODS' order, each one's variants after it by name."""
    base = spec.split(":")[0]
    return (METHODS.index(base) if base in METHODS else len(METHODS), spec != base, spec)


def plot(path: Path, records: list[dict], title: str) -> None:
    """Steps and wall time (compile excluded) to each target against dimension, the mean
    over the seeds that reached it; a method that missed a target on every seed has no point."""
    from cpgjax.plots import save_figure, subplots

    fig, axes = subplots(1, 2, figsize=(11, 4.2))
    fig.subplots_adjust(wspace=0.3)
    styles = {0.90: "-", 0.95: "--", 0.99: ":"}
    methods = sorted({r["method"] for r in records}, key=_method_order)
    for c, m in enumerate(methods):
        mine = [r for r in records if r["method"] == m]
        dims = sorted({r["dim"] for r in mine})
        for frac, ls in styles.items():
            key = f"{round(frac * 100)}pct"
            for ax, what in zip(axes, ("steps", "wall_s_excl_compile")):
                xs, ys = [], []
                for d in dims:
                    vals = [r["to_target"][key][what] for r in mine if r["dim"] == d and r["to_target"][key][what] is not None]
                    if vals:
                        xs.append(d)
                        ys.append(statistics.mean(vals))
                if xs:
                    ax.plot(xs, ys, ls, marker="o", color=f"C{c}", label=f"{m} {key.replace('pct', ' %')}")
    axes[0].set_ylabel("forward simulator steps to target")
    axes[1].set_ylabel("wall time to target, compile excluded (s)")
    for ax in axes:
        ax.set_xlabel("free variables")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jobs", nargs="*", help="one job file per level (same robot and objective)")
    ap.add_argument("--methods", nargs="+", default=list(METHODS), metavar="METHOD[:KEY=VALUE...]",
                    help="methods, or variants with their own settings, each its own row: gradient:lr=0.05, "
                         "hybrid:lr=0.01:switch=0.3, cmaes:sigma=0.5 (keys: the method's job table, lr, switch, pop)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--population", type=int, help="override every level's population (e.g. 256 on a GPU)")
    ap.add_argument("--sim-steps", type=int, help="override every level's budget (forward simulator steps per run)")
    ap.add_argument("--holdout-starts", type=int, default=16, help="starts of the held-out evaluation (0: none)")
    ap.add_argument("--label", default="", help="what this run is, in every record (e.g. 'CPU smoke', 'H100')")
    ap.add_argument("--out", default="runs/dim_sweep")
    ap.add_argument("--figure", help="figure file (default OUT/dim_sweep.png)")
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--results", type=Path, default=RESULTS, help="the records file to append to (and read, with --plot-only)")
    ap.add_argument("--plot-only", metavar="LABEL", help="no runs: draw the figure from the recorded runs with this label")
    a = ap.parse_args(argv)
    if a.plot_only is not None:
        files = [Path(f) for f in a.jobs] or [a.results]  # here the positional arguments are records files
        runs = [r for f in files for r in json.loads(f.read_text()) if r.get("benchmark") == RUN and r.get("label") == a.plot_only]
        if not runs:
            ap.error(f"{', '.join(map(str, files))}: no {RUN} records labelled '{a.plot_only}'")
        summary = level_records(runs)
        print_table(summary)
        dims = sorted({r["dim"] for r in summary})
        seeds = sorted({r["seed"] for r in summary})
        figure = Path(a.figure or "dim_sweep.png")
        plot(figure, summary, f"{runs[0]['robot']} {runs[0]['objective']}: dimensions {dims}, {a.plot_only}, seeds {seeds}")
        print(f"figure: {figure}", file=sys.stderr)
        return 0
    if not a.jobs:
        ap.error("give the job files of the levels (or --plot-only LABEL)")

    import jax

    from cpgjax import cache, jobs
    from cpgjax.errors import InputError

    try:  # every level and variant checked before the first compile
        levels = [jobs.override(jobs.load(p), population=a.population, sim_steps=a.sim_steps, early_stop=False) for p in a.jobs]
        check_levels(levels)
        for base in levels:
            check_variants(base, a.methods)
    except InputError as err:
        print(f"dim_sweep: {err}", file=sys.stderr)
        return 2
    cache.enable()
    holdout = holdout_fn(levels[0], a.holdout_starts)
    runs = []
    for base in levels:
        start_holdout = holdout(jobs.start_config(base)) if holdout else None  # hidden oscillators differ per level
        for seed in a.seeds:
            for method in a.methods:
                out = Path(a.out) / run_folder(base, method, seed)
                o, history, total = run_one(base, method, seed, out, plots=False)
                run = run_record(a.label, base, method, seed, o, history, total, jax.default_backend(),
                                 holdout(out / "best.json") if holdout else None, start_holdout)
                if not a.no_record:  # run by run: a call cut short keeps every run it finished
                    record([run], a.results)
                runs.append(run)
                print(f"{base.name} {method} seed {seed}: best {o.best_value:.5g} in {total:.0f} s", file=sys.stderr)
    summary = level_records(runs)
    print_table(summary)
    figure = Path(a.figure) if a.figure else Path(a.out) / "dim_sweep.png"
    dims = sorted({r["dim"] for r in summary})
    plot(figure, summary, f"{levels[0].robot} {levels[0].objective}: dimensions {dims}, {a.label or jax.default_backend()}, "
                          f"seeds {a.seeds}, population {a.population or 'per job'}")
    print(f"figure: {figure}", file=sys.stderr)
    return 0 if all(math.isfinite(r["best"]) for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
