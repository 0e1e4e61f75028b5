"""twinlab's controllers on MuJoCo: the export under the robot's own controller and stage,
against the Rapier run of the same scenario."""

import math

import numpy as np
import pytest

import twinlab
from twinlab import crosscheck

tmj = pytest.importorskip("twinlab.mujoco")
pytest.importorskip("mujoco")


def gap(robot, signal, **keys):
    a = twinlab.run(robot, **keys).columns[f"physics.{signal}"]
    b = tmj.run(robot, **keys).columns[f"mujoco.{signal}"]
    assert len(a) == len(b)
    return float(np.max(np.abs(a - b)))


@pytest.mark.parametrize("robot", ["cartpole", "particle", "vehicle", "quadrotor", "ballbot"])
def test_mujoco_starts_where_the_physics_starts(robot):
    # The start is Rapier's world copied into MuJoCo (free bodies' poses and velocities,
    # joints' positions and velocities); the state is then read back through the robot's
    # own mapping. Two independent readings of one configuration: they agree to the f32
    # precision of Rapier's bodies (1e-6 relative).
    keys = {"duration": 0.05}
    if robot == "quadrotor":
        keys.update({"initial.velocity": [0.5, -0.2, 0.1], "initial.body_rates": [0.3, -0.2, 0.4], "initial.rpy": [0.1, -0.05, 0.3]})
    if robot == "cartpole":
        keys.update({"initial.theta_dot": 0.7, "initial.x_dot": -0.3})
    rapier = twinlab.run(robot, **keys)
    mujoco = tmj.run(robot, **keys)
    ctrl = twinlab.controller(robot, **keys)
    for s in ctrl.states:
        a, b = rapier.columns[f"physics.{s}"][0], mujoco.columns[f"mujoco.{s}"][0]
        assert abs(a - b) <= 1e-5 * max(1.0, abs(a)), f"{robot}.{s}: Rapier {a}, MuJoCo {b}"


def test_cartpole_engines_agree_within_their_integration_error_and_halving_the_steps_halves_it():
    # Both engines integrate the cart-pole by semi-implicit Euler, each in its own
    # coordinates (Rapier: reduced multibody coordinates in f32; MuJoCo: joint coordinates
    # in f64), so their closed-loop gap is the difference of two first-order errors: halving
    # both steps must halve it. From 0.5 rad the gap is ~1e-5 rad, far above Rapier's f32
    # floor (~3e-7 rad here), so the ratio is the integrators' own: 2 within ±15%.
    gaps = [gap("cartpole", "pole_angle", dt=dt, **{"initial.theta": 0.5}) for dt in (0.01, 0.005, 0.0025)]
    ratios = [gaps[0] / gaps[1], gaps[1] / gaps[2]]
    print("pole-angle gap at dt 10, 5, 2.5 ms:", gaps, "ratios", ratios)
    for r in ratios:
        assert 1.7 < r < 2.3, ratios
    # The default scenario: LQR from 0.2 rad at 1 ms, 10 s.
    g = gap("cartpole", "pole_angle")
    print("default scenario pole-angle gap:", g)
    assert g < crosscheck.CARTPOLE_ANGLE_GAP


def test_quadrotor_figure_eight_on_mujoco_is_within_20_percent_of_rapier():
    # The cascade flies both engines; the RMS position error is the robot's own metric on
    # each trajectory. Rapier gives 0.023 m with drag compensation.
    rapier = tmj.metrics("quadrotor", twinlab.run("quadrotor"))["rms_position_error"]
    mujoco = tmj.metrics("quadrotor", tmj.run("quadrotor"))["rms_position_error"]
    print(f"RMS position error: Rapier {rapier:.5f} m, MuJoCo {mujoco:.5f} m")
    assert abs(mujoco - rapier) <= crosscheck.QUADROTOR_RMS_RATIO * rapier


def test_the_vehicle_slip_limit_agrees_on_mujocos_elliptic_cone_and_not_on_its_pyramid():
    # A tyre at its friction limit: Rapier caps the tangential impulse at μ times the
    # normal one (a friction circle), as MuJoCo's elliptic cone, which the export asks for,
    # does; the pyramid holds only μN/√2 on its diagonals, and the limit falls ~10%.
    rapier, _ = crosscheck.vehicle_slip_limit("rapier")
    elliptic, _ = crosscheck.vehicle_slip_limit("mujoco")
    pyramid, _ = crosscheck.vehicle_slip_limit("mujoco", mujoco_options={"cone": "pyramidal"})
    print(f"slip limit: Rapier {rapier:.3f}, MuJoCo elliptic {elliptic:.3f}, pyramidal {pyramid:.3f} m/s")
    assert abs(elliptic - rapier) <= crosscheck.VEHICLE_SLIP_RATIO * rapier
    assert abs(pyramid - rapier) > crosscheck.VEHICLE_SLIP_RATIO * rapier


