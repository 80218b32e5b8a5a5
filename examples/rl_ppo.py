"""Stable-Baselines3's PPO on usvtrack/Tracking-v0, seeded, with its learning curve.

    python examples/rl_ppo.py --steps 500000 --level easy --out ppo-easy

PPO — SB3's default hyper-parameters unless ``--gamma``, ``--gae-lambda``,
``--log-std-init``, ``--batch-size``, ``--n-steps``, ``--normalise-reward`` or ``--sde`` say
otherwise — trains on ``--envs`` copies of paper-I at ``--level`` through the vector adapter
(``usvtrack.envs.sb3.SB3VecEnv``, the registered defaults: frame_skip 10 unless
``--frame-skip``, the normalised observation, the default reward). After each rollout the mean
return and mean episode length of the episodes that ended in it are printed and
written to ``OUT/curve.csv``. Then the deterministic policy, the untrained policy (the same
network before learning), the paper's law as a policy, no thrust and full astern each play the
same ``--eval-seeds`` seeded episodes (seeds 1000, 1001, …) at each of ``--eval-levels``
(default: the training level and the paper level); the table is printed and written to
``OUT/evaluation.csv``. ``OUT/summary.json`` has the command, the wall times and the rates:
the adapter's own (random actions, no learner), the learning's, and the rollouts' alone.
Needs ``pip install 'usvtrack[sb3]'``.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

import usvtrack
from usvtrack.envs import (
    LEVELS,
    RL_DEFAULTS,
    LawPolicy,
    TrackingEnv,
    constant_policy,
    run_episode,
)

#: the seeds the policies are evaluated on (none of them is a training copy's first seed)
EVAL_SEED0 = 1000


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=500_000, help="training steps (all copies)")
    ap.add_argument("--level", default="easy", help=f"one of {', '.join(LEVELS)}")
    ap.add_argument("--envs", type=int, default=8, help="copies stepped together")
    ap.add_argument("--frame-skip", type=int, default=RL_DEFAULTS["frame_skip"],
                    help="samples per step, in training and evaluation (the registered default)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-seeds", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1, help="PyTorch's threads")
    ap.add_argument("--gamma", type=float, default=0.99, help="the discount (SB3's default)")
    ap.add_argument("--log-std-init", type=float, default=0.0,
                    help="the initial log standard deviation of the actions (SB3's default)")
    ap.add_argument("--batch-size", type=int, default=64, help="the minibatch (SB3's default)")
    ap.add_argument("--n-steps", type=int, default=2048,
                    help="steps per copy and rollout (SB3's default)")
    ap.add_argument("--eval-levels", default=None,
                    help="comma-separated levels to evaluate at (default: --level and paper)")
    ap.add_argument("--normalise-reward", action="store_true",
                    help="scale the rewards by SB3's VecNormalize (the observation is already)")
    ap.add_argument("--gae-lambda", type=float, default=0.95,
                    help="GAE's lambda (SB3's default)")
    ap.add_argument("--sde", action="store_true",
                    help="generalised state-dependent exploration (SB3's use_sde; off by default)")
    ap.add_argument("--sde-sample-freq", type=int, default=-1,
                    help="with --sde: resample the exploration matrix every N steps (-1: once "
                    "per rollout, SB3's default)")
    ap.add_argument("--out", default="rl-ppo", help="directory of the CSV and JSON files")
    args = ap.parse_args(argv)
    for name, value, lo in (("--steps", args.steps, 1), ("--envs", args.envs, 1),
                            ("--eval-seeds", args.eval_seeds, 1), ("--threads", args.threads, 1),
                            ("--batch-size", args.batch_size, 2), ("--n-steps", args.n_steps, 2),
                            ("--frame-skip", args.frame_skip, 1)):
        if value < lo:
            ap.exit(2, f"{ap.prog}: {name} = {value}: must be an integer >= {lo}\n")
    if not 0.0 <= args.gae_lambda <= 1.0:
        ap.exit(2, f"{ap.prog}: --gae-lambda = {args.gae_lambda:g}: must be a number in [0, 1]\n")
    if not 0.0 < args.gamma <= 1.0:
        ap.exit(2, f"{ap.prog}: --gamma = {args.gamma:g}: must be a number in (0, 1]\n")
    args.eval_levels = list(dict.fromkeys(
        [args.level, "paper"] if args.eval_levels is None else args.eval_levels.split(",")))
    for name, levels in (("--level", [args.level]), ("--eval-levels", args.eval_levels)):
        if not set(levels) <= set(LEVELS):
            ap.exit(2, f"{ap.prog}: {name} = {','.join(levels)!r}: must be of "
                       f"{', '.join(LEVELS)}\n")
    return args


def env_rate(level: str, envs: int, frame_skip: int, steps: int = 2000) -> float:
    """The adapter's own steps per second (all copies), random actions, no learner."""
    from usvtrack.envs.sb3 import SB3VecEnv

    venv = SB3VecEnv(envs, "paper-I", level=level, frame_skip=frame_skip)
    venv.seed(0)
    venv.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, envs, 2)).astype(np.float32)
    venv.step(actions[0])
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return steps * envs / (time.perf_counter() - t0)


