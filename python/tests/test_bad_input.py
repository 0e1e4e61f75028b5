"""Bad input raises ValueError naming what was wrong; nothing crashes Python."""

import os
import textwrap

import numpy as np
import pytest

import twinlab
from conftest import interrupted

ENV_CASES = [
    # (what, call, exception, words in the message)
    ("NaN action", lambda e: e.step([np.nan]), ValueError, "force = NaN is not a finite number"),
    ("inf action", lambda e: e.step([np.inf]), ValueError, "not a finite number"),
    ("outside the space", lambda e: e.step([10.5]), ValueError, "force = 10.5 N is outside [-10, 10]"),
    ("wrong shape", lambda e: e.step([1.0, 2.0]), ValueError, "expected shape (1,)"),
    ("2-D action", lambda e: e.step([[1.0]]), ValueError, "expected shape (1,)"),
    ("text action", lambda e: e.step(["x"]), ValueError, "could not convert"),
    ("negative seed", lambda e: e.reset(seed=-1), ValueError, "seed: expected None or an integer"),
    ("unknown option", lambda e: e.reset(options={"rnd": 1}), ValueError, "options: unknown keys"),
    ("complex action", lambda e: e.step(np.array([1 + 2j])), TypeError, "action: complex values"),
]


@pytest.mark.parametrize("what,call,exc,says", ENV_CASES, ids=[c[0] for c in ENV_CASES])
def test_bad_env_calls(what, call, exc, says):
    env = twinlab.make("cartpole")
    env.reset()
    with pytest.raises(exc) as e:
        call(env)
    assert says in str(e.value), str(e.value)
    env.step([0.0])  # the environment is still usable


MAKE_CASES = [
    ("unknown robot", dict(robot="robo"), "robot: unknown robot `robo`"),
    ("unknown plant", dict(robot="cartpole", plant="modle"), "plant `modle`: this robot has `physics`, `model`, `linear`"),
    ("unknown action", dict(robot="quadrotor", action="torques"), "action `torques`: this robot has `plant`, `rates`"),
    ("unknown key", dict(robot="cartpole", initial__thta=0.1), "unknown scenario key `initial.thta`"),
    ("out of range", dict(robot="cartpole", dt=-1.0), "dt"),
    ("wrong type", dict(robot="cartpole", duration="long"), "duration"),
    ("NaN value", dict(robot="cartpole", duration=float("nan")), "scenario key `duration` = nan: expected a finite number"),
    ("None value", dict(robot="cartpole", duration=None), "None is not a value"),
    ("a step that never ends", dict(robot="cartpole", dt=1e-300), "scenario key `dt` = 1e-300: expected 1e-6 <= dt"),
]


@pytest.mark.parametrize("what,kw,says", MAKE_CASES, ids=[c[0] for c in MAKE_CASES])
def test_bad_make(what, kw, says):
    with pytest.raises(ValueError) as e:
        twinlab.make(**kw)
    assert says in str(e.value), str(e.value)


def test_unknown_robot_lists_the_robots():
    with pytest.raises(ValueError) as e:
        twinlab.make("robo")
    for r in twinlab.robots():
        assert r in str(e.value)


def test_other_bad_calls(tmp_path):
    with pytest.raises(ValueError, match="source: `exact` is not a linearisation of cartpole"):
        twinlab.linearize("cartpole", source="exact")
    with pytest.raises(ValueError, match="n: expected a whole number"):
        twinlab.VectorEnv("cartpole", 0)
    vec = twinlab.VectorEnv("cartpole", 2)
    vec.reset()
    with pytest.raises(ValueError, match=r"expected shape \(2, 1\)"):
        vec.step(np.zeros((3, 1)))
    with pytest.raises(ValueError, match="environment 1: force = NaN"):
        vec.step(np.array([[0.0], [np.nan]]))
    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("")
    with pytest.raises(ValueError, match="file/x.rrd"):
        twinlab.run("particle", rrd=not_a_dir / "x.rrd", duration=0.1)


