"""Components: every registered component of each kind through the same contract checks (a new
component is tested by being registered), selection by name, plug-ins by ``module:Class`` and by
entry point, and the layering of the package."""

from __future__ import annotations

import ast
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack import ConfigError, dumps, loads
from usvtrack.config import SLOTS
from usvtrack.control.openloop import OpenLoopParams
from usvtrack.control.quantizer import NoQuantizer
from usvtrack.core.params import check_number
from usvtrack.models.combined import combine
from usvtrack.models.disturbance import NoDisturbanceParams
from usvtrack.sim.layout import Layout

ROOT = Path(__file__).resolve().parent.parent
PLUGINS = ROOT / "examples" / "plugins"
SRC = ROOT / "src" / "usvtrack"
sys.path.insert(0, str(PLUGINS))

from pd_heading import PDHeading  # noqa: E402  (the example plug-in, registered below)

usvtrack.CONTROLLERS.get("pd_heading:PDHeading")


def _all(kind: str) -> list[type]:
    comps = list(usvtrack.components()[kind].values())
    if kind == "controller":
        comps.append(PDHeading)
    if kind == "disturbance":  # combinations: forces and a current with state; forces alone
        reg = usvtrack.DISTURBANCES
        comps += [combine(tuple(reg.get(n) for n in names))
                  for names in (("gauss-markov", "current", "waves"), ("sinusoid", "none"))]
    return comps


def _slot(kind: str) -> str:
    return next(s.attr for s in SLOTS if s.registry.kind == kind)


def _with(comp, base=None) -> usvtrack.Scenario:
    """The paper preset (short) with ``comp`` in its slot, default parameters."""
    s = base or usvtrack.paper_scenario("I")
    s = s.replace(simulation=s.simulation.replace(T=1.0))
    if comp.kind == "quantizer":
        return s.replace(quantizer_u=comp.example(), quantizer_r=comp.example())
    return s.replace(**{_slot(comp.kind): comp.example()})


def _ids(comps):
    return [c.name for c in comps]


# ---------------------------------------------------------------- contract: every component
@pytest.mark.parametrize("kind", [k.kind for k in usvtrack.core.component.KINDS])
def test_every_component_fulfils_its_contract(kind):
    for comp in _all(kind):
        comp.check()
        assert comp.description and comp.source, comp
        assert set(comp.roles) <= set(comp.kernels), comp
        assert len(set(comp.state_names + comp.signal_names)) == len(comp.state_names
                                                                     + comp.signal_names)


@pytest.mark.parametrize("comp", [c for k in ("vessel", "reference", "disturbance", "actuator",
                                              "quantizer", "link", "thruster", "controller")
                                  for c in _all(k)],
                         ids=lambda c: f"{c.kind}-{c.name}")
def test_parameters_round_trip_through_toml(comp):
    s = _with(comp)
    again = loads(dumps(s))
    assert again == s
    assert loads(dumps(s, minimal=True)) == s  # defaults commented out, the same scenario
    assert again.component(_slot(comp.kind)) is comp


@pytest.mark.parametrize("comp", _all("controller"), ids=_ids(_all("controller")))
def test_controller_writes_what_it_declares(comp):
    """The record has exactly the declared columns; init/step tuples have the declared lengths;
    every value on a short run is finite."""
    s = _with(comp)
    r = usvtrack.simulate(s)
    assert r.names == Layout.of(s).columns
    assert all(n in r.names for n in comp.signal_names + comp.state_names)
    assert r.status == "ok", r.message
    assert np.isfinite(r._data).all()
    args = usvtrack.sim.simulate.kernel_args(s).case
    ref = (0.5, 0.0, 0.05, 0.5, 0.0, 0.0)
    track = (5.5, 5.0, math.hypot(5.5, 5.0), 30.0, -3.0)
    eta_nu = args.eta_nu0
    law = comp.stepper(s.controller, s)  # the kernels with pm, pk bound; a python-level law
    st, det, cs = law.init(0.0, eta_nu, ref, track)
    out = law.step(0.0, 0.001, eta_nu, ref, track, cs)
    assert len(cs) == len(comp.state_names) and len(out[4]) == len(comp.signal_names)
    assert len(out[5]) == len(comp.state_names)


