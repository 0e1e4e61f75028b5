"""Environment steps per second: ``python -m twinlab.bench``.

For the cart-pole and the quadrotor physics, and the particle's model (whose step is so
cheap that its row is Python's overhead alone): one environment stepped from Python against
the same environment stepped in a Rust loop (the difference per step is Python's overhead),
then ``VectorEnv`` with n = 1, 2, 8 and 64 on one thread and on every core, and Gymnasium's
own ``CartPole-v1`` in the same run as a reference. Every figure is the median of
``--rounds`` rounds.
"""

import argparse
import json
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import twinlab


def _rate(step, steps, setup=None):
    """Steps per second of ``step(steps)``, after ``setup()`` (not timed)."""
    if setup is not None:
        setup()
    started = time.perf_counter()
    step(steps)
    return steps / (time.perf_counter() - started)


def _python_loop(env, action):
    def run(steps):
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

    return run


def _vector_loop(vec, actions):
    def run(steps):
        for _ in range(steps):
            vec.step(actions)

    return run


def single(robot, plant, steps, rounds, **scenario):
    """One environment from Python and in a Rust loop, interleaved round by round."""
    env = twinlab.make(robot, plant, **scenario)
    action = env.spec_info.u_ref.copy()
    rust, python, overhead = [], [], []
    for _ in range(rounds):
        r = env._native.rust_steps_per_second(steps)
        p = _rate(_python_loop(env, action), steps, env.reset)
        rust.append(r)
        python.append(p)
        overhead.append((1.0 / p - 1.0 / r) * 1e6)
    return {
        "robot": robot,
        "plant": plant,
        "control_period_s": env.spec_info.control_period,
        "rust_loop_steps_per_s": statistics.median(rust),
        "python_env_steps_per_s": statistics.median(python),
        "python_overhead_us": statistics.median(overhead),
    }


def vector(robot, steps, rounds, sizes):
    """VectorEnv of each size on one thread and on every core, interleaved."""
    action = twinlab.make(robot).spec_info.u_ref
    out = []
    for n in sizes:
        actions = np.tile(action, (n, 1))
        vsteps = max(steps // n, 50)
        envs = {label: twinlab.VectorEnv(robot, n, threads=t) for label, t in (("one_thread", 1), ("all_cores", None))}
        rates = {label: [] for label in envs}
        for _ in range(rounds):
            for label, vec in envs.items():
                rates[label].append(n * _rate(_vector_loop(vec, actions), vsteps, vec.reset))
        entry = {"n": n, **{label: statistics.median(r) for label, r in rates.items()}}
        entry["scaling"] = entry["all_cores"] / entry["one_thread"]
        out.append(entry)
    return out


def gymnasium_cartpole(steps, rounds):
    env = gym.make("CartPole-v1").unwrapped

    def run(n):
        env.reset(seed=0)
        for _ in range(n):
            _, _, terminated, truncated, _ = env.step(1 if np.random.random() < 0.5 else 0)
            if terminated or truncated:
                env.reset()

    return statistics.median(_rate(run, steps) for _ in range(rounds))


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m twinlab.bench", description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=4000, help="steps per timed loop (default 4000)")
    p.add_argument("--rounds", type=int, default=5, help="rounds per figure; medians are printed (default 5)")
    p.add_argument("--sizes", default="1,2,8,64", help="VectorEnv sizes (default 1,2,8,64)")
    p.add_argument("--robots", default="cartpole,quadrotor", help="robots (default cartpole,quadrotor)")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    a = p.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    robots = a.robots.split(",")
    # The particle's model costs ~0.3 µs a step: its row is Python's overhead alone.
    rows = [single("particle", "model", a.steps * 5, a.rounds, duration=1000.0)]
    rows += [single(r, "physics", a.steps, a.rounds) for r in robots]
    vectors = {r: vector(r, a.steps, a.rounds, sizes) for r in robots}
    reference = gymnasium_cartpole(a.steps * 5, a.rounds)
    if a.json:
        print(json.dumps({"cores": os.cpu_count(), "single": rows, "vector": vectors, "gymnasium_cartpole_v1_steps_per_s": reference}, indent=2))
        return
    print(f"twinlab {twinlab.__version__}, {os.cpu_count()} cores, median of {a.rounds} rounds\n")
    print("| env | control period | Rust loop (steps/s) | Python env (steps/s) | Python overhead per step |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['robot']} {r['plant']} | {r['control_period_s'] * 1e3:g} ms | {r['rust_loop_steps_per_s']:,.0f} "
            f"| {r['python_env_steps_per_s']:,.0f} | {r['python_overhead_us']:.2f} µs |"
        )
    print(f"\nGymnasium CartPole-v1 (pure Python, no engine), same run: {reference:,.0f} steps/s\n")
    print("| robot | n | VectorEnv, 1 thread (env steps/s) | VectorEnv, all cores | scaling |")
    print("|---|---|---|---|---|")
    for robot, entries in vectors.items():
        for v in entries:
            print(f"| {robot} | {v['n']} | {v['one_thread']:,.0f} | {v['all_cores']:,.0f} | {v['scaling']:.2f}× |")


if __name__ == "__main__":
    main()
