"""usvtrack: simulate and evaluate trajectory tracking of underactuated USVs.

Exit status: 0 success; 1 a run finished with a non-``ok`` status (its outputs are written);
2 bad input (one line on stderr naming the field, the value and what is allowed); 130 and 143
interrupted by SIGINT (Ctrl-C) and SIGTERM (one line saying what was kept).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import sys
from pathlib import Path

from .core.files import atomic_dir, check_out
from .core.params import ConfigError

__all__ = ["main", "entry"]


class _Parser(argparse.ArgumentParser):
    def __init__(self, *a, **kw) -> None:
        kw.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"usvtrack: error: {message} (see 'usvtrack {self._sub} --help')\n")

    _sub = ""


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {n}")
    return n


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {x:g}")
    return x


def _fraction(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0 and < 1, got {text!r}") from None
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"must be a number >= 0 and < 1, got {x:g}")
    return x


_OVERWRITE = "replace a non-empty --out (removed only once the new outputs are complete)"
_DASK = "tcp://HOST:PORT of a Dask scheduler, or local:N for a LocalCluster of N workers"
_DASK_TIMEOUT = "seconds to wait for the Dask scheduler before giving up"


def _add_paper(sub) -> None:
    pp = sub.add_parser("paper", help="run the paper's four scenarios and write report.md")
    pp._sub = "paper"
    pp.add_argument("--out", required=True, help="output directory (absent or empty)")
    pp.add_argument("--csv-every", type=_positive_int, default=10, metavar="N",
                    help="keep every N-th sample in each timeseries.csv (metrics and figures "
                    "use every sample)")
    pp.add_argument("--no-figures", action="store_true", help="skip the figures")
    pp.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    _figure_options(pp)


def _paper_parser() -> argparse.ArgumentParser:
    """The parser of ``usvtrack paper`` alone: the full one imports the configuration (for the
    presets' names in its help), which ``usvtrack paper`` leaves to its simulation process."""
    p = _Parser(prog="usvtrack", description=__doc__.split("\n")[0])
    _add_paper(p.add_subparsers(dest="cmd", required=True, parser_class=_Parser))
    return p


def _parser() -> argparse.ArgumentParser:
    from . import __version__
    from .config import PRESETS
    from .studies.compare import VARIANTS

    p = _Parser(prog="usvtrack", description=__doc__.split("\n")[0])
    p.add_argument("--version", action="version", version=f"usvtrack {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    c = sub.add_parser("config", help="print a complete, commented scenario file for a preset")
    c._sub = "config"
    c.add_argument("preset", help="one of: " + ", ".join(PRESETS))
    c.add_argument("--quantizer", default=None, choices=("hlq", "log", "uniform", "none"),
                   help="quantizer of both channels (default: the preset's; hlq is the paper's)")
    c.add_argument("--minimal", action="store_true",
                   help="write keys at their component's default commented out, so that "
                   "selecting another component keeps only what the preset changed")

    r = sub.add_parser("run", help="run one scenario file (or preset) and write its outputs")
    r._sub = "run"
    r.add_argument("config", help="scenario TOML file, or a preset name")
    r.add_argument("--out", required=True, help="output directory (absent or empty)")
    r.add_argument("--log-every", type=_positive_int, default=None, metavar="N",
                   help="record every N-th control sample (None: simulation.log_every); "
                   "metrics use every sample")
    r.add_argument("--record", default="parquet", choices=("parquet", "csv"),
                   help="file of the record: timeseries.parquet (compact, exact) or "
                   "timeseries.csv (exact text, about 2.5 times larger)")
    r.add_argument("--no-figures", action="store_true", help="skip the figures")
    r.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    r.add_argument("--no-jit", action="store_true",
                   help="run every kernel as plain Python, uncompiled (the same bits; for "
                        "writing a component: an error is a traceback ending in its line)")
    _figure_options(r)

    _add_paper(sub)

    ls = sub.add_parser("presets", help="list the built-in presets")
    ls._sub = "presets"

    co = sub.add_parser("components", help="list every registered component by kind, with its "
                        "description and source; or one component whole: its parameters, "
                        "defaults, units, ranges, signals and states")
    co._sub = "components"
    co.add_argument("name", nargs="?", default=None,
                    help="a component's name (e.g. gnss, otter, pid-los): show it whole")
    co.add_argument("--kind", default=None, help="the kind, where a name is used by several "
                    "(e.g. ideal: link, thruster, sensor)")

    cp = sub.add_parser("compare", help="one scenario under several controller/quantizer "
                        "variants: overlay figures and a table")
    cp._sub = "compare"
    cp.add_argument("scenario", help="scenario TOML file or preset name")
    cp.add_argument("--out", required=True, help="output directory (absent or empty)")
    cp.add_argument("--variants", default=",".join(VARIANTS),
                    help="comma-separated, of: " + "; ".join(f"{k} ({v[0]})"
                                                             for k, v in VARIANTS.items()))
    cp.add_argument("--no-figures", action="store_true", help="skip the overlay figures")
    cp.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    _figure_options(cp)

    mc = sub.add_parser("montecarlo", help="the robustness Monte Carlo (two halves) or the "
                        "stress suite (one study per family): tables, failures as scenario "
                        "files, histograms")
    mc._sub = "montecarlo"
    mc.add_argument("--suite", default="default", choices=("default", "stress"),
                    help="default: the robustness study's two halves; stress: one study per "
                    "family of widened conditions (docs/robust.md)")
    mc.add_argument("--controller", default="paper", choices=("paper", "robust"),
                    help="controller to test, on the base preset's scenario (every family)")
    mc.add_argument("--base", default="I", help="base scenario: I, II, III or IV")
    mc.add_argument("--cases", type=_positive_int, default=None, metavar="N",
                    help="at least 2: cases in all (half in each half) for the default suite "
                    "(None: 1000), cases per family for stress (None: 200)")
    mc.add_argument("--seed", type=int, default=20261213, help="study seed, an integer >= 0")
    mc.add_argument("--sensor", default="ideal", choices=("ideal", "rtk", "dgnss", "sbas"),
                    help="what the law sees: the true state, or a GNSS grade in the paper "
                    "vessel's units with a sensor seed per case (docs/sensors.md)")
    mc.add_argument("--families", default=None, metavar="F,G",
                    help="only these studies of the suite (halves or families, comma-separated; "
                    "default: all)")
    mc.add_argument("--estimator", default="none", choices=("none", "kalman"),
                    help="what the law reads of the sensor: its measurement, or the kinematic "
                    "Kalman filter told the grade")
    mc.add_argument("--out", required=True, help="output directory")
    _pool_options(mc)
    mc.add_argument("--no-progress", action="store_true", help="no progress output")
    _figure_options(mc)

    bm = sub.add_parser("benchmark", help="every controller of a suite on every scenario: "
                        "leaderboard.csv/.md/.tex and overlay figures")
    bm._sub = "benchmark"
    bm.add_argument("suite", help="a suite file, or a built-in suite: standard, quick")
    bm.add_argument("--out", required=True, help="output directory (resumed if it holds the "
                    "same suite's benchmark)")
    _pool_options(bm)
    bm.add_argument("--no-figures", action="store_true", help="skip the overlay figures")
    bm.add_argument("--feasibility", action="store_true",
                    help="decide each scenario with the feasibility oracle (CasADi) and show "
                    "the verdicts beside the leaderboard; cached per scenario, the first "
                    "decision of a scenario costs some hundreds of its simulations")
    bm.add_argument("--overwrite", action="store_true",
                    help="replace an output directory that holds something else")
    bm.add_argument("--no-progress", action="store_true", help="no progress output")

    tu = sub.add_parser("tune", help="seeded random search of a controller's declared gains on "
                        "a suite's training scenarios: a TOML fragment of the best")
    tu._sub = "tune"
    tu.add_argument("controller", help="a controller that declares tunable gains")
    tu.add_argument("--suite", required=True, help="a suite file, or a built-in suite")
    tu.add_argument("--out", required=True, help="output directory (resumed: same search)")
    tu.add_argument("--candidates", type=_positive_int, default=64, metavar="N",
                    help="gain sets drawn")
    tu.add_argument("--seed", type=int, default=2026, help="seed of the draws, an integer >= 0")
    tu.add_argument("--vessel", default=None, metavar="NAME",
                    help="tune for one vessel model: only the training scenarios of that "
                    "vessel (None: every training scenario)")
    _pool_options(tu)
    tu.add_argument("--no-progress", action="store_true", help="no progress output")

    fe = sub.add_parser("feasibility", help="is the prescribed bound achievable at all? an "
                        "optimal-control witness replayed through the simulator, a proof that "
                        "it is not, or undecided (needs CasADi: usvtrack[optimal])")
    fe._sub = "feasibility"
    fe.add_argument("config", help="scenario TOML file, or a preset name")
    fe.add_argument("--out", required=True, help="output directory (absent or empty): "
                    "feasibility.json, and witness.toml when feasible")
    fe.add_argument("--horizon", type=_positive_float, default=None, metavar="S",
                    help="seconds to decide (None: the scenario's simulation.T)")
    fe.add_argument("--grid", type=_positive_float, default=None, metavar="S",
                    help="the optimiser's control interval [s], a multiple of 8 Ts (None: the "
                    "smallest with at most 300 intervals over the horizon)")
    fe.add_argument("--margin", type=_fraction, default=0.1,
                    help="the optimiser keeps R_e <= (1 - margin) b1")
    fe.add_argument("--rounds", type=_positive_int, default=3, metavar="N",
                    help="solve-track-replay rounds at most per kind of plan, nominal then "
                    "robust (the replay's force error fed into the next solve)")
    fe.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    fe.add_argument("--no-progress", action="store_true", help="no progress output")

    en = sub.add_parser("envelope", help="is a scenario's reference inside its vessel's "
                        "envelope? speed, turning rate, speed gains and losses against what "
                        "the vessel can do under its force limits (exit 1 when outside)")
    en._sub = "envelope"
    en.add_argument("config", help="scenario TOML file, or a preset name")
    en.add_argument("--dt", type=_positive_float, default=0.05, metavar="S",
                    help="the reference's sampling interval [s]")

    mv = sub.add_parser("manoeuvre", help="a turning circle or zig-zag of a vessel model: "
                        "figures and the usual numbers")
    mv._sub = "manoeuvre"
    mv.add_argument("model", help="vessel model (see 'usvtrack components')")
    mv.add_argument("kind", choices=("turning-circle", "zigzag"), help="the manoeuvre")
    mv.add_argument("--out", required=True, help="output directory (absent or empty)")
    mv.add_argument("--speed", type=_positive_float, default=None,
                    help="approach speed [m/s] (None: the model's default)")
    mv.add_argument("--tau-r", type=_positive_float, default=None,
                    help="yaw moment (None: the model's default)")
    mv.add_argument("--angle", type=_positive_float, default=10.0,
                    help="zig-zag heading change that flips the moment [deg]")
    mv.add_argument("--T", type=_positive_float, default=None, help="duration [s] (None: "
                    "600 for the turning circle, 300 for the zig-zag)")
    mv.add_argument("--no-figures", action="store_true", help="skip the figure")
    mv.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    _figure_options(mv)

    pl = sub.add_parser("plot", help="redraw the figures of a run directory written by "
                        "'usvtrack run' (another --format or --style), without simulating")
    pl._sub = "plot"
    pl.add_argument("run_dir", metavar="RUN_DIR", help="a directory written by 'usvtrack run'")
    pl.add_argument("--out", required=True, help="directory for the figures")
    pl.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
    _figure_options(pl)

    an = sub.add_parser("animate", help="an animation (GIF, or MP4 with ffmpeg) of a run "
                        "directory written by 'usvtrack run'")
    an._sub = "animate"
    an.add_argument("run_dir", help="a directory written by 'usvtrack run'")
    an.add_argument("--out", required=True, help="the animation file, .gif or .mp4")
    an.add_argument("--fps", type=_positive_int, default=20, help="frames per second")
    an.add_argument("--duration", type=_positive_float, default=10.0,
                    help="length of the animation [s] (the run is spread over it)")
    an.add_argument("--width", type=_positive_int, default=640, help="pixels")
    an.add_argument("--height", type=_positive_int, default=480, help="pixels")
    an.add_argument("--hull-length", type=_positive_float, default=None, metavar="L",
                    help="drawn hull length [m] (None: a 25th of the plot's extent)")
    an.add_argument("--no-progress", action="store_true", help="no progress output")

    sw = sub.add_parser("sweep", help="run or resume a study (see also: sweep rerun | export | "
                        "report)", epilog="Also: 'usvtrack sweep rerun DIR CASE --out D' (full "
                        "outputs of one stored case), 'usvtrack sweep export DIR' (cases as "
                        "parquet or csv), 'usvtrack sweep report DIR' (report.md and figures); "
                        "each has its own --help.")
    sw._sub = "sweep"
    sw.add_argument("study", help="study TOML file")
    sw.add_argument("--out", required=True, help="study directory (results.sqlite); absent, "
                    "empty, or holding this same study (which is then resumed)")
    _pool_options(sw)
    sw.add_argument("--chunk-size", type=_positive_int, default=None, metavar="N",
                    help="cases per task (default: at least 64 cases or 2**19 samples, "
                         "but at least 4 tasks per worker)")
    sw.add_argument("--keep-timeseries", action="store_true",
                    help="also write every case's record to DIR/timeseries/<case>.npz")
    sw.add_argument("--force-new", action="store_true",
                    help="discard results of a different study (or code version) stored in DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress output")
    return p


def _pool_options(p: argparse.ArgumentParser) -> None:
    """Where a study's cases run: local worker processes or a Dask scheduler."""
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="local worker processes (None: all CPUs)")
    p.add_argument("--dask", default=None, metavar="ADDR", help=_DASK)
    p.add_argument("--dask-timeout", type=_positive_float, default=10.0, metavar="S",
                   help=_DASK_TIMEOUT)


def _check_pool(args: argparse.Namespace) -> None:
    """A ``--dask`` scheduler (of :func:`_pool_options`) that cannot be reached is an error
    before anything is created."""
    if args.dask is not None:
        from .studies.sweep import check_dask

        check_dask(args.dask, args.dask_timeout)


def _figure_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", default="png", choices=("png", "pdf", "svg"),
                   help="file format of the figures")
    p.add_argument("--style", default="default", choices=("default", "paper"),
                   help="'paper': serif fonts, column-width figures (use with pdf or svg)")