@pytest.mark.parametrize("comp", _all("controller"), ids=_ids(_all("controller")))
def test_controller_finite_on_random_valid_states(comp):
    rng = np.random.default_rng(3)
    s = _with(comp)
    law = comp.stepper(s.controller, s)
    for _ in range(200):
        x, y = rng.uniform(-20, 20, 2)
        psi_d = rng.uniform(-math.pi, math.pi)
        eta_nu = (x, y, rng.uniform(-math.pi, math.pi), *rng.uniform(-1, 1, 3))
        ref = (0.0, 0.0, psi_d, 0.5 * math.cos(psi_d), 0.5 * math.sin(psi_d), 0.01)
        R_e = math.hypot(x, y)
        track = (-x, -y, R_e, R_e / 0.6, -0.1)
        _st, _det, cs = law.init(0.0, eta_nu, ref, track)
        st, _det, tau_u, tau_r, sig, nxt = law.step(1.0, 0.001, eta_nu, ref, track, cs)
        if st == usvtrack.Status.OK:
            assert math.isfinite(tau_u) and math.isfinite(tau_r)
            assert all(math.isfinite(v) for v in nxt)


@pytest.mark.parametrize("comp", _all("controller"), ids=_ids(_all("controller")))
def test_controller_tuning_ranges_lie_inside_the_valid_ranges(comp):
    """``tuning``: each searched field exists, its range is a proper interval inside the
    field's valid range (positive for a log scale), and the box's corners are valid
    parameters."""
    fields = comp.params_class.field_names()
    for name, (lo, hi, scale) in comp.tuning.items():
        assert name in fields and scale in ("log", "linear") and lo < hi, (name, lo, hi)
        assert lo > 0 or scale == "linear", name
        for value in (lo, hi):
            check_number(f"controller.{name}", value, comp.params_class.field_meta(name))
    for corner in (0, 1):
        comp.example().replace(**{n: r[corner] for n, r in comp.tuning.items()})