def test_controller_from_python_is_the_run_controller():
    # Feeding the controller the Rapier run's own states reproduces the run's inputs: the
    # controller is the one `run` drives the physics with (its saturation included).
    r = twinlab.run("cartpole", duration=2.0)
    ctrl = twinlab.controller("cartpole", duration=2.0)
    assert ctrl.period == pytest.approx(0.01) and ctrl.inputs == ["force"]
    X = np.column_stack([r.columns[f"physics.{s}"] for s in ctrl.states])
    u = np.array([ctrl.control(t, x)[0] for t, x in zip(r.time, X)])
    assert np.array_equal(u, r.columns["physics.force"])
    ctrl.reset()
    assert ctrl.control(0.0, X[0])[0] == r.columns["physics.force"][0]


def test_metrics_of_the_rapier_run_equal_the_run_summary():
    r = twinlab.run("quadrotor")
    m = tmj.metrics("quadrotor", r)
    assert m["rms_position_error"] == r.summary["metrics"]["rms_position_error"]
    assert m["rms_model_vs_physics"] == pytest.approx(r.summary["metrics"]["rms_model_vs_physics"], rel=1e-12)


def test_bad_input_names_what_is_wrong():
    with pytest.raises(ValueError, match="unknown robot `tricycle`"):
        twinlab.controller("tricycle")
    with pytest.raises(ValueError, match="unknown robot `tricycle`"):
        tmj.run("tricycle")
    ctrl = twinlab.controller("cartpole")
    with pytest.raises(ValueError, match=r"state: expected shape \(4,\)"):
        ctrl.control(0.0, [0.0, 0.1, 0.0])
    with pytest.raises(ValueError, match=r"state: expected shape \(4,\)"):
        ctrl._native.control(0.0, np.zeros(5))
    with pytest.raises(ValueError, match=r"links: expected shape \(0, 16\)"):
        ctrl._native.state(np.zeros((1, 16)), np.zeros((2, 2)))
    # The ideal omniwheel is an engine-side constraint: the export says so.
    with pytest.raises(ValueError, match="wheels = ideal"):
        tmj.run("ballbot", wheels="ideal")
    with pytest.raises(ValueError, match="duration"):
        twinlab.controller("cartpole", duration=-1.0)


def test_an_export_mujoco_refuses_is_a_value_error_naming_the_robot():
    ctrl = twinlab.controller("cartpole")

    class Broken:
        """The native drive with an export MuJoCo cannot read."""

        def __init__(self, native):
            self._n = native

        def mjcf(self):
            return "<mujoco><worldbody><body><joint type='hinge' axis='0 0 0'/></body></worldbody></mujoco>"

        def __getattr__(self, name):
            return getattr(self._n, name)

    ctrl._native = Broken(ctrl._native)
    with pytest.raises(ValueError, match="cartpole: MuJoCo refuses the export"):
        tmj.MujocoPlant(ctrl)


def test_crosscheck_writes_its_table_and_figures(tmp_path):
    status = crosscheck.main(["particle", "--out", str(tmp_path)])
    assert status == 0
    rows = (tmp_path / "crosscheck.csv").read_text().splitlines()
    assert rows[0] == "robot,quantity,unit,rapier,mujoco"
    assert rows[1].startswith("particle,")
    assert (tmp_path / "particle.svg").read_text().startswith("<svg")
    header = (tmp_path / "particle.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "rapier.position", "rapier.velocity"] and "mujoco.position" in header
    with pytest.raises(SystemExit):
        crosscheck.main(["tricycle"])
    assert math.isfinite(float(rows[1].split(",")[-1]))


def test_crosscheck_fails_when_a_gap_exceeds_its_bound(tmp_path, monkeypatch, capsys):
    # The CI stage relies on the exit status: with the quadrotor's bound set below the
    # engines' measured 0.4% difference, the cross-check must fail and say why.
    monkeypatch.setattr(crosscheck, "QUADROTOR_RMS_RATIO", 1e-6)
    assert crosscheck.main(["quadrotor", "--out", str(tmp_path)]) == 1
    assert "FAILED quadrotor: RMS position error" in capsys.readouterr().err
