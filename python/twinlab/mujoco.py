"""twinlab's own controllers on a second engine: MuJoCo.

:func:`run` loads ``twinlab export mjcf <robot>`` into MuJoCo (``pip install
"twinlab[mujoco]"``) and drives it with the controller ``twinlab run`` uses, through the
robot's own stage between input and engine (motors, speed loops, servos, rotor drag, a
scheduled push), all from :func:`twinlab.controller`. The loop is the twin's: every control
period the controller reads the state and its input, saturated, is held (zero-order hold);
every physics step the stage turns the held input and MuJoCo's readings into the actuator
controls and external wrenches, which MuJoCo holds over the step's substeps. The run starts
where the physics plant starts (every link's pose and velocity, every joint's position and
velocity), and returns the same columns as :func:`twinlab.run`, named ``mujoco.<signal>``.

The mapping from MuJoCo to the robot's state is the robot's own (written in Rust beside the
physics plant, shared with it): this module only reads MuJoCo's bodies and joints by their
URDF names.
"""

import json

import numpy as np

from . import _twinlab
from ._controller import Controller
from ._scenario import overrides_json
from .lab import Run

__all__ = ["MujocoPlant", "run", "metrics"]


def _import_mujoco():
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - mujoco is an extra
        raise ImportError('twinlab.mujoco needs MuJoCo: pip install "twinlab[mujoco]"') from e
    return mujoco