@pytest.mark.parametrize("comp", _all("vessel"), ids=_ids(_all("vessel")))
def test_vessel_zero_input_never_gains_energy(comp):
    """Zero input and no disturbance: ½ νᵀMν never increases along the simulated run (open loop,
    every stage of RK4 through the compiled loop)."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        u, v, r = rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5)
        s = usvtrack.Scenario(vessel=comp.params_class(), controller=OpenLoopParams(),
                              disturbance=NoDisturbanceParams(), quantizer_u=NoQuantizer(),
                              quantizer_r=NoQuantizer())
        s = s.replace(initial=s.initial.replace(u=u, v=v, r=r),
                      simulation=s.simulation.replace(T=30.0, Ts=0.01))
        res = usvtrack.simulate(s)
        E = comp.kinetic_energy(np.stack([res["u"], res["v"], res["r"]], axis=-1), s.vessel)
        assert np.all(np.diff(E) <= 1e-14 * E[0]) and E[-1] < E[0]


@pytest.mark.parametrize("comp", _all("vessel"), ids=_ids(_all("vessel")))
def test_vessel_solves_the_general_form_exactly(comp):
    """M ν̇ + C(ν)ν + D(ν)ν = τ with ν̇ from the kernel, C(ν) written from MODELS.md's formula
    and D(ν) from the model's own matrix form (a second formulation); and the power balance
    d/dt(½νᵀMν) = νᵀτ − νᵀD(ν)ν (C does no work)."""
    rng = np.random.default_rng(9)
    p = comp.params_class()
    M = comp.mass_matrix(p)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    for _ in range(100):
        nu = rng.uniform(-1.5, 1.5, 3)
        tau = rng.uniform(-2, 2, 3)
        nu_dot = comp.rhs(0.0, [0, 0, 0.3, *nu], tau, p)[3:]
        u, v, r = nu
        m11, m22, m23 = M[0, 0], M[1, 1], M[1, 2]
        C = np.array([[0, 0, -m22 * v - m23 * r], [0, 0, m11 * u],
                      [m22 * v + m23 * r, -m11 * u, 0]])
        D = comp.damping_matrix(p, nu)
        scale = np.abs(tau).max() + np.abs(D @ nu).max() + np.abs(C @ nu).max()
        np.testing.assert_allclose(M @ nu_dot + C @ nu + D @ nu, tau, atol=1e-12 * scale)
        assert nu @ M @ nu_dot == pytest.approx(nu @ tau - nu @ D @ nu, abs=1e-12 * scale)


@pytest.mark.parametrize("comp", _all("vessel"), ids=_ids(_all("vessel")))
def test_vessel_kinematics_rotate_body_velocities(comp):
    rng = np.random.default_rng(6)
    p = comp.params_class()
    for _ in range(50):
        psi, u, v, r = rng.uniform(-3, 3), *rng.uniform(-2, 2, 3)
        d = comp.rhs(0.0, [0, 0, psi, u, v, r], rng.uniform(-1, 1, 3), p)
        assert np.isfinite(d).all() and len(d) == 6
        assert d[0] == pytest.approx(u * math.cos(psi) - v * math.sin(psi), abs=1e-14)
        assert d[1] == pytest.approx(u * math.sin(psi) + v * math.cos(psi), abs=1e-14)
        assert d[2] == r


@pytest.mark.parametrize("comp", _all("reference"), ids=_ids(_all("reference")))
def test_reference_rates_match_its_motion(comp):
    """The output's rates equal the central differences of its pose, integrated from its rhs."""
    p = comp.kernel_params(comp.example(), None)
    eta = comp.kernels["init"](p)
    h = 1e-3
    poses, rates = [], []
    for k in range(2001):
        out = comp.kernels["output"](k * h, eta, p)
        assert len(out) == 6 and all(math.isfinite(v) for v in out)
        poses.append(out[:3])
        rates.append(out[3:])
        f = comp.kernels["rhs"]
        k1 = f(k * h, math.cos(eta[2]), math.sin(eta[2]), eta, p)
        mid = tuple(e + 0.5 * h * d for e, d in zip(eta, k1, strict=True))
        k2 = f(k * h + h / 2, math.cos(mid[2]), math.sin(mid[2]), mid, p)
        eta = tuple(e + h * d for e, d in zip(eta, k2, strict=True))
    poses, rates = np.array(poses), np.array(rates)
    poses[:, 2] = np.unwrap(poses[:, 2])
    fd = (poses[2:] - poses[:-2]) / (2 * h)
    np.testing.assert_allclose(fd[:, :2], rates[1:-1, :2], atol=1e-6)
    # a spline's heading rate may kink at its knots: the central difference there is O(h)
    np.testing.assert_allclose(fd[:, 2], rates[1:-1, 2], atol=1e-4)


@pytest.mark.parametrize("comp", _all("disturbance"), ids=_ids(_all("disturbance")))
def test_disturbance_stages_are_the_forces_at_the_stage_times(comp):
    p = comp.kernel_params(comp.example(), _with(comp))
    st = comp.kernels["init"](p)
    h = 0.01
    for k in range(100):
        t = 3.7 * k
        w = comp.kernels["stages"](t, h, st, p)
        n = len(comp.signal_names)  # forces, and the current where the component has one
        assert n in (3, 5) and comp.signal_names[:3] == ("tau_wu", "tau_wv", "tau_wr")
        assert len(w) == 3 and all(len(x) == n and all(map(math.isfinite, x)) for x in w)
        later = comp.kernels["stages"](t + h, h, st, p)[0]
        np.testing.assert_allclose(w[2], later, atol=1e-12)
        st = comp.kernels["update"](t, h, st, p)
        assert len(st) == len(comp.state_names)


@pytest.mark.parametrize("comp", _all("quantizer") + _all("actuator"),
                         ids=_ids(_all("quantizer") + _all("actuator")))
