"""The search loop shared by every method: batched evaluation sharded over devices, the
best point so far, one JSONL log line per iteration, atomic checkpoints and exact resume.

Determinism: iteration ``i`` draws its randomness from ``fold_in(key, i)``, and the
whole search state is checkpointed, so a run killed after any iteration and resumed
computes the same iterations as one that was never interrupted (same backend).

Devices: the population axis is sharded over a 1-D mesh of all JAX devices (all
hosts' devices once ``jax.distributed`` is initialised). Members are independent
in the objective, so sharding changes where they are computed, not what.

Faults: a state entry that turns NaN or inf (where the method's fresh ``init`` state is
finite) restarts its member, or the whole method when the entry is shared (CMA-ES's
distribution), and the log line counts it with the method's own restarts; SIGKILL at any
moment leaves the checkpoint and the log readable, and ``stop`` (a signal, asked by the
CLI) checkpoints the last whole iteration before the loop raises :class:`Stopped`.
"""

from __future__ import annotations

import functools
import io
import json
import os
import time
from pathlib import Path
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from cpgjax._io import atomic_write_bytes, atomic_write_text
from cpgjax.errors import JobError
from cpgjax.optim import stopping
from cpgjax.optim.methods import Evaluator, Method
from cpgjax.optim.objective import Objective
from cpgjax.optim.space import Space, decode, sample_uniform

AXIS = "pop"
_REPAIR = 0x5EED  # folded into an iteration's key for the restarts' draws
LOG = "log.jsonl"
CHECKPOINT = "checkpoint.npz"
CHECKPOINT_FORMAT = "cpgjax.checkpoint/1"


class SearchState(NamedTuple):
    method: Any
    best_z: jax.Array  # (dim,)
    best_f: jax.Array  # ()


class Progress(NamedTuple):
    """What one iteration did, as host numbers (the log line and the progress bar)."""

    iteration: int  # iterations completed, 1-based
    iterations: int  # iterations planned
    sim_steps: int  # forward simulator steps so far
    best: float  # best objective value so far
    f_max: float  # best of this iteration
    f_mean: float  # mean of this iteration's finite values
    n_bad: int  # members repaired or restarted in this iteration
    seconds: float  # wall time of this iteration (the first includes compilation)
    steps_per_s: float

    def log_line(self, method: str) -> dict:
        line = {"iteration": self.iteration, "method": method, **{k: getattr(self, k) for k in self._fields if k not in ("iteration", "iterations")}}
        if self.n_bad:
            line["note"] = f"{self.n_bad} member(s) had a non-finite value, gradient or state and were restarted"
        return line


class Stopped(Exception):
    """The search stopped on request (``stop()`` returned true) after checkpointing
    ``iteration`` whole iterations; ``--resume`` continues from there."""

    def __init__(self, iteration: int, iterations: int):
        super().__init__(f"stopped after iteration {iteration} of {iterations}")
        self.iteration, self.iterations = iteration, iterations


class Result(NamedTuple):
    best_z: np.ndarray
    best_f: float
    iterations: int
    sim_steps: int
    history: list[dict]  # the log lines, one per iteration
    resumed_from: int  # iteration the run continued from (0: fresh)
    stopped: str | None = None  # why the run ended before ``iterations`` (early stopping)


def device_mesh(devices=None) -> Mesh:
    devices = jax.devices() if devices is None else devices
    return Mesh(np.array(devices), (AXIS,))


