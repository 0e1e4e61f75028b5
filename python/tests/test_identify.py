"""twinlab.identify from Python: the same fit as `twinlab identify`, and bad input as
ValueError naming the key, bound or log column."""


import numpy as np
import pytest

import twinlab


@pytest.fixture(scope="module")
def cartpole_log(tmp_path_factory):
    # A physics whose pole is 25% heavier and 10% shorter than the scenario says, excited.
    d = tmp_path_factory.mktemp("identify")
    r = twinlab.run(
        "cartpole", duration=6.0, physics__pole_mass_scale=1.25, physics__pole_length_scale=0.9, excitation__amplitude=3.0
    )
    path = d / "log.csv"
    df = {"t": r.columns["t"]}
    for s in ("cart_position", "pole_angle", "cart_velocity", "pole_rate", "force"):
        df[f"physics.{s}"] = r.columns[f"physics.{s}"]
    names = list(df)
    rows = np.column_stack([df[n] for n in names])
    np.savetxt(path, rows, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return path


def test_identify_recovers_the_pole_and_returns_a_calibrated_scenario(cartpole_log):
    fit = twinlab.identify(
        "cartpole",
        cartpole_log,
        fit=["physics.pole_mass_scale", "physics.pole_length_scale"],
        add_noise=1e-3,
        seed=4,
        excitation__amplitude=3.0,
        duration=6.0,
    )
    for p, truth in zip(fit["parameters"], (1.25, 0.9)):
        assert p["identifiable"], p
        lo, hi = p["interval"]
        assert lo <= truth <= hi, p
    calibrated = fit["calibrated"]
    assert calibrated["physics"]["pole_mass_scale"] == fit["parameters"][0]["fitted"]
    assert calibrated["excitation"]["amplitude"] == 3.0
    assert "pole_mass_scale" in fit["calibrated_toml"]
    assert {s["signal"] for s in fit["holdout"]} == {"cart_position", "pole_angle", "cart_velocity", "pole_rate"}


def test_identify_names_bad_keys_bounds_and_columns(cartpole_log, tmp_path):
    with pytest.raises(ValueError, match="`gravity` is not a fittable key of cartpole"):
        twinlab.identify("cartpole", cartpole_log, fit=["gravity"])
    with pytest.raises(ValueError, match="--holdout 1.5"):
        twinlab.identify("cartpole", cartpole_log, fit="physics.pole_mass_scale", holdout=1.5)
    with pytest.raises(ValueError, match="against"):
        twinlab.identify("cartpole", cartpole_log, fit="physics.pole_mass_scale", against="mujoco")
    text = cartpole_log.read_text().splitlines()
    bad = tmp_path / "no_force.csv"
    bad.write_text("\n".join(",".join(l.split(",")[:5]) for l in text) + "\n")
    with pytest.raises(ValueError, match="no_force.csv: no column `force`"):
        twinlab.identify("cartpole", bad, fit="physics.pole_mass_scale")
    with pytest.raises(ValueError, match="missing.csv"):
        twinlab.identify("cartpole", tmp_path / "missing.csv", fit="physics.pole_mass_scale")
    with pytest.raises(TypeError, match="log: expected a file path"):
        twinlab.identify("cartpole", 3, fit="physics.pole_mass_scale")
