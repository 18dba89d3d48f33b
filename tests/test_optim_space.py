"""The search space: bounds by reparametrisation, ties, mirrored entries, round trips."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from cpgjax import gaits, jobs
from cpgjax.errors import JobError
from cpgjax.optim import space as sp

from _jobs import write_job


@pytest.fixture
def space(tmp_path):
    job = jobs.load(write_job(tmp_path))
    return jobs.make_space(job, jobs.start_config(job))._replace(mode="reparam")


def test_labels_and_dimension(space):
    # omega tied (1), phi mirrored and tied (1), R untied on two joints (2)
    assert space.labels == ["omega[middle,left,right]", "phi[left<middle,-right<middle]", "R[left]", "R[right]"]
    assert space.dim == 4


def test_decode_writes_ties_signs_and_keeps_the_rest(space):
    z = jnp.array([0.3, -0.7, 1.1, -2.0])
    p = sp.decode(space, z)
    v = np.asarray(sp.values(space, z))
    np.testing.assert_allclose(p.omega, [v[0]] * 3, rtol=1e-6)
    assert p.phi[1, 0] == pytest.approx(v[1]) and p.phi[2, 0] == pytest.approx(-v[1])
    np.testing.assert_allclose(p.R[1:], v[2:], rtol=1e-6)
    base = gaits.hexapod_params("forward")
    # entries no variable touches keep the start gait's values
    assert p.R[0] == pytest.approx(base.R[0])
    np.testing.assert_allclose(p.w, base.w)
    assert p.phi[0, 1] == 0.0 and p.phi[1, 2] == 0.0


def test_any_z_stays_inside_the_bounds(space):
    z = jnp.array([[-1e4, 1e4, -50.0, 50.0], [1e4, -1e4, 0.0, 3.0]])
    v = np.asarray(jax.vmap(lambda q: sp.values(space, q))(z))
    assert np.all(v >= space.lo) and np.all(v <= space.hi)
    assert np.all(np.isfinite(v))


def test_encode_inverts_decode_and_clips_out_of_bounds(space):
    z = np.array([0.5, -1.5, 2.0, -0.25])
    back = sp.encode(space, sp.decode(space, jnp.asarray(z, jnp.float32)))
    np.testing.assert_allclose(back, z, atol=1e-4)
    far = gaits.hexapod_params("forward")._replace(omega=np.full(3, 100.0))
    assert np.isfinite(sp.encode(space, far)).all()
    assert sp.values(space, jnp.asarray(sp.encode(space, far)))[0] == pytest.approx(15.0, abs=0.01)


def test_decode_gradient_matches_finite_differences(space, x64):
    check_grads(lambda z: sp.decode(space, z).phi[2, 0] + sp.decode(space, z).omega.sum(), (jnp.array([0.1, 0.2, 0.3, 0.4]),), order=1, modes=("rev",))


@pytest.mark.parametrize(
    "vary, key",
    [
        ('param = "R"\nentries = ["leg"]\nbounds = [0.1, 0.5]', "vary[3].entries"),
        ('param = "phi"\nentries = ["left-middle"]\nbounds = [0.0, 1.0]', "vary[3].entries"),
        ('param = "a_r"\nentries = ["left"]\nbounds = [1.0, 3.0]', "vary[3].entries"),
        ('param = "omega"\nentries = ["left"]\nbounds = [1.0, 3.0]', "vary[3].entries"),  # already set by vary[0]
        ('param = "R"\nentries = ["middle"]\nbounds = [0.1, 9.0]', "vary[3].bounds"),  # beyond 2 pi
    ],
)
def test_bad_entries_name_the_key(tmp_path, vary, key):
    job = jobs.load(write_job(tmp_path, extra=f"\n[[vary]]\n{vary}\n"))
    with pytest.raises(JobError) as err:
        jobs.make_space(job, jobs.start_config(job))
    assert "tiny.toml" in str(err.value) and f"'{key}" in str(err.value)


def test_exported_gait_starts_on_the_phase_pattern_its_couplings_lock():
    """Middle drives left and right (the seed's topology), so the locked pattern is
    phi_i = phi_middle - phi[i, middle]; after a long CPG-only warm-up the exported
    initial phases sit there, and amplitudes still start at rest."""
    start = gaits.hexapod_gait("forward")
    p = start.params._replace(phi=np.array([[0, 0, 0], [1.0, 0, 0], [-2.0, 0, 0]]))
    init = jobs.locked_init(start, p, 60.0)
    np.testing.assert_allclose(init.phi, [0.0, -1.0, 2.0], atol=0.02)
    np.testing.assert_array_equal(init.r, start.init.r)
    assert jobs.locked_init(start, p, 0.0) is start.init
