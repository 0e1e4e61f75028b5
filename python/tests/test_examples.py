"""The Python examples run and print what they promise."""

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def test_sim_to_sim_prints_model_and_physics_returns():
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "sim_to_sim.py"), "--candidates", "3", "--starts", "2", "--duration", "1"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line]
    assert rows[0].startswith("| gain | K | model | physics")
    assert [r.split(" | ")[0] for r in rows[1:]] == ["| tuned on the model", "| LQR (linearize)", "| half the LQR"]
    # Each row has a return on the model and on both physics.
    for r in rows[1:]:
        cells = r.strip("| ").split(" | ")
        assert all(float(c.split()[0]) < 0 for c in cells[2:]), r


def test_bench_runs_and_prints_both_tables():
    out = subprocess.run(
        [sys.executable, "-m", "twinlab.bench", "--steps", "200", "--rounds", "1", "--sizes", "1,2"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "| particle model |" in out and "| cartpole physics |" in out and "| quadrotor physics |" in out
    assert "Gymnasium CartPole-v1" in out
    assert out.count("| cartpole | ") == 2 and out.count("| quadrotor | ") == 2


def test_train_ppo_without_stable_baselines3_says_what_to_install():
    # The test environment has no Stable-Baselines3 (it brings PyTorch, a few GB): the
    # example must say what it needs instead of failing with a traceback. With it installed
    # the example trains for minutes, which is not a CI test (docs/python.md has its figures).
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        pass
    else:
        import pytest

        pytest.skip("Stable-Baselines3 is installed here: the example would train")
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "train_ppo.py"), "--steps", "10"],
        capture_output=True,
        text=True,
    )
    assert run.returncode != 0
    assert "pip install stable-baselines3" in run.stderr
    assert "Traceback" not in run.stderr


def test_train_ppo_refuses_a_bad_argument_naming_it():
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "train_ppo.py"), "--steps", "0"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert "--steps" in run.stderr
