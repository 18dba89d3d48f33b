"""The salamander robot (mjcf/salamander.xml) as a registry robot: how Ijspeert's
20-oscillator network (:func:`cpgjax.networks.salamander_drive`) drives its ten
actuators, its gaits, and the world it runs in. docs/salamander.md says why.

* Body: joint ``joint_k`` (k = 1..6, head to tail) is set to the left minus the right
  oscillator of body segment k - 1, ``theta = x_l - x_r`` (Ijspeert 2007: the
  difference of the two sides' motoneuron outputs), with sign -1: a positive yaw of
  ``joint_k`` about +z swings the body behind it to the right (the right side
  shortens), so a positive set-point, the left oscillator ahead, shortens the left
  side, as the left muscles would. Measured: with sign +1 the walk goes backwards
  (-0.13 m in 3 s at d = 2, against +0.13 m). The network has eight segments; the
  last two (behind ``joint_6``: the passive tail) drive nothing and only couple.
* Limbs: each limb joint rotates continuously with its oscillator's phase,
  ``angle = phi`` (the paper's limbs rotate, they do not swing): phase 0 points the leg
  straight down, and a growing phase sweeps the foot backwards under the body (a
  positive rotation about the body's lateral axis +y), so every limb pushes the robot
  forward while its foot is down. Above d = 3 the limb oscillators stop (Ijspeert's
  drive maps) and the limbs stay where their phases stopped.

The default world is the pool (:func:`cpgjax.media.pool`): ground up to x = 1 m, water
12 cm deep beyond; the head starts at x = 0.5 m facing the water.
"""

from __future__ import annotations

import numpy as np

from cpgjax import networks
from cpgjax.errors import InputError
from cpgjax.params import CPGConfig
from cpgjax.robots.registry import JointMap, Robot

BODY_JOINTS = 6  # actuated yaw joints, head to tail
LIMBS = ("limb_lf", "limb_rf", "limb_lh", "limb_rh")  # oscillator = actuator name
WALK_DRIVE = 2.0  # Ijspeert's walking range is 1 <= d <= 3
SWIM_DRIVE = 5.0  # swimming: 3 < d <= 5 (limbs off); the top of the range: 0.32 BL/s (4.5: 0.29, 4.0: 0.25)
GAIT_DRIVES = {"walk": WALK_DRIVE, "swim": SWIM_DRIVE}
LENGTH = 0.85  # m, head to tail tip (the MJCF's, published)


def _body(k: int) -> JointMap:
    return JointMap(((f"body_l{k}", 1.0), (f"body_r{k}", -1.0)), f"joint_{k + 1}", sign=-1.0)


JOINTS = tuple(_body(k) for k in range(BODY_JOINTS)) + tuple(JointMap(limb, limb, source="phase") for limb in LIMBS)


def gait(name: str) -> CPGConfig:
    """The drive-map network at the gait's drive (``walk`` 2, ``swim`` 5): one params set
    for every drive, so ``--drive`` ramps from one gait into the other."""
    return networks.salamander_drive(default=GAIT_DRIVES[name]).replace(name=f"salamander_{name}")


SALAMANDER = Robot(
    name="salamander",
    mjcf="salamander.xml",
    joints=JOINTS,
    torso="head",
    gaits=tuple(GAIT_DRIVES),
    gait_fn=gait,
    network=networks.SALAMANDER_JOINTS,
    world="pool",
    # Fallen = the head's up axis below horizontal (on its side or upside down), not the
    # hexapod's 60 deg: the rotating front limbs vault the head, which pitches by up to
    # 55 deg while walking at d = 2 (up_z 0.55-0.7, measured over a 30 s ramp) and 70 deg
    # when the start drops it from two diagonal feet onto its belly (0.32).
    fall_up_z=0.0,
    description="Salamandra robotica (Ijspeert et al. 2007): 6 body joints, 4 rotating limbs, walks and swims",
)

# --------------------------------------------------------------------------- measuring a gait
# Host-side numpy over one rollout's recorded outputs (cpgjax.sim.SimOut of one start).

JOINT_SPACING = 0.09  # m between body joints (the MJCF's element length)