def make_evaluator(space: Space, objective: Objective, mesh: Mesh | None = None, args: tuple | None = None) -> Evaluator:
    """Batched objective over (P, dim) points, each device evaluating its block of members.

    The blocks are cut inside a ``shard_map`` from a replicated copy of the points, and
    the values are gathered back to every device. So the method's own arithmetic
    (CMA-ES's sampling and weighted means) is never partitioned by XLA: partitioned
    matmuls and sums add in another order, and a sharded run would drift from the
    single-device one in the last bits. Only the members' evaluations are split, and
    those are independent of each other.

    ``args``: values (traced, inside a jitted step) for ``objective.fn_args`` in place
    of the ones ``objective.fn`` bakes in; None uses ``objective.fn``.
    """

    def one(z, a):
        if args is not None and objective.fn_args is not None:
            return objective.fn_args(decode(space, z), *a)
        return objective.fn(decode(space, z))

    def value_block(z, a):
        return jax.vmap(lambda zi: one(zi, a))(z)

    def value_and_grad_block(z, a):
        return jax.vmap(jax.value_and_grad(lambda zi: one(zi, a)))(z)

    if mesh is None:
        a0 = () if args is None else tuple(args)
        return Evaluator(value=lambda z: value_block(z, a0), value_and_grad=lambda z: value_and_grad_block(z, a0))

    replicated = NamedSharding(mesh, PartitionSpec())
    n_dev = mesh.size

    def blocked(fn, z):
        z = jax.lax.with_sharding_constraint(z, replicated)
        block = z.shape[0] // n_dev

        def local(zr, a):
            mine = jax.lax.dynamic_slice_in_dim(zr, jax.lax.axis_index(AXIS) * block, block)
            return fn(mine, a)

        a = () if args is None else tuple(args)
        out = jax.shard_map(local, mesh=mesh, in_specs=(PartitionSpec(), PartitionSpec()), out_specs=PartitionSpec(AXIS), check_vma=False)(z, a)
        return jax.tree.map(lambda a: jax.lax.with_sharding_constraint(a, replicated), out)

    return Evaluator(
        value=lambda z: blocked(value_block, z),
        value_and_grad=lambda z: blocked(value_and_grad_block, z),
    )


def initial_population(space: Space, start_z, population: int, key) -> jax.Array:
    """Member 0 at the start gait, the others uniform in the box."""
    z = sample_uniform(space, key, population)
    return z.at[0].set(jnp.asarray(start_z, z.dtype))


def _keys(seed: int):
    k_init, k_pop, k_iter = jax.random.split(jax.random.PRNGKey(seed), 3)
    return k_init, k_pop, k_iter


def init_state(method: Method, space: Space, start_z, population: int, seed: int) -> SearchState:
    k_init, k_pop, _ = _keys(seed)
    z0 = initial_population(space, start_z, population, k_pop)
    state = jax.jit(method.init)(k_init, z0)
    return SearchState(state, jnp.asarray(start_z, z0.dtype), jnp.asarray(-jnp.inf, z0.dtype))


def state_shardings(method: Method, state: SearchState, population: int, mesh: Mesh):
    """Population-axis leaves of a per-member state sharded, everything else replicated."""
    split, whole = NamedSharding(mesh, PartitionSpec(AXIS)), NamedSharding(mesh, PartitionSpec())

    def one(leaf):
        shape = np.shape(leaf)
        return split if method.member_state and len(shape) >= 1 and shape[0] == population else whole

    return SearchState(jax.tree.map(one, state.method), whole, whole)


def place(state: SearchState, shardings: SearchState) -> SearchState:
    """Put host or device arrays where the step expects them (works across hosts too)."""

    def one(leaf, sharding):
        host = np.asarray(leaf)
        return jax.make_array_from_callback(host.shape, sharding, lambda idx: host[idx])

    return jax.tree.map(one, state, shardings)


def _corrupt(leaf, fresh_leaf):
    """Entries that are NaN or inf where a fresh state's are finite (a method may keep
    infinities on purpose: evosax starts its best fitness at inf)."""
    if not jnp.issubdtype(jnp.result_type(leaf), jnp.inexact):
        return jnp.zeros(jnp.shape(leaf), bool)
    return ~jnp.isfinite(leaf) & jnp.isfinite(fresh_leaf)


def repair_state(method: Method, space: Space, population: int, mstate, best_z, key) -> tuple[Any, jax.Array]:
    """Restart what turned non-finite in a method's state, for any method's pytree.

    The replacement is ``method.init`` on a fresh population (member 0 at the best point
    so far, the others uniform). With per-member state (``method.member_state``) a bad
    entry in a leaf with a leading population axis restarts that member's rows of every
    such leaf; a bad entry anywhere else (or in a method whose state is one distribution)
    restarts the whole state. Returns the state and how many members were restarted."""
    leaves, treedef = jax.tree.flatten(mstate)
    z = sample_uniform(space, key, population).astype(best_z.dtype).at[0].set(best_z)
    fresh = jax.tree.leaves(method.init(jax.random.fold_in(key, 1), z))
    per_member = [method.member_state and jnp.ndim(a) >= 1 and jnp.shape(a)[0] == population for a in leaves]
    member_bad = jnp.zeros((population,), bool)
    shared_bad = jnp.zeros((), bool)
    for a, b, mine in zip(leaves, fresh, per_member):
        bad = _corrupt(a, b)
        if mine:
            member_bad = member_bad | jnp.any(bad.reshape(population, -1), axis=1)
        else:
            shared_bad = shared_bad | jnp.any(bad)
    redo = member_bad | shared_bad

    def pick(a, b, mine):
        if mine:
            return jnp.where(redo.reshape((population,) + (1,) * (jnp.ndim(a) - 1)), b, a)
        return jnp.where(shared_bad, b, a)

    repaired = [pick(a, b, mine) for a, b, mine in zip(leaves, fresh, per_member)]
    return jax.tree.unflatten(treedef, repaired), jnp.sum(redo).astype(jnp.int32)


