"""The same controller on two engines: every robot's default scenario and headline study,
run on Rapier (``twinlab.run``) and on MuJoCo (``twinlab.mujoco.run``, the robot's MJCF
export under twinlab's own controller and stage).

    python -m twinlab.crosscheck <robot>|all [--out DIR] [--quick]

Per robot it prints, for every state signal, the largest gap between the engines beside the
largest gap between the analytic model and the Rapier physics, then the headline figure as
each engine gives it. It writes ``DIR/<robot>.csv`` (the default run on both engines and
the model), ``DIR/<robot>.svg`` (the robot's key signal on both engines and the model) and
``DIR/crosscheck.csv`` (every headline figure). ``--quick`` runs the CI-sized subset: the
cart-pole, the quadrotor and the vehicle, and the cart-pole's recoverable angle on a 2° grid.

It exits with status 1 when a bound of the cross-check fails: the cart-pole's angle gap from
0.2 rad above 1e-3 rad, the quadrotor's RMS position error on MuJoCo more than 20% away
from Rapier's, or the vehicle's slip limit (a contact at its friction limit) on MuJoCo more
than 5% away from Rapier's.
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

from . import lab
from . import mujoco as tmj
from ._controller import controller

ROBOTS = ("cartpole", "particle", "vehicle", "quadrotor", "ballbot")

# The signal each robot's figure shows.
KEY_SIGNAL = {
    "cartpole": "pole_angle",
    "particle": "position",
    "vehicle": "y",
    "quadrotor": "py",
    "ballbot": "lean_x",
}

# Bounds that fail the cross-check (exit status 1).
CARTPOLE_ANGLE_GAP = 1e-3  # rad, closed loop from 0.2 rad (first-order integration error ~4e-7)
QUADROTOR_RMS_RATIO = 0.20  # MuJoCo's RMS position error within 20% of Rapier's
# The vehicle's slip limit on MuJoCo within 5% of Rapier's: both engines hold a tyre's
# friction to a circle (measured 1.5% apart), where MuJoCo's pyramidal cone, which holds
# only μN/√2 on its diagonals, puts the limit 10% lower.
VEHICLE_SLIP_RATIO = 0.05


class Engines:
    """One scenario on both engines: ``rapier`` and ``mujoco`` dicts of the robot's states
    and inputs by name (plus ``model`` where ``twinlab.run`` runs one), and the times."""

    def __init__(self, robot, **keys):
        ctrl = controller(robot, **keys)
        self.robot, self.keys = robot, keys
        self.signals = ctrl.states + ctrl.inputs
        self.units = ctrl.units
        self.rapier_run = lab.run(robot, **keys)
        self.mujoco_run = tmj.run(robot, **keys)
        self.t = self.rapier_run.time
        self.rapier = {s: self.rapier_run.columns[f"physics.{s}"] for s in self.signals}
        self.mujoco = {s: self.mujoco_run.columns[f"mujoco.{s}"] for s in self.signals}
        self.model = {s: self.rapier_run.columns[f"model.{s}"] for s in self.signals if f"model.{s}" in self.rapier_run.columns}
        self.stopped = self.mujoco_run.summary["stopped"]

    def gap(self, signal, other="mujoco"):
        """The largest |Rapier − other| of a signal over the common times."""
        b = getattr(self, other).get(signal)
        if b is None:
            return math.nan
        n = min(len(self.rapier[signal]), len(b))
        return float(np.max(np.abs(self.rapier[signal][:n] - b[:n]))) if n else math.nan

    def metrics(self, engine):
        run = self.rapier_run if engine == "rapier" else self.mujoco_run
        return tmj.metrics(self.robot, run, **self.keys)


def engines_metrics(robot, **keys):
    """The robot's figures of merit of one scenario on both engines: ``(rapier, mujoco)``."""
    e = Engines(robot, **keys)
    return e.metrics("rapier"), e.metrics("mujoco"), e


def cartpole_recovers(engine, theta_deg, **keys):
    """Whether the LQR brings the cart-pole back from ``theta_deg`` in 10 s on ``engine``:
    the criterion of ``twinlab validate cartpole`` (at the end |θ| < 0.01 rad and |x| <
    0.05 m; never |θ| ≥ π/2 or |x| ≥ 4.8 m)."""
    keys = {"initial.theta": math.radians(theta_deg), "duration": 10.0, "controller": "lqr", **keys}
    if engine == "rapier":
        try:
            r = lab.run("cartpole", **keys)
        except ValueError:
            return False
        x, th = r.columns["physics.cart_position"], r.columns["physics.pole_angle"]
    else:
        r = tmj.run("cartpole", **keys)
        if r.summary["stopped"]:
            return False
        x, th = r.columns["mujoco.cart_position"], r.columns["mujoco.pole_angle"]
    return bool(abs(th[-1]) < 0.01 and abs(x[-1]) < 0.05 and np.max(np.abs(th)) < math.pi / 2 and np.max(np.abs(x)) < 4.8)