def test_channel_parts_pass_zero_and_stay_finite(comp):
    """Quantizers keep the sign; actuators never amplify: the applied force lies between the
    previous applied force and the command (a rate limit lags, a saturation clips)."""
    rng = np.random.default_rng(8)
    p = comp.kernel_params(comp.example(), _with(comp))
    st = comp.kernels["init"](p)
    prev = (0.0, 0.0)
    for tau in rng.normal(0, 3, 500):
        if comp.kind == "quantizer":
            q, st = comp.kernels["step"](float(tau), st, p)
            assert math.isfinite(q) and (q == 0.0 or np.sign(q) == np.sign(tau))
        else:
            tu, tr, su, sr, st = comp.kernels["step"](float(tau), -float(tau), st, p)
            assert abs(tu) <= max(abs(tau), abs(prev[0])) and abs(tr) <= max(abs(tau),
                                                                                abs(prev[1]))
            prev = (tu, tr)
    if comp.kind == "quantizer":
        assert comp.kernels["step"](0.0, comp.kernels["init"](p), p)[0] == 0.0


# ---------------------------------------------------------------- selection by name
def test_records_follow_the_components():
    """A controller without λ̂ has no λ̂ column, and the figures needing one are skipped."""
    s = _with(usvtrack.CONTROLLERS.get("open-loop"))
    r = usvtrack.simulate(s)
    assert "lambda1_hat" not in r.names and "psi_e" not in r.names
    from usvtrack.outputs.plots import figures_for

    assert figures_for([r]) == ["fig2_trajectory.png", "fig3_position_errors.png",
                                "fig8_forces.png"]
    assert "fig5_lambda_hat.png" in figures_for([usvtrack.simulate(_with(
        usvtrack.CONTROLLERS.get("paper")))])


def test_open_loop_is_not_ended_by_the_bound():
    s = usvtrack.Scenario(controller=OpenLoopParams(tau_u=1.0), quantizer_u=NoQuantizer(),
                          quantizer_r=NoQuantizer())
    s = s.replace(simulation=s.simulation.replace(T=100.0, Ts=0.01),
                  performance=s.performance.replace(b0=8.0, b_inf=1.0))
    r = usvtrack.simulate(s)
    assert r.status == "ok" and r.summary["max_R_n"] > 1.0
    assert "left b1(t)" in r.message


@pytest.mark.parametrize("table, key, bad", [
    ("vessel", "model", "titanic"), ("reference", "kind", "spiral"),
    ("disturbance", "kind", "storm"), ("controller", "name", "lqr"),
    ("actuator", "kind", "magic"),
])
def test_unknown_component_names_list_the_allowed(tmp_path, table, key, bad):
    p = tmp_path / "s.toml"
    p.write_text(f'[{table}]\n{key} = "{bad}"\n')
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(p), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and f"{table}.{key}" in line and "known:" in line
    assert not (tmp_path / "o").exists()


def test_unknown_key_of_a_component_lists_its_keys():
    with pytest.raises(ConfigError, match="controller.k1 .*allowed keys: tau_u, tau_r"):
        loads('[controller]\nname = "open-loop"\nk1 = 0.1\n')


def test_old_target_table_still_loads():
    old = loads("[target]\nU_d = 0.7\nx_d0 = 1.0\n")
    new = loads('[reference]\nkind = "target"\nU_d = 0.7\nx_d0 = 1.0\n')
    assert old == new and old.reference.U_d == 0.7
    with pytest.raises(ConfigError, match="not both"):
        loads("[target]\nU_d = 0.7\n[reference]\nU_d = 0.7\n")


def test_switching_a_component_by_dotted_path_keeps_shared_fields():
    s = usvtrack.paper_scenario("I").set("controller.k1", 0.05)
    r = s.set("controller.name", "robust")
    assert r.controller_name == "robust" and r.controller.k1 == 0.05
    assert s.set("quantizer.u.kind", "log").quantizer_u.delta == s.quantizer_u.delta
    assert s.set("target.x_d0", 1.5).reference.x_d0 == 1.5  # the older name