def make_step(method: Method, evaluator: Evaluator | Callable[[tuple], Evaluator], seed: int,
              shardings: SearchState | None = None, args: tuple | None = None,
              space: Space | None = None, population: int | None = None, mesh: Mesh | None = None) -> Callable:
    """``step(state, i)``: one jitted iteration. With ``args``, ``evaluator`` is a
    function of them (``args -> Evaluator``) and they enter the compiled program as
    arguments, not constants: the simulator's start phases, which the seed sets; so do
    the method's ``hyper`` settings (placed replicated over ``mesh``).
    With ``space`` and ``population``, non-finite state is restarted (:func:`repair_state`)."""
    _, _, k_iter = _keys(seed)
    outer = method

    @functools.partial(jax.jit, out_shardings=None if shardings is None else (shardings, None))
    def _step(state: SearchState, i, a, key, h=None):
        method = outer if h is None else outer.bind(h)  # None: the settings as constants (as lowered by tests)
        ev_fn = evaluator if args is None else evaluator(a)
        k_step = jax.random.fold_in(key, i)
        mstate, n_before = state.method, 0
        if space is not None:  # what came in (a checkpoint, the last step) is repaired before the method sees it
            mstate, n_before = repair_state(method, space, population, mstate, state.best_z, jax.random.fold_in(k_step, _REPAIR))
        mstate, ev = method.step(mstate, k_step, ev_fn)
        k = jnp.argmax(ev.f)
        better = (ev.f[k] > state.best_f) & jnp.all(jnp.isfinite(ev.z[k]))
        best_z = jnp.where(better, ev.z[k], state.best_z)
        best_f = jnp.where(better, ev.f[k], state.best_f)
        n_bad = ev.n_bad + n_before
        if space is not None:  # and what the step made, so that no checkpoint holds it
            mstate, n_after = repair_state(method, space, population, mstate, best_z, jax.random.fold_in(k_step, _REPAIR + 1))
            n_bad = n_bad + n_after
        ok = jnp.isfinite(ev.f)
        f_mean = jnp.sum(jnp.where(ok, ev.f, 0.0)) / jnp.maximum(jnp.sum(ok), 1)
        stats = {"f_max": ev.f[k], "f_mean": f_mean, "n_bad": n_bad}
        return SearchState(mstate, best_z, best_f), stats

    a = () if args is None else tuple(args)

    # The key is an argument too: as a constant it would make each seed a new program;
    # so are the method's settings in ``hyper`` (a learning rate).
    h = None if method.hyper is None else jax.tree.map(lambda x: np.asarray(x, np.float32), method.hyper)
    if h is not None and mesh is not None:  # replicated on every device, like the objective's args
        h = place(h, jax.tree.map(lambda _: NamedSharding(mesh, PartitionSpec()), h))

    def step(state: SearchState, i):
        return _step(state, i, a, k_iter, h)

    step.jitted, step.args, step.key, step.hyper = _step, a, k_iter, h  # for inspection (tests lower the program)
    return step


def build_step(method: Method, space: Space, objective: Objective, seed: int, mesh: Mesh | None = None,
               shardings: SearchState | None = None, population: int | None = None) -> Callable:
    """The search's jitted iteration for an objective: its ``args`` (if any) are passed
    as arguments of the compiled program, so seeds that differ only there share it.
    With ``population``, the step restarts non-finite state (:func:`repair_state`)."""
    repair = {"mesh": mesh} if population is None else {"space": space, "population": population, "mesh": mesh}
    if objective.fn_args is None:
        return make_step(method, make_evaluator(space, objective, mesh), seed, shardings, **repair)
    args = tuple(objective.args)
    if mesh is not None:  # replicated on every device, like the method's own state
        whole = NamedSharding(mesh, PartitionSpec())
        args = tuple(place(a, jax.tree.map(lambda _: whole, a)) for a in args)
    return make_step(method, lambda a: make_evaluator(space, objective, mesh, a), seed, shardings, args=args, **repair)