def recoverable_angle(engine, step_deg=1.0, resolution_deg=0.1, **keys):
    """The largest initial angle (°) recovered with every smaller one on a ``step_deg`` grid
    recovered too, refined by bisection to ``resolution_deg`` (``twinlab validate``'s)."""
    good, angle = 0.0, step_deg
    while angle <= 89.0 and cartpole_recovers(engine, angle, **keys):
        good, angle = angle, angle + step_deg
    lo, hi = good, angle
    while hi - lo > resolution_deg:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cartpole_recovers(engine, mid, **keys) else (lo, mid)
    return lo


def ballbot_recovers(engine, tilt, mujoco_options=None, **keys):
    """Whether the ballbot comes back from a lean of ``tilt`` rad towards +x in 6 s, no path
    and no push (``bench/ballbot_tilt_study.py``'s criterion: never past 1 rad, within 0.02
    rad at the end)."""
    keys = {"initial.lean_x": tilt, "initial.lean_y": 0.0, "push.time": -1.0, "path": [], "duration": 6.0, **keys}
    if engine == "rapier":
        try:
            r = lab.run("ballbot", **keys)
        except ValueError:
            return False
        prefix = "physics"
    else:
        r = tmj.run("ballbot", mujoco_options=mujoco_options, **keys)
        if r.summary["stopped"]:
            return False
        prefix = "mujoco"
    lx, ly = r.columns[f"{prefix}.lean_x"], r.columns[f"{prefix}.lean_y"]
    lean = np.hypot(lx, ly)
    return bool(np.max(lean) < 1.0 and lean[-1] < 0.02)


def vehicle_slip_limit(engine, phi=0.35, mujoco_options=None):
    """Where the kinematic model's curvature error passes 10% at steering ``phi``: the speed
    (m/s) by bisection between the grid's last passing and first failing speed (``twinlab
    validate vehicle``'s grid and six halvings), and the lateral acceleration it asks there
    over μg. ``mujoco_options`` set MuJoCo's ``<option>`` attributes (``{"cone": "pyramidal"}``)."""

    def error(speed):
        keys = {"speed": speed, "steer": phi}
        if engine == "rapier":
            m = tmj.metrics("vehicle", lab.run("vehicle", **keys), **keys)
        else:
            m = tmj.metrics("vehicle", tmj.run("vehicle", mujoco_options=mujoco_options, **keys), **keys)
        return m["curvature_error"], m["predicted_lateral_acceleration"]

    speeds = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
    errors = [error(v)[0] for v in speeds]
    passing = [v for v, e in zip(speeds, errors) if e <= 0.10]
    failing = [v for v, e in zip(speeds, errors) if e > 0.10]
    if not passing or not failing or max(passing) > min(failing):
        return math.nan, math.nan
    lo, hi = max(passing), min(failing)
    for _ in range(6):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if error(mid)[0] > 0.10 else (mid, hi)
    v = 0.5 * (lo + hi)
    scenario = lab.scenario("vehicle", speed=v, steer=phi)
    mu_g = scenario["friction"] * 9.81
    return v, error(v)[1] / mu_g


