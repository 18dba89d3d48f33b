"""Where a gradient of the MJX rollout spends its time: one physics step's pipeline
(mjx.forward's groups, then the Euler integrator) cut after each group, and the CPG
step, timed forward, reverse (value and vjp) and forward mode (value and one jvp),
batched as a search runs them. Each cut is one jitted program from the start of the
step, so a group's cost is its row minus the row before; the states are those the
rollout really visits (the forward gait after some steps, feet on the floor).

    python benchmarks/grad_profile.py --batch 32768          # on the GPU
    python benchmarks/grad_profile.py --batch 64 --repeats 2  # CPU smoke run

Appends one record per stage to benchmarks/results.json (``benchmark: grad_profile``) as
soon as it is timed, unless --no-record (``--only TEXT`` times only the stages whose name
contains it), and prints a table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _results import record  # noqa: E402
from sim_speed import _timed  # noqa: E402


def stages():
    """(group, fn(m, d) -> d) in the order mjx.step runs them (MJX 3.17's forward.py),
    grouped as its pipeline is: position, velocity, actuation and smooth acceleration,
    the constraint solver, the integrator."""
    from mujoco.mjx._src import collision_driver, constraint, forward, passive, smooth, solver

    def velocity_prologue(m, d):
        return d.tree_replace({"_impl.actuator_velocity": d._impl.actuator_moment @ d.qvel,
                               "_impl.ten_velocity": d._impl.ten_J @ d.qvel})

    return (
        ("kinematics+inertia", _compose((smooth.kinematics, smooth.com_pos, smooth.crb, smooth.factor_m))),
        ("collision+constraints", _compose((collision_driver.collision, constraint.make_constraint, smooth.transmission))),
        ("velocity (com_vel, passive, rne)", _compose((velocity_prologue, smooth.com_vel, passive.passive, smooth.rne))),
        ("actuation+acceleration", _compose((forward.fwd_actuation, forward.fwd_acceleration))),
        ("solver", solver.solve),
        ("euler", forward.euler),
    )


def _float_split(tree):
    """(float leaves, rebuild(leaves) -> tree): the differentiable part of a pytree."""
    import jax
    import jax.numpy as jnp

    leaves, treedef = jax.tree.flatten(tree)
    idx = [i for i, x in enumerate(leaves) if jnp.issubdtype(jnp.asarray(x).dtype, jnp.floating)]

    def rebuild(floats):
        out = list(leaves)
        for i, x in zip(idx, floats):
            out[i] = x
        return jax.tree.unflatten(treedef, out)

    return [leaves[i] for i in idx], rebuild


def _compose(fns):
    def run(m, d):
        for fn in fns:
            d = fn(m, d)
        return d
    return run


def profile(batch: int, repeats: int, settle_steps: int, on_row=None, only=None):
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from cpgjax import network, robots, sim

    robot = robots.get_robot("hexapod3")
    plant = sim.load_plant(robot)
    m = plant.mjx_model
    gait = robot.gait("forward")
    params = sim._as_params(gait.params, jnp.float32)
    state = sim.warm_up(params, gait.init, plant.T, 1000)
    d = sim.initial_data(plant, network.output(state))
    _, d, _ = jax.jit(lambda s, d: sim.rollout(plant, params, s, d, settle_steps), )(state, d)
    # The batch: the same state with small velocity noise (a search's members differ).
    noise = 1e-3 * jax.random.normal(jax.random.PRNGKey(0), (batch,) + d.qvel.shape, d.qvel.dtype)
    data = jax.vmap(lambda n: d.replace(qvel=d.qvel + n))(noise)

    rows = []
    floats, rebuild = _float_split(data)
    weights = [jax.random.normal(jax.random.PRNGKey(i), x.shape, x.dtype) for i, x in enumerate(floats)]

    def timed(name, fn):
        """Time ``fn`` (the pipeline up to a stage, in one program, as XLA fuses a step)."""
        if only and not any(o in name for o in only):
            return None

        def scalar(fl):
            out = jax.vmap(lambda dd: fn(m, dd))(rebuild(fl))
            o_fl, _ = _float_split(out)
            return sum(jnp.sum(jnp.where(jnp.isfinite(x), x, 0.0)) for x in o_fl)

        progs = {"forward": lambda args: scalar(args[0]),
                 "reverse": lambda args: jax.value_and_grad(scalar)(args[0]),
                 "forward_mode": lambda args: jax.jvp(scalar, (args[0],), (args[1],))}
        res = {"stage": name}
        for kind, prog in progs.items():
            try:
                _, best = _timed(jax.jit(prog), (floats, weights), repeats)
                res[f"{kind}_ms"] = best * 1e3
            except Exception as err:  # a stage reverse mode cannot pass: say so, go on
                res[f"{kind}_error"] = " ".join(str(err).split())[:160]
        rows.append(res)
        if on_row is not None:
            on_row(res, plant)
        print(f"{name:34s} " + "  ".join(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}"
                                          for k, v in res.items() if k != "stage"), flush=True)
        return res

    # The pipeline up to and including each group, one program each: a group's cost is
    # the difference from the one before (XLA fuses across stage boundaries inside a step,
    # so separate programs per stage would add a launch and a read of the state each).
    done = []
    for name, fn in stages():
        done.append(fn)
        timed(f"up to {name}", lambda mm, dd, fns=tuple(done): _compose(fns)(mm, dd))
    timed("mjx.step (whole)", mjx.step)

    def cpg_step(mm, dd):  # the CPG's share: one Euler step of the network per CPG step
        del mm
        return network.step(params, state._replace(phi=state.phi + dd.qvel[0]), plant.T)

    timed("cpg step", cpg_step)
    return rows, plant


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, default=8192)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--settle-steps", type=int, default=50, help="CPG steps of walking before the states are taken")
    ap.add_argument("--only", nargs="+", metavar="TEXT", help="only the stages whose name contains one of these")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args(argv)
    import jax

    device = f"{jax.default_backend()}:{getattr(jax.devices()[0], 'device_kind', '')}"

    def on_row(r, plant):  # row by row: a call cut short keeps every stage it timed
        if not a.no_record:
            record([{"benchmark": "grad_profile", "name": "hexapod3-forward", "device": device, "batch": a.batch,
                     "substeps": plant.substeps, **r}])

    rows, plant = profile(a.batch, a.repeats, a.settle_steps, on_row, a.only)
    print("\npipeline                                 forward ms  reverse ms  rev/fwd  fwd-mode ms")
    for r in rows:
        f, b, j = r.get("forward_ms"), r.get("reverse_ms"), r.get("forward_mode_ms")
        ratio = f"{b / f:6.1f}" if f and b else "     -"
        print(f"{r['stage']:40s} {f or 0:10.3f} {b or 0:11.3f} {ratio}  {j or 0:11.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
