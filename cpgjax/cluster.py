"""Several processes in one run (``distributed = true``): ``jax.distributed`` from the
environment, with bounded waits.

Every process runs the same ``cpgjax optimize`` command; the population is sharded
over all processes' devices, and only process 0 writes the run folder (which every
process must see for ``--resume``: a shared file system, or one host).

Environment: ``JAX_COORDINATOR_ADDRESS`` (``host:port`` of process 0),
``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``; any that are unset come from a cluster
manager jax.distributed recognises (SLURM, Open MPI, Kubernetes, Cloud TPU).
``CPGJAX_DISTRIBUTED_TIMEOUT`` (seconds, default 60) bounds the wait for the others at
the start and how long a process that sends no heartbeat counts as alive: a process
that dies makes the others fail within it instead of hanging.
"""

from __future__ import annotations

import os

from cpgjax.errors import InputError

DEFAULT_TIMEOUT = 60


def _int_env(name: str, minimum: int) -> int | None:
    text = os.environ.get(name)
    if text is None or text == "":
        return None
    try:
        value = int(text)
    except ValueError:
        raise InputError(f"environment variable {name} must be an integer, got '{text}'") from None
    if value < minimum:
        raise InputError(f"environment variable {name} must be >= {minimum}, got {value}")
    return value


def initialize(source: str = "job") -> None:
    """``jax.distributed.initialize`` from the environment; InputError if it fails."""
    import jax

    timeout = _int_env("CPGJAX_DISTRIBUTED_TIMEOUT", 1) or DEFAULT_TIMEOUT
    # A task that dies is then not broadcast as fatal to the others: without it, the
    # coordination service's error polling aborts a survivor with a C++ stack trace
    # whenever it learns of the death before its next collective fails (a race a loaded
    # machine loses); with it, that failing collective is how every survivor finds out,
    # and the CLI says so in one line (cli/optimize.py: _peer_failed).
    jax.config.update("jax_enable_recoverability", True)
    try:
        jax.distributed.initialize(
            num_processes=_int_env("JAX_NUM_PROCESSES", 1),
            process_id=_int_env("JAX_PROCESS_ID", 0),
            initialization_timeout=timeout,
            heartbeat_timeout_seconds=timeout,
            shutdown_timeout_seconds=timeout,
        )
    except (RuntimeError, ValueError, TypeError) as err:
        raise InputError(f"{source}: key 'distributed': jax.distributed.initialize failed ({' '.join(str(err).split())[:300]})") from None


def processes() -> tuple[int, int]:
    """(this process's index, number of processes); (0, 1) without jax.distributed."""
    import jax

    return jax.process_index(), jax.process_count()
