#!/usr/bin/env python3
"""Loads every robot that `twinlab export mjcf` writes in MuJoCo and checks, body by body,
that MuJoCo's compiled masses and principal moments of inertia are those of the URDF,
read here on its own with xml.etree and numpy; then steps each model for one second with
zero input and checks that its state stays finite and that the robots standing on the floor
(vehicle, ballbot) are held there by their contacts.

    python bench/peers/check_mjcf.py [path/to/twinlab]

Needs `mujoco` and `numpy` (pip install mujoco numpy). Exits 1 on any mismatch.
"""

import math
import pathlib
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Robots that stand on the floor: (body, height of its frame when its spheres rest on z = 0);
# after one second with zero input the contacts must hold it there within 1 mm.
RESTING = {"vehicle": ("chassis", 0.05), "ballbot": ("ball", 0.11)}
ROBOTS = {
    "cartpole": "cartpole.urdf",
    "particle": "particle.urdf",
    "quadrotor": "quadrotor.urdf",
    "vehicle": "vehicle.urdf",
    "ballbot": "ballbot.urdf",
}


def rpy_matrix(r, p, y):
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def urdf_inertials(path):
    """{link: (mass, principal moments sorted)} of the links with mass."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = float(inertial.find("mass").get("value"))
        if mass == 0.0:
            continue
        i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        tensor = np.array(
            [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
        )
        origin = inertial.find("origin")
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()] if origin is not None else [0, 0, 0]
        r = rpy_matrix(*rpy)
        out[link.get("name")] = (mass, np.sort(np.linalg.eigvalsh(r @ tensor @ r.T)))
    return out


def main():
    twinlab = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "twinlab")
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        for robot, urdf in ROBOTS.items():
            xml = pathlib.Path(tmp) / f"{robot}.xml"
            subprocess.run([twinlab, "export", "mjcf", robot, "--out", str(xml)], check=True)
            model = mujoco.MjModel.from_xml_path(str(xml))
            data = mujoco.MjData(model)
            worst_mass = worst_inertia = 0.0
            for link, (mass, moments) in urdf_inertials(ROOT / "assets" / urdf).items():
                body = model.body(link)
                worst_mass = max(worst_mass, abs(body.mass[0] - mass) / mass)
                mj = np.sort(body.inertia)
                worst_inertia = max(worst_inertia, np.max(np.abs(mj - moments)) / np.max(moments))
            mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))
            finite = bool(np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)))
            resting = ""
            rests = True
            if robot in RESTING:
                body, height = RESTING[robot]
                sink = height - data.body(body).xpos[2]
                rests = abs(sink) < 1e-3
                resting = f"  {body} {1e3 * sink:+.2f} mm from resting"
            ok = worst_mass < 1e-12 and worst_inertia < 1e-9 and finite and rests
            failures += not ok
            print(
                f"{robot:10s} bodies {model.nbody - 1:3d}  joints {model.njnt:2d}  actuators {model.nu}  "
                f"mass gap {worst_mass:.1e}  inertia gap {worst_inertia:.1e}  1 s finite {finite}{resting}  "
                f"{'ok' if ok else 'MISMATCH'}"
            )
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