def test_a_step_after_the_end_is_a_runtime_error_and_reset_recovers():
    env = twinlab.make("particle", duration=0.002)
    env.reset()
    env.step([0.0])
    assert env.step([0.0])[3]  # truncated
    with pytest.raises(RuntimeError, match="the episode has ended"):
        env.step([0.0])
    env.reset()
    env.step([0.0])


def test_a_diverging_physics_ends_the_episode_without_an_exception():
    # Full thrust on every rotor: the quadrotor climbs out of its 5 m box and the episode
    # is terminated with the reason, never an exception.
    env = twinlab.make("quadrotor")
    env.reset()
    full = env.action_space.high
    for _ in range(env.spec_info.max_steps):
        obs, reward, terminated, truncated, info = env.step(full)
        if terminated:
            break
    assert terminated and "flew 5 m away along z" in info["reason"], info
    assert np.isfinite(obs).all()


def test_ctrl_c_during_a_long_run_raises_keyboard_interrupt():
    script = textwrap.dedent(
        """
        import sys, twinlab
        print("started", flush=True)
        try:
            twinlab.run("ballbot", duration=600)
        except KeyboardInterrupt:
            print("KeyboardInterrupt", flush=True)
            sys.exit(3)
        """
    )
    code, out, waited = interrupted(script, after=1.5, timeout=60)
    assert code == 3 and "KeyboardInterrupt" in out, (code, out)
    assert waited < 10, f"took {waited:.1f} s to stop"


def test_deep_xml_is_an_error_not_a_crash(tmp_path):
    # 20,000 nested elements overflowed the XML parser's stack and killed Python (SIGSEGV).
    deep = tmp_path / "deep.urdf"
    deep.write_text('<robot name="x">' + "<a>" * 20000 + "</a>" * 20000 + "</robot>")
    with pytest.raises(ValueError) as e:
        twinlab.make("cartpole", urdf=str(deep))
    assert "deep.urdf:1: <a> is nested 65 elements deep" in str(e.value), str(e.value)


def test_step_before_reset_and_after_close_raise():
    env = twinlab.make("cartpole")
    with pytest.raises(RuntimeError, match=r"step\(\) before reset\(\)"):
        env.step([0.0])
    env.reset()
    env.step([0.0])
    env.close()
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\)"):
        env.step([0.0])
    with pytest.raises(RuntimeError, match=r"reset\(\) after close\(\)"):
        env.reset()
    vec = twinlab.VectorEnv("cartpole", 2)
    with pytest.raises(RuntimeError, match=r"step\(\) before reset\(\)"):
        vec.step(np.zeros((2, 1)))
    vec.reset()
    with pytest.raises(TypeError, match="actions: complex values"):
        vec.step(np.zeros((2, 1), dtype=complex))
    vec.step(np.zeros((2, 1)))
    vec.close()
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\)"):
        vec.step(np.zeros((2, 1)))


@pytest.mark.parametrize(
    "kw,says",
    [
        (dict(n=True), "n: expected a whole number of environments in 1..=4096, got True"),
        (dict(n=100000), "n: expected a whole number of environments in 1..=4096, got 100000"),
        (dict(n=2, threads=10000), "threads: expected None (one per core) or a whole number in 1..=256"),
        (dict(n=2, threads=True), "threads: expected None"),
    ],
)
def test_vector_env_sizes_are_bounded(kw, says):
    with pytest.raises(ValueError) as e:
        twinlab.VectorEnv("cartpole", **kw)
    assert says in str(e.value), str(e.value)


def test_rrd_must_be_a_path_and_validate_names_its_seed(tmp_path):
    with pytest.raises(TypeError, match="rrd: expected a file path"):
        twinlab.make("cartpole", render_mode="rerun", rrd=123)
    with pytest.raises(TypeError, match="rrd: expected a file path"):
        twinlab.run("cartpole", rrd=123, duration=0.1)
    assert not (tmp_path / "123").exists() and not os.path.exists("123")
    with pytest.raises(ValueError, match=r"seed: expected None or an integer in \[0, 2\*\*64\), got -1"):
        twinlab.validate("particle", seed=-1)
