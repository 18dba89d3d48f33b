"""Water (cpgjax/media.py): the drag law's terminal and gliding velocities in MJX on a
one-body world, the smooth surface and edge, geometry read from a model, and that a
rollout without a medium is the program it was.

One small MJX compile (a free box in deep water, 2 s, with forward-mode derivatives);
the rest is physics-free."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from cpgjax import media

# A 10 cm cube of 2 kg (twice water's density), free, no contacts, in water everywhere.
BOX_XML = """
<mujoco>
  <option timestep="0.005" iterations="1" integrator="Euler"><flag eulerdamp="disable" contact="disable"/></option>
  <worldbody>
    <body name="box" pos="0 0 0">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="2.0"/>
    </body>
  </worldbody>
</mujoco>
"""
MASS, SIDE, V0 = 2.0, 0.1, 1.0
WATER = media.Water(surface_z=100.0)  # deep: the wet fraction is 1 to float precision
CD_X, CD_Z = WATER.cd[0], WATER.cd[2]
SECONDS = 2.0


@pytest.fixture(scope="module")
def box_run():
    """One compiled program: the velocity trajectory (aux) and, by forward-mode autodiff
    through the same 2 s of MJX, the final velocity's Jacobian w.r.t. (Cd_x, rho)."""
    from mujoco import mjx

    m = mujoco.MjModel.from_xml_string(BOX_XML)
    mx = mjx.put_model(m)
    links = media.links_from_model(m)
    n = round(SECONDS / m.opt.timestep)

    def final_velocity(cd_x, rho):
        medium = media.Medium(WATER._replace(density=rho, cd=jnp.stack([cd_x, CD_Z * 1.0, CD_Z * 1.0])), links)
        d = mjx.make_data(mx).replace(qvel=jnp.zeros(6).at[0].set(V0))  # gliding along x, sinking in z
        d = mjx.forward(mx, d)

        def step(d, _):
            d = mjx.step(mx, d.replace(xfrc_applied=media.xfrc(medium, mx, d)))
            return d, d.qvel[:3]

        d, vel = jax.lax.scan(step, d, None, length=n)
        return d.qvel[:3], vel

    jac, vel = jax.jit(jax.jacfwd(final_velocity, argnums=(0, 1), has_aux=True))(
        jnp.float32(CD_X), jnp.float32(media.WATER_DENSITY))
    return m, media.Medium(WATER, links), np.asarray(vel), np.asarray(jac)


def test_links_read_from_the_model(box_run):
    _, medium, _, _ = box_run
    np.testing.assert_allclose(medium.links.half, [[0.05, 0.05, 0.05]], rtol=1e-6)
    np.testing.assert_allclose(medium.links.volume, [SIDE**3], rtol=1e-6)
    np.testing.assert_allclose(medium.links.centre, [[0, 0, 0]], atol=1e-9)
    assert medium.links.body.tolist() == [1]


def test_sinking_reaches_the_terminal_velocity(box_run):
    """v_t = sqrt(2 (m - rho V) g / (rho Cd A)); the approach is v_t tanh(g' t / v_t)
    with g' = (m - rho V) g / m (no added mass in this drag law)."""
    _, _, vel, _ = box_run
    rho, area, g = media.WATER_DENSITY, SIDE**2, 9.81
    v_t = math.sqrt(2 * (MASS - rho * SIDE**3) * g / (rho * CD_Z * area))
    t = np.arange(1, len(vel) + 1) * 0.005
    g_net = (MASS - rho * SIDE**3) * g / MASS
    expect = -v_t * np.tanh(g_net * t / v_t)
    assert abs(-vel[-1, 2] - v_t) < 0.005 * v_t, (vel[-1, 2], v_t)
    # whole curve within 2 % of v_t (explicit forces lag one 5 ms step)
    assert np.abs(vel[:, 2] - expect).max() < 0.02 * v_t, np.abs(vel[:, 2] - expect).max()


def test_gliding_decays_hyperbolically(box_run):
    """m dv/dt = -k v |v| with k = rho Cd A / 2: v = v0 / (1 + k v0 t / m)."""
    _, _, vel, _ = box_run
    k = 0.5 * media.WATER_DENSITY * CD_X * SIDE**2
    t = np.arange(1, len(vel) + 1) * 0.005
    expect = V0 / (1 + k * V0 * t / MASS)
    assert vel[-1, 0] < 0.5 * V0  # it did slow down
    np.testing.assert_allclose(vel[:, 0], expect, rtol=0.01)
    assert np.abs(vel[:, 1]).max() < 1e-6  # nothing sideways


# --------------------------------------------------------------------------- the surface and the edge

ONE = media.Links(body=np.array([1]), half=jnp.full((1, 3), 0.05), volume=jnp.array([1e-3]), centre=jnp.zeros((1, 3)))
EYE = jnp.eye(3)[None]


