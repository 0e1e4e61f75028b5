"""The vector environment against single environments."""

import numpy as np
import pytest

import twinlab


@pytest.mark.parametrize("plant", ["physics", "model"])
def test_vector_env_equals_n_single_envs(plant):
    n, seed = 4, 100
    kw = dict(plant=plant, random_reset=True, duration=0.25)  # short: every env autoresets
    vec = twinlab.VectorEnv("cartpole", n, **kw)
    singles = [twinlab.make("cartpole", **kw) for _ in range(n)]
    obs, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        assert obs[i].tobytes() == e.reset(seed=seed + i)[0].tobytes()
    rng = np.random.default_rng(0)
    done = [False] * n
    resets = 0
    for _ in range(80):
        actions = rng.uniform(-10, 10, size=(n, 1))
        obs, rewards, term, trunc, infos = vec.step(actions)
        for i, e in enumerate(singles):
            if done[i]:  # next-step autoreset
                o, r, te, tr = e.reset()[0], 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, _ = e.step(actions[i])
            done[i] = te or tr
            assert obs[i].tobytes() == o.tobytes()
            assert (rewards[i], term[i], trunc[i]) == (r, te, tr)
    assert resets >= n


def test_vector_spaces_and_shapes():
    vec = twinlab.VectorEnv("quadrotor", 3)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 14) and obs.dtype == np.float64
    assert vec.action_space.shape == (3, 4)
    hover = np.tile(vec.spec_info.u_ref, (3, 1))
    obs, rewards, term, trunc, _ = vec.step(hover)
    assert rewards.shape == (3,) and term.dtype == bool and not term.any()


def test_gymnasium_make_vec_reaches_the_rust_vector_env():
    import gymnasium as gym

    vec = gym.make_vec("twinlab/CartPole-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, twinlab.VectorEnv) and vec.num_envs == 3
    obs, _ = vec.reset(seed=1)
    assert obs.shape == (3, 4)
    obs, rewards, term, trunc, _ = vec.step(np.zeros((3, 1)))
    assert rewards.shape == (3,) and not term.any()
    vec.close()
