"""A tiny random search for a linear policy on usvtrack/Tracking-v0 (no RL library needed).

    python examples/rl_random_search.py --iterations 20 --episodes 2

The policy maps the observation to the scaled action, a = clip(W obs), and random search keeps a
perturbation of W when it raises the mean return of a few seeded episodes. It only shows the
environment's API in use; it is no serious learner.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import usvtrack
import usvtrack.envs  # registers usvtrack/Tracking-v0


def episode_return(env, W: np.ndarray, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, r, terminated, truncated, _ = env.step(np.clip(W @ obs, -1.0, 1.0))
        total += r
        done = terminated or truncated
    return total


def main(argv: list[str] | None = None) -> float:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--iterations", type=int, default=20)
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--horizon", type=float, default=20.0, help="episode length [s]")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for name, value, lo in (("--iterations", args.iterations, 0), ("--episodes", args.episodes, 1)):
        if value < lo:
            ap.exit(2, f"{ap.prog}: {name} = {value}: must be an integer >= {lo}\n")
    if not args.horizon > 0:
        ap.exit(2, f"{ap.prog}: --horizon = {args.horizon:g}: must be a number > 0 [s]\n")
    s = usvtrack.paper_scenario("I")
    s = s.replace(simulation=s.simulation.replace(T=args.horizon))
    # the scales and the raw observation the starting gains W below were chosen for (the
    # environment's own defaults, usvtrack.envs.scales and the normalised observation, are
    # docs/rl.md's)
    env = gymnasium.make("usvtrack/Tracking-v0", scenario=s, frame_skip=100, tau_u_max=4.0,
                         tau_r_max=1.0, observation="raw")
    rng = np.random.default_rng(args.seed)
    W = np.zeros((2, len(usvtrack.envs.OBSERVATION_NAMES)))
    W[0, 0], W[1, 3] = 0.2, 1.0  # a start: surge on the along-track error, yaw on psi_e

    def score(w: np.ndarray) -> float:
        return float(np.mean([episode_return(env, w, args.seed + e)
                              for e in range(args.episodes)]))

    best = score(W)
    print(f"start: mean return {best:.2f}")
    for i in range(args.iterations):
        trial = W + 0.05 * rng.standard_normal(W.shape)
        value = score(trial)
        if value > best:
            W, best = trial, value
        print(f"iteration {i + 1}: best mean return {best:.2f}")
    return best


if __name__ == "__main__":
    main()
