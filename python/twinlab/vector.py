"""A Gymnasium vector environment whose sub-environments step in parallel in Rust."""

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from . import _twinlab
from ._scenario import overrides_json
from ._spec import EnvSpec
from .envs import _check_seed

#: The most environments one ``VectorEnv`` holds: each is a world of its own (a ballbot's
#: is about a megabyte), and 4096 stepped together already fill the cores many times over.
MAX_ENVS = 4096
#: The most threads it steps them on.
MAX_THREADS = 256

__all__ = ["VectorEnv"]

try:  # Gymnasium ≥ 1.1 names its autoreset modes
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - Gymnasium 1.0
    _NEXT_STEP = "NextStep"


class VectorEnv(gym.vector.VectorEnv):
    """``n`` environments of one robot's plant, stepped in parallel on Rust threads with the
    GIL released; observations come back as one ``n × d`` array.

    Follows ``gymnasium.vector``: ``reset(seed=s)`` seeds environment ``i`` with ``s + i``;
    an environment whose episode ended is reset by the next ``step`` (next-step autoreset:
    that step returns its first observation with reward 0). Results equal ``n`` single
    :class:`twinlab.TwinlabEnv` stepped the same way. ``threads`` sets how many threads
    step them (default: one per core).
    """

    metadata = {"autoreset_mode": _NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        robot="cartpole",
        n=1,
        plant="physics",
        action="plant",
        random_reset=False,
        threads=None,
        scenario=None,
        num_envs=None,
        **keys,
    ):
        # `num_envs` is how `gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`
        # passes the count.
        if num_envs is not None:
            n = num_envs
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_ENVS:
            raise ValueError(f"n: expected a whole number of environments in 1..={MAX_ENVS}, got {n!r}")
        if threads is not None and (
            isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= MAX_THREADS
        ):
            raise ValueError(f"threads: expected None (one per core) or a whole number in 1..={MAX_THREADS}, got {threads!r}")
        self._native = _twinlab.NativeVectorEnv(
            robot,
            plant,
            overrides_json(scenario, keys),
            int(n),
            bool(random_reset),
            None if threads is None else int(threads),
            action,
        )
        self.spec_info = EnvSpec(self._native.spec_json)
        s = self.spec_info
        self.robot, self.plant = s.robot, s.plant
        self.state_names, self.input_names = s.state_names, s.input_names
        self.num_envs = int(n)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(len(s.state_names),), dtype=np.float64)
        self.single_action_space = spaces.Box(-s.action_limits, s.action_limits, dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._shape = (self.num_envs, len(s.input_names))

    def reset(self, *, seed=None, options=None):
        if options:
            raise ValueError("options: a vector environment takes none (random resets are chosen at construction)")
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(_check_seed(seed))
        return self._native.reset(_check_seed(seed)), {}

    def step(self, actions):
        if np.iscomplexobj(actions):
            raise TypeError("actions: complex values; an action is real (its imaginary part would be dropped)")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self._shape:
            raise ValueError(f"{self.robot}: actions: expected shape {self._shape}, got {a.shape}")
        obs, rewards, terminated, truncated, reasons = self._native.step(a)
        infos = {}
        if any(r is not None for r in reasons):
            infos["reason"] = np.array([r if r is not None else "" for r in reasons], dtype=object)
            infos["_reason"] = np.array([r is not None for r in reasons])
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs):
        """Closes the environments: a later ``step`` or ``reset`` raises ``RuntimeError``."""
        self._native.close()
