"""A small CPG-only job for tests (compiles in about a second)."""

from __future__ import annotations

from pathlib import Path

TINY_JOB = """
name = "tiny"
robot = "cpg"
objective = "{objective}"
start = "forward"
horizon = 0.5
method = "{method}"
population = {population}
seed = 3
checkpoint_every = {checkpoint_every}

[options]
target_omega = 9.0

[budget]
iterations = {iterations}

[gradient]
optimizer = "adam"
learning_rate = 0.2
schedule = "cosine"

[cmaes]
sigma = 1.0

[[vary]]
param = "omega"
tied = true
bounds = [2.0, 15.0]

[[vary]]
param = "phi"
entries = ["left<middle", "-right<middle"]
tied = true
bounds = [-3.1416, 3.1416]

[[vary]]
param = "R"
entries = ["left", "right"]
bounds = [0.1, 1.0]
"""


def write_job(folder: Path, name: str = "tiny.toml", *, objective="track", method="gradient", population=8, iterations=6, checkpoint_every=1, extra="") -> Path:
    path = Path(folder) / name
    text = TINY_JOB.format(objective=objective, method=method, population=population, iterations=iterations, checkpoint_every=checkpoint_every)
    path.write_text(text + extra)
    return path


class Killed(Exception):
    """Raised by :func:`kill_after`'s callback: a run cut short after an iteration."""


def kill_after(n):
    """A search callback that stops the run after iteration ``n`` (a kill, in-process)."""

    def callback(progress):
        if progress.iteration == n:
            raise Killed

    return callback
