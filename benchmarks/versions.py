"""The speed of this checkout against an earlier commit, measured in the same run.

    python benchmarks/versions.py b5ecc75            # 4 interleaved rounds (about 2 minutes)
    python benchmarks/versions.py b5ecc75 --rounds 6

The commit is checked out into a temporary git worktree; each round runs the same timing
script (:data:`ROUND`) in a fresh process for each tree, alternately, each tree with its own
warm compile cache (``USVTRACK_CACHE_DIR``, compiled before the first round), the package
imported from the tree's ``src`` (``PYTHONPATH``). The rows are the default scenario's runs —
the ideal sensor, no estimator — so a slowdown of what existed before a change shows here:
one 200 s run of paper-I (200,000 samples), a block of 64 cases of 20 s and the same 64 case by
case. Each figure is the minimum over the rounds of a best-of-n inside the round; the ratio is
now/then. Machines of this kind vary by up to 2x from one minute to the next: read the ratio
of the minima, not a single pair.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: one round: prints {row: seconds} as JSON
ROUND = r'''
import json, time
import usvtrack
from usvtrack.sim.batch import simulate_batch

def best(f, n):
    ts = []
    for _ in range(n):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    return min(ts)

s = usvtrack.paper_scenario("I")
cases = [s.replace(simulation=s.simulation.replace(T=20.0),
                   initial=s.initial.replace(x=s.initial.x + 0.1 * i)) for i in range(64)]
usvtrack.simulate(s.replace(simulation=s.simulation.replace(T=0.01)))
simulate_batch(cases[:2], workers=1, vectorised=True)
simulate_batch(cases[:2], workers=1, vectorised=False)
print(json.dumps({
    "one run, paper-I, 200 s": best(lambda: usvtrack.simulate(s), 5),
    "block of 64 x 20 s": best(lambda: simulate_batch(cases, workers=1, vectorised=True), 3),
    "64 x 20 s case by case": best(lambda: simulate_batch(cases, workers=1,
                                                          vectorised=False), 3)}))
'''


def _round(src: Path, cache: Path) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(src), "USVTRACK_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", ROUND], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rev", help="the earlier commit")
    ap.add_argument("--rounds", type=int, default=4)
    args = ap.parse_args()
    if args.rounds < 1:
        print("versions.py: --rounds must be >= 1", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="usvtrack-versions-") as tmp:
        tree = Path(tmp) / "then"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                        args.rev], check=True, capture_output=True)
        try:
            trees = {"then": tree / "src", "now": ROOT / "src"}
            caches = {k: Path(tmp) / f"cache-{k}" for k in trees}
            for k in trees:  # compile both before the clock matters
                _round(trees[k], caches[k])
            rounds: dict[str, list[dict[str, float]]] = {k: [] for k in trees}
            for i in range(args.rounds):
                for k in trees:
                    rounds[k].append(_round(trees[k], caches[k]))
                print(f"round {i + 1}/{args.rounds} done", file=sys.stderr)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], capture_output=True)
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip()
    print(f"| row | {args.rev} [s] | {rev} (this checkout) [s] | now / then |")
    print("|---|---|---|---|")
    for row in rounds["now"][0]:
        then = min(r[row] for r in rounds["then"])
        now = min(r[row] for r in rounds["now"])
        print(f"| {row} | {then:.4f} | {now:.4f} | {now / then:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