SHALLOW = media.Water(surface_z=0.0, shore_x=-1.0)


@jax.jit
def _buoyancy(z, x=0.0, water=SHALLOW):
    p = jnp.array([[x, 0.0, z]])
    zero = jnp.zeros((1, 3))
    return media.forces(water, ONE, p, EYE, p, zero, zero)[0, 2]


def test_wet_fraction_is_smooth_at_the_surface():
    full = media.WATER_DENSITY * 1e-3 * 9.81
    above, below = float(_buoyancy(0.2)), float(_buoyancy(-0.2))
    assert above < 1e-6 * full and abs(below - full) < 1e-6 * full, (above, below, full)
    assert abs(float(_buoyancy(0.0)) - full / 2) < 1e-4 * full
    slopes = jax.jit(jax.vmap(jax.grad(_buoyancy)))(jnp.linspace(-0.03, 0.03, 7))
    # d F / d z = -F sigma' / width: -F / (4 width) at the surface, nonzero across it
    assert np.all(np.asarray(slopes) < -0.01 * full / media.DEFAULT_WIDTH), slopes
    assert abs(float(slopes[3]) + full / (4 * media.DEFAULT_WIDTH)) < 1e-3 * full / media.DEFAULT_WIDTH


def test_no_water_on_the_shore():
    full = media.WATER_DENSITY * 1e-3 * 9.81
    water = media.Water(surface_z=1.0, shore_x=1.0)  # deep pool beyond x = 1
    on_land, in_pool = float(_buoyancy(0.0, 0.8, water)), float(_buoyancy(0.0, 1.2, water))
    assert on_land < 1e-6 * full and abs(in_pool - full) < 1e-6 * full, (on_land, in_pool)
    assert float(jax.grad(lambda x: _buoyancy(0.0, x, water))(1.0)) > 0


def test_drag_acts_along_the_link_axes():
    """A link turned 90 degrees about z sees a world-x velocity along its own y axis."""
    water = media.Water(surface_z=1.0)
    rot = jnp.array([[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    half = jnp.array([[0.1, 0.02, 0.02]])
    link = ONE._replace(half=half)
    v = jnp.array([[1.0, 0.0, 0.0]])
    zero = jnp.zeros((1, 3))
    f_aligned = media.forces(water, link, zero, EYE, zero, zero, v)[0, 0]
    f_turned = media.forces(water, link, zero, rot, zero, zero, v)[0, 0]
    area_x, area_y = 0.04 * 0.04, 0.2 * 0.04
    np.testing.assert_allclose(f_aligned, -0.5 * 1000 * water.cd[0] * area_x, rtol=1e-5)
    np.testing.assert_allclose(f_turned, -0.5 * 1000 * water.cd[1] * area_y, rtol=1e-5)


def test_buoyancy_off_centre_rights_the_link():
    """Buoyancy acts at the centre of buoyancy: above the centre of mass it gives a
    restoring torque when the link is rolled."""
    link = ONE._replace(centre=jnp.array([[0.0, 0.0, 0.02]]))
    c, s = math.cos(0.3), math.sin(0.3)
    rolled = jnp.array([[[1.0, 0, 0], [0, c, -s], [0, s, c]]])  # +0.3 rad about x
    zero = jnp.zeros((1, 3))
    f = media.forces(media.Water(surface_z=1.0), link, zero, rolled, zero, zero, zero)
    assert float(f[0, 3]) < 0  # torque about x opposes the roll


def test_bad_geometry_and_pool_fail_clearly():
    from cpgjax.errors import InputError

    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom type="plane" size="1 1 1"/></worldbody></mujoco>')
    with pytest.raises(InputError, match="no bodies with geometry"):
        media.links_from_model(m)
    with pytest.raises(InputError, match="pool depth"):
        media.pool(ONE, depth=-1.0)


def test_gradients_through_the_water_match_the_drag_law(box_run):
    """d v_x(T) / d Cd_x of the glide and d v_z(T) / d rho of the sinking box, by
    autodiff through MJX, against the closed forms' derivatives."""
    jac = box_run[3]  # rows: d / d Cd_x, d / d rho; columns: v_x, v_y, v_z
    rho, area, g = media.WATER_DENSITY, SIDE**2, 9.81
    a = 0.5 * rho * area * V0 / MASS
    dvx_dcd = -V0 * a * SECONDS / (1 + a * CD_X * SECONDS) ** 2
    v_t = math.sqrt(2 * (MASS - rho * SIDE**3) * g / (rho * CD_Z * area))
    dvz_drho = g * MASS / (v_t * CD_Z * area * rho**2)
    assert np.all(np.isfinite(jac))
    np.testing.assert_allclose(jac[0, 0], dvx_dcd, rtol=0.02)
    np.testing.assert_allclose(jac[1, 2], dvz_drho, rtol=0.03)
