"""The vector environment: registration, buffers, both auto-reset modes, and bitwise the
same episodes as single Rust environments of the same seeds (Gymnasium has no vector
checker, so these are its checks)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import aerotrack

N, T = 4, 25  # environments, steps per episode


def make(mode=AutoresetMode.NEXT_STEP, **kw):
    return gym.make_vec(
        "AeroTrack-v0",
        num_envs=N,
        vectorization_mode="vector_entry_point",
        scenario="random",
        episode_steps=T,
        autoreset_mode=mode,
        **kw,
    )


def singles(root):
    """The reference: one Rust environment per row, reset by the vector env's seed rule."""
    envs = [aerotrack._aerotrack.Env("random", episode_steps=T) for _ in range(N)]
    obs = np.array([e.reset(aerotrack.episode_seed(root, i, 0)) for i, e in enumerate(envs)])
    return envs, obs


def test_registered_as_the_vector_entry_point():
    v = make()
    assert isinstance(v, aerotrack.AeroTrackVectorEnv)
    assert v.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert v.single_observation_space.shape == (5,)
    assert v.observation_space.shape == (N, 5)
    assert v.action_space.shape == (N, 4)
    obs, _ = v.reset(seed=0)
    assert obs.shape == (N, 5) and obs.dtype == np.float64
    assert v.observation_space.contains(obs)


def test_with_copy_false_buffers_are_reused_and_written_in_place():
    v = make(copy=False)
    obs0, _ = v.reset(seed=1)
    first = obs0.copy()
    obs1, rew1, term1, trunc1, _ = v.step(v.action_space.sample())
    obs2, rew2, _, trunc2, _ = v.step(v.action_space.sample())
    assert obs1 is obs2 and rew1 is rew2 and trunc1 is trunc2 and obs0 is obs1
    assert not np.array_equal(first, obs2), "the buffer now holds a later step"
    assert rew1.dtype == np.float64 and trunc1.dtype == np.bool_ and not term1.any()


def run_next_step(root, steps, rng):
    """Steps the vector env (NEXT_STEP) and the single environments with Gymnasium's
    NEXT_STEP rule applied by hand; asserts every value bitwise equal."""
    v = make()
    obs, _ = v.reset(seed=root)
    envs, ref = singles(root)
    assert np.array_equal(obs, ref)
    episode = [0] * N
    ended = [False] * N
    for _ in range(steps):
        a = rng.integers(0, 5, size=(N, 4))
        obs, rew, term, trunc, _ = v.step(a)
        for i, e in enumerate(envs):
            if ended[i]:
                episode[i] += 1
                o = e.reset(aerotrack.episode_seed(root, i, episode[i]))
                r, t = 0.0, False
                ended[i] = False
            else:
                o, r, t = e.step(list(a[i]))
                ended[i] = t
            assert np.array_equal(obs[i], o), (i, episode[i])
            assert rew[i] == r and trunc[i] == t and not term[i]
    return episode


def test_next_step_is_bitwise_the_rust_episodes():
    episodes = run_next_step(7, 3 * T + 5, np.random.default_rng(0))
    assert min(episodes) >= 2, "several episodes ended and restarted"


def test_same_step_is_bitwise_the_rust_episodes_with_final_obs():
    v = make(AutoresetMode.SAME_STEP)
    assert v.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    root = 3
    obs, _ = v.reset(seed=root)
    envs, ref = singles(root)
    assert np.array_equal(obs, ref)
    episode = [0] * N
    rng = np.random.default_rng(1)
    finals = 0
    for _ in range(2 * T + 3):
        a = rng.integers(0, 5, size=(N, 4))
        obs, rew, _, trunc, infos = v.step(a)
        for i, e in enumerate(envs):
            o, r, t = e.step(list(a[i]))
            assert rew[i] == r and trunc[i] == t
            if t:
                finals += 1
                assert infos["_final_obs"][i]
                assert np.array_equal(infos["final_obs"][i], o)
                episode[i] += 1
                o = e.reset(aerotrack.episode_seed(root, i, episode[i]))
            elif "_final_obs" in infos:
                assert not infos["_final_obs"][i]
            assert np.array_equal(obs[i], o)
    assert finals == 2 * N


def test_by_default_fresh_arrays_of_the_same_episodes_as_the_buffers():
    """Gymnasium's semantics by default (``copy=True``, as ``SyncVectorEnv``): what a step
    returned is never overwritten, so ``prev = obs`` keeps the earlier step."""
    v, c = make(copy=False), make()
    assert c.copy and not v.copy
    obs, _ = v.reset(seed=2)
    cobs, _ = c.reset(seed=2)
    assert c.root_seed == v.root_seed == 2
    kept = [cobs]
    rows = [obs.copy()]
    rng = np.random.default_rng(3)
    for _ in range(T + 2):
        a = rng.integers(0, 5, size=(N, 4))
        out, cout = v.step(a), c.step(a)
        for x, y in zip(out[:4], cout[:4]):
            assert np.array_equal(x, y) and x is not y
        assert cout[0] is not kept[-1]
        kept.append(cout[0])
        rows.append(out[0].copy())
    # what was returned earlier still holds its own step
    assert all(np.array_equal(k, r) for k, r in zip(kept, rows))
    assert not np.array_equal(kept[0], kept[-1])


def test_threads_do_not_change_the_bits():
    outs = []
    for threads in (1, 3):
        v = make(threads=threads)
        v.reset(seed=5)
        rng = np.random.default_rng(2)
        rows = []
        for _ in range(T + 3):
            obs, rew, *_ = v.step(rng.integers(0, 5, size=(N, 4)))
            rows.append(np.concatenate([obs.ravel(), rew]))
        outs.append(np.array(rows))
    assert np.array_equal(outs[0], outs[1])


def test_reset_without_seed_gives_new_but_reproducible_episodes():
    a, b = make(), make()
    a.reset(seed=9)
    b.reset(seed=9)
    oa, _ = a.reset()
    ob, _ = b.reset()
    assert np.array_equal(oa, ob)
    _, ref = singles(9)
    assert not np.array_equal(oa, ref)


def test_ground_truth_in_infos_on_request():
    v = make(ground_truth=True)
    _, infos = v.reset(seed=0)
    assert infos["visible"].shape == (N,) and infos["_visible"].all()
    _, _, _, _, infos = v.step(np.full((N, 4), 2))
    assert (infos["step"] == 1).all()
    assert infos["vehicle_position"].shape == (N, 3)


def test_bad_actions_and_arguments_name_the_field():
    v = make()
    v.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        v.step(np.full((N, 4), 5))
    with pytest.raises(ValueError, match="actions"):
        v.step(np.zeros((N + 1, 4), dtype=np.int64))
    with pytest.raises(ValueError, match="autoreset_mode"):
        aerotrack.AeroTrackVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_envs"):
        aerotrack.AeroTrackVectorEnv(0)
    with pytest.raises(ValueError, match="seed"):
        v.reset(seed=[1, 2, 3, 4])
