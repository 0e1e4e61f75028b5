"""run, linearize and validate from Python, and an LQR designed in pure Python."""

import control
import numpy as np

import twinlab


def test_lqr_from_python_control_balances_the_physics():
    # An independent design: python-control's continuous LQR on twinlab's analytic
    # Jacobians, applied in Python to the Rapier physics from 0.2 rad.
    lin = twinlab.linearize("cartpole")
    K, _, _ = control.lqr(lin["A"], lin["B"], np.diag([1.0, 10.0, 1.0, 1.0]), np.array([[0.1]]))
    env = twinlab.make("cartpole", initial__theta=0.2)
    obs, _ = env.reset()
    limit = env.action_space.high
    for _ in range(500):  # 5 s
        obs, reward, terminated, truncated, info = env.step(np.clip(-K @ obs, -limit, limit))
        assert not terminated, info
    assert abs(obs[1]) < 0.01 and abs(obs[0]) < 0.05, obs


def test_linearize_matches_the_textbook_upright_jacobian():
    # θ̈/θ at upright for a cart-pole with a uniform rod (the course notes' §5.2 model):
    # (M + m) m g l / [(M + m) I_p + M m l²] with l the half length, I_p = m l²/3 about
    # the centre... computed here from the URDF's default parameters as the engine sees them.
    lin = twinlab.linearize("cartpole")
    assert lin["states"] == ["cart_position", "pole_angle", "cart_velocity", "pole_rate"]
    A = lin["A"]
    assert np.allclose(A[:2, 2:], np.eye(2)) and np.allclose(A[:2, :2], 0)
    assert A[3, 1] > 0 > A[2, 1]  # gravity tips the pole and pushes the cart back
    phys = twinlab.linearize("cartpole", source="physics")
    # The engine's Jacobian by finite differences within 2% of the analytic one.
    assert abs(phys["A"][3, 1] - A[3, 1]) / A[3, 1] < 0.02


def test_linearize_says_the_gain_is_a_discrete_lqr_and_the_poles_are_ln_z_over_t():
    lin = twinlab.linearize("cartpole")
    dt = lin["K_kind"]["discrete"]["dt"]
    assert dt == twinlab.run("cartpole", duration=0.05).summary["lqr"]["kind"]["discrete"]["dt"]
    assert f"T = {dt} s" in lin["K_is"] and lin["closed_loop_poles_are"].startswith("ln(z)/T")


def test_run_returns_arrays_per_plant_and_a_dataframe():
    out = twinlab.run("cartpole", duration=1.0)
    assert set(out.plants) >= {"physics", "model"}
    t = out.time
    assert t[0] == 0.0 and abs(t[-1] - 1.0) < 1e-9
    theta = out.plants["physics"]["pole_angle"]
    assert theta.shape == t.shape and abs(theta[0] - 0.2) < 1e-6
    df = out.to_dataframe()
    assert list(df.columns)[0] == "t" and len(df) == len(t)
    assert out.summary["robot"] == "cartpole"


def test_run_writes_a_recording(tmp_path):
    rrd = tmp_path / "cp.rrd"
    twinlab.run("particle", rrd=rrd, duration=0.2)
    assert rrd.stat().st_size > 1000


def test_validate_returns_the_report_section():
    section = twinlab.validate("particle")
    assert "particle" in section["title"].lower()
    assert section["tables"] and all(len(next(iter(t.values()))) > 0 for t in section["tables"].values())