class MujocoPlant:
    """``robot``'s MJCF export in MuJoCo, at the physics plant's start, read and driven
    through the robot's stage."""

    def __init__(self, ctrl, options=None):
        mj = _import_mujoco()
        self._mj = mj
        self.controller = ctrl
        native = ctrl._native
        xml = native.mjcf()
        try:
            self.model = mj.MjModel.from_xml_string(xml)
        except ValueError as e:
            raise ValueError(f"{ctrl.robot}: MuJoCo refuses the export: {e}") from None
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"mujoco_options: expected a dict of MuJoCo <option> attributes, got {options!r}")
        # The export's step is the physics step over its substeps; a timestep of one's own
        # must divide the physics step, so that the engine still covers it exactly.
        self._per_step = ctrl.substeps
        for name, value in (options or {}).items():
            if name == "timestep":
                self._per_step = self._steps_per_physics_step(value)
            self._set_option(name, value)
        self.data = mj.MjData(self.model)
        self._body = [self._id(mj.mjtObj.mjOBJ_BODY, name, "link") for name in native.links]
        joint_ids = [self._id(mj.mjtObj.mjOBJ_JOINT, name, "joint") for name in native.joints]
        self._qadr = np.array([self.model.jnt_qposadr[j] for j in joint_ids], dtype=int)
        self._vadr = np.array([self.model.jnt_dofadr[j] for j in joint_ids], dtype=int)
        self._links = np.zeros((len(self._body), 16))
        self._velocity = np.zeros(6)
        self._set_start(*native.start())

    def _steps_per_physics_step(self, timestep):
        """MuJoCo steps per physics step of ``timestep``, or a ``ValueError`` naming the
        option and its range."""
        dt = self.controller.dt
        what = f"mujoco option `timestep` = {timestep!r}: expected a step that divides the physics step {dt:g} s (0 < timestep <= {dt:g}, a whole number of them per physics step)"
        if isinstance(timestep, bool) or not isinstance(timestep, (int, float, np.floating)):
            raise ValueError(what)
        timestep = float(timestep)
        if not (np.isfinite(timestep) and 0 < timestep <= dt * (1 + 1e-9)):
            raise ValueError(what)
        n = round(dt / timestep)
        if abs(n * timestep - dt) > 1e-9 * dt:
            raise ValueError(what)
        return n

    def _set_option(self, name, value):
        """Sets MuJoCo's ``<option>`` attribute ``name`` (``cone="elliptic"``,
        ``impratio=10``, ``noslip_iterations=30``, ``integrator="implicitfast"`` …)."""
        mj, opt = self._mj, self.model.opt
        if not hasattr(opt, name) or name.startswith("_"):
            raise ValueError(f"mujoco option `{name}`: MuJoCo's <option> has no such attribute")
        enums = {"cone": mj.mjtCone, "integrator": mj.mjtIntegrator, "jacobian": mj.mjtJacobian, "solver": mj.mjtSolver}
        if name in enums and isinstance(value, str):
            members = {k.split("_", 1)[1].lower(): v for k, v in enums[name].__members__.items()}
            if value.lower() not in members:
                raise ValueError(f"mujoco option `{name}` = {value!r}: expected one of {', '.join(sorted(members))}")
            value = members[value.lower()]
        try:
            setattr(opt, name, value)
        except (TypeError, ValueError) as e:
            raise ValueError(f"mujoco option `{name}` = {value!r}: {e}") from None

    def _id(self, kind, name, what):
        i = self._mj.mj_name2id(self.model, kind, name)
        if i < 0:
            raise ValueError(f"{self.controller.robot}: the export has no {what} `{name}`")
        return i

    def _set_start(self, links, joints):
        mj, m, d = self._mj, self.model, self.data
        by_link = {name: rest for name, *rest in links}
        by_joint = {name: (q, v) for name, q, v in joints}
        for j in range(m.njnt):
            name = mj.mj_id2name(m, mj.mjtObj.mjOBJ_JOINT, j)
            qa, va = m.jnt_qposadr[j], m.jnt_dofadr[j]
            if m.jnt_type[j] == mj.mjtJoint.mjJNT_FREE:
                body = mj.mj_id2name(m, mj.mjtObj.mjOBJ_BODY, m.jnt_bodyid[j])
                if body not in by_link:
                    raise ValueError(f"{self.controller.robot}: the physics has no link `{body}` for MuJoCo's free joint")
                p, q, com, v, w = (np.asarray(a, dtype=float) for a in by_link[body])
                d.qpos[qa : qa + 3] = p
                d.qpos[qa + 3 : qa + 7] = q
                # MuJoCo's free joint: the frame origin's velocity (world), the angular
                # velocity in the body frame.
                rot = np.zeros(9)
                mj.mju_quat2Mat(rot, q)
                rot = rot.reshape(3, 3)
                d.qvel[va : va + 3] = v - np.cross(w, com - p)
                d.qvel[va + 3 : va + 6] = rot.T @ w
            elif name in by_joint:
                d.qpos[qa], d.qvel[va] = by_joint[name]
        mj.mj_forward(m, d)

    def readings(self):
        """The stage's readings now: links ``(n, 16)`` and joints ``(m, 2)``."""
        mj, m, d = self._mj, self.model, self.data
        out = self._links
        for k, b in enumerate(self._body):
            mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_BODY, b, self._velocity, 0)
            out[k, 0:3] = d.xpos[b]
            out[k, 3:7] = d.xquat[b]
            out[k, 7:10] = d.xipos[b]
            out[k, 10:13] = self._velocity[3:6]
            out[k, 13:16] = self._velocity[0:3]
        joints = np.column_stack([d.qpos[self._qadr], d.qvel[self._vadr]]) if len(self._qadr) else np.zeros((0, 2))
        return out, joints

    def state(self):
        """The robot's state vector, as the controller reads it."""
        return self.controller._native.state(*self.readings())

    def step(self, t):
        """One physics step from time ``t``: the stage's commands, held over the substeps."""
        mj, m, d = self._mj, self.model, self.data
        mj.mj_step1(m, d)
        controls, wrenches = self.controller._native.step(float(t), *self.readings())
        d.ctrl[:] = controls
        d.xfrc_applied[:] = 0.0
        d.qfrc_applied[:] = 0.0
        for link, at_subtree, force, torque in wrenches:
            b = self._id(mj.mjtObj.mjOBJ_BODY, link, "link")
            if at_subtree:
                mj.mj_applyFT(m, d, np.asarray(force), np.asarray(torque), d.subtree_com[b].copy(), b, d.qfrc_applied)
            else:
                d.xfrc_applied[b, 0:3] = force
                d.xfrc_applied[b, 3:6] = torque
        mj.mj_step2(m, d)
        for _ in range(self._per_step - 1):
            mj.mj_step(m, d)


