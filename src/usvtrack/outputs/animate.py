"""Animations of a run: ``usvtrack animate RUN_DIR --out run.gif``.

The vessel's and the target's hull outlines, the prescribed bound ``b1(t)`` as a circle around
the target, the vessel's trail, the time and the run's status, and the sent commands as bars.
Pillow writes GIFs (no external program needed); ``.mp4`` needs ffmpeg on the PATH.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402

from ..config import load_config  # noqa: E402
from ..control.funnel import b1 as b1_of_t  # noqa: E402
from ..core.params import ConfigError  # noqa: E402
from ..core.status import status_label  # noqa: E402
from ..sim.result import read_record as _read_record  # noqa: E402

__all__ = ["animate", "read_record", "hull"]


def read_record(run_dir: str | Path) -> dict[str, np.ndarray]:
    """The recorded signals of a run directory (``timeseries.parquet`` or ``.csv``)."""
    names, data = _read_record(Path(run_dir))
    return {c: data[:, i] for i, c in enumerate(names)}


def hull(x: float, y: float, psi: float, length: float) -> np.ndarray:
    """A boat-shaped outline (bow at +x) of ``length``, placed at ``(x, y)`` heading ``psi``."""
    L, B = length, length / 3.0
    pts = np.array([[0.5 * L, 0.0], [0.2 * L, 0.5 * B], [-0.5 * L, 0.5 * B],
                    [-0.5 * L, -0.5 * B], [0.2 * L, -0.5 * B]])
    c, s = np.cos(psi), np.sin(psi)
    return pts @ np.array([[c, s], [-s, c]]) + (x, y)


def animate(run_dir: str | Path, out: str | Path, *, fps: int = 20, duration: float = 10.0,
            width: int = 640, height: int = 480, hull_length: float | None = None,
            progress: Callable[[int, int], None] | None = None) -> Path:
    """Write an animation of the run in ``run_dir`` to ``out`` (``.gif``, or ``.mp4``).

    ``fps × duration`` frames, spread evenly over the run's recorded time, at ``width ×
    height`` pixels. Returns the path.
    """
    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ConfigError("--out", str(out), "must end in .gif or .mp4")
    if out.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise ConfigError("--out", str(out), "an .mp4 needs ffmpeg on the PATH; write a .gif")
    cfg = load_config(Path(run_dir) / "config.toml")
    rec = read_record(run_dir)
    summary_path = Path(run_dir) / "summary.json"
    status = (status_label(json.loads(summary_path.read_text())["status"])  # an older run's too
              if summary_path.exists() else "?")
    t = rec["t"]
    n_frames = max(1, int(round(fps * duration)))
    idx = np.linspace(0, t.size - 1, n_frames).round().astype(int)
    xs = np.concatenate([rec["x"], rec["x_d"]])
    ys = np.concatenate([rec["y"], rec["y_d"]])
    span = max(np.ptp(xs), np.ptp(ys), 1e-6)
    L = hull_length or span / 25.0
    dpi = 100
    fs = max(5.0, 9.0 * min(width / 640.0, height / 480.0))  # fonts scale with the frame
    with plt.rc_context({"font.size": fs, "axes.titlesize": fs, "axes.labelsize": fs,
                         "xtick.labelsize": 0.85 * fs, "ytick.labelsize": 0.85 * fs}):
        return _animate(cfg, rec, status, idx, n_frames, L, fs, span, fps, width, height, dpi,
                        out, progress)


def _animate(cfg, rec, status, idx, n_frames, L, fs, span, fps, width, height, dpi, out,
             progress) -> Path:
    t = rec["t"]
    xs = np.concatenate([rec["x"], rec["x_d"]])
    ys = np.concatenate([rec["y"], rec["y_d"]])
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    fig.suptitle(cfg.name, fontsize=0.9 * fs, x=0.02, ha="left")
    ax = fig.add_axes((0.1, 0.1, 0.64, 0.8))
    bars = fig.add_axes((0.84, 0.2, 0.12, 0.6))
    pad = 0.1 * span + L
    ax.set_xlim(xs.min() - pad, xs.max() + pad)
    ax.set_ylim(ys.min() - pad, ys.max() + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.plot(rec["x_d"], rec["y_d"], color="0.75", lw=0.8, ls="--")
    trail, = ax.plot([], [], color="tab:blue", lw=1.0)
    vessel = plt.Polygon(hull(0, 0, 0, L), closed=True, color="tab:blue")
    target = plt.Polygon(hull(0, 0, 0, L), closed=True, color="k", alpha=0.6)
    bound = plt.Circle((0, 0), 1.0, fill=False, color="tab:red", lw=1.0)
    for p in (vessel, target, bound):
        ax.add_patch(p)
    label = ax.set_title("")
    q_u = rec.get("Q_tau_u", np.zeros_like(t))
    q_r = rec.get("Q_tau_r", np.zeros_like(t))
    scale, what = bar_scales(cfg, t, q_u, q_r, idx)
    rects = bars.bar([0, 1], [0, 0], color=["tab:blue", "tab:orange"])
    bars.set_ylim(-1.05, 1.05)
    bars.set_xticks([0, 1], ["u", "r"])
    bars.set_title(f"Q(tau) / {what}", fontsize=0.85 * fs)
    b1 = b1_of_t(t, cfg.performance)

    def draw(frame: int):
        i = idx[frame]
        trail.set_data(rec["x"][: i + 1], rec["y"][: i + 1])
        vessel.set_xy(hull(rec["x"][i], rec["y"][i], rec["psi"][i], L))
        target.set_xy(hull(rec["x_d"][i], rec["y_d"][i], rec["psi_d"][i], L))
        bound.center = (rec["x_d"][i], rec["y_d"][i])
        bound.set_radius(float(b1[i]))
        rects[0].set_height(q_u[i] / scale[0][frame])
        rects[1].set_height(q_r[i] / scale[1][frame])
        label.set_text(f"t = {t[i]:.1f} s   status: {status}")
        return trail, vessel, target, bound, *rects, label

    anim = animation.FuncAnimation(fig, draw, frames=n_frames, blit=False)
    writer = (animation.PillowWriter(fps=fps) if out.suffix == ".gif"
              else animation.FFMpegWriter(fps=fps))
    if not out.parent.is_dir():
        raise ConfigError("--out", str(out), f"cannot be written: {out.parent} is not a directory")
    tmp = out.with_name(f".{out.stem}.partial-{os.getpid()}{out.suffix}")
    try:  # whole or not at all
        anim.save(tmp, writer=writer, dpi=dpi, progress_callback=progress)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out


#: the trailing window [s] the command bars are scaled over when the commands have no limit
BAR_WINDOW = 10.0


def bar_scales(cfg, t: np.ndarray, q_u: np.ndarray, q_r: np.ndarray,
               idx: np.ndarray) -> tuple[tuple[np.ndarray, np.ndarray], str]:
    """What the command bars of each frame (rows ``idx``) divide by, per channel, and its name:
    the channel's limit where the scenario has one (:meth:`usvtrack.Scenario.command_limits`),
    else the largest ``|Q(τ)|`` over the trailing :data:`BAR_WINDOW` seconds — never the whole
    run's maximum, which the first transient sets and which leaves the bars empty after it."""
    start = np.searchsorted(t, t[idx] - BAR_WINDOW)
    out, whats = [], set()
    for q, lim in zip((np.abs(q_u), np.abs(q_r)), cfg.command_limits(), strict=True):
        if lim is not None:
            out.append(np.full(idx.size, lim))
            whats.add("limit")
        else:
            out.append(np.array([max(q[a:b + 1].max(), 1e-12)
                                 for a, b in zip(start, idx, strict=True)]))
            whats.add(f"max of the last {BAR_WINDOW:g} s")
    return (out[0], out[1]), " | ".join(sorted(whats))


def print_progress(i: int, n: int, stream=sys.stderr) -> None:
    """A progress line every tenth of the frames."""
    if n and (i + 1 == n or (i + 1) % max(1, n // 10) == 0):
        print(f"frame {i + 1}/{n}", file=stream, flush=True)
