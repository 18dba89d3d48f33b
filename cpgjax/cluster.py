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

A dead process is noticed one of two ways: a collective with it fails (its sockets
closed), or the coordination service stops counting it as alive (:class:`Watch`, which
also catches a peer that hangs). Both end in one line from the CLI and exit 3.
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


def timeout() -> int:
    """CPGJAX_DISTRIBUTED_TIMEOUT, s."""
    return _int_env("CPGJAX_DISTRIBUTED_TIMEOUT", 1) or DEFAULT_TIMEOUT


def initialize(source: str = "job") -> None:
    """``jax.distributed.initialize`` from the environment; InputError if it fails."""
    import jax

    wait = timeout()
    # A task that dies is then not broadcast as fatal to the others: without it, the
    # coordination service's error polling aborts a survivor with a C++ stack trace
    # whenever it learns of the death before its next collective fails (a race a loaded
    # machine loses); with it, a survivor finds out from its next failing collective or
    # from its Watch, and the CLI says so in one line (cli/optimize.py: _peer_failed).
    jax.config.update("jax_enable_recoverability", True)
    try:
        jax.distributed.initialize(
            num_processes=_int_env("JAX_NUM_PROCESSES", 1),
            process_id=_int_env("JAX_PROCESS_ID", 0),
            initialization_timeout=wait,
            heartbeat_timeout_seconds=wait,
            shutdown_timeout_seconds=wait,
        )
    except (RuntimeError, ValueError, TypeError) as err:
        raise InputError(f"{source}: key 'distributed': jax.distributed.initialize failed ({' '.join(str(err).split())[:300]})") from None


class Watch:
    """Calls ``on_lost(detail)`` (it must not return) from a daemon thread as soon as the
    coordination service no longer counts every process as alive, or cannot be reached
    (process 0, which hosts it, died). A survivor then says so even when it is not in a
    collective that would fail, or waits in one that never will (a barrier, a peer that
    hangs). Tasks are recoverable (:func:`initialize`), so jax.distributed's shutdown
    barrier no longer holds a finished process back: :meth:`finish` is that barrier, and a
    process that passed it is not reported."""

    _DONE = "cpgjax/done/"

    def __init__(self, on_lost, every: float = 1.0):
        import threading

        from jax._src import distributed as _dist

        self._client, self._n = _dist.global_state.client, _dist.global_state.num_processes
        self._stop = threading.Event()
        if self._client is None or not hasattr(self._client, "get_live_nodes"):
            self._stop.set()
            return
        self._on_lost, self._every = on_lost, every
        threading.Thread(target=self._loop, name="cpgjax-cluster-watch", daemon=True).start()

    def _finished(self, k: int) -> bool:
        try:
            return self._client.key_value_try_get(f"{self._DONE}{k}") == "1"
        except Exception:  # not set (NOT_FOUND), or the service is gone
            return False

    def _loop(self) -> None:
        while not self._stop.wait(self._every):
            try:
                live = self._client.get_live_nodes(list(range(self._n)))
                dead = [k for k in range(self._n) if k not in live and not self._finished(k)]
            except Exception as err:  # the service is gone with process 0
                detail = " ".join(str(err).split())[:200]
            else:
                if not dead:
                    continue
                detail = f"process {', '.join(map(str, dead))} stopped answering the coordination service"
            if not self._stop.is_set():
                self._on_lost(detail)

    def finish(self, timeout_s: int) -> None:
        """This process's run ended well: wait (still watching) until every process's
        has, then leave in order. Process 0 hosts the coordination service, so it goes
        last: the others disconnect first (a client whose service is gone aborts at exit)."""
        if not self._stop.is_set():
            import time

            import jax
            from jax._src import distributed as _dist

            pid = _dist.global_state.process_id
            self._client.key_value_set(f"{self._DONE}{pid}", "1", allow_overwrite=True)
            self._client.wait_at_barrier("cpgjax/finish", timeout_s * 1000)
            self._stop.set()
            if pid != 0:
                jax.distributed.shutdown()
            else:
                deadline = time.monotonic() + timeout_s
                while time.monotonic() < deadline and len(self._client.get_live_nodes(list(range(self._n)))) > 1:
                    time.sleep(0.05)
        self._stop.set()

    def stop(self) -> None:
        self._stop.set()


def processes() -> tuple[int, int]:
    """(this process's index, number of processes); (0, 1) without jax.distributed."""
    import jax

    return jax.process_index(), jax.process_count()
