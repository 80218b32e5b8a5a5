"""The RL examples: arguments outside their values refused in one line (exit 2), the decision
interval measurement's verdict on a frame_skip docs/rl.md says loses the bound, and (where SB3
is installed) a tiny PPO run writing its curve, evaluation and summary."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def _run(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True,
                          text=True, cwd=cwd)


@pytest.mark.parametrize("args, named", [
    (("--steps", "0"), "--steps"), (("--level", "hard"), "--level"),
    (("--gamma", "0"), "--gamma"), (("--envs", "0"), "--envs"),
])
def test_the_ppo_example_refuses_a_meaningless_argument_in_one_line(args, named, tmp_path):
    p = _run("rl_ppo.py", *args, cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0, p.stderr
    assert named in p.stderr and "must be" in p.stderr
    assert not any(tmp_path.iterdir())  # nothing written


def test_the_decision_interval_example_finds_frame_skip_25_loses_the_easy_bound(tmp_path):
    p = _run("rl_decision_interval.py", "--frame-skips", "25", "--levels", "easy", "--seeds",
             "2", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "easy frame_skip  25: kept 0/2 (lost: pp_violated at" in p.stdout


def test_a_tiny_ppo_run_writes_its_curve_evaluation_and_summary(tmp_path):
    pytest.importorskip("stable_baselines3")
    p = _run("rl_ppo.py", "--steps", "128", "--envs", "2", "--n-steps", "32", "--eval-seeds",
             "1", "--eval-levels", "easy", "--out", "o", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    with open(tmp_path / "o" / "curve.csv") as f:
        assert f.readline().startswith("steps,episodes,mean_return,mean_length")
    with open(tmp_path / "o" / "evaluation.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["policy"] for r in rows] == ["PPO", "untrained", "paper law", "no thrust",
                                           "full astern"]
    law = rows[2]
    assert law["kept"] == "1" and float(law["mean_length"]) == 3000.0  # easy: 30 s of 10 ms
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["learn_steps"] == 128 and summary["command"].startswith(
        "python examples/rl_ppo.py --steps 128")
