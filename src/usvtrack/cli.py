"""usvtrack: simulate and evaluate trajectory tracking of underactuated USVs.

Exit status: 0 success; 1 a run finished with a non-``ok`` status (its outputs are written);
2 bad input (one line on stderr naming the field, the value and what is allowed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .core.params import ConfigError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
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


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="usvtrack", description=__doc__.split("\n")[0])
    from . import __version__

    p.add_argument("--version", action="version", version=f"usvtrack {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    c = sub.add_parser("config", help="print a complete, commented scenario file for a preset")
    c._sub = "config"
    c.add_argument("preset", help="paper-I, paper-II, paper-III or paper-IV")
    c.add_argument("--quantizer", default="hlq", choices=("hlq", "log", "none"),
                   help="quantizer of both channels (default: hlq, the paper's)")

    r = sub.add_parser("run", help="run one scenario file (or preset) and write its outputs")
    r._sub = "run"
    r.add_argument("config", help="scenario TOML file, or a preset name")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--log-every", type=_positive_int, default=None, metavar="N",
                   help="record every N-th control sample (default: simulation.log_every)")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")

    pp = sub.add_parser("paper", help="run the paper's four scenarios and write report.md")
    pp._sub = "paper"
    pp.add_argument("--out", required=True, help="output directory")
    pp.add_argument("--csv-every", type=_positive_int, default=10, metavar="N",
                    help="keep every N-th sample in each timeseries.csv (default 10; metrics "
                    "and figures use every sample)")
    pp.add_argument("--no-figures", action="store_true", help="skip the PNG figures")

    ls = sub.add_parser("presets", help="list the built-in presets")
    ls._sub = "presets"

    co = sub.add_parser("components", help="list every registered component by kind, with its "
                        "description and source")
    co._sub = "components"

    cp = sub.add_parser("compare", help="one scenario under several controller/quantizer "
                        "variants: overlay figures and a table")
    cp._sub = "compare"
    cp.add_argument("scenario", help="scenario TOML file or preset name")
    cp.add_argument("--out", required=True, help="output directory")
    cp.add_argument("--variants", default=None,
                    help="comma-separated (default all): paper, no-ppc, known-quantizer, "
                    "static-log, no-quantizer")
    cp.add_argument("--no-figures", action="store_true")

    mc = sub.add_parser("montecarlo", help="the robustness Monte Carlo (two halves): table, "
                        "failures as scenario files, histograms")
    mc._sub = "montecarlo"
    mc.add_argument("--controller", default="paper",
                    help="controller to test: paper or robust (the base preset's scenario "
                    "under that controller)")
    mc.add_argument("--base", default="I", help="base scenario I, II, III or IV (default I)")
    mc.add_argument("--cases", type=_positive_int, default=1000, metavar="N")
    mc.add_argument("--seed", type=int, default=20261213)
    mc.add_argument("--out", required=True)
    mc.add_argument("--workers", type=_positive_int, default=None, metavar="N")
    mc.add_argument("--dask", default=None, metavar="ADDR")
    mc.add_argument("--no-progress", action="store_true")

    sw = sub.add_parser("sweep", help="run or resume a study (see also: sweep rerun | export | "
                        "report)")
    sw._sub = "sweep"
    sw.add_argument("study", help="study TOML file")
    sw.add_argument("--out", required=True, help="study directory (results.sqlite)")
    sw.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                    help="local worker processes (default: all CPUs)")
    sw.add_argument("--dask", default=None, metavar="ADDR",
                    help="tcp://HOST:PORT of a Dask scheduler, or local:N for a LocalCluster")
    sw.add_argument("--chunk-size", type=_positive_int, default=None, metavar="N",
                    help="cases per task")
    sw.add_argument("--keep-timeseries", action="store_true",
                    help="also write every case's record to DIR/timeseries/<case>.npz")
    sw.add_argument("--force-new", action="store_true",
                    help="discard results of a different study stored in DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress output")
    return p


def _sweep_parser(verb: str) -> argparse.ArgumentParser:
    p = _Parser(prog=f"usvtrack sweep {verb}")
    p._sub = f"sweep {verb}"
    p.add_argument("dir", help="study directory")
    if verb == "rerun":
        p.add_argument("case", help="case id, e.g. c000042")
        p.add_argument("--out", required=True, help="output directory of the rerun")
        p.add_argument("--no-figures", action="store_true")
    elif verb == "export":
        p.add_argument("--format", default="parquet", choices=("parquet", "csv"))
        p.add_argument("--to", default=None, help="file to write (default DIR/cases.FORMAT)")
    return p


def _check_out(path: str, create: bool = True) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", path, "must be a directory (a file of that name exists)")
    if not create:
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError("--out", path, f"cannot be created: {exc.strerror}") from None
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``usvtrack`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) >= 2 and argv[0] == "sweep" and argv[1] in ("rerun", "export", "report"):
        args = _sweep_parser(argv[1]).parse_args(argv[2:])
        args.cmd = f"sweep-{argv[1]}"
    else:
        args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except ConfigError as exc:
        print(f"usvtrack: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


def _dispatch(args: argparse.Namespace) -> int:
    from . import config as cfg

    if args.cmd == "presets":
        for name in cfg.PRESETS:
            print(f"{name:<10} {cfg.preset(name).description}")
        return 0
    if args.cmd == "components":
        from . import REGISTRIES

        for kind, reg in REGISTRIES.items():
            print(f"{kind} ({reg.key} = ...):")
            for name, comp in reg.items():
                print(f"  {name:<12} {comp.description}  [{comp.source}]")
        return 0
    if args.cmd == "config":
        if args.preset not in cfg.PRESETS:
            raise ConfigError("preset", args.preset,
                              f"unknown preset; known: {', '.join(cfg.PRESETS)}")
        sys.stdout.write(cfg.dumps(cfg.paper_scenario(args.preset, quantizer=args.quantizer)))
        return 0
    if args.cmd == "run":
        scenario = cfg.load_config(args.config)
        out = _check_out(args.out, create=False)  # created by save(), once the run exists
        from .sim.simulate import simulate

        result = simulate(scenario, log_every=args.log_every)
        result.save(out)
        if not args.no_figures:
            from .outputs.plots import save_figures

            save_figures(result, out)
        s = result.summary
        print(f"{scenario.name}: {s['status']} — {s['message']}")
        rms = s["rms_R_e_last_50s"]
        print(f"max R_n = {s['max_R_n']:.4f}, RMS R_e (last 50 s) = "
              f"{'n/a' if rms is None else format(rms, '.4g')}, "
              f"transmissions u/r = {s['transmissions_u']}/{s['transmissions_r']}; "
              f"outputs in {out}")
        return 0 if result.ok else 1
    if args.cmd == "paper":
        out = _check_out(args.out)
        from .outputs.report import run_paper

        run_paper(out, csv_every=args.csv_every, figures=not args.no_figures)
        return 0
    if args.cmd == "compare":
        from .studies.compare import VARIANTS, compare, variant

        scenario = cfg.load_config(args.scenario)
        names = [n.strip() for n in args.variants.split(",")] if args.variants else list(VARIANTS)
        for n in names:
            variant(scenario, n)
        out = _check_out(args.out)
        compare(scenario, out, names, figures=not args.no_figures)
        print(f"table: {out / 'compare.md'}")
        return 0
    if args.cmd == "montecarlo":
        from .studies.montecarlo import run_montecarlo

        if args.controller not in ("paper", "robust"):
            raise ConfigError("--controller", args.controller, "must be one of paper, robust")
        if args.seed < 0:
            raise ConfigError("--seed", args.seed, "must be an integer >= 0")
        base = f"{args.controller}-{args.base.split('-')[-1]}"
        if base not in cfg.PRESETS:
            raise ConfigError("--base", args.base, "must be one of I, II, III, IV")
        if args.cases < 2:
            raise ConfigError("--cases", args.cases, "must be an integer >= 2")
        if args.dask is not None:
            from .studies.sweep import check_dask

            check_dask(args.dask)
        out = _check_out(args.out)
        run_montecarlo(out, cases=args.cases, seed=args.seed, base=base,
                       workers=args.workers, dask=args.dask, progress=not args.no_progress)
        print(f"table: {out / 'montecarlo.md'}")
        return 0
    if args.cmd == "sweep":
        from .studies.study import load_study
        from .studies.sweep import check_dask, run_study

        study = load_study(args.study)  # every case valid before anything is created
        if args.dask is not None:
            check_dask(args.dask)
        out = _check_out(args.out)
        res = run_study(study, out, workers=args.workers, dask=args.dask,
                        chunk_size=args.chunk_size, keep_timeseries=args.keep_timeseries,
                        force_new=args.force_new, progress=not args.no_progress)
        print(f"{res['finished']}/{res['cases']} cases in {out / 'results.sqlite'} "
              f"({res['ran']} run now)")
        return 0
    if args.cmd == "sweep-rerun":
        from .studies.sweep import rerun_case

        dest = _check_out(args.out, create=False)  # created once the case has run
        r = rerun_case(args.dir, args.case, dest, figures=not args.no_figures)
        print(f"{args.case}: {r.status} — {r.message}; outputs in {dest}")
        return 0 if r.ok else 1
    if args.cmd == "sweep-export":
        from .studies.sweep import export

        print(export(args.dir, args.format, args.to))
        return 0
    if args.cmd == "sweep-report":
        from .studies.sweep import report

        print(report(args.dir))
        return 0
    raise AssertionError(args.cmd)  # pragma: no cover
