"""The batched search with its population sharded over 1..N devices of one host (issue 8).

The same job (same population, budget and seed) runs once per device count, the
population's evaluations split over the devices (strong scaling: each device gets
population / n members). For each run:

* ``steps_per_s``: simulator steps per second of the search, from the median iteration
  after the first (the first includes compilation);
* ``scaling_efficiency``: steps per second per device over the one-device figure;
* steps and wall time until the best-so-far reaches 90 % of the best any run found
  (``optim_compare.reach``; the same rule as the method comparison).

Sharding splits only the members' evaluations (tests/test_optim_devices.py: the same
result as one device), so the runs are the same search and only their speed differs.

    python benchmarks/multi_gpu.py optimize/hexapod-forward.toml --population 1024 --sim-steps 50000000
    XLA_FLAGS=--xla_force_host_platform_device_count=4 python benchmarks/multi_gpu.py \\
        optimize/cpg-track.toml --devices 1 2 4 --no-record        # a smoke run on the CPU

Keep NCCL's NVLink multicast off on shared machines (NCCL_NVLS_ENABLE=0): the device
tool's notes say why; this script refuses to run on several GPUs without it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402
from optim_compare import reach, target_of  # noqa: E402


def steps_per_second(history: list[dict]) -> float:
    """Median over iterations after the first of that iteration's steps over its time."""
    per = [(b["sim_steps"] - a["sim_steps"]) / b["seconds"] for a, b in itertools.pairwise(history)]
    if not per:
        raise SystemExit("the run needs at least 2 iterations to time one without compilation")
    return statistics.median(per)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("job")
    ap.add_argument("--devices", type=int, nargs="+", help="device counts to run (default: 1 and all)")
    ap.add_argument("--population", type=int, help="override the job's population (a multiple of every count)")
    ap.add_argument("--sim-steps", type=int, help="override the job's budget")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/multi_gpu")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)

    import jax

    from cpgjax import cache, jobs
    from cpgjax.optim import harness

    devices = jax.devices()
    if jax.default_backend() == "gpu" and len(devices) > 1 and os.environ.get("NCCL_NVLS_ENABLE") != "0":
        raise SystemExit("set NCCL_NVLS_ENABLE=0 (NVLink multicast off) before running on several GPUs")
    counts = sorted(set(a.devices or [1, len(devices)]))
    if counts[0] < 1 or counts[-1] > len(devices):
        raise SystemExit(f"--devices must be between 1 and the {len(devices)} devices present, got {counts}")
    cache.enable()
    job = jobs.override(jobs.load(a.job), population=a.population, sim_steps=a.sim_steps, seed=a.seed, early_stop=False)
    job = jobs.for_method(job)
    bad = [n for n in counts if job.population % n]
    if bad:
        raise SystemExit(f"population {job.population} is not a multiple of device counts {bad}")

    runs = []
    for n in counts:
        out = Path(a.out) / f"{job.name}-{n}dev"
        t0 = time.perf_counter()
        outcome = jobs.run_job(job, out, force=True, plots=False, mesh=harness.device_mesh(devices[:n]))
        total = time.perf_counter() - t0
        history = harness.RunStore(out).read_log()
        runs.append({"n": n, "history": history, "outcome": outcome, "total_s": total,
                     "steps_per_s": steps_per_second(history)})
        print(f"{n} device(s): {runs[-1]['steps_per_s'] / 1e6:.3f} M steps/s, best {outcome.best_value:.5g}, "
              f"{total:.0f} s in all", file=sys.stderr, flush=True)

    target = target_of(max(r["outcome"].best_value for r in runs), runs[0]["outcome"].start_value)
    one = next((r["steps_per_s"] for r in runs if r["n"] == 1), None)
    records = []
    for r in runs:
        steps, wall = reach(r["history"], target)
        records.append({
            "benchmark": "multi_gpu",
            "job": job.name,
            "method": job.method,
            "device": f"{jax.default_backend()}:{getattr(devices[0], 'device_kind', str(devices[0]))}",
            "n_devices": r["n"],
            "population": job.population,
            "budget_sim_steps": r["outcome"].sim_steps,
            "steps_per_s": r["steps_per_s"],
            "scaling_efficiency": r["steps_per_s"] / r["n"] / one if one else None,
            "best": r["outcome"].best_value,
            "target_90pct_of_best": target,
            "steps_to_target": steps,
            "wall_s_to_target_excl_compile": wall,
            "first_iteration_s_incl_compile": r["history"][0]["seconds"],
            "total_wall_s_incl_compile": r["total_s"],
            "xla_flags": os.environ.get("XLA_FLAGS", ""),
        })
    print(json.dumps(records, indent=1))
    if not a.no_record:
        record(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
