"""A fork server for the kill tests: imports cpgjax's CLI once, then runs each command
``cpgjax.cli.main(argv)`` in a forked child, so a killed-and-resumed run costs its
compile and its work, not a fresh interpreter's imports (seconds each on 2 cores).

Nothing here touches JAX's backend before forking (XLA's threads do not survive a
fork): only modules that import without creating arrays are preloaded; each child
starts its own backend. Protocol, one JSON object a line: the test writes
``{"argv": [...], "cwd": DIR, "log": FILE}``; the server answers ``{"pid": N}`` when
the child starts and ``{"pid": N, "rc": CODE}`` when it ends (``-9`` for SIGKILL).
"""

from __future__ import annotations

import functools
import json
import os
import sys
import traceback

import matplotlib.pyplot  # noqa: F401
import optax  # noqa: F401
from jax._src import xla_bridge

import cpgjax.cache
import cpgjax.cli
import cpgjax.jobs
import cpgjax.plots

cpgjax.cli.build_parser()  # imports every command module (MuJoCo included)
# Cache every compile, not only those over a second: a child's dozens of small programs
# then load from disk. The cache returns the same executables, so results do not change.
cpgjax.cache.enable = functools.partial(cpgjax.cache.enable, min_compile_secs=0.0)
assert not xla_bridge._backends, "the fork server must not start JAX's backend"


def child(req: dict) -> None:
    os.chdir(req["cwd"])
    fd = os.open(req["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    rc = 1
    try:
        rc = cpgjax.cli.main(req["argv"])
    except BaseException:  # noqa: BLE001 - whatever ends main, the log shows it before _exit
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)


def main() -> None:
    print(json.dumps({"ready": True}), flush=True)
    for text in sys.stdin:
        req = json.loads(text)
        sys.stdout.flush()
        pid = os.fork()
        if pid == 0:
            child(req)
        print(json.dumps({"pid": pid}), flush=True)
        _, status = os.waitpid(pid, 0)
        print(json.dumps({"pid": pid, "rc": os.waitstatus_to_exitcode(status)}), flush=True)


if __name__ == "__main__":
    main()