def test_a_shared_field_of_another_kind_takes_the_new_components_default():
    # open-loop's tau_u is a number, replay's a list: switching either way keeps what fits
    s = usvtrack.paper_scenario("I").set_all([("controller.name", "open-loop"),
                                              ("controller.tau_u", 0.3)])
    r = s.set("controller.name", "replay")
    assert r.controller_name == "replay" and r.controller.tau_u == (0.0,)
    r = r.set_all([("controller.tau_u", [0.1, 0.2]), ("controller.tau_r", [0.0, 0.0]),
                   ("controller.dt", 0.5)])
    back = r.set("controller.name", "open-loop")
    assert back.controller.tau_u == 0.0 and back.controller_name == "open-loop"
    assert s.set("controller.name", "replay").set("controller.name", "open-loop") \
        .controller.tau_u == 0.0  # the value that did not fit is not remembered


def test_components_command_lists_every_registered_component():
    r = subprocess.run([sys.executable, "-m", "usvtrack", "components"], capture_output=True,
                       text=True, check=True)
    for kind, comps in usvtrack.components().items():
        assert f"{kind} (" in r.stdout
        for name, comp in comps.items():
            assert name in r.stdout and comp.source in r.stdout


# ---------------------------------------------------------------- plug-ins
def _env(*paths: Path) -> dict:
    import os

    return {**os.environ, "PYTHONPATH": os.pathsep.join(str(p) for p in paths)}


def test_plugin_by_module_path_end_to_end_through_the_cli(tmp_path):
    """The example plug-in runs from the CLI: its signals are columns, figures that need λ̂ are
    skipped, and it tracks as designed."""
    out = tmp_path / "pd"
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run",
                        str(PLUGINS / "pd-heading.toml"), "--out", str(out), "--record", "csv"],
                       capture_output=True, text=True, env=_env(PLUGINS))
    assert r.returncode == 0, r.stderr
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert '"psi_los","psi_e","u_ref","tau_u"' in header and "lambda" not in header
    assert (out / "fig3_position_errors.png").exists()
    assert not (out / "fig5_lambda_hat.png").exists()
    assert 'name = "pd_heading:PDHeading"' in (out / "config.toml").read_text()


def test_plugin_steady_offset_matches_its_design():
    """P surge on distance: chasing a target on a straight line at U with no disturbance, the
    law settles where m11 k_u (U + k_R R_e − U) equals the surge damping at U, i.e.
    R_e = f_u(U)/(m11 k_u k_R) (a closed form of the design, not of the run)."""
    s = usvtrack.load_config(PLUGINS / "pd-heading.toml")
    s = s.replace(reference=s.reference.replace(R_d=0.0), disturbance=NoDisturbanceParams(),
                  quantizer_u=NoQuantizer(), quantizer_r=NoQuantizer(),
                  simulation=s.simulation.replace(T=300.0, Ts=0.005))
    r = usvtrack.simulate(s)
    v, c, U = s.vessel, s.controller, s.reference.U_d
    expected = (v.d_u + v.d_u2 * U + v.d_u3 * U * U) * U / (v.m11 * c.k_u * c.k_R)
    assert r.status == "ok"
    assert r.summary["final_R_e"] == pytest.approx(expected, rel=1e-3)
    assert abs(r["psi_e"][-1]) < 1e-4


def test_plugin_by_entry_point(tmp_path):
    """An installed package's entry point (group usvtrack.components) registers the plug-in
    under its own name; ``usvtrack components`` lists it and a scenario selects it."""
    dist = tmp_path / "site" / "usvtrack_pd_heading-0.1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: usvtrack-pd-heading\n"
                                   "Version: 0.1.0\n")
    (dist / "entry_points.txt").write_text("[usvtrack.components]\n"
                                           "pd-heading = pd_heading:PDHeading\n")
    env = _env(tmp_path / "site", PLUGINS)
    r = subprocess.run([sys.executable, "-m", "usvtrack", "components"], capture_output=True,
                       text=True, env=env, check=True)
    assert "pd-heading" in r.stdout
    toml = (PLUGINS / "pd-heading.toml").read_text().replace('"pd_heading:PDHeading"',
                                                             '"pd-heading"')
    (tmp_path / "s.toml").write_text(toml.replace("T = 100.0", "T = 2.0"))
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(tmp_path / "s.toml"),
                        "--out", str(tmp_path / "o"), "--no-figures"], capture_output=True,
                       text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert 'name = "pd-heading"' in (tmp_path / "o" / "config.toml").read_text()