def run(robot, scenario=None, mujoco_options=None, **keys):
    """Runs ``robot``'s scenario on MuJoCo under twinlab's controller (module docs);
    ``mujoco_options`` sets attributes of MuJoCo's ``<option>`` on the loaded export (a dict:
    ``{"cone": "elliptic", "impratio": 10}``).

    Returns a :class:`twinlab.Run` with columns ``t`` and ``mujoco.<state>``,
    ``mujoco.<input>`` at every control tick, like :func:`twinlab.run`'s ``physics.*``; its
    ``summary`` holds the robot, the scenario and, if the run stopped early, why.
    """
    ctrl = Controller(robot, scenario, **keys)
    plant = MujocoPlant(ctrl, mujoco_options)
    per_control = max(1, int(round(ctrl.period / ctrl.dt)))
    ticks = int(round(ctrl.duration / ctrl.period))
    xs, us, ts = [], [], []
    stopped = None
    native = ctrl._native
    for tick in range(ticks + 1):
        t = tick * ctrl.period
        fault = native.fault()
        if fault is not None:
            stopped = f"t = {t:.4f} s: {fault}"
            break
        x = plant.state()
        if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > 1e6:
            stopped = f"t = {t:.4f} s: the state diverged"
            break
        u = ctrl.control(t, x)
        ts.append(t)
        xs.append(x)
        us.append(u)
        if tick == ticks:
            break
        for k in range(per_control):
            plant.step(t + k * ctrl.dt)
    columns = {"t": np.array(ts)}
    X = np.array(xs).reshape(len(ts), len(ctrl.states))
    U = np.array(us).reshape(len(ts), len(ctrl.inputs))
    for i, name in enumerate(ctrl.states):
        columns[f"mujoco.{name}"] = X[:, i]
    for i, name in enumerate(ctrl.inputs):
        columns[f"mujoco.{name}"] = U[:, i]
    summary = {"robot": robot, "engine": f"MuJoCo {plant._mj.__version__}", "mujoco_options": dict(mujoco_options or {}), "stopped": stopped}
    summary["scenario"] = json.loads(_twinlab.check_scenario(robot, overrides_json(scenario, keys)))
    return Run(columns, summary, f"{robot} on MuJoCo: {len(ts)} ticks" + (f", stopped at {stopped}" if stopped else ""))


def metrics(robot, result, scenario=None, **keys):
    """The robot's figures of merit (``twinlab sweep``'s columns, computed by the robot's
    own code) of a :class:`twinlab.Run` from :func:`run` (its ``mujoco.*`` columns) or from
    :func:`twinlab.run` (its ``physics.*``), as a dict."""
    native = _twinlab.NativeDrive(robot, overrides_json(scenario, keys))
    ctrl_states = [n for n, _ in native.states]
    ctrl_inputs = [n for n, _ in native.inputs]
    prefix = "mujoco" if f"mujoco.{ctrl_states[0]}" in result.columns else "physics"
    missing = [n for n in ctrl_states + ctrl_inputs if f"{prefix}.{n}" not in result.columns]
    if missing:
        other = getattr(result, "summary", {}).get("robot")
        raise ValueError(
            f"metrics: the run has no column `{prefix}.{missing[0]}` of {robot}'s signals"
            + (f"; it is a run of {other}" if other and other != robot else "")
        )
    X = np.column_stack([result.columns[f"{prefix}.{n}"] for n in ctrl_states])
    U = np.column_stack([result.columns[f"{prefix}.{n}"] for n in ctrl_inputs])
    pairs = _twinlab.metrics(robot, overrides_json(scenario, keys), list(map(float, result.time)), X, U)
    return dict(pairs)
