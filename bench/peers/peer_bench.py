#!/usr/bin/env python3
"""twinlab against MuJoCo on the same robots, timed alternately in one run.

    python bench/peers/peer_bench.py [--twinlab path/to/twinlab] [--baseline other/twinlab]
                                     [--rounds 3] [--only ballbot,vehicle] [--json]

For every robot, each round times `twinlab bench <robot> --no-recorded-run --json` (the closed
loop: physics, controller and twin bookkeeping, single thread) and then MuJoCo stepping the
same robot for the same simulated time through its C loop (`mj_step(model, data, nstep)`:
physics only, zero input, default solver). The robots come
from the project's files: the cart-pole's URDF as MuJoCo's own importer reads it, and every
robot as `twinlab export mjcf <robot>` writes it. The table gives the median of the rounds;
the ratio is twinlab's closed loop over MuJoCo's physics (above 1: twinlab is faster).
Each engine steps at the step it integrates: an export's timestep is twinlab's
`dt / substeps`, so MuJoCo takes `substeps` steps per twinlab physics step, and the ratio is
of real-time factors (the same simulated time). With `--baseline`, a second twinlab binary
(for example the build against the patched Rapier, bench/rapier-patch/build.sh) is timed in
the same rounds, and the table gets its closed loop and its ratio as two more columns.

Needs `mujoco` and `numpy` (pip install mujoco numpy). Not part of the test suite.
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco

ROOT = pathlib.Path(__file__).resolve().parents[2]

# (label, twinlab robot, MuJoCo model: "export" or an asset loaded as it is)
CASES = [
    ("cartpole (URDF as is)", "cartpole", "assets/cartpole.urdf"),
    ("cartpole (export)", "cartpole", "export"),
    ("particle (export)", "particle", "export"),
    ("quadrotor (export)", "quadrotor", "export"),
    ("vehicle (export)", "vehicle", "export"),
    ("ballbot (export)", "ballbot", "export"),
]

# Simulated seconds per timing: long enough that process start-up and loading are a few
# percent of the wall time at most, short enough for the table to take minutes.
DURATION = {"cartpole": 60.0, "particle": 60.0, "quadrotor": 60.0, "vehicle": 20.0, "ballbot": 20.0}


def twinlab_bench(twinlab, robot, duration):
    """One `twinlab bench` run: (closed-loop steps/s, engine-alone steps/s, steps, dt), the
    steps being twinlab's physics steps (each of `substeps` solver substeps)."""
    out = subprocess.run(
        [twinlab, "bench", robot, "--duration", str(duration), "--no-recorded-run", "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    b = json.loads(out)
    dt = b["simulated"] / b["physics_steps"]
    return b["steps_per_second"], 1e6 / b["physics_us_per_step"], b["physics_steps"], dt


def mujoco_rate(model, simulated):
    """MuJoCo's real-time factor (simulated seconds per wall second) and steps per second
    over `simulated` seconds from the model's start, at the model's own step."""
    steps = max(1, round(simulated / model.opt.timestep))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    started = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    wall = time.perf_counter() - started
    return simulated / wall, steps / wall


def load(twinlab, robot, source, tmp):
    if source == "export":
        path = pathlib.Path(tmp) / f"{robot}.xml"
        subprocess.run([twinlab, "export", "mjcf", robot, "--out", str(path)], check=True)
    else:
        path = ROOT / source
    return mujoco.MjModel.from_xml_path(str(path))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twinlab", default=str(ROOT / "target" / "release" / "twinlab"))
    parser.add_argument("--baseline", help="a second twinlab binary, timed in the same rounds")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--only", help="comma-separated robots (default: all)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    only = set(args.only.split(",")) if args.only else None
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, robot, source in CASES:
            if only and robot not in only:
                continue
            model = load(args.twinlab, robot, source, tmp)
            closed, engine, mj, mj_steps, baseline = [], [], [], [], []
            for _ in range(args.rounds):
                if args.baseline:
                    baseline.append(twinlab_bench(args.baseline, robot, DURATION[robot])[0])
                c, e, steps, dt = twinlab_bench(args.twinlab, robot, DURATION[robot])
                if source != "export":
                    # The URDF importer knows no step: give it twinlab's.
                    model.opt.timestep = dt
                closed.append(c * dt)
                engine.append(e)
                rtf, rate = mujoco_rate(model, steps * dt)
                mj.append(rtf)
                mj_steps.append(rate)
            row = {
                "robot": label,
                "dt": dt,
                "mujoco_dt": model.opt.timestep,
                "twinlab_closed_loop": statistics.median(closed) / dt,
                "twinlab_engine": statistics.median(engine),
                "mujoco": statistics.median(mj_steps),
                "bodies": model.nbody - 1,
                "dofs": model.nv,
            }
            # The ratio of real-time factors: the same simulated time, each engine at the
            # step it integrates (an export's is twinlab's dt / substeps).
            row["ratio"] = statistics.median(closed) / statistics.median(mj)
            if baseline:
                row["baseline_closed_loop"] = statistics.median(baseline)
                row["baseline_ratio"] = statistics.median(baseline) * dt / statistics.median(mj)
            rows.append(row)
            print(f"  {label}: done", file=sys.stderr)
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"median of {args.rounds} alternating rounds, single thread; steps/s at each engine's step;"
          " ratio = twinlab's real-time factor over MuJoCo's")
    extra = " baseline closed loop | baseline ratio |" if args.baseline else ""
    print(f"| robot | twinlab dt / MuJoCo step (ms) | bodies / dofs | twinlab closed loop | twinlab engine alone | MuJoCo | ratio |{extra}")
    print("|---|---|---|---|---|---|---|" + ("---|---|" if args.baseline else ""))
    for r in rows:
        line = (
            f"| {r['robot']} | {1e3 * r['dt']:g} / {1e3 * r['mujoco_dt']:g} | {r['bodies']} / {r['dofs']} | {r['twinlab_closed_loop']:,.0f} "
            f"| {r['twinlab_engine']:,.0f} | {r['mujoco']:,.0f} | {r['ratio']:.2f}× |"
        )
        if "baseline_ratio" in r:
            line += f" {r['baseline_closed_loop']:,.0f} | {r['baseline_ratio']:.2f}× |"
        print(line)

if __name__ == "__main__":
    main()