def _host(x) -> np.ndarray:
    x = jnp.asarray(x) if not isinstance(x, jax.Array) else x
    if not x.is_fully_addressable:  # multi-host: gather the shards every process holds
        from jax.experimental import multihost_utils

        x = multihost_utils.process_allgather(x, tiled=True)
    return np.asarray(x)


# --------------------------------------------------------------------------- checkpoint and log


class RunStore:
    """A run's folder: the JSONL log and the checkpoint.

    The checkpoint is replaced atomically; the log is appended line by line, and on
    resume a line cut short by a kill, and any line past the checkpoint, is dropped
    (those iterations are computed again)."""

    def __init__(self, folder: str | Path, writer: bool | None = None):
        self.folder = Path(folder)
        # With several hosts every process gathers (a collective) but only one writes.
        self.writer = jax.process_index() == 0 if writer is None else writer

    @property
    def log_path(self) -> Path:
        return self.folder / LOG

    @property
    def checkpoint_path(self) -> Path:
        return self.folder / CHECKPOINT

    def read_log(self) -> list[dict]:
        if not self.log_path.exists():
            return []
        lines = []
        for text in self.log_path.read_text().splitlines():
            try:
                lines.append(json.loads(text))
            except json.JSONDecodeError:  # a line cut short by a kill
                break
        return lines

    def write_log(self, lines: list[dict]) -> None:
        if not self.writer:
            return
        atomic_write_text(self.log_path, "".join(json.dumps(line) + "\n" for line in lines))

    def append_log(self, line: dict) -> None:
        if not self.writer:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        # One write(2) of the whole line: a kill lands before or after it, so the file
        # never holds part of a line (short of a full disk, which read_log survives).
        data = (json.dumps(line) + "\n").encode()
        fd = os.open(self.log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            if os.write(fd, data) != len(data):
                raise OSError(f"{self.log_path}: short write")
        finally:
            os.close(fd)

    def save_checkpoint(self, state: SearchState, meta: dict) -> None:
        leaves = [_host(x) for x in jax.tree.leaves(state)]
        if not self.writer:
            return
        buf = io.BytesIO()
        arrays = {f"leaf_{i:04d}": a for i, a in enumerate(leaves)}
        np.savez(buf, meta=np.array(json.dumps({"format": CHECKPOINT_FORMAT, **meta})), **arrays)
        atomic_write_bytes(self.checkpoint_path, buf.getvalue())

    def load_checkpoint(self, template: SearchState) -> tuple[SearchState, dict]:
        path = self.checkpoint_path
        try:
            with np.load(path) as data:
                meta = json.loads(str(data["meta"]))
                leaves = [data[k] for k in sorted(k for k in data.files if k.startswith("leaf_"))]
        except (OSError, ValueError, KeyError) as err:
            raise JobError(f"{path}: cannot read the checkpoint ({err})") from None
        if meta.get("format") != CHECKPOINT_FORMAT:
            raise JobError(f"{path}: not a {CHECKPOINT_FORMAT} checkpoint")
        t_leaves, treedef = jax.tree.flatten(template)
        if len(leaves) != len(t_leaves) or any(a.shape != np.shape(t) for a, t in zip(leaves, t_leaves)):
            raise JobError(f"{path}: the checkpoint does not fit this job (method, population or parameters changed)")
        restored = [np.asarray(a, dtype=np.asarray(t).dtype) for a, t in zip(leaves, t_leaves)]
        return jax.tree.unflatten(treedef, [jnp.asarray(a) for a in restored]), meta


# --------------------------------------------------------------------------- the loop


def search(
    method: Method,
    space: Space,
    objective: Objective,
    start_z,
    *,
    population: int,
    iterations: int,
    seed: int = 0,
    store: RunStore | None = None,
    resume: bool = False,
    fingerprint: dict | None = None,
    checkpoint_every: int = 1,
    mesh: Mesh | None = None,
    callback: Callable[[Progress], None] | None = None,
    early_stop: stopping.EarlyStop | None = None,
    interrupted: Callable[[], bool] | None = None,
) -> Result:
    """Run ``iterations`` iterations of ``method`` (counted from the start, so a resumed
    run stops at the same place an uninterrupted one does), fewer if ``early_stop``
    ends it; its counter is in the checkpoint, so a resumed run stops where an
    uninterrupted one does.

    ``interrupted``: asked before each iteration and after the last; when it says true
    the search checkpoints its last whole iteration and raises :class:`Stopped`."""
    if mesh is not None and population % mesh.size:
        raise JobError(f"population {population} is not a multiple of the {mesh.size} devices")
    if fingerprint is not None:
        fingerprint = json.loads(json.dumps(fingerprint))  # as it reads back from the file
    steps_per_iter = population * objective.steps_per_eval * method.evals_per_member
    state = init_state(method, space, start_z, population, seed)
    history: list[dict] = []
    done = 0
    stop, stop_note = stopping.START, None
    if resume and store is not None and store.checkpoint_path.exists():
        state, meta = store.load_checkpoint(state)
        stop, stop_note = stopping.from_meta(meta.get("early_stop")), meta.get("stopped")
        if fingerprint is not None and meta.get("fingerprint") != fingerprint:
            raise JobError(f"{store.checkpoint_path}: the job changed since this checkpoint was written; use --force to start over")
        done = int(meta["iteration"])
        history = [line for line in store.read_log() if line.get("iteration", 0) <= done]
        store.write_log(history)  # drop lines written after the checkpoint, they are redone
    elif store is not None:
        store.write_log([])
    resumed_from = done
    shardings = None
    if mesh is not None:
        shardings = state_shardings(method, state, population, mesh)
        state = place(state, shardings)
    step = build_step(method, space, objective, seed, mesh, shardings, population)

    def meta_at(n: int) -> dict:  # what a checkpoint of n iterations records besides the state
        meta = {"iteration": n, "fingerprint": fingerprint}
        if early_stop is not None:
            meta |= {"early_stop": stopping.to_meta(stop), "stopped": stop_note}
        return meta

    saved = done
    for i in range(done, iterations if stop_note is None else done):
        _stop_if_asked(interrupted, store, state, i, saved, iterations, meta_at)
        t0 = time.perf_counter()
        state, stats = step(state, jnp.int32(i))
        stats = {k: _host(v) for k, v in stats.items()}
        best = float(_host(state.best_f))
        seconds = time.perf_counter() - t0
        progress = Progress(
            iteration=i + 1,
            iterations=iterations,
            sim_steps=(i + 1) * steps_per_iter,
            best=best,
            f_max=float(stats["f_max"]),
            f_mean=float(stats["f_mean"]),
            n_bad=int(stats["n_bad"]),
            seconds=seconds,
            steps_per_s=steps_per_iter / max(seconds, 1e-9),
        )
        line = progress.log_line(method.name)
        if early_stop is not None:
            stop = stopping.update(early_stop, stop, best)
            if stopping.stopped(early_stop, stop):
                stop_note = line["stopped"] = stopping.message(early_stop, i + 1)
        history.append(line)
        if store is not None:
            store.append_log(line)
            if (i + 1) % checkpoint_every == 0 or i + 1 == iterations or stop_note is not None:
                store.save_checkpoint(state, meta_at(i + 1))
                saved = i + 1
        if callback is not None:
            callback(progress)
        if stop_note is not None:
            done = i + 1
            break
    last = done if stop_note is not None else max(iterations, done)
    _stop_if_asked(interrupted, store, state, last, saved, iterations, meta_at)
    return Result(
        best_z=_host(state.best_z),
        best_f=float(_host(state.best_f)),
        iterations=last,
        sim_steps=last * steps_per_iter,
        history=history,
        resumed_from=resumed_from,
        stopped=stop_note,
    )


def _stop_if_asked(interrupted, store: RunStore | None, state: SearchState, done: int, saved: int, iterations: int,
                   meta_at: Callable[[int], dict]) -> None:
    """Between iterations: on request, checkpoint the ``done`` whole iterations (unless
    the last checkpoint has them) and raise :class:`Stopped`. Any method's state is
    one pytree, and the host's counters (early stopping) are in ``meta_at``, so there
    is nothing method-specific to save."""
    if interrupted is None or not interrupted():
        return
    if store is not None and saved != done:
        store.save_checkpoint(state, meta_at(done))
    raise Stopped(done, iterations)
