"""The sim-to-sim gap in two lines: tune a policy on the textbook model, evaluate it on the
physics.

A linear state feedback u = −K x for the cart-pole is tuned by random search on the
analytic-model environment (the course notes' §5.2 model), starting from the LQR gain of
``twinlab.linearize``; the tuned gain, the LQR gain and a gain at half the LQR's are then
run on the Rapier physics from the same seeded random starts, and on a physics whose pole
is 1.5× as long and 2× as heavy as the model believes. The table shows what the model
promised and what each physics gave.

    python python/examples/sim_to_sim.py [--candidates 60] [--starts 5] [--seed 0]
"""

import argparse

import numpy as np

import twinlab


def episode_return(env, K, seed):
    obs, _ = env.reset(seed=seed, options={"random": True})
    limit = env.action_space.high
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.clip(-K @ obs, -limit, limit))
        total += reward
        if terminated or truncated:
            return total, info.get("reason", "time limit")


def mean_return(env, K, seeds):
    results = [episode_return(env, K, s) for s in seeds]
    fell = sum(reason != "time limit" for _, reason in results)
    return float(np.mean([r for r, _ in results])), fell


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--candidates", type=int, default=60, help="random-search candidates (default 60)")
    p.add_argument("--starts", type=int, default=5, help="seeded random starts per evaluation (default 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search and the starts (default 0)")
    p.add_argument("--duration", type=float, default=5.0, help="episode length in s (default 5)")
    a = p.parse_args(argv)

    # The two lines: the same environment on the model and on the physics.
    model = twinlab.make("cartpole", "model", duration=a.duration)
    physics = twinlab.make("cartpole", "physics", duration=a.duration)
    # A physics the model is wrong about (the scaled URDF; the model keeps the nominal one).
    wrong = twinlab.make(
        "cartpole", "physics", duration=a.duration, physics__pole_length_scale=1.5, physics__pole_mass_scale=2.0
    )

    K_lqr = twinlab.linearize("cartpole")["K"]
    seeds = [a.seed * 1000 + i for i in range(a.starts)]
    rng = np.random.default_rng(a.seed)
    best_K, (best, _) = K_lqr, mean_return(model, K_lqr, seeds)
    for _ in range(a.candidates):
        K = best_K * np.exp(rng.normal(0.0, 0.3, size=K_lqr.shape))
        score, fell = mean_return(model, K, seeds)
        if fell == 0 and score > best:
            best_K, best = K, score

    print(f"cart-pole, {a.starts} random starts (seeds {seeds[0]}…{seeds[-1]}), {a.duration:g} s episodes, mean return\n")
    print("| gain | K | model | physics | physics, pole 1.5× long, 2× heavy |")
    print("|---|---|---|---|---|")
    for name, K in (("tuned on the model", best_K), ("LQR (linearize)", K_lqr), ("half the LQR", 0.5 * K_lqr)):
        cells = []
        for env in (model, physics, wrong):
            score, fell = mean_return(env, K, seeds)
            cells.append(f"{score:.1f}" + (f" ({fell} fell)" if fell else ""))
        k = ", ".join(f"{v:.2f}" for v in K.ravel())
        print(f"| {name} | [{k}] | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
