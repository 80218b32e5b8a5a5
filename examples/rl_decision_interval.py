"""How coarse a decision interval the paper's law survives as a policy (docs/rl.md).

    python examples/rl_decision_interval.py --frame-skips 10,15,20,25 --seeds 10

For each level and frame_skip, the paper's law (``usvtrack.envs.LawPolicy``: sampled every
``frame_skip`` samples, its commands divided by the derived scales and clipped to the action
box) plays the seeded episodes of paper-I from the default initial distribution; printed: how
many kept the bound to the horizon and, of those that did not, the status and time of the end.
"""

from __future__ import annotations

import argparse

from usvtrack.envs import LEVELS, LawPolicy, TrackingEnv, run_episode


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frame-skips", default="10,15,20,25", help="comma-separated integers")
    ap.add_argument("--levels", default=",".join(LEVELS), help="comma-separated levels")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0 … N−1")
    args = ap.parse_args(argv)
    try:
        skips = [int(v) for v in args.frame_skips.split(",")]
    except ValueError:
        ap.exit(2, f"{ap.prog}: --frame-skips = {args.frame_skips!r}: must be integers >= 1\n")
    levels = args.levels.split(",")
    if args.seeds < 1 or min(skips) < 1 or not set(levels) <= set(LEVELS):
        ap.exit(2, f"{ap.prog}: --seeds and --frame-skips must be integers >= 1 and --levels "
                   f"of {', '.join(LEVELS)}\n")
    kept = {}
    for level in levels:
        for fs in skips:
            env = TrackingEnv("paper-I", level=level, frame_skip=fs)
            eps = [run_episode(env, LawPolicy(env), seed) for seed in range(args.seeds)]
            kept[level, fs] = sum(e.kept for e in eps)
            lost = ", ".join(f"{e.status} at {e.t:.1f} s" for e in eps if not e.kept)
            print(f"{level:>6} frame_skip {fs:>3}: kept {kept[level, fs]}/{args.seeds}"
                  + (f" (lost: {lost})" if lost else ""), flush=True)
    return kept


if __name__ == "__main__":
    main()