def headline(robot, quick=False):
    """The robot's headline figures on both engines: rows ``(quantity, unit, rapier,
    mujoco)``."""
    if robot == "cartpole":
        step = 2.0 if quick else 1.0
        resolution = 0.5 if quick else 0.1
        rows = [("recoverable angle, LQR, ±10 N", "°", recoverable_angle("rapier", step, resolution), recoverable_angle("mujoco", step, resolution))]
        if not quick:
            rows.append(
                ("recoverable angle, LQR, ±20 N", "°", recoverable_angle("rapier", step, resolution, force_limit=20.0), recoverable_angle("mujoco", step, resolution, force_limit=20.0))
            )
        return rows
    if robot == "quadrotor":
        rows = []
        for drag in (True, False):
            a, b, _ = engines_metrics("quadrotor", drag_compensation=drag)
            name = "figure-eight RMS position error" + (", drag compensation" if drag else ", no drag compensation")
            rows.append((name, "m", a["rms_position_error"], b["rms_position_error"]))
        return rows
    if robot == "vehicle":
        va, aa = vehicle_slip_limit("rapier")
        vb, ab = vehicle_slip_limit("mujoco")
        a, b, _ = engines_metrics("vehicle")
        return [
            ("speed where the no-slip model's curvature error passes 10%, φ = 0.35 rad", "m/s", va, vb),
            ("lateral acceleration asked there", "μg", aa, ab),
            ("default run's curvature error", "", a["curvature_error"], b["curvature_error"]),
        ]
    if robot == "ballbot":
        tilts = [round(0.05 + 0.025 * k, 3) for k in range(15)]

        def largest(engine, **keys):
            best = 0.0
            for tilt in tilts:
                if not ballbot_recovers(engine, tilt, **keys):
                    break
                best = tilt
            return best

        def time_to_fall(engine, mujoco_options=None):
            # Passive: the controller off, the wheels held by their speed loops at zero.
            keys = {"controller": "none", "initial.lean_x": 0.1, "initial.lean_y": 0.1, "push.time": -1.0, "path": [], "duration": 1.0}
            if engine == "rapier":
                r, prefix = lab.run("ballbot", **keys), "physics"
            else:
                r, prefix = tmj.run("ballbot", mujoco_options=mujoco_options, **keys), "mujoco"
            lean = np.hypot(r.columns[f"{prefix}.lean_x"], r.columns[f"{prefix}.lean_y"])
            return float(r.time[np.argmax(lean > 0.6)]) if np.any(lean > 0.6) else math.nan

        noslip = {"noslip_iterations": 30}

        def path_falls(mujoco_options):
            r = tmj.run("ballbot", mujoco_options=mujoco_options)
            lean = np.hypot(r.columns["mujoco.lean_x"], r.columns["mujoco.lean_y"])
            return float(r.time[np.argmax(lean > 0.5)]) if np.any(lean > 0.5) else math.nan

        return [
            ("passive fall from a (0.1, 0.1) rad lean: time to 0.6 rad", "s", time_to_fall("rapier"), time_to_fall("mujoco")),
            ("the same, MuJoCo with noslip_iterations = 30", "s", time_to_fall("rapier"), time_to_fall("mujoco", noslip)),
            ("recoverable tilt, jointed rollers (Rapier: barrel surfaces; the export: spheres)", "rad", largest("rapier"), largest("mujoco")),
            ("recoverable tilt, sphere rollers in both", "rad", largest("rapier", roller_shape="sphere"), largest("mujoco", roller_shape="sphere")),
            ("recoverable tilt, MuJoCo with noslip_iterations = 30", "rad", math.nan, largest("mujoco", mujoco_options=noslip)),
            ("default path with noslip_iterations = 30: time the lean passes 0.5 rad (n/a: never)", "s", math.nan, path_falls(noslip)),
            # The ideal omniwheel is a constraint inside Rapier; MJCF has no way to say it.
            ("recoverable tilt, ideal omniwheels (no MJCF export)", "rad", largest("rapier", wheels="ideal"), math.nan),
        ]
    if robot == "particle":
        a, b, _ = engines_metrics("particle")
        return [("largest position error against the closed form", "m", a["max_position_error_m"], b["max_position_error_m"])]
    raise ValueError(f"unknown robot `{robot}`; known robots: {', '.join(ROBOTS)}")


def write_csv(path, columns):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        names = list(columns)
        w.writerow(names)
        n = max(len(v) for v in columns.values())
        for i in range(n):
            w.writerow([f"{columns[c][i]:.9g}" if i < len(columns[c]) else "" for c in names])


