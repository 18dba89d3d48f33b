"""Which test file each pytest-xdist worker runs next, by measured weight.

xdist's `--dist loadfile` hands out files largest-count first and gives a worker its
next file as soon as it has two tests left; the suite's weight is in a few files whose
first test compiles MJX for minutes, so two of them could land on one worker while the
other ran dozens of quick files, and the same suite took 11:56 or 15:52 by chance.

Here each test has a weight in seconds (tests/durations.json, measured from a cold compile
cache: `python tests/_schedule.py TIMES.jsonl` after a run with CPGJAX_TEST_TIMES=TIMES.jsonl;
tests not in it weigh DEFAULT_S). A worker about to go idle takes the heaviest file left
(longest first keeps the last file to finish short); a worker that needs its next file only
as look-ahead (xdist runs a test once it knows the next one) while its last test is long
takes the lightest file, so the heavy files stay for whoever frees up first.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from xdist.scheduler import LoadFileScheduling

DURATIONS = Path(__file__).with_name("durations.json")
DEFAULT_S = 1.0
# A worker whose unfinished tests weigh less than this is about to go idle.
SOON_IDLE_S = 10.0


def load(path: Path = DURATIONS) -> dict[str, float] | None:
    try:
        return {str(k): float(v) for k, v in json.loads(path.read_text()).items()}
    except (OSError, ValueError, AttributeError):
        return None


class WeightedFiles(LoadFileScheduling):
    def __init__(self, config, log=None, *, weights: dict[str, float]):
        super().__init__(config, log)
        self.weights = weights

    def _weight(self, nodeids) -> float:
        return sum(self.weights.get(n, DEFAULT_S) for n in nodeids)

    def _unfinished(self, node) -> list[str]:
        work = self.assigned_work.get(node, {})
        return [n for unit in work.values() for n, done in unit.items() if not done]

    def _reschedule(self, node) -> None:
        # Bind files as late as xdist allows: a worker with two tests left needs nothing yet.
        if self.workqueue and len(self._unfinished(node)) >= 2:
            return
        super()._reschedule(node)

    def _assign_work_unit(self, node) -> None:
        pick = max if self._weight(self._unfinished(node)) < SOON_IDLE_S else min
        scope = pick(self.workqueue, key=lambda s: self._weight(self.workqueue[s]))
        self.workqueue.move_to_end(scope, last=False)  # xdist hands out the first
        super()._assign_work_unit(node)


def durations(times: Path) -> dict[str, float]:
    """Each test's seconds (setup + call + teardown) from CPGJAX_TEST_TIMES lines."""
    lines = [json.loads(line) for line in times.read_text().splitlines()]
    if any(r.get("worker") for r in lines):  # two workers: the controller's lines name them
        lines = [r for r in lines if r.get("worker")]
    out: dict[str, float] = {}
    for r in lines:
        out[r["nodeid"]] = round(out.get(r["nodeid"], 0.0) + r["s"], 2)
    return dict(sorted(out.items()))


if __name__ == "__main__":
    weights = durations(Path(sys.argv[1]))
    DURATIONS.write_text(json.dumps(weights, indent=0) + "\n")
    by_file: dict[str, float] = {}
    for nodeid, s in weights.items():
        by_file[nodeid.split("::")[0]] = by_file.get(nodeid.split("::")[0], 0.0) + s
    for f, s in sorted(by_file.items(), key=lambda x: -x[1]):
        print(f"{s:8.1f} s  {f}")
    print(f"{sum(by_file.values()):8.1f} s  in all, {len(weights)} tests")