def _sweep_parser(verb: str) -> argparse.ArgumentParser:
    p = _Parser(prog=f"usvtrack sweep {verb}")
    p._sub = f"sweep {verb}"
    p.add_argument("dir", help="study directory")
    if verb == "rerun":
        p.add_argument("case", help="case id, e.g. c000042")
        p.add_argument("--out", required=True, help="output directory of the rerun")
        p.add_argument("--record", default="parquet", choices=("parquet", "csv"),
                       help="file of the record")
        p.add_argument("--no-figures", action="store_true", help="skip the figures")
        p.add_argument("--overwrite", action="store_true", help=_OVERWRITE)
        _figure_options(p)
    elif verb == "report":
        _figure_options(p)
    elif verb == "export":
        p.add_argument("--format", default="parquet", choices=("parquet", "csv"),
                       help="file format")
        p.add_argument("--to", default=None, help="file to write (None: DIR/cases.FORMAT)")
    return p


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like KeyboardInterrupt for SIGINT."""

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.args == self.args

    __hash__ = BaseException.__hash__


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


#: what an interrupt leaves behind, set by the command that is running
_kept = ["nothing was written"]


def _quiet_interrupt(unraisable) -> None:
    """``sys.unraisablehook`` of the command: a Ctrl-C that lands inside a destructor (a
    library's ``__del__`` run while the stack unwinds) is not one more message — the one
    interrupt line says what happened; any other unraisable error prints as Python prints it."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt):
        return
    sys.__unraisablehook__(unraisable)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``usvtrack`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    hook, sys.unraisablehook = sys.unraisablehook, _quiet_interrupt
    try:
        if len(argv) >= 2 and argv[0] == "sweep" and argv[1] in ("rerun", "export", "report"):
            args = _sweep_parser(argv[1]).parse_args(argv[2:])
            args.cmd = f"sweep-{argv[1]}"
        elif argv[:1] == ["paper"]:
            args = _paper_parser().parse_args(argv)
        else:
            args = _parser().parse_args(argv)
        if hasattr(args, "style") and args.cmd != "paper":  # paper: after its first process
            from .outputs.plots import figure_options

            figure_options(args.format, args.style)
        return _dispatch(args)
    except ConfigError as exc:
        print(f"usvtrack: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print(f"usvtrack: interrupted (SIGINT); {_kept[0]}", file=sys.stderr)
        return 130
    except Terminated:
        print(f"usvtrack: terminated (SIGTERM); {_kept[0]}", file=sys.stderr)
        return 143
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = hook


def entry() -> None:
    """The ``usvtrack`` command: :func:`main`, then exit. Once the command's work is done, a
    late Ctrl-C or SIGTERM cannot interrupt the interpreter's shutdown into a bare signal death."""
    try:
        code = main()
    except KeyboardInterrupt:  # in the instant between main's return and the line below
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _exit(code)


def _exit(code: int) -> None:
    """Exit with ``code``. Every output is whole by now (written atomically, stores and pools
    closed), so when no child process or thread is left the interpreter's teardown — the
    garbage of numba's and matplotlib's objects, 0.15–0.2 s after ``usvtrack paper`` — is
    skipped; otherwise the usual exit waits for them."""
    import multiprocessing
    import threading

    alive = [t for t in threading.enumerate()
             if t is not threading.main_thread() and not t.daemon]
    if alive or multiprocessing.active_children():
        sys.exit(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing more to say there
            pass
    os._exit(code)


def _dispatch(args: argparse.Namespace) -> int:
    if args.cmd == "paper":  # before the numerics are imported: see outputs.report._Paper
        from .outputs.report import run_paper

        check_out(args.out, args.overwrite)
        with atomic_dir(args.out, args.overwrite) as tmp:
            run_paper(tmp, csv_every=args.csv_every, figures=not args.no_figures,
                      format=args.format, style=args.style,
                      echo=lambda s: print(s.replace(str(tmp), args.out)))
        return 0
    from . import config as cfg

    if args.cmd == "presets":
        for name in cfg.PRESETS:
            print(f"{name:<24} {cfg.preset(name).description}")
        return 0
    if args.cmd == "components":
        from . import REGISTRIES

        if args.name is not None:
            return _component(args.name, args.kind, REGISTRIES, cfg)
        for kind, reg in REGISTRIES.items():
            print(f"{kind} ({reg.key} = ...):")
            for name, comp in reg.items():
                print(f"  {name:<12} {comp.description}  [{comp.source}]")
        return 0
    if args.cmd == "config":
        if args.preset not in cfg.PRESETS:
            raise ConfigError("preset", args.preset,
                              f"unknown preset; known: {', '.join(cfg.PRESETS)}")
        s = cfg.preset(args.preset)
        if args.quantizer is not None:
            s = s.set_all([("quantizer.u.kind", args.quantizer),
                           ("quantizer.r.kind", args.quantizer)])
        sys.stdout.write(cfg.dumps(s, minimal=args.minimal))
        return 0
    if args.cmd == "run":
        return _run(args, cfg)
    if args.cmd == "compare":
        from .studies.compare import compare, variant

        scenario = cfg.load_config(args.scenario)
        names = [n.strip() for n in args.variants.split(",") if n.strip()]
        for n in names:
            variant(scenario, n)
        check_out(args.out, args.overwrite)
        with atomic_dir(args.out, args.overwrite) as tmp:
            compare(scenario, tmp, names, figures=not args.no_figures)
        print(f"table: {Path(args.out) / 'compare.md'}")
        return 0
    if args.cmd == "montecarlo":
        return _montecarlo(args, cfg)
    if args.cmd == "benchmark":
        return _benchmark(args)
    if args.cmd == "tune":
        return _tune(args)
    if args.cmd == "sweep":
        return _sweep(args)
    if args.cmd == "sweep-rerun":
        from .studies.sweep import rerun_case

        check_out(args.out, args.overwrite)
        r = rerun_case(args.dir, args.case, args.out, figures=not args.no_figures,
                       format=args.record, overwrite=args.overwrite)
        print(f"{args.case}: {r.status} — {r.message}; outputs in {args.out}")
        return 0 if r.ok else 1
    if args.cmd == "feasibility":
        return _feasibility(args, cfg)
    if args.cmd == "envelope":
        from .studies.envelope import check, report

        c = check(cfg.load_config(args.config), args.dt)
        print(report(c))
        return 0 if c["inside"] else 1
    if args.cmd == "manoeuvre":
        from .studies.manoeuvre import manoeuvre

        check_out(args.out, args.overwrite)
        nums = manoeuvre(args.model, args.kind, args.out, speed=args.speed, tau_r=args.tau_r,
                         angle_deg=args.angle, T=args.T, figures=not args.no_figures,
                         overwrite=args.overwrite)
        units = nums.pop("units")
        for k, v in nums.items():
            if v == "":
                continue  # no note
            value = f"{v:.4g}" if isinstance(v, float) else str(v)
            print(f"{k:<20} {value}" + (f" {units[k]}" if k in units and v is not None
                                        else ""))
        return 0
    if args.cmd == "plot":
        from .sim.result import Result

        result = Result.load(args.run_dir)  # a bad RUN_DIR creates nothing
        check_out(args.out, args.overwrite)
        from .outputs.plots import save_figures

        with atomic_dir(args.out, args.overwrite) as tmp:
            paths = save_figures(result, tmp)
        print(f"{len(paths)} figures of {result.config.name} ({len(result)} recorded rows) in "
              f"{args.out}")
        return 0
    if args.cmd == "animate":
        from .outputs.animate import animate, print_progress

        path = animate(args.run_dir, args.out, fps=args.fps, duration=args.duration,
                       width=args.width, height=args.height, hull_length=args.hull_length,
                       progress=None if args.no_progress else print_progress)
        print(f"animation: {path}")
        return 0
    if args.cmd == "sweep-export":
        from .studies.sweep import export

        print(export(args.dir, args.format, args.to))
        return 0
    if args.cmd == "sweep-report":
        from .studies.sweep import report

        print(report(args.dir))
        return 0
    raise AssertionError(args.cmd)  # pragma: no cover


def _run(args: argparse.Namespace, cfg) -> int:
    if args.no_jit:
        from .core.jit import NO_JIT_ENV

        os.environ[NO_JIT_ENV] = "1"
    scenario = cfg.load_config(args.config)
    check_out(args.out, args.overwrite)  # before the run: a bad --out wastes no time
    from .sim.metrics import rms_label, shown_status
    from .sim.simulate import simulate

    result = simulate(scenario, log_every=args.log_every)
    with atomic_dir(args.out, args.overwrite) as tmp:
        result.write(tmp, format=args.record)
        if not args.no_figures:
            from .outputs.plots import save_figures

            save_figures(result, tmp)
    s = result.summary
    print(f"{scenario.name}: {shown_status(s)} — {s['message']}")
    rms = s["rms_R_e_last_50s"]
    print(f"max R_n = {s['max_R_n']:.4f}, RMS R_e ({rms_label(s)}) = "
          f"{'n/a' if rms is None else format(rms, '.4g')}, "
          f"transmissions u/r = {s['transmissions_u']}/{s['transmissions_r']}; "
          f"outputs in {args.out}")
    for w in s.get("warnings", []):
        print(f"warning: {w}")
    return 0 if result.ok else 1


def _feasibility(args: argparse.Namespace, cfg) -> int:
    """``usvtrack feasibility``: every input checked before DIR is created; one verdict line."""
    from .studies.feasibility import check_options, feasibility

    scenario = cfg.load_config(args.config)
    check_options(scenario, args.horizon, args.grid, args.margin)
    check_out(args.out, args.overwrite)
    echo = None if args.no_progress else (lambda s: print(f"  {s}", file=sys.stderr, flush=True))
    with atomic_dir(args.out, args.overwrite) as tmp:
        doc = feasibility(scenario, tmp, horizon=args.horizon, grid=args.grid,
                          margin=args.margin, rounds=args.rounds, echo=echo)
    out = Path(args.out)
    w, v = doc["witness"], doc["verdict"]
    if v == "feasible":
        why = (f"the witness keeps max R_n = {w['max_R_n']:.4f} < 1, replayed through the "
               f"simulator (status ok): {out / 'witness.toml'}")
    elif v == "infeasible":
        why = f"proof by the speed envelope: {doc['certificate']['statement']}"
    else:
        why = (f"no witness (the best replay: {w['status']}, max R_n = {w['max_R_n']:.4f}) and "
               "no certificate applies")
    print(f"{scenario.name}: {v} over {doc['horizon_s']:g} s — {why}; "
          f"{out / 'feasibility.json'} ({doc['wall_s']:.0f} s)")
    return 0


def _component(name: str, kind: str | None, registries, cfg) -> int:
    """``usvtrack components NAME``: each component of that name (of ``kind``), whole."""
    from .core.component import SLOTS
    from .core.params import suggest

    if kind is not None and kind not in registries:
        raise ConfigError("--kind", kind, "unknown kind" + suggest(kind, registries)
                          + f"; kinds: {', '.join(registries)}")
    found = [(k, reg) for k, reg in registries.items()
             if (kind is None or k == kind) and name in reg]
    if not found:
        known = sorted({n for k, reg in registries.items() if kind is None or k == kind
                        for n in reg.names()})
        raise ConfigError("components", name, "unknown component" + suggest(name, known)
                          + f"; known: {', '.join(known)}")
    for i, (k, reg) in enumerate(found):
        comp = reg.get(name)
        tables = [slot.table for slot in SLOTS if slot.kind == k]
        print(("\n" if i else "") + f"{k} {name}: {comp.description}")
        print(f"  source: {comp.source}")
        print("  select: " + ", ".join(f'[{t}] {reg.key} = "{name}"' for t in tables))
        params = comp.params_class
        fields = [f for f in dataclasses.fields(params) if f.metadata]
        print("  parameters:" + ("" if fields else " none"))
        for f in fields:  # the declared defaults (an example's values could be made up)
            value = f.default_factory() if f.default is dataclasses.MISSING else f.default
            print(f"    {f.name} = {cfg._fmt(value)}{cfg._comment(params, f.name)}")
        print("  signals: " + (", ".join(comp.signal_names) or "none"))
        print("  states: " + (", ".join(comp.state_names) or "none"))
    return 0


def _montecarlo(args: argparse.Namespace, cfg) -> int:
    from .studies.montecarlo import run_montecarlo

    if args.seed < 0:
        raise ConfigError("--seed", args.seed, "must be an integer >= 0")
    base = f"{args.controller}-{args.base.split('-')[-1]}"
    if base not in cfg.PRESETS:
        raise ConfigError("--base", args.base, "must be one of I, II, III, IV")
    if args.cases is not None and args.cases < 2:
        raise ConfigError("--cases", args.cases, "must be an integer >= 2")
    _check_pool(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", args.out, "must be a directory (a file of that name exists)")
    part = "half" if args.suite == "default" else "family"
    _kept[0] = (f"the finished cases are kept in {out}/<{part}>/results.sqlite; the same "
                "command resumes the Monte Carlo")
    run_montecarlo(out, suite=args.suite, cases=args.cases, seed=args.seed, base=base,
                   workers=args.workers, dask=args.dask, dask_timeout=args.dask_timeout,
                   progress=not args.no_progress, sensor=args.sensor, estimator=args.estimator,
                   families=None if args.families is None else args.families.split(","))
    print(f"table: {out / 'montecarlo.md'}")
    return 0


def _benchmark(args: argparse.Namespace) -> int:
    from .studies.benchmark import load_suite, run_benchmark

    suite = load_suite(args.suite)
    _check_pool(args)
    if args.feasibility:
        from .models.symbolic import casadi

        casadi()  # missing: one line before anything runs
    _kept[0] = (f"the finished cases are kept in {args.out}/studies/; the same command "
                "resumes the benchmark")
    rows = run_benchmark(suite, args.out, workers=args.workers, dask=args.dask,
                         dask_timeout=args.dask_timeout, figures=not args.no_figures,
                         overwrite=args.overwrite, progress=not args.no_progress,
                         feasibility=args.feasibility)
    ok = sum(r["status"] == "ok" for r in rows)
    print(f"{len(rows)} runs ({ok} ok); leaderboard: {Path(args.out) / 'leaderboard.md'}")
    if args.feasibility:
        from .studies.benchmark import VERDICTS, lost_bound, verdicts_of

        for name, v in verdicts_of(args.out).items():
            lost = [r["controller"] for r in rows if r["scenario"] == name
                    and v["verdict"] == "feasible" and lost_bound(r)]
            print(f"  {name}: {v['verdict']}" + (f" (lost by: {', '.join(lost)})" if lost
                                                 else ""))
        print(f"verdicts: {Path(args.out) / VERDICTS}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    from .studies.benchmark import load_suite
    from .studies.tune import run_tuning

    if args.seed < 0:
        raise ConfigError("--seed", args.seed, "must be an integer >= 0")
    suite = load_suite(args.suite)
    _check_pool(args)
    _kept[0] = (f"the finished candidates are kept in {args.out}/studies/; the same command "
                "resumes the search")
    r = run_tuning(args.controller, suite, args.out, candidates=args.candidates,
                   seed=args.seed, workers=args.workers, dask=args.dask,
                   dask_timeout=args.dask_timeout, progress=not args.no_progress,
                   vessel=args.vessel)
    what = (f"candidate {r['best']} scores {r['score']:.6g} (defaults {r['default_score']:.6g})"
            if r["improved"] else f"no candidate beat the defaults ({r['default_score']:.6g})")
    print(f"{args.controller}: {what}; gains: {Path(args.out) / 'tuned.toml'}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .studies.study import load_study
    from .studies.sweep import STORE, run_study, stored_digest

    study = load_study(args.study)  # every case valid before anything is created
    _check_pool(args)
    out = Path(args.out)
    if stored_digest(out) is None:  # a directory holding a study is run_study's to judge
        others = out.is_dir() and any(not p.name.startswith(STORE) for p in out.iterdir())
        if others or not out.is_dir():  # a sweep never writes beside other outputs
            check_out(out, replace=None)
    _kept[0] = (f"every finished chunk is kept in {out / STORE}; run the same command again to "
                "resume")
    res = run_study(study, out, workers=args.workers, dask=args.dask,
                    dask_timeout=args.dask_timeout, chunk_size=args.chunk_size,
                    keep_timeseries=args.keep_timeseries, force_new=args.force_new,
                    progress=not args.no_progress)
    print(f"{res['finished']}/{res['cases']} cases in {out / STORE} ({res['ran']} run now)")
    return 0
