"""cpgjax optimize JOB.toml: run an optimisation job, write best.json, a log and figures."""

from __future__ import annotations

import os
import signal
import threading
import sys

from cpgjax.cli import EXIT_FAILED
from cpgjax.errors import InputError

EXAMPLE = "cpgjax optimize optimize/hexapod-forward.toml"


def _positive_int(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def add_parser(sub):
    p = sub.add_parser("optimize", help="run an optimisation job (optimize/*.toml)")
    p.add_argument("job", metavar="JOB.toml", help="the job file")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the job's 'output')")
    p.add_argument("--iterations", type=_positive_int, metavar="N", help="run N iterations instead of what the budget buys")
    p.add_argument("--method", choices=("gradient", "cmaes", "random", "hybrid", "sep_cmaes", "auto"),
                   help="override the job's method (same budget)")
    p.add_argument("--population", type=_positive_int, metavar="N",
                   help="override the members searched in parallel, every method's (e.g. hundreds on a GPU)")
    p.add_argument("--sim-steps", type=_positive_int, metavar="N", help="override the budget: N simulator steps")
    p.add_argument("--seed", type=int, metavar="N", help="override the job's seed")
    p.add_argument("--no-early-stop", action="store_true", help="run the whole budget even if the job has [early_stop]")
    p.add_argument("--resume", action="store_true", help="continue the run in DIR from its last checkpoint")
    p.add_argument("--force", action="store_true", help="overwrite the run in DIR")
    p.add_argument("--cache-dir", metavar="DIR", help="JAX compilation cache folder (default: the job's cache_dir, else $CPGJAX_CACHE_DIR or ~/.cache/cpgjax/jax)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _distributed(path: str) -> bool:
    """Several processes: jax.distributed from the environment (cpgjax.cluster). It must
    start before anything touches JAX's backend, loading the job included (its checks
    import the methods), so the job file's ``distributed`` key is read on its own here;
    a file that does not parse is left for jobs.load to report."""
    import tomllib

    wanted = os.environ.get("CPGJAX_DISTRIBUTED") == "1"
    try:
        with open(path, "rb") as f:
            wanted = wanted or tomllib.load(f).get("distributed") is True
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        pass
    if not wanted:
        return False
    from cpgjax import cluster

    cluster.initialize(path)
    return cluster.processes()[1] > 1


class _Signals:
    """SIGINT and SIGTERM during a run. Alone, the first asks the search to checkpoint
    and stop between iterations; a second, or any with several processes (they must
    stop together or not at all), stops at once: the last checkpoint is whole anyway."""

    def __init__(self):
        self.signum = None
        self.at_once = False

    def __call__(self, signum, frame):
        again = self.signum is not None
        self.signum = self.signum or signum
        if again or self.at_once:
            raise KeyboardInterrupt

    def requested(self) -> bool:
        return self.signum is not None

    def install(self) -> dict:
        """Handle both signals; returns the handlers they had."""
        return {sig: signal.signal(sig, self) for sig in (signal.SIGINT, signal.SIGTERM)}

    def exit_code(self) -> int:
        return 128 + int(self.signum or signal.SIGINT)  # 130 SIGINT, 143 SIGTERM

    def name(self) -> str:
        return signal.Signals(self.signum or signal.SIGINT).name


_ONE_LINE = threading.Lock()


def _peer_failed(err, out, processes: tuple[int, int], what: str = "a collective with the other processes failed") -> None:
    """A collective failed with several processes, or the coordination service lost one
    (cluster.watch): another one died. Say so on one line and leave now: jax.distributed's
    exit barrier would wait for the dead process, then abort this one with a stack trace."""
    _ONE_LINE.acquire()  # the main thread and the watch may both find out: one says it, the other waits for the exit
    first = " ".join(str(err).split())[:200]
    print(f"cpgjax optimize: error: process {processes[0]} of {processes[1]}: {what} "
          f"({first}); another process has probably died. The last checkpoint in {out} is whole: "
          "run every process again with --resume", file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(EXIT_FAILED)


def run(args) -> int:
    if args.resume and args.force:
        raise InputError("--resume and --force contradict each other")
    signals = _Signals()
    previous = signals.install()
    try:
        return _run(args, signals)
    finally:  # a caller in the same process (a test, a notebook) gets its own handlers back
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _run(args, signals: _Signals) -> int:
    from cpgjax import cache, jobs

    signals.at_once = several = _distributed(args.job)
    job = jobs.override(jobs.load(args.job), population=args.population, sim_steps=args.sim_steps, seed=args.seed,
                        early_stop=False if args.no_early_stop else None)
    if args.cache_dir or job.cache_dir:
        cache.enable(args.cache_dir or job.cache_dir)
    bar = None
    callback = None
    if not args.no_progress:
        from tqdm import tqdm

        def callback(p):
            nonlocal bar
            if bar is None:
                bar = tqdm(total=p.iterations, initial=p.iteration - 1, desc=job.name, unit="it", file=sys.stderr, dynamic_ncols=True)
            bar.set_postfix_str(f"best {p.best:.4g}  {p.steps_per_s:,.0f} steps/s" + (f"  restarted {p.n_bad}" if p.n_bad else ""), refresh=False)
            bar.update(1)

    import jax

    from cpgjax.optim.harness import Stopped

    out = args.out or job.output
    watch = None
    if several:
        from cpgjax import cluster

        where = cluster.processes()
        watch = cluster.Watch(lambda detail: _peer_failed(detail, out, where, "lost the other processes"))
    try:
        outcome = jobs.run_job(job, args.out, iterations=args.iterations, resume=args.resume, force=args.force, method=args.method,
                               callback=callback, stop=signals.requested)
        if watch is not None:  # process 0 may still be writing and plotting; the watch still catches a death meanwhile
            watch.finish(10 * cluster.timeout())
    except Stopped as stopped:
        print(f"cpgjax optimize: interrupted by {signals.name()}: stopped after iteration {stopped.iteration} of {stopped.iterations}, "
              f"checkpoint saved in {out}; continue with --resume", file=sys.stderr)
        return signals.exit_code()
    except KeyboardInterrupt:
        if not signals.requested():
            raise
        print(f"cpgjax optimize: interrupted by {signals.name()}: stopped at once; the last checkpoint in {out} is whole, "
              "continue with --resume", file=sys.stderr)
        return signals.exit_code()
    except jax.errors.JaxRuntimeError as err:
        if several:
            from cpgjax import cluster

            _peer_failed(err, out, cluster.processes())
        raise
    finally:
        if watch is not None:
            watch.stop()
        if bar is not None:
            bar.close()
    s = outcome.summary
    ratio = f" ({s['best_over_start']:.3g} x the start gait's {s['start_value']:.4g})" if s.get("best_over_start") is not None else ""
    chosen = f" (auto chose {s['method']}: {s['auto']['reason']})" if "auto" in s else ""
    stopped = f" ({s['stopped_early']})" if s.get("stopped_early") else ""
    print(f"{job.name}: best {s['objective']} = {outcome.best_value:.6g}{ratio} after {outcome.iterations} iterations, "
          f"{outcome.sim_steps:,} simulator steps{stopped}{chosen} -> {outcome.out / 'best.json'}", file=args.stdout)
    return 0
