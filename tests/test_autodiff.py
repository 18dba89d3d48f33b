"""Forward-mode and reverse-mode gradients agree (cpgjax.autodiff)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cpgjax import autodiff, gaits, network
from cpgjax.errors import InputError


def _objective(params):
    # A CPG-only objective with every params leaf in play: the joint angles after 3 s
    # from the seed's forward gait, weighted so no two leaves' slopes coincide.
    config = gaits.hexapod_gait("forward")
    traj = network.rollout(params, config.init, config.T, 300)
    weights = jnp.arange(1.0, 1.0 + traj.theta.shape[1])
    return jnp.sum(jnp.sin(traj.theta[-50:]) * weights) + jnp.sum(traj.state.r[-1] ** 2)


@pytest.fixture(scope="module")
def params():
    return jax.tree.map(lambda a: jnp.asarray(a, jnp.float32), gaits.hexapod_gait("forward").params)


def test_forward_mode_equals_reverse_mode(params):
    v_rev, g_rev = jax.jit(autodiff.value_and_grad(_objective, "reverse"))(params)
    v_fwd, g_fwd = jax.jit(autodiff.value_and_grad(_objective, "forward"))(params)
    assert float(v_fwd) == pytest.approx(float(v_rev), rel=1e-6)
    assert jax.tree.structure(g_fwd) == jax.tree.structure(g_rev)
    flat_rev = np.concatenate([np.ravel(a) for a in jax.tree.leaves(g_rev)])
    flat_fwd = np.concatenate([np.ravel(a) for a in jax.tree.leaves(g_fwd)])
    assert np.count_nonzero(np.abs(flat_rev) > 1e-3) >= 5  # a gradient with content, not zeros
    np.testing.assert_allclose(flat_fwd, flat_rev, rtol=2e-3, atol=2e-4 * np.max(np.abs(flat_rev)))


def test_unknown_mode_is_an_input_error():
    with pytest.raises(InputError, match="gradient mode must be one of reverse, forward, got 'sideways'"):
        autodiff.value_and_grad(_objective, "sideways")
