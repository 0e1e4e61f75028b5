"""The lab commands from Python: run, linearize, validate."""

import json
import os

import numpy as np

from . import _twinlab
from ._scenario import overrides_json

__all__ = ["robots", "default_scenario", "scenario", "run", "linearize", "validate", "identify", "Run"]


def robots():
    """The robots' names."""
    return [name for name, _ in _twinlab.robots()]


def default_scenario(robot):
    """A robot's default scenario, as a nested dict."""
    return json.loads(_twinlab.default_scenario(robot))


def scenario(robot, scenario=None, **keys):
    """The default scenario with the given keys applied and checked (``ValueError`` naming
    the key and its range otherwise), as a nested dict."""
    return json.loads(_twinlab.check_scenario(robot, overrides_json(scenario, keys)))


class Run:
    """What ``run`` returned: ``columns`` (``t`` and ``<plant>.<signal>``, numpy
    arrays), ``plants`` (per plant, its signals), ``summary`` (the summary JSON as a dict)
    and ``markdown``."""

    def __init__(self, columns, summary, markdown):
        self.columns = columns
        self.summary = summary
        self.markdown = markdown
        self.time = columns.get("t")
        plants = {}
        for name, values in columns.items():
            if "." in name:
                plant, signal = name.split(".", 1)
                plants.setdefault(plant, {})[signal] = values
        self.plants = plants

    def to_dataframe(self):
        """The columns as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.columns)

    def __repr__(self):
        return f"Run({', '.join(self.plants)}; {len(self.time)} samples)"


def run(robot, rrd=None, scenario=None, whole=False, **keys):
    """Runs a scenario, every plant under its controller (recording to ``rrd`` if given;
    its directory must exist).

    Returns a :class:`Run`; with pandas installed, ``run(...).to_dataframe()``. A run longer
    than 131,072 control ticks thins its columns to keep its memory flat (its summary says
    ``thinned``); ``whole=True`` keeps every tick. Ctrl-C stops the simulation at its next
    control tick and raises ``KeyboardInterrupt``, in every call it stops.
    """
    if rrd is not None and not isinstance(rrd, (str, os.PathLike)):
        raise TypeError(f"rrd: expected a file path (str or os.PathLike), got {rrd!r}")
    columns, summary, markdown = _twinlab.run(
        robot, overrides_json(scenario, keys), None if rrd is None else os.fspath(rrd), bool(whole)
    )
    return Run(columns, json.loads(summary), markdown)


def linearize(robot, source="analytic", scenario=None, **keys):
    """The linearisation ``ẋ = A x + B u`` at the scenario's operating point from
    ``source`` (``analytic``, ``seed`` or ``physics``; see ``twinlab linearize``).

    Returns a dict with ``A`` and ``B`` (numpy arrays), ``states``, ``inputs`` and, where the
    robot designs a gain on it, ``K``, ``K_is`` (what ``K`` is: for the built-in robots'
    LQRs "discrete LQR on the zero-order-hold model at the control period T = … s"),
    ``K_kind`` (as the run summary's ``lqr.kind``, e.g. ``{"discrete": {"dt": 0.01}}``; LQR
    gains only), ``closed_loop_poles`` (continuous time, 1/s) and ``closed_loop_poles_are``
    (for a discrete design "ln(z)/T of the discrete closed loop's eigenvalues z").
    """
    out = json.loads(_twinlab.linearize(robot, overrides_json(scenario, keys), source))
    result = {
        "source": out["source"],
        "A": np.array(out["a"], dtype=float),
        "B": np.array(out["b"], dtype=float),
        "states": out["states"],
        "inputs": out["inputs"],
    }
    if "k" in out:
        result["K"] = np.array(out["k"], dtype=float)
        result["closed_loop_poles"] = np.array([complex(re, im) for re, im in out["closed_loop_poles"]])
        result["K_is"] = out.get("k_is")
        result["closed_loop_poles_are"] = out.get("closed_loop_poles_are")
        if "k_kind" in out:
            result["K_kind"] = out["k_kind"]
    return result


def validate(robot, seed=None):
    """The robot's validation report section: a dict with ``title``, ``markdown`` and
    ``tables`` (each a dict of numpy columns). It runs the same experiments as
    ``twinlab validate <robot>``; the ballbot's take minutes."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64):
        raise ValueError(f"seed: expected None or an integer in [0, 2**64), got {seed!r}")
    title, markdown, tables = _twinlab.validate(robot, None if seed is None else int(seed))
    return {"title": title, "markdown": markdown, "tables": tables}


