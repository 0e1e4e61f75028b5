"""twinlab: physics-engine-backed digital twins of textbook robots.

- :func:`make` — a Gymnasium environment on one plant of a robot: ``physics`` (Rapier),
  ``model`` (the textbook's analytic model) or ``linear``;
- :class:`VectorEnv` — ``n`` of them stepped in parallel in Rust;
- :func:`run`, :func:`linearize`, :func:`validate` — the lab's commands;
- :func:`controller` — the robot's own controller (the one ``run`` uses), to drive another
  engine; :mod:`twinlab.mujoco` runs it on the MJCF export in MuJoCo, and ``python -m
  twinlab.crosscheck`` compares the two engines.

Gymnasium ids (``twinlab/CartPole-v0`` …) are registered on import when Gymnasium is
installed (``pip install "twinlab[gymnasium]"``).
"""

from . import _twinlab
from ._controller import Controller, controller
from .lab import FitNotConverged, Run, default_scenario, identify, linearize, robots, run, scenario, validate

__version__ = _twinlab.__version__

__all__ = ["make", "VectorEnv", "TwinlabEnv", "run", "linearize", "validate", "robots", "default_scenario", "scenario", "Run", "controller", "Controller", "identify", "FitNotConverged"]


def make(robot, plant="physics", action="plant", **scenario):
    """The environment of ``robot``'s ``plant`` at action level ``action`` (see
    :class:`twinlab.TwinlabEnv`); scenario keys as keyword arguments."""
    from .envs import TwinlabEnv

    return TwinlabEnv(robot, plant, action, **scenario)


def __getattr__(name):
    # The Gymnasium classes load on first use, so that run/linearize/validate need numpy only.
    if name == "TwinlabEnv":
        from .envs import TwinlabEnv

        return TwinlabEnv
    if name == "VectorEnv":
        from .vector import VectorEnv

        return VectorEnv
    if name == "ENV_IDS":
        from .envs import ENV_IDS

        return ENV_IDS
    raise AttributeError(f"module 'twinlab' has no attribute {name!r}")


try:
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:  # pragma: no cover - gymnasium is an extra
    pass
else:
    from .envs import register_envs as _register_envs

    _register_envs()
