"""XLA:CPU's code generator settings against compile and run time of the hexapod's
objective (what cpgjax/cache.py's CPU_FLAGS and the suite's flags in tests/conftest.py
rest on): for each setting, a fresh process lowers, compiles (no compilation cache) and
runs ``sim.make_objective`` (hexapod3, forward gait, 1 s, 4 starts), or its gradient
with ``--grad``. Appends one record to benchmarks/results.json.

    python benchmarks/xla_cpu_flags.py [--grad] [--label "CPU 2-core"] [--no-record]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record

SETTINGS = {
    "xla default": "--xla_cpu_use_fusion_emitters=true",
    "cpgjax default (elemental emitters)": "--xla_cpu_use_fusion_emitters=false",
    "suite (elemental, no expensive LLVM passes)": "--xla_cpu_use_fusion_emitters=false --xla_llvm_disable_expensive_passes=true",
    "old suite (-O0, fusion emitters)": "--xla_cpu_use_fusion_emitters=true --xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true",
}

CHILD = """
import json, sys, time
import jax
from cpgjax import robots, sim
robot = robots.get_robot("hexapod3")
f = sim.make_objective(robot, 1.0, "forward", 4, seed=0, init=robot.gait("forward").init)
p = sim._as_params(robot.gait("forward").params, jax.numpy.float32)
fn = jax.jit(jax.value_and_grad(f) if sys.argv[1] == "grad" else f)
t0 = time.perf_counter(); low = fn.lower(p); t1 = time.perf_counter(); c = low.compile(); t2 = time.perf_counter()
jax.block_until_ready(c(p)); t3 = time.perf_counter()
for _ in range(3):
    jax.block_until_ready(c(p))
t4 = time.perf_counter()
print(json.dumps({"lower_s": t1 - t0, "compile_s": t2 - t1, "run_s": (t4 - t3) / 3}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grad", action="store_true", help="the gradient's program (minutes per setting on 2 cores)")
    ap.add_argument("--label", default="")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)
    program = "grad" if a.grad else "objective"
    rows = []
    for name, flags in SETTINGS.items():
        env = dict(os.environ, XLA_FLAGS=flags, CPGJAX_CACHE_DIR="off", JAX_PLATFORMS="cpu")
        r = subprocess.run([sys.executable, "-c", CHILD, program], env=env, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            print(r.stderr[-2000:], file=sys.stderr)
            return 1
        row = {"setting": name, "xla_flags": flags, **json.loads(r.stdout.strip().splitlines()[-1])}
        rows.append(row)
        print(f"{name:45s} lower {row['lower_s']:6.1f} s  compile {row['compile_s']:6.1f} s  run {row['run_s']:.3f} s", flush=True)
    if not a.no_record:
        record([{"benchmark": "xla_cpu_flags", "label": a.label, "program": f"hexapod3 forward 1 s, 4 starts, {program}",
                 "rows": rows}])
    return 0


if __name__ == "__main__":
    sys.exit(main())