def write_svg(path, title, t, lines, unit):
    """A line plot: ``lines`` is ``[(label, colour, values)]`` over times ``t``."""
    width, height, pad = 720, 360, 56
    values = np.concatenate([np.asarray(v[: len(t)], dtype=float) for _, _, v in lines])
    values = values[np.isfinite(values)]
    lo, hi = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
    if hi - lo < 1e-12:
        lo, hi = lo - 1.0, hi + 1.0
    t0, t1 = float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0

    def xy(ti, v):
        return pad + (ti - t0) / (t1 - t0) * (width - 2 * pad), height - pad - (v - lo) / (hi - lo) * (height - 2 * pad)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">']
    out.append(f'<rect width="{width}" height="{height}" fill="white"/>')
    out.append(f'<text x="{width / 2}" y="20" text-anchor="middle">{title}</text>')
    out.append(f'<rect x="{pad}" y="{pad}" width="{width - 2 * pad}" height="{height - 2 * pad}" fill="none" stroke="#888"/>')
    out.append(f'<text x="{pad}" y="{height - pad + 16}">{t0:g} s</text><text x="{width - pad}" y="{height - pad + 16}" text-anchor="end">{t1:g} s</text>')
    out.append(f'<text x="{pad - 4}" y="{pad + 4}" text-anchor="end">{hi:.3g}</text><text x="{pad - 4}" y="{height - pad}" text-anchor="end">{lo:.3g}</text>')
    out.append(f'<text x="12" y="{height / 2}" transform="rotate(-90 12 {height / 2})" text-anchor="middle">{unit}</text>')
    for k, (label, colour, v) in enumerate(lines):
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in (xy(ti, vi) for ti, vi in zip(t, v)) if math.isfinite(y))
        dash = ' stroke-dasharray="6 4"' if k == 1 else ""
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.5"{dash} points="{pts}"/>')
        out.append(f'<text x="{pad + 8 + 150 * k}" y="{pad + 16}" fill="{colour}">{label}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def crosscheck(robot, out, quick=False):
    """Runs the robot's cross-check (module docs); returns ``(rows, failures)``."""
    e = Engines(robot)
    print(f"\n## {robot}: default scenario, {len(e.t)} control ticks" + (f" (MuJoCo stopped at {e.stopped})" if e.stopped else ""))
    print("| signal | unit | largest Rapier − MuJoCo | largest model − Rapier |")
    print("|---|---|---|---|")
    for s in e.signals:
        print(f"| {s} | {e.units.get(s, '')} | {e.gap(s):.3e} | {e.gap(s, 'model'):.3e} |")
    columns = {"t": e.t}
    for name, d in (("rapier", e.rapier), ("mujoco", e.mujoco), ("model", e.model)):
        columns.update({f"{name}.{s}": v for s, v in d.items()})
    write_csv(os.path.join(out, f"{robot}.csv"), columns)
    key = KEY_SIGNAL[robot]
    lines = [("Rapier", "#1f5fbf", e.rapier[key]), ("MuJoCo", "#d2691e", e.mujoco[key])]
    if key in e.model:
        lines.append(("model", "#2e8b57", e.model[key]))
    write_svg(os.path.join(out, f"{robot}.svg"), f"{robot}: {key}, default scenario, twinlab's controller on two engines", e.t, lines, e.units.get(key, ""))
    rows = [(robot, q, unit, a, b) for q, unit, a, b in headline(robot, quick)]
    print(f"\n| {robot}: headline | Rapier | MuJoCo |\n|---|---|---|")
    cell = lambda v: "n/a" if math.isnan(v) else f"{v:.4g}"  # noqa: E731
    for _, q, unit, a, b in rows:
        print(f"| {q}" + (f" ({unit})" if unit else "") + f" | {cell(a)} | {cell(b)} |")
    failures = []
    if robot == "cartpole":
        gap = e.gap("pole_angle")
        rows.append((robot, "largest pole-angle gap between the engines, LQR from 0.2 rad", "rad", gap, gap))
        if not gap < CARTPOLE_ANGLE_GAP:
            failures.append(f"cartpole: the engines' pole angles differ by {gap:.3e} rad, bound {CARTPOLE_ANGLE_GAP:g}")
    if robot == "quadrotor":
        a, b = rows[0][3], rows[0][4]
        if not abs(b - a) <= QUADROTOR_RMS_RATIO * a:
            failures.append(f"quadrotor: RMS position error {b:.4f} m on MuJoCo against {a:.4f} m on Rapier, beyond ±{QUADROTOR_RMS_RATIO:.0%}")
    if robot == "vehicle":
        a, b = rows[0][3], rows[0][4]
        if not abs(b - a) <= VEHICLE_SLIP_RATIO * a:
            failures.append(f"vehicle: slip limit {b:.3f} m/s on MuJoCo against {a:.3f} m/s on Rapier, beyond ±{VEHICLE_SLIP_RATIO:.0%}")
    return rows, failures


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m twinlab.crosscheck", description=__doc__.splitlines()[0])
    p.add_argument("robot", help=f"one of {', '.join(ROBOTS)}, or all")
    p.add_argument("--out", default="crosscheck", help="output directory (default: crosscheck)")
    p.add_argument("--quick", action="store_true", help="the CI-sized subset: cart-pole, quadrotor and vehicle, coarse studies")
    a = p.parse_args(argv)
    if a.robot == "all":
        robots = ("cartpole", "quadrotor", "vehicle") if a.quick else ROBOTS
    elif a.robot in ROBOTS:
        robots = (a.robot,)
    else:
        p.error(f"robot: unknown robot `{a.robot}`; known robots: {', '.join(ROBOTS)}, all")
    try:
        os.makedirs(a.out, exist_ok=True)
    except OSError as e:
        p.exit(2, f"crosscheck: error: --out {a.out}: {e.strerror or e}\n")
    all_rows, failures = [], []
    for robot in robots:
        rows, fails = crosscheck(robot, a.out, a.quick)
        all_rows += rows
        failures += fails
    with open(os.path.join(a.out, "crosscheck.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robot", "quantity", "unit", "rapier", "mujoco"])
        for robot, q, unit, x, y in all_rows:
            w.writerow([robot, q, unit, f"{x:.6g}", f"{y:.6g}"])
    print(f"\ncrosscheck: wrote {a.out}/crosscheck.csv and one CSV and SVG per robot")
    for f in failures:
        print(f"FAILED {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
