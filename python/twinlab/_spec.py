"""An environment's spec, read from the native module's JSON."""

import json
import math

import numpy as np


def _number(v):
    # JSON has no infinity: the native side writes an unbounded limit as null.
    return math.inf if v is None else float(v)


class EnvSpec:
    """What an environment is: robot, plant, signals with units, limits, clock, rules."""

    def __init__(self, text):
        raw = json.loads(text)
        self.raw = raw
        self.robot = raw["robot"]
        self.plant = raw["plant"]
        self.plants = list(raw["plants"])
        self.action = raw["action"]
        self.actions = list(raw["actions"])
        self.state_names = [s["name"] for s in raw["states"]]
        self.state_units = [s["unit"] for s in raw["states"]]
        self.input_names = [s["name"] for s in raw["inputs"]]
        self.input_units = [s["unit"] for s in raw["inputs"]]
        self.action_limits = np.array([_number(v) for v in raw["action_limits"]])
        self.control_period = float(raw["control_period"])
        self.max_steps = int(raw["max_steps"])
        self.reset_ranges = [
            {"key": r["key"], "low": r["low"], "high": r["high"], "unit": r["unit"]}
            for r in raw["reset_ranges"]
        ]
        rules = raw["rules"]
        self.q = np.array(rules["q"], dtype=float)
        self.r = np.array(rules["r"], dtype=float)
        self.x_ref = np.array(rules["x_ref"], dtype=float)
        self.u_ref = np.array(rules["u_ref"], dtype=float)
        self.bounds = [
            {"state": self.state_names[b["state"]], "limit": _number(b["limit"]), "reason": b["reason"]}
            for b in rules["bounds"]
        ]
