"""Train PPO (Stable-Baselines3) to balance the physics cart-pole from random starts.

The recipe, and why each part is there:

- **The environment** is ``twinlab/CartPole-v0`` on the Rapier physics with random resets
  (``random_reset=True``), so the policy sees starts it has to recover from.
- **An alive bonus.** The environment's reward is minus the LQR stage cost, which is never
  positive: an episode that ends early (the pole past horizontal, the cart at the rail's
  end) then scores *better* than a long one, and PPO learns to fall fast. ``AliveBonus``
  adds a constant per step (``--bonus``, default 1) to the reward the agent trains on; the
  figures printed are always the environment's own reward, the one the LQR is scored by.
- **Actions in [-1, 1]** (``RescaleAction``), so that the policy's unit Gaussian explores
  the whole force range, as Stable-Baselines3 advises.
- **``VecNormalize``** scales observations and rewards to unit size (the cart's position,
  the angles and the rates differ by an order of magnitude; the raw costs run to thousands).
- **PPO**, ``MlpPolicy`` (two layers of 64), 8 environments in parallel, ``n_steps=256``,
  ``batch_size=256``, ``gamma=0.99`` and ``--steps`` (default 300,000) environment steps.

The policy is scored before and after training, and the LQR of ``twinlab.linearize`` beside
it, on the same seeded random starts of full-length episodes, with the environment's reward.

    pip install stable-baselines3     # brings PyTorch
    python python/examples/train_ppo.py [--steps 300000] [--starts 20] [--seed 0]
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import twinlab

ENV_ID = "twinlab/CartPole-v0"


class AliveBonus(gym.RewardWrapper):
    """Adds ``bonus`` to every step's reward, so that staying up pays."""

    def __init__(self, env, bonus):
        super().__init__(env)
        self.bonus = float(bonus)

    def reward(self, reward):
        return reward + self.bonus


def episode(env, act, seed):
    """One full episode from the seeded random start ``seed``: its return under the
    environment's own reward, and why it ended."""
    obs, _ = env.reset(seed=seed, options={"random": True})
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += reward
        if terminated or truncated:
            return total, (info.get("reason") if terminated else None)


def score(act, seeds, wrap=lambda env: env):
    """Mean return over the seeds, and how many episodes failed, on the environment
    wrapped by ``wrap`` (the reward left as it is)."""
    env = wrap(gym.make(ENV_ID))
    results = [episode(env, act, s) for s in seeds]
    env.close()
    failed = sum(reason is not None for _, reason in results)
    return float(np.mean([r for r, _ in results])), failed


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=300_000, help="training steps (default 300000)")
    p.add_argument("--envs", type=int, default=8, help="environments trained on in parallel (default 8)")
    p.add_argument("--bonus", type=float, default=1.0, help="alive bonus per step (default 1)")
    p.add_argument("--no-rescale", action="store_true", help="act in newtons, not in [-1, 1]")
    p.add_argument("--starts", type=int, default=20, help="seeded random starts scored (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the training and the starts (default 0)")
    a = p.parse_args(argv)
    if a.steps < 1 or a.envs < 1 or a.starts < 1:
        p.error("--steps, --envs and --starts must be at least 1")

    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import VecNormalize
    except ImportError:
        raise SystemExit("this example needs Stable-Baselines3: pip install stable-baselines3")

    def rescaled(env):
        # The policy acts in [-1, 1] (a unit Gaussian explores the whole force range).
        return env if a.no_rescale else gym.wrappers.RescaleAction(env, -1.0, 1.0)

    def make():
        return AliveBonus(rescaled(gym.make(ENV_ID, random_reset=True)), a.bonus)

    train_env = VecNormalize(make_vec_env(make, n_envs=a.envs, seed=a.seed), gamma=0.99)
    model = PPO(
        "MlpPolicy",
        train_env,
        n_steps=256,
        batch_size=256,
        gamma=0.99,
        seed=a.seed,
        device="cpu",
        verbose=0,
    )

    def policy(obs):
        # The normalisation the policy was trained with, frozen at its current statistics.
        normalised = train_env.normalize_obs(obs.reshape(1, -1))
        action, _ = model.predict(normalised, deterministic=True)
        return action[0]

    seeds = [10_000 + a.seed * 1000 + i for i in range(a.starts)]
    K = twinlab.linearize("cartpole")["K"]
    limit = gym.make(ENV_ID).action_space.high

    before = score(policy, seeds, rescaled)
    started = time.perf_counter()
    model.learn(total_timesteps=a.steps)
    trained_s = time.perf_counter() - started
    after = score(policy, seeds, rescaled)
    lqr = score(lambda obs: np.clip(-K @ obs, -limit, limit), seeds)

    print(
        f"PPO on the physics cart-pole: {a.steps} steps on {a.envs} environments in {trained_s:.0f} s "
        f"(seed {a.seed}); {a.starts} seeded random starts, full episodes, the environment's reward\n"
    )
    print("| policy | mean return | episodes failed |")
    print("|---|---|---|")
    for name, (ret, failed) in (("PPO before training", before), ("PPO after training", after), ("LQR", lqr)):
        print(f"| {name} | {ret:.1f} | {failed} of {a.starts} |")


if __name__ == "__main__":
    main()