def _seed(seed, name="seed"):
    """``seed`` as a seed of the Rust side (0 to 2⁶⁴ − 1), or a ``ValueError`` naming it."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"{name}: expected a whole number from 0 to 2^64 - 1, got {seed!r}")
    return int(seed)


def _count(name, n):
    """``n`` as a count (0 to 2³² − 1), or a ``ValueError`` naming ``name``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= int(n) < 2**32:
        raise ValueError(f"{name}: expected a whole number from 0, got {n!r}")
    return int(n)


def identify(robot, log, fit, against="physics", holdout=0.3, segment=1.0, add_noise=None, seed=0,
             max_iterations=50, accept_unconverged=False, scenario=None, **keys):
    """Fits scenario keys ``fit`` of ``robot`` to the log ``log`` (see ``twinlab
    identify``): the plant ``against`` (``"physics"`` or ``"model"``) replayed on the log's
    inputs in segments of ``segment`` s, the last ``holdout`` of the log scored and not
    fitted; ``add_noise`` adds white noise of that standard deviation (seeded by ``seed``)
    to the logged states first; at most ``max_iterations`` Levenberg–Marquardt iterations.
    A fit that does not converge identifies no key and raises ``FitNotConverged`` (its
    report in ``.report``) unless ``accept_unconverged``.

    Returns a dict: ``parameters`` (per key: ``nominal``, ``fitted``, ``interval``,
    ``std_error``, ``identifiable``, ``reason``), ``correlation``, ``singular_values``,
    ``holdout`` (per signal: RMSE and R² before and after), ``termination`` (how the fit
    ended: ``{"ended": "converged", "on": "cost"}``, ``{"ended": "iteration_limit"}``, …),
    ``calibrated`` (the scenario, as a nested dict, with the identifiable keys set) and the
    rest of the report. A ``ValueError`` names a bad key, bound, log column or row.
    """
    if isinstance(fit, str):
        fit = [fit]
    if fit is None or not all(isinstance(k, str) for k in (fit if isinstance(fit, (list, tuple)) else [None])):
        raise ValueError(f"fit: expected a scenario key or a list of keys, got {fit!r}")
    if not isinstance(log, (str, os.PathLike)):
        raise TypeError(f"log: expected a file path (str or os.PathLike), got {log!r}")
    report, calibrated, calibrated_toml = _twinlab.identify(
        robot,
        overrides_json(scenario, keys),
        os.fspath(log),
        [str(k) for k in fit],
        against,
        float(holdout),
        float(segment),
        None if add_noise is None else float(add_noise),
        _seed(seed),
        _count("max_iterations", max_iterations),
    )
    out = json.loads(report)
    out["calibrated"] = json.loads(calibrated)
    out["calibrated_toml"] = calibrated_toml
    ended = out.get("termination", {}).get("ended", "converged")
    if ended != "converged" and not accept_unconverged:
        raise FitNotConverged(out)
    return out


class FitNotConverged(RuntimeError):
    """A fit that did not converge (it stopped at ``max_iterations``, or no step lowered its
    cost): it identifies no key. ``.report`` holds its report; ``accept_unconverged=True``
    returns it instead."""

    def __init__(self, report):
        self.report = report
        ended = report.get("termination", {}).get("ended", "?")
        why = {
            "iteration_limit": "it stopped at the iteration limit",
            "no_progress": "no step lowered the cost any more",
        }.get(ended, ended.replace("_", " "))
        n = report.get("iterations", "?")
        super().__init__(
            f"identify {report.get('robot', '')}: the fit did not converge: {why}, after {n} "
            f"iteration{'' if n == 1 else 's'}; it identifies no key; raise max_iterations, "
            "or pass accept_unconverged=True to keep its report")