def body_wave(joint_angles, T: float) -> dict:
    """The body's wave from its joint angles (n, 6), head to tail, sampled every ``T`` s:
    ``freq_hz`` (the strongest frequency of the summed spectrum), ``lags`` (5,) rad by
    which each joint lags the one ahead of it at that frequency (wrapped to (-pi, pi]),
    ``wavelengths`` over the body length (``LENGTH``) at the mean lag per joint, and
    ``travelling``: mean |sin(lag)|, about 0 for a standing wave (neighbours in phase or
    anti-phase), 0.7 for Ijspeert's swimming lag of 2 pi / 8 per segment."""
    q = np.asarray(joint_angles, float)
    q = q - q.mean(0)
    pad = 16 * len(q)  # zero-padded: the peak's frequency to 1/16 of a bin
    spec = np.fft.rfft(q, n=pad, axis=0)
    k = 1 + int(np.argmax(np.sum(np.abs(spec[1:]) ** 2, axis=1)))
    c = spec[k]
    lags = np.angle(c[:-1] * np.conj(c[1:]))
    return {
        "freq_hz": k / (pad * T),
        "lags": lags,
        "wavelengths": float(np.mean(lags) / (2 * np.pi) * LENGTH / JOINT_SPACING),
        "travelling": float(np.mean(np.abs(np.sin(lags)))),
    }


def speed(pos, heading, T: float, period: float | None = None) -> float:
    """Forward speed in body lengths per second: the head's displacement along its mean
    heading over the samples, per time. The head swings with the body wave, so its
    heading at one instant is no direction of travel; the circular mean is. With
    ``period`` (s, the gait's cycle) the positions are averaged over one cycle first, so
    a window of a few cycles does not measure where in its lurch the head ends."""
    pos, heading = np.asarray(pos, float), np.asarray(heading, float)
    u = np.array([np.mean(np.cos(heading)), np.mean(np.sin(heading))])
    u /= np.linalg.norm(u)
    ahead = pos[:, :2] @ u
    if period is not None:
        k = max(1, round(period / T))
        if k >= len(ahead):
            raise InputError(f"speed over {len(ahead)} samples cannot average over a cycle of {k} samples")
        ahead = np.convolve(ahead, np.ones(k) / k, mode="valid")
    return float((ahead[-1] - ahead[0]) / ((len(ahead) - 1) * T) / LENGTH)


def period(drive: float) -> float:
    """s, the gait's cycle at a drive: the limbs' below d = 3, the body's above
    (Ijspeert's frequency maps, cpgjax.networks)."""
    nu = networks._limb(drive)[0] if drive <= networks.LIMB_RANGE[1] else networks._body(drive)[0]
    return 1.0 / nu


def rollouts(levels, waters, seconds: float, warmup: float = 0.0, shift: float = 0.0, config: CPGConfig | None = None):
    """The salamander in several cases at once, one compiled program: case k runs at the
    drive ``levels[k]`` (one per CPG step, (K, n)) in the water ``waters[k]`` (a
    :class:`cpgjax.media.Water` whose leaves have a leading axis K; density 0 is dry
    ground), after ``warmup`` s of CPG alone at its first drive, from the gait's
    initial state with the first oscillator's phase at ``shift`` (the evaluation
    protocol's one start). Returns :class:`cpgjax.sim.SimOut` with leading axis K."""
    import jax
    import jax.numpy as jnp

    from cpgjax import media, sim

    plant = sim.load_plant(SALAMANDER)
    config = gait("walk") if config is None else config
    n, n_warm = plant.steps(seconds), plant.steps(warmup)
    links = media.links_from_model(plant.mj_model)
    f32 = lambda tree: jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), tree)
    params, init = f32(config.params), f32(config.init)
    quiet = f32(sim.build_events(plant, n, n_osc=config.n, drive=np.zeros(n)))
    shifts = jnp.asarray([shift], jnp.float32)

    @jax.jit
    def run(levels, waters):
        def one(level, water):
            events = quiet._replace(drive=level)
            out = sim.run_starts(plant, params, init, shifts, n, n_warm, events, remat=False,
                                 medium=media.Medium(water, links))
            return jax.tree.map(lambda a: a[0], out)

        return jax.vmap(one)(levels, waters)

    return jax.tree.map(np.asarray, run(jnp.asarray(levels, jnp.float32), f32(waters)))


def stack_waters(waters):
    """Waters as one :class:`cpgjax.media.Water` with a leading case axis."""
    import jax

    return jax.tree.map(lambda *a: np.stack([np.asarray(x, np.float32) for x in a]), *waters)
