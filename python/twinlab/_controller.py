"""The robot's own controller, as ``twinlab run`` drives its physics, callable from Python."""

import numpy as np

from . import _twinlab
from ._scenario import overrides_json

__all__ = ["Controller", "controller"]


class Controller:
    """The controller ``twinlab run`` drives ``robot``'s physics with, its inner loops
    included (the quadrotor's cascade and mixer; the ballbot's LQ balance over its path),
    and the robot's stage between input and engine (the ballbot's speed loops and motors,
    the quadrotor's motors, battery and rotor drag, the vehicle's servos).

    - ``control(t, state) -> inputs``: the input at time ``t`` (s) for ``state``, in the
      robot's conventions (``states`` and ``inputs`` give names and units), saturated as
      ``run`` saturates it;
    - ``reset()`` starts over (a new controller, as built);
    - ``period``: the control period (s), ``dt`` the physics step, ``substeps`` the engine
      steps per physics step, ``duration`` the scenario's run length.
    """

    def __init__(self, robot, scenario=None, **keys):
        self.robot = robot
        self._native = _twinlab.NativeDrive(robot, overrides_json(scenario, keys))
        self.dt, self.substeps, self.period, self.duration = self._native.timing
        self.states = [name for name, _ in self._native.states]
        self.inputs = [name for name, _ in self._native.inputs]
        self.units = dict(self._native.states + self._native.inputs)

    def reset(self):
        """Starts over: a new controller and stage, as built."""
        self._native.reset()

    def control(self, t, state):
        """The (saturated) input at time ``t`` for ``state``; the stage holds it."""
        state = np.asarray(state, dtype=float)
        if state.shape != (len(self.states),):
            raise ValueError(f"state: expected shape ({len(self.states)},) for {self.robot}, got {state.shape}")
        return self._native.control(float(t), state)

    def __repr__(self):
        return f"Controller({self.robot}: {len(self.states)} states, {len(self.inputs)} inputs, every {self.period:g} s)"


def controller(robot, scenario=None, **keys):
    """The :class:`Controller` of ``robot`` under its default scenario with the given keys."""
    return Controller(robot, scenario, **keys)
