"""Gymnasium environments on any twinlab robot's plant."""

import os

import gymnasium as gym

import numpy as np
from gymnasium import spaces

from . import _twinlab
from ._scenario import overrides_json
from ._spec import EnvSpec

__all__ = ["TwinlabEnv", "ENV_IDS", "register_envs"]

#: Gymnasium ids, one per robot (``gymnasium.make("twinlab/CartPole-v0", plant="model")``).
ENV_IDS = {
    "cartpole": "twinlab/CartPole-v0",
    "particle": "twinlab/Particle-v0",
    "vehicle": "twinlab/Vehicle-v0",
    "quadrotor": "twinlab/Quadrotor-v0",
    "ballbot": "twinlab/Ballbot-v0",
}


def _check_seed(seed):
    if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0 or seed >= 2**64):
        raise ValueError(f"seed: expected None or an integer in [0, 2**64), got {seed!r}")
    return None if seed is None else int(seed)


class TwinlabEnv(gym.Env):
    """One plant of a twinlab robot: ``physics`` (the Rapier multibody), a model's name
    (``model``: the textbook's analytic model) or ``linear`` (its linearisation).

    - The observation is the controller's state vector (``state_names``, ``state_units``).
    - The action is the plant's input vector, held for one control period
      (``input_names``, ``input_units``); the action space comes from the input limits.
    - The reward is minus the LQR stage cost of the state reached and the action held, with
      the weights ``spec.q``, ``spec.r`` about ``spec.x_ref``, ``spec.u_ref``.
    - ``terminated`` when a bound of ``spec.bounds`` is crossed or the plant diverges or
      faults (``info["reason"]`` says which); ``truncated`` at the scenario's duration.
    - ``reset(seed=…)`` starts from the scenario's initial state; with
      ``options={"random": True}`` (or ``random_reset=True``) from a state drawn from
      ``spec.reset_ranges`` with the environment's seeded generator.

    ``action`` picks the action level: ``plant`` (the plant's own input) or one of
    ``spec_info.actions`` (the quadrotor's ``rates``: collective thrust and body rates,
    through the project's body-rate LQR and mixer).

    ``render_mode="rerun"`` records every reset and step to the Rerun file ``rrd``
    (default ``<robot>_<plant>.rrd``): the robot in 3D, the state, the action and the
    reward over time, episode after episode; ``close()`` finishes it.

    Scenario keys are keyword arguments (``initial__theta=0.3``) or a dict
    (``scenario={"initial.theta": 0.3}``), checked as the command line checks ``--set``.
    """

    metadata = {"render_modes": ["rerun"]}

    def __init__(
        self,
        robot="cartpole",
        plant="physics",
        action="plant",
        random_reset=False,
        scenario=None,
        render_mode=None,
        rrd=None,
        **keys,
    ):
        if render_mode not in (None, "rerun"):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rerun'")
        self._native = _twinlab.NativeEnv(robot, plant, overrides_json(scenario, keys), action)
        self.spec_info = EnvSpec(self._native.spec_json)
        s = self.spec_info
        self.robot, self.plant = s.robot, s.plant
        self.state_names, self.state_units = s.state_names, s.state_units
        self.input_names, self.input_units = s.input_names, s.input_units
        self.random_reset = bool(random_reset)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / s.control_period)}
        self.rrd = None
        if render_mode == "rerun":
            # Every step and reset is logged as it happens; render() has nothing to add.
            if rrd is not None and not isinstance(rrd, (str, os.PathLike)):
                raise TypeError(f"rrd: expected a file path (str or os.PathLike), got {rrd!r}")
            self.rrd = str(rrd if rrd is not None else f"{s.robot}_{s.plant}.rrd")
            self._native.record(self.rrd)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(s.state_names),), dtype=np.float64)
        self.action_space = spaces.Box(-s.action_limits, s.action_limits, dtype=np.float64)
        if type(self).step is TwinlabEnv.step:
            # The hot path without a Python frame: the native step is the instance's step.
            self.step = self._native.step

    def reset(self, *, seed=None, options=None):
        seed = _check_seed(seed)
        super().reset(seed=seed)
        random = self.random_reset
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options: expected a dict such as {{'random': True}} or None, got {options!r}")
        if options:
            unknown = set(options) - {"random"}
            if unknown:
                raise ValueError(f"options: unknown keys {sorted(unknown)}; the one option is 'random'")
            random = bool(options.get("random", random))
        obs = self._native.reset(seed, random)
        return obs, {"time": 0.0}

    def step(self, action):
        # One native call: shape check, step, info (see ``__init__`` for the fast path).
        return self._native.step(action)

    def render(self):
        """Nothing to do: with ``render_mode="rerun"`` every step is already recorded to
        ``self.rrd`` (open it with ``rerun``)."""
        return None

    def close(self):
        """Finishes the recording, if one runs."""
        self._native.close_recording()
        super().close()

    def link_poses(self):
        """World poses of the plant's links: ``(name, [x, y, z], [qx, qy, qz, qw])``."""
        return self._native.link_poses()

    def __repr__(self):
        return f"TwinlabEnv({self.robot!r}, plant={self.plant!r})"


def register_envs():
    """Registers :data:`ENV_IDS` with Gymnasium (done on ``import twinlab``)."""
    for robot, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="twinlab.envs:TwinlabEnv",
                vector_entry_point="twinlab.vector:VectorEnv",
                kwargs={"robot": robot},
            )
