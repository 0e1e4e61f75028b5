"""Inputs that used to slip through, and calls a Ctrl-C must stop: each is refused with a
ValueError naming the argument (or the element, or the option), or interrupted at once."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import twinlab
from conftest import interrupted


def write_log(run, path):
    """Every column of ``run`` as a CSV log at ``path``."""
    names = list(run.columns)
    rows = np.column_stack([run.columns[n] for n in names])
    np.savetxt(path, rows, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return path


@pytest.fixture(scope="module")
def cartpole_log(tmp_path_factory):
    """A noise-free cart-pole log (10 s, the pole 25% heavier), written by ``twinlab.run``."""
    path = tmp_path_factory.mktemp("log") / "cartpole.csv"
    return write_log(twinlab.run("cartpole", physics__pole_mass_scale=1.25), path)


@pytest.mark.parametrize("robot", ["cartpole", "quadrotor"])
def test_a_non_finite_state_is_refused_naming_the_element_and_leaves_the_controller_as_it_was(robot):
    ctrl = twinlab.controller(robot)
    r = twinlab.run(robot, duration=0.1)
    x = np.array([r.columns[f"physics.{s}"][0] for s in ctrl.states])
    fresh = twinlab.controller(robot).control(0.0, x)
    bad = x.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match=rf"state\[2\] \(`{ctrl.states[2]}`\) = NaN: expected a finite number"):
        ctrl.control(0.0, bad)
    # The refused state reached no filter or integrator: a valid state gets what a fresh
    # controller gives it.
    np.testing.assert_array_equal(ctrl.control(0.0, x), fresh)


@pytest.mark.parametrize("timestep", [float("nan"), 0.0, -1.0, 1.0, 3e-4])
def test_a_mujoco_timestep_that_does_not_divide_the_physics_step_is_refused(timestep):
    tmj = pytest.importorskip("twinlab.mujoco")
    pytest.importorskip("mujoco")
    with pytest.raises(ValueError, match=r"mujoco option `timestep` = .*: expected a step that divides the physics step 0.001 s"):
        tmj.run("cartpole", duration=0.1, mujoco_options={"timestep": timestep})


def test_a_mujoco_timestep_that_divides_the_physics_step_runs_the_whole_duration():
    tmj = pytest.importorskip("twinlab.mujoco")
    pytest.importorskip("mujoco")
    run = tmj.run("cartpole", duration=0.1, mujoco_options={"timestep": 5e-4})
    assert len(run.time) == len(twinlab.run("cartpole", duration=0.1).time)


CASES = [
    # (what, call, words in the ValueError)
    ("identify seed", lambda log: twinlab.identify("cartpole", log, "physics.pole_mass_scale", seed=-1), "seed: expected a whole number"),
    ("identify fit None", lambda log: twinlab.identify("cartpole", log, None), "fit: expected a scenario key or a list of keys, got None"),
    ("identify max_iterations", lambda log: twinlab.identify("cartpole", log, "physics.pole_mass_scale", max_iterations=-1), "max_iterations: expected a whole number"),
    ("mujoco_options 5", lambda log: pytest.importorskip("twinlab.mujoco").run("cartpole", duration=0.1, mujoco_options=5), "mujoco_options: expected a dict"),
    ("metrics of another robot's run", lambda log: pytest.importorskip("twinlab.mujoco").metrics("quadrotor", twinlab.run("cartpole", duration=0.1)), "it is a run of cartpole"),
    ("reset options 5", lambda log: twinlab.make("cartpole").reset(options=5), "options: expected a dict such as {'random': True} or None, got 5"),
    ("rrd in a missing directory", lambda log: twinlab.run("particle", rrd="/nonexistent/dir/x.rrd", duration=0.1), "rrd: /nonexistent/dir/x.rrd: the directory /nonexistent/dir does not exist"),
]


@pytest.mark.parametrize("what,call,says", CASES, ids=[c[0] for c in CASES])
def test_bad_arguments_are_value_errors_naming_the_argument(what, call, says, cartpole_log):
    with pytest.raises(ValueError) as e:
        call(cartpole_log)
    assert says in str(e.value), str(e.value)
    assert not os.path.exists("/nonexistent")


def test_crosscheck_out_that_cannot_be_made_is_a_message_not_a_traceback():
    p = subprocess.run([sys.executable, "-m", "twinlab.crosscheck", "particle", "--out", "/proc/nope"], capture_output=True, text=True)
    assert p.returncode == 2, p
    assert "--out /proc/nope" in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_a_strided_action_is_accepted_and_acts_as_its_copy():
    a, b = twinlab.make("quadrotor"), twinlab.make("quadrotor")
    a.reset(seed=0)
    b.reset(seed=0)
    hover = 0.5 * (a.action_space.low + a.action_space.high)
    # Every other double of a larger array: a view with a stride of 16 bytes.
    wide = np.zeros(2 * len(hover))
    wide[::2] = hover
    strided = wide[::2]
    assert not strided.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(a.step(strided)[0], b.step(hover.copy())[0])


def test_a_fit_stopped_at_its_iteration_limit_raises_unless_accepted(cartpole_log):
    with pytest.raises(twinlab.FitNotConverged) as e:
        twinlab.identify("cartpole", cartpole_log, "physics.pole_mass_scale", max_iterations=1)
    assert "did not converge: it stopped at the iteration limit, after 1 iteration;" in str(e.value)
    assert e.value.report["termination"] == {"ended": "iteration_limit"}
    assert not any(p["identifiable"] for p in e.value.report["parameters"])
    kept = twinlab.identify("cartpole", cartpole_log, "physics.pole_mass_scale", max_iterations=1, accept_unconverged=True)
    assert kept["termination"] == {"ended": "iteration_limit"} and kept["iterations"] == 1
    done = twinlab.identify("cartpole", cartpole_log, "physics.pole_mass_scale")
    assert done["termination"]["ended"] == "converged"
    lo, hi = done["parameters"][0]["interval"]
    assert lo <= 1.25 <= hi and done["parameters"][0]["identifiable"]


def test_ctrl_c_stops_identify_within_a_second(tmp_path):
    # A long two-key fit on one thread (a 60 s log, 1000 iterations at most): a SIGINT
    # mid-fit must raise KeyboardInterrupt at once, not when the fit ends.
    log = tmp_path / "long.csv"
    write_log(twinlab.run("cartpole", duration=60.0, excitation__amplitude=3.0), log)
    script = textwrap.dedent(
        f"""
        import sys, twinlab
        print("started", flush=True)
        try:
            twinlab.identify("cartpole", {str(log)!r}, ["physics.pole_mass_scale", "physics.pole_length_scale"],
                             add_noise=1e-3, max_iterations=1000, segment=0.5)
        except KeyboardInterrupt:
            print("KeyboardInterrupt", flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    code, out, waited = interrupted(script, after=2.0, env=env)
    assert code == 3 and "KeyboardInterrupt" in out, (code, out)
    # The interrupt is looked at every 64 samples of every replay (well under 1 ms here);
    # a second leaves room for a loaded machine.
    print(f"stopped {waited:.3f} s after the SIGINT")
    assert waited < 1.0, f"took {waited:.2f} s to stop"


def test_a_ctrl_c_that_cuts_a_run_in_another_thread_raises_there_too():
    # The main thread is interrupted while a worker thread runs a long simulation: the
    # worker's call must not return a partial run as if it were whole.
    script = textwrap.dedent(
        """
        import sys, threading, twinlab
        outcome = []
        def work():
            try:
                r = twinlab.run("ballbot", duration=600)
                outcome.append("returned interrupted=%s" % r.summary.get("interrupted"))
            except KeyboardInterrupt:
                outcome.append("KeyboardInterrupt")
        t = threading.Thread(target=work)
        t.start()
        print("started", flush=True)
        try:
            twinlab.run("ballbot", duration=600)
            print("main returned", flush=True)
        except KeyboardInterrupt:
            print("main KeyboardInterrupt", flush=True)
        t.join()
        print("worker", outcome[0], flush=True)
        """
    )
    _, out, _ = interrupted(script, after=1.5, timeout=60)
    assert "main KeyboardInterrupt" in out, out
    assert "worker KeyboardInterrupt" in out, out