def train(args: argparse.Namespace, out: Path):
    """PPO with SB3's defaults; returns the untrained and the trained model, the curve and the
    learning's wall time."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from usvtrack.envs.sb3 import SB3VecEnv

    torch.set_num_threads(args.threads)
    venv = VecMonitor(SB3VecEnv(args.envs, "paper-I", level=args.level,
                                frame_skip=args.frame_skip))
    if args.normalise_reward:  # the monitor below it still records the environment's rewards
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=args.gamma)
    kw = dict(seed=args.seed, device="cpu", verbose=0, gamma=args.gamma, n_steps=args.n_steps,
              batch_size=args.batch_size, policy_kwargs={"log_std_init": args.log_std_init},
              gae_lambda=args.gae_lambda, use_sde=args.sde, sde_sample_freq=args.sde_sample_freq)
    model = PPO("MlpPolicy", venv, **kw)
    untrained = PPO("MlpPolicy", venv, **kw)
    untrained.policy.load_state_dict(model.policy.state_dict())
    rows: list[dict] = []
    t0 = time.perf_counter()

    class Curve(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.ended: list[tuple[float, int]] = []
            self.collecting = 0.0  # the wall time of the rollouts (the rest is the updates)

        def _on_rollout_start(self) -> None:
            self.started = time.perf_counter()

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.ended.append((info["episode"]["r"], info["episode"]["l"]))
            return True

        def _on_rollout_end(self) -> None:
            self.collecting += time.perf_counter() - self.started
            if self.ended:
                r, n = np.array(self.ended).T
                row = {"steps": self.num_timesteps, "episodes": len(self.ended),
                       "mean_return": float(r.mean()), "mean_length": float(n.mean()),
                       "wall_s": time.perf_counter() - t0, "collect_s": self.collecting}
                rows.append(row)
                print(f"steps {row['steps']:>8}: {row['episodes']:>4} episodes, mean return "
                      f"{row['mean_return']:9.1f}, mean length {row['mean_length']:7.1f}, "
                      f"{row['wall_s']:7.1f} s", flush=True)
            self.ended = []

    curve = Curve()
    model.learn(args.steps, callback=curve)
    wall = time.perf_counter() - t0
    _write_csv(out / "curve.csv", rows, CURVE)
    model.save(out / "ppo")
    return untrained, model, rows, wall, curve.collecting


def evaluate(models: dict, level: str, frame_skip: int, seeds: range) -> list[dict]:
    """Every policy on the same seeded episodes of paper-I at ``level`` (the normalised
    observation)."""
    env = TrackingEnv("paper-I", level=level, frame_skip=frame_skip, observation="normalised")
    policies = {name: (lambda obs, m=m: m.predict(obs, deterministic=True)[0])
                for name, m in models.items()}
    policies |= {"paper law": LawPolicy(env), "no thrust": constant_policy((0.0, 0.0)),
                 "full astern": constant_policy((-1.0, 0.0))}
    rows = []
    for name, policy in policies.items():
        eps = [run_episode(env, policy, seed) for seed in seeds]
        rows.append({"level": level, "policy": name, "kept": sum(e.kept for e in eps),
                     "episodes": len(eps), "mean_return": float(np.mean([e.ret for e in eps])),
                     "mean_length": float(np.mean([e.steps for e in eps])),
                     "mean_t_end": float(np.mean([e.t for e in eps]))})
        r = rows[-1]
        print(f"{level:>6} {name:>12}: kept {r['kept']}/{r['episodes']}, mean return "
              f"{r['mean_return']:9.1f}, mean length {r['mean_length']:8.1f} steps "
              f"({r['mean_t_end']:.1f} s)", flush=True)
    return rows


CURVE = ("steps", "episodes", "mean_return", "mean_length", "wall_s", "collect_s")
EVALUATION = ("level", "policy", "kept", "episodes", "mean_return", "mean_length", "mean_t_end")


def _write_csv(path: Path, rows: list[dict], fields: tuple[str, ...]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def main(argv: list[str] | None = None) -> dict:
    args = parse(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rate = env_rate(args.level, args.envs, args.frame_skip)
    print(f"the adapter alone: {rate:.0f} steps/s ({args.envs} copies, random actions)")
    untrained, model, rows, wall, collect = train(args, out)
    steps = model.num_timesteps
    print(f"learning: {steps} steps in {wall:.1f} s, {steps / wall:.0f} steps/s; collecting "
          f"the rollouts {collect:.1f} s ({steps / collect:.0f} steps/s), the updates the rest")
    seeds = range(EVAL_SEED0, EVAL_SEED0 + args.eval_seeds)
    t0 = time.perf_counter()
    table = []
    for level in args.eval_levels:
        table += evaluate({"PPO": model, "untrained": untrained}, level, args.frame_skip,
                          seeds)
    _write_csv(out / "evaluation.csv", table, EVALUATION)
    summary = {"command": f"python examples/rl_ppo.py --steps {args.steps} --level "
                          f"{args.level} --envs {args.envs} --frame-skip {args.frame_skip} "
                          f"--seed {args.seed} --eval-seeds "
                          f"{args.eval_seeds} --threads {args.threads} --gamma "
                          f"{args.gamma:g} --gae-lambda {args.gae_lambda:g} --log-std-init "
                          f"{args.log_std_init:g} "
                          f"--batch-size {args.batch_size} --n-steps {args.n_steps}"
                          + (" --normalise-reward" if args.normalise_reward else "")
                          + (f" --sde --sde-sample-freq {args.sde_sample_freq}" if args.sde
                             else "")
                          + f" --eval-levels {','.join(args.eval_levels)}",
               "usvtrack": usvtrack.__version__, "env_steps_per_s": rate,
               "learn_steps": steps, "learn_wall_s": wall, "learn_steps_per_s": steps / wall,
               "collect_wall_s": collect, "collect_steps_per_s": steps / collect,
               "evaluation_wall_s": time.perf_counter() - t0, "curve_points": len(rows)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


if __name__ == "__main__":
    main()
