"""Every robot's every plant as a Gymnasium environment."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import twinlab

PLANTS = [(r, p) for r in twinlab.robots() for p in twinlab.make(r).spec_info.plants]


def test_every_robot_has_physics_and_a_model():
    assert {r for r, _ in PLANTS} == {"cartpole", "particle", "vehicle", "quadrotor", "ballbot"}
    for robot in twinlab.robots():
        plants = [p for r, p in PLANTS if r == robot]
        assert plants[0] == "physics" and "model" in plants, plants
    assert ("cartpole", "linear") in PLANTS


@pytest.mark.parametrize("robot,plant", PLANTS)
def test_check_env(robot, plant):
    check_env(twinlab.make(robot, plant), skip_render_check=True)
    check_env(twinlab.make(robot, plant, random_reset=True), skip_render_check=True)


@pytest.mark.parametrize("plant", ["physics", "model"])
def test_quadrotor_rate_level(plant):
    env = twinlab.make("quadrotor", plant, action="rates")
    check_env(env, skip_render_check=True)
    assert env.input_names == ["collective", "rate_x", "rate_y", "rate_z"]
    assert env.input_units == ["m/s²", "rad/s", "rad/s", "rad/s"]
    obs, _ = env.reset()
    for _ in range(200):  # 1 s at g with a 1 rad/s yaw-rate command
        obs, *_ = env.step([9.81, 0.0, 0.0, 1.0])
    assert abs(obs[12] - 1.0) < 0.05, obs[12]  # the yaw rate follows the command


def test_ballbot_voltage_level():
    env = twinlab.make("ballbot", action="voltages")
    check_env(env, skip_render_check=True)
    assert env.input_names == ["voltage_1", "voltage_2", "voltage_3"] and env.input_units == ["V"] * 3
    assert env.action_space.high.tolist() == [12.0] * 3  # the motors' supply
    with pytest.raises(ValueError, match="the `model` plant has none to drive"):
        twinlab.make("ballbot", "model", action="voltages")


@pytest.mark.parametrize("robot", twinlab.robots())
def test_registered_ids(robot):
    env = gym.make(twinlab.ENV_IDS[robot], plant="model")
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and info["time"] == 0.0
    assert env.unwrapped.plant == "model"


def test_names_units_and_spaces_come_from_the_robot():
    env = twinlab.make("cartpole")
    assert env.state_names == ["cart_position", "pole_angle", "cart_velocity", "pole_rate"]
    assert env.state_units == ["m", "rad", "m/s", "rad/s"]
    assert env.input_names == ["force"] and env.input_units == ["N"]
    assert env.action_space.high.tolist() == [10.0]
    q = twinlab.make("quadrotor")
    assert q.input_names == [f"thrust_{i}" for i in range(1, 5)]
    # The ballbot's twin saturates inside its motors, but its action space is finite (as
    # Gymnasium's and SB3's checkers need): the motor's no-load speed at the wheel,
    # V / (k N) from the parameter file, and g for the ball accelerations.
    v, k, n = 12.0, 0.011, 34.0
    for plant in ["physics", "model"]:
        high = twinlab.make("ballbot", plant).action_space.high
        assert high.tolist() == pytest.approx([v / (k * n)] * 3 + [9.81] * 2, rel=1e-12), high
        assert np.isfinite(twinlab.make("ballbot", plant).action_space.low).all()


def test_every_robots_action_space_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    for robot, plant in PLANTS:
        env = twinlab.make(robot, plant)
        assert np.isfinite(env.action_space.low).all() and np.isfinite(env.action_space.high).all(), (robot, plant)
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("robot", ["cartpole", "quadrotor", "ballbot"])
def test_seeded_random_resets_repeat_bit_for_bit(robot):
    def episode(seed):
        env = twinlab.make(robot, random_reset=True)
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        action = env.spec_info.u_ref
        for _ in range(20):
            obs, *_ = env.step(action)
            trace.append(obs)
        trace.append(env.reset()[0])  # an unseeded reset goes on from the seeded generator
        return np.array(trace)

    a, b, c = episode(5), episode(5), episode(6)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a[0], c[0])


def test_random_reset_draws_within_the_documented_ranges():
    env = twinlab.make("cartpole", random_reset=True)
    ranges = {r["key"]: r for r in env.spec_info.reset_ranges}
    starts = np.array([env.reset(seed=s)[0] for s in range(200)])
    for i, key in enumerate(["initial.x", "initial.theta", "initial.x_dot", "initial.theta_dot"]):
        lo, hi = ranges[key]["low"], ranges[key]["high"]
        # f32 positions in the engine: 1e-6 of slack at the ends.
        assert starts[:, i].min() >= lo - 1e-6 and starts[:, i].max() <= hi + 1e-6
        # 200 uniform draws cover most of the range (a gap of 10% has odds 0.9^200).
        assert starts[:, i].max() - starts[:, i].min() > 0.9 * (hi - lo)


def test_truncation_comes_at_the_duration():
    env = twinlab.make("particle", duration=0.01)
    env.reset()
    flags = [env.step([0.0])[3] for _ in range(env.spec_info.max_steps)]
    assert flags == [False] * (len(flags) - 1) + [True] and len(flags) == 10


def test_a_fall_terminates_with_its_reason():
    env = twinlab.make("cartpole")
    env.reset()
    for _ in range(env.spec_info.max_steps):
        obs, reward, terminated, truncated, info = env.step([10.0])
        if terminated:
            break
    assert terminated and not truncated
    assert "pole fell" in info["reason"] or "rail" in info["reason"], info


def test_the_reward_is_minus_the_lqr_stage_cost():
    env = twinlab.make("cartpole")
    env.reset()
    obs, reward, *_ = env.step([3.0])
    s = env.spec_info
    expected = -(np.sum(s.q * (obs - s.x_ref) ** 2) + np.sum(s.r * (3.0 - s.u_ref) ** 2))
    assert reward == pytest.approx(expected, rel=1e-12)


def test_render_mode_rerun_records_every_step(tmp_path):
    rrd = tmp_path / "run.rrd"
    env = twinlab.make("quadrotor", render_mode="rerun", rrd=rrd)
    check_env(env)  # render() included
    env.reset(seed=1)
    for _ in range(50):
        env.step(env.spec_info.u_ref)
    env.close()
    size = rrd.stat().st_size
    assert size > 10_000, size  # the drone's shapes and 50+ steps of 14 states
    with pytest.raises(ValueError, match="render_mode: 'human' is not one of None, 'rerun'"):
        twinlab.make("cartpole", render_mode="human")
