"""wormesh.gym.MeshEnv: the Gymnasium contract, determinism and the rewards."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wormesh
import wormesh.gym
from wormesh import errors


def test_check_env_passes_for_both_actions_and_rewards():
    check_env(wormesh.gym.MeshEnv(max_cycles=6), skip_render_check=True)
    check_env(wormesh.gym.MeshEnv(action="velocity", reward="goal", goal_mm=None, max_cycles=6),
              skip_render_check=True)


def test_registered_and_made_by_id():
    env = gym.make("wormesh/Mesh-v0", gait="fig9a", max_cycles=3)
    obs, info = env.reset(seed=0)
    assert obs.shape == (11,) and info["cycle"] == 0
    env.close()


def rollout(seed):
    env = wormesh.gym.MeshEnv(gait="table3", reward="goal", goal_mm=None, max_cycles=5)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(5):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), env.goal


def test_a_seeded_rollout_is_bit_identical():
    a, ra, ga = rollout(7)
    b, rb, gb = rollout(7)
    assert a.tobytes() == b.tobytes() and ra.tobytes() == rb.tobytes()
    assert ga.tobytes() == gb.tobytes()
    c, _, gc = rollout(8)
    assert gc.tobytes() != ga.tobytes()


def test_steps_are_cycles_of_the_simulation():
    # Keeping the start gait, the env's cycles are `simulate`'s run: the same speed.
    env = wormesh.gym.MeshEnv(gait="fig9a", direction_deg=90.0, max_cycles=3)
    obs, _ = env.reset(seed=0)
    keep = obs[7:]
    rewards = []
    for _ in range(3):
        obs, reward, _, truncated, info = env.step(keep)
        rewards.append(reward)
        assert not info["gait_changed"]
    assert truncated
    r = wormesh.simulate("fig9a", cycles=3, skip_cycles=1)
    # The reward is the COM speed along +y (ground frame) over the cycle, mm/s; fig9a's
    # gait frame is the ground frame at the start.
    assert np.mean(rewards[1:]) == pytest.approx(r.v_y_mm_s, rel=0.05)
    np.testing.assert_allclose(obs[4:6] * 1e3, [r.v_x_mm_s, r.v_y_mm_s], rtol=0.05, atol=0.05)


def test_a_changed_gait_changes_the_motion():
    env = wormesh.gym.MeshEnv(gait="fig9a", direction_deg=180.0, max_cycles=4)
    obs, _ = env.reset(seed=0)
    sideways = obs[7:].copy()
    sideways[2] = np.pi  # beta = pi: transverse motion along -x (C2)
    env.step(sideways)
    _, reward, _, _, info = env.step(sideways)
    assert not info["gait_changed"]
    assert reward > 1.0


def test_bad_actions_and_options_are_refused_by_name():
    env = wormesh.gym.MeshEnv(max_cycles=3)
    obs, _ = env.reset(seed=0)
    too_much = env.action_space.high.copy()
    too_much[0] *= 1.5
    with pytest.raises(errors.OutOfRangeError) as e:
        env.step(too_much)
    assert e.value.field == "A_v"
    with pytest.raises(errors.OutOfRangeError):
        env.step(np.zeros(3))
    with pytest.raises(errors.InputError) as e:
        wormesh.gym.MeshEnv(reward="fastest")
    assert e.value.field == "reward"
    with pytest.raises(errors.OutOfRangeError) as e:
        wormesh.gym.MeshEnv(max_cycles=0)
    assert e.value.field == "max_cycles"


def test_the_vectorised_env_steps_every_copy():
    envs = wormesh.gym.make_vec(2, gait="fig9a", max_cycles=3)
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, 11)
    obs, rewards, _, _, _ = envs.step(np.stack([obs[0, 7:], obs[1, 7:]]))
    assert rewards.shape == (2,) and rewards[0] == rewards[1]
    envs.close()