def test_a_class_that_is_no_component_is_refused():
    with pytest.raises(ConfigError, match="is not a controller component"):
        loads('[controller]\nname = "usvtrack.config:Scenario"\n')
    with pytest.raises(ConfigError, match="cannot be imported"):
        loads('[controller]\nname = "no_such_module:Law"\n')


# ---------------------------------------------------------------- layering
LAYERS = ["core", "models", "control", "config", "sim", "outputs", "studies", "cli"]


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "usvtrack" or len(parts) == 1:
        return None
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else None


def _imports(path: Path) -> list[str]:
    rel = path.relative_to(SRC.parent).with_suffix("")
    pkg = list(rel.parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = pkg[:len(pkg) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            names = [mod + "." + a.name for a in node.names] if not node.module else [mod]
            out += names
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names]
    return out


def test_imports_only_go_down_the_layers():
    """No module imports from a layer above its own (core < models < control < config < sim <
    outputs < studies < cli)."""
    bad = []
    for path in SRC.rglob("*.py"):
        own = _layer(".".join(path.relative_to(SRC.parent).with_suffix("").parts))
        if own is None:
            continue
        for mod in _imports(path):
            other = _layer(mod)
            if other is not None and other > own:
                bad.append(f"{path.relative_to(SRC)} imports {mod}")
    assert not bad, bad


def test_every_module_imports_alone():
    """Each module imports first, in a fresh package state (an import cycle would fail)."""
    mods = [".".join(p.relative_to(SRC.parent).with_suffix("").parts).removesuffix(".__init__")
            for p in SRC.rglob("*.py") if p.name != "__main__.py"]
    code = ("import importlib, sys\nfor m in sys.argv[1:]:\n"
            "    for k in [k for k in sys.modules if k.split('.')[0] == 'usvtrack']:\n"
            "        del sys.modules[k]\n"
            "    importlib.import_module(m)\n")
    r = subprocess.run([sys.executable, "-c", code, *sorted(mods)], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def test_docs_code_blocks_run():
    """Every Python block of docs/components.md runs (from the repository root)."""
    import re

    text = (ROOT / "docs" / "components.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    code = "\n".join(blocks)
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, capture_output=True)


def test_a_new_law_does_not_enforce_the_bound_unless_it_says_so():
    """The bound is the scenario's requirement, judged for every law; only a law that declares
    ``bounded = True`` is stopped by it (the paper's, the robust law and ``mpc``)."""
    from usvtrack.control.openloop import open_loop_init, open_loop_step

    class Plain(usvtrack.Controller):
        name = "plain"
        params_class = OpenLoopParams
        kernels = {"init": open_loop_init, "step": open_loop_step}

    assert not Plain.stops_at_bound(OpenLoopParams())
    bounded = {n for n, c in usvtrack.components()["controller"].items() if c.bounded}
    assert bounded == {"paper", "robust", "mpc"}


def test_every_registered_component_is_in_the_docs_table():
    """docs/components.md's table of kinds lists every built-in component of each kind (a new
    component is documented by being added there), and nothing that is not registered."""
    text = (ROOT / "docs" / "components.md").read_text(encoding="utf-8")
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] in usvtrack.components():
            rows[cells[0]] = set(re.findall(r"`([^`]+)`", cells[2]))
    for kind, comps in usvtrack.components().items():
        assert rows.get(kind) == set(comps), (kind, rows.get(kind), set(comps))
