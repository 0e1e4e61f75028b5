#!/usr/bin/env python3
"""Which constant yaw gear makes the quadrotor's MJCF export fly its yaw as twinlab's physics:
the secant κ(f₀) = τ(f₀)/f₀ or the tangent dτ/df at the hover thrust f₀ = m g / 4.

    python bench/peers/yaw_gear.py [path/to/twinlab] [--yaw-rate 1.0] [--duration 2]

twinlab's physics applies each rotor's drag torque τ(f) = κ(f) f, a curve; a MuJoCo site
actuator has one constant gear from thrust to torque. Around hover the four ±τ(f₀) cancel,
and a yaw torque comes from thrust differences δf, which the curve turns into torque at its
slope dτ/df, not at τ/f.

The script flies the cascade in twinlab (`twinlab run quadrotor`, hover mission, a start
spinning at `--yaw-rate` about z, no sensor noise, one row per control period), then replays
its rotor commands open loop in MuJoCo on the export, through the same motors and battery
as twinlab's powertrain, once with each gear (the export's actuators rewritten), from the
same state, with the free joint's angular damping
set to the sidecar's rotor-drag rate damping B (`rotor.torque_b`, which twinlab's physics
applies). It prints the yaw-rate error of each against twinlab's physics.

Needs `mujoco` and `numpy` (pip install mujoco numpy). Not part of the test suite.
"""

import argparse
import csv
import pathlib
import re
import subprocess
import sys
import tempfile
import tomllib

import mujoco
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rotor_curves():
    """The sidecar's thrust and drag-torque polynomials of the command u: f(u), τ(u)."""
    with open(ROOT / "assets" / "quadrotor.toml", "rb") as f:
        cfg = tomllib.load(f)
    return cfg["rotor"]["thrust"], cfg["rotor"]["torque"], cfg["drag"]["torque_b"]


def gears(f0):
    """Secant τ(f₀)/f₀ and tangent dτ/df at f₀, from the polynomials (eqs. 3-5)."""
    (a, b, c), (ta, tb, tc), _ = rotor_curves()
    u = (-b + np.sqrt(b * b - 4 * a * (c - f0))) / (2 * a)
    tau = ta * u * u + tb * u + tc
    slope = (2 * ta * u + tb) / (2 * a * u + b)
    return float(tau / f0), float(slope)


def fly_twinlab(twinlab, yaw_rate, duration, out):
    csv_path = pathlib.Path(out) / "quad.csv"
    subprocess.run(
        [twinlab, "run", "quadrotor", "--duration", str(duration),
         "--set", "mission=hover", "--set", "sensor_noise=false",
         "--set", "record_period=0.005",
         "--set", f"initial.body_rates=[0.0, 0.0, {yaw_rate}]",
         "--out", str(pathlib.Path(out) / "quad.rrd"), "--csv", str(csv_path)],
        check=True, capture_output=True,
    )
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    col = lambda name: np.array([float(r[name]) for r in rows])
    return {k: col(f"physics.{k}") for k in
            ["px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
             "thrust_1", "thrust_2", "thrust_3", "thrust_4"]} | {"t": col("t")}


def powertrain():
    """The sidecar's motor time constant and battery (eqs. 6, 65)."""
    with open(ROOT / "assets" / "quadrotor.toml", "rb") as f:
        cfg = tomllib.load(f)
    return cfg["motor"]["time_constant"], cfg["battery"]


def replay(xml, flown, gear, f0):
    """MuJoCo on the export with yaw gear ±`gear`, fed the thrusts twinlab's rotors
    produce from the cascade's recorded commands: each command held over its control
    period (zero-order hold, as in twinlab), through the first-order motors (eq. 6, exact
    per step, from hover) and the battery's thrust ratio and drain (eq. 65), as twinlab's
    powertrain does. Returns MuJoCo's body yaw rate at the recorded times."""
    xml = re.sub(r'gear="0\.0 0\.0 1\.0 0\.0 0\.0 (-?)[0-9.e-]+"',
                 lambda m: f'gear="0 0 1 0 0 {m.group(1)}{float(gear)!r}"', xml)
    model = mujoco.MjModel.from_xml_string(xml)
    model.dof_damping[3:6] = rotor_curves()[2]
    data = mujoco.MjData(model)
    data.qpos[:7] = [flown[k][0] for k in ["px", "py", "pz", "qw", "qx", "qy", "qz"]]
    data.qvel[:3] = [flown[k][0] for k in ["vx", "vy", "vz"]]
    data.qvel[3:6] = [flown[k][0] for k in ["wx", "wy", "wz"]]
    t = flown["t"]
    commands = np.stack([flown[f"thrust_{i}"] for i in range(1, 5)], axis=1)
    dt = model.opt.timestep
    alpha, battery = powertrain()
    k = 1.0 - np.exp(-dt / alpha)
    motors = np.full(4, f0)
    voltage = battery["full_voltage"]
    out = [data.qvel[5]]
    steps_per_row = round((t[1] - t[0]) / dt)
    for row in range(len(t) - 1):
        for _ in range(steps_per_row):
            motors += (commands[row] - motors) * k
            ratio = max(battery["ratio"][0] * voltage + battery["ratio"][1], 1e-3)
            produced = motors / ratio
            voltage -= battery["drain"] * produced.sum() * dt
            data.ctrl[:] = produced
            mujoco.mj_step(model, data)
        out.append(data.qvel[5])
    return np.array(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("twinlab", nargs="?", default=str(ROOT / "target/release/twinlab"))
    parser.add_argument("--yaw-rate", type=float, default=1.0)
    parser.add_argument("--duration", type=float, default=2.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        flown = fly_twinlab(args.twinlab, args.yaw_rate, args.duration, tmp)
        xml = subprocess.run([args.twinlab, "export", "mjcf", "quadrotor"],
                             check=True, capture_output=True, text=True).stdout
    model = mujoco.MjModel.from_xml_string(xml)
    mass = float(model.body_mass.sum())
    f0 = mass * 9.81 / 4
    secant, tangent = gears(f0)
    exported = float(re.search(r'gear="0\.0 0\.0 1\.0 0\.0 0\.0 -?([0-9.e-]+)"', xml).group(1))
    print(f"hover thrust {f0:.4f} N per rotor; secant tau/f = {secant:.6f} m, "
          f"tangent dtau/df = {tangent:.6f} m; the export's gear is {exported:.6f} m")
    print(f"yaw rate from {args.yaw_rate} rad/s, {args.duration} s under the cascade "
          f"(twinlab physics), thrusts replayed open loop in MuJoCo:")
    print("| gear | value (m) | RMS yaw-rate error (rad/s) | largest (rad/s) | yaw-rate at the end, MuJoCo / twinlab |")
    print("|---|---|---|---|---|")
    wz = flown["wz"]
    for name, g in [("secant τ/f", secant), ("tangent dτ/df", tangent)]:
        mj = replay(xml, flown, g, f0)
        err = mj - wz
        print(f"| {name} | {g:.6f} | {np.sqrt(np.mean(err ** 2)):.2e} | {np.abs(err).max():.2e} "
              f"| {mj[-1]:.4f} / {wz[-1]:.4f} |")


if __name__ == "__main__":
    sys.exit(main())
