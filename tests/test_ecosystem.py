"""The ecosystem: the Gymnasium environment, python-control interop, animations."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import usvtrack
from usvtrack.control.openloop import OpenLoopParams
from usvtrack.control.quantizer import NoQuantizer
from usvtrack.models.disturbance import NoDisturbanceParams
from usvtrack.sim.machine import ControllerMachine

gymnasium = pytest.importorskip("gymnasium")
import usvtrack.envs  # noqa: E402
import usvtrack.interop  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _short(T=5.0):
    s = usvtrack.paper_scenario("I")
    return s.replace(simulation=s.simulation.replace(T=T))


def test_the_environment_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("usvtrack/Tracking-v0", scenario=_short(), frame_skip=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded observation Box is reported, not wrong
        check_env(env.unwrapped)


def test_the_papers_law_as_a_policy_reproduces_simulate():
    """One step per sample; action = tau / 1024 (a power of two: the scaling is exact). The
    environment then runs exactly the loop of simulate(), to the bit."""
    cfg = _short(T=3.0)
    ref = usvtrack.simulate(cfg)
    env = usvtrack.envs.TrackingEnv(cfg, tau_u_max=1024.0, tau_r_max=1024.0, initial=None)
    obs, _ = env.reset(seed=0)
    law = ControllerMachine(cfg)
    cs = law.init(0.0, env.state)
    R_e = [obs[2]]
    done = False
    while not done:
        (tau_u, tau_r), cs, _sig, status = law.step(env.t, env.Ts, env.state, cs)
        obs, _r, terminated, truncated, _ = env.step([tau_u / 1024.0, tau_r / 1024.0])
        R_e.append(obs[2])
        done = terminated or truncated
    assert not terminated and len(R_e) == len(ref)
    np.testing.assert_array_equal(R_e, ref["R_e"])  # the same sample: the same bits


def test_seeding_reproduces_episodes():
    def episode(seed):
        env = usvtrack.envs.TrackingEnv(_short(), frame_skip=100)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [obs]
        for _ in range(30):
            obs, *_ = env.step(rng.uniform(-1, 1, 2))
            out.append(obs)
        return np.array(out)

    np.testing.assert_array_equal(episode(4), episode(4))
    assert not np.array_equal(episode(4)[0], episode(5)[0])


def test_bound_and_horizon_end_episodes():
    env = usvtrack.envs.TrackingEnv(_short(T=2.0), frame_skip=100)
    env.reset(seed=1)
    steps = 0
    while True:
        _, _, te, tr, info = env.step([0.0, 0.0])
        steps += 1
        if te or tr:
            break
    assert tr and not te and steps == 20 and info["t"] == pytest.approx(2.0)
    s = _short(T=60.0)
    env = usvtrack.envs.TrackingEnv(s.replace(performance=s.performance.replace(l=1.0)),
                                    frame_skip=100, initial=None)
    env.reset(seed=0)
    while True:  # no thrust: the shrinking bound overtakes the vessel
        _, r, te, tr, info = env.step([0.0, 0.0])
        if te or tr:
            break
    assert te and info["status"] == "pp_violated" and r < -50


def test_the_vector_environment_steps_and_resets_its_copies():
    venv = usvtrack.envs.TrackingVectorEnv(3, _short(T=1.0), frame_skip=100)
    obs, _ = venv.reset(seed=7)
    assert obs.shape == (3, len(usvtrack.envs.OBSERVATION_NAMES))
    for _ in range(10):
        obs, rew, term, trunc, _ = venv.step(np.zeros((3, 2)))
    assert trunc.all() and rew.shape == (3,)
    obs2, rew2, *_ = venv.step(np.zeros((3, 2)))  # NEXT_STEP autoreset
    assert (rew2 == 0).all()
    single = usvtrack.envs.TrackingEnv(_short(T=1.0), frame_skip=100)
    np.testing.assert_array_equal(single.reset(seed=8)[0], venv.reset(seed=7)[0][1])


def test_the_vector_environment_is_its_copies_stepped_at_once():
    """One compiled call for all copies gives each copy exactly what a TrackingEnv gives."""
    s = _short(T=5.0)
    venv = usvtrack.envs.TrackingVectorEnv(3, s, frame_skip=100)
    vo, _ = venv.reset(seed=11)
    singles = [usvtrack.envs.TrackingEnv(s, frame_skip=100) for _ in range(3)]
    so = [e.reset(seed=11 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(vo, np.stack(so))
    rng = np.random.default_rng(2)
    ended = [False] * 3
    for _ in range(50):
        a = rng.uniform(-1, 1, (3, 2))
        ov, rv, tv, trv, _ = venv.step(a)
        for i, e in enumerate(singles):
            if ended[i]:  # Gymnasium's next-step autoreset: this step resets the copy
                (o, _info), r, te, tr = e.reset(), 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(a[i])
            assert np.array_equal(ov[i], o) and rv[i] == r and (tv[i], trv[i]) == (te, tr)
            ended[i] = te or tr


def test_the_random_search_example_runs():
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "rl_random_search.py"),
                        "--iterations", "2", "--episodes", "1", "--horizon", "5"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "iteration 2: best mean return" in r.stdout


# ---------------------------------------------------------------- python-control
control = pytest.importorskip("control")


def test_linearisation_about_a_straight_run_is_the_analytic_jacobian():
    v = usvtrack.paper_scenario("I").vessel
    u0 = 0.5
    X0 = (v.d_u + v.d_u2 * u0 + v.d_u3 * u0 * u0) * u0  # the thrust that holds u0
    sys_ = usvtrack.interop.to_nlsys("paper-I")
    lin = control.linearize(sys_, [0, 0, 0, u0, 0, 0], [X0, 0, 0, 0, 0])
    A = np.zeros((6, 6))
    A[0, 3] = 1.0
    A[1, 2], A[1, 4] = u0, 1.0
    A[2, 5] = 1.0
    A[3, 3] = -(v.d_u + 2 * v.d_u2 * u0 + 3 * v.d_u3 * u0 * u0) / v.m11
    A[4, 4], A[4, 5] = -v.d_v / v.m22, -(v.m11 / v.m22) * u0
    A[5, 4], A[5, 5] = (v.m11 - v.m22) / v.m33 * u0, -v.d_r / v.m33
    np.testing.assert_allclose(lin.A, A, atol=2e-5)
    B = np.zeros((6, 5))
    B[3, 0] = B[3, 2] = 1 / v.m11
    B[4, 3] = 1 / v.m22
    B[5, 1] = B[5, 4] = 1 / v.m33
    np.testing.assert_allclose(lin.B, B, atol=2e-5)
    assert sys_.state_labels == ["x", "y", "psi", "u", "v", "r"]
    assert sys_.input_labels[:2] == ["tau_u", "tau_r"]


def test_python_controls_integrator_agrees_with_usvtracks_rk4():
    s = usvtrack.Scenario(controller=OpenLoopParams(tau_u=0.05, tau_r=0.01),
                          disturbance=NoDisturbanceParams(), quantizer_u=NoQuantizer(),
                          quantizer_r=NoQuantizer())
    s = s.replace(initial=s.initial.replace(x=0.0, y=0.0, psi=0.0, u=0.3),
                  simulation=s.simulation.replace(T=30.0, Ts=0.01))
    r = usvtrack.simulate(s)
    t = r.t
    U = np.tile(np.array([[0.05], [0.01], [0.0], [0.0], [0.0]]), (1, t.size))
    resp = control.input_output_response(usvtrack.interop.to_nlsys(s), t, U,
                                         X0=[0, 0, 0, 0.3, 0, 0], solve_ivp_method="RK45",
                                         solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-12})
    ours = np.stack([r[n] for n in ("x", "y", "psi", "u", "v", "r")])
    np.testing.assert_allclose(resp.states, ours, atol=1e-9)
    # python-control's defaults (RK45, rtol 1e-3): the README's 3.3e-3 m, the solver's error
    loose = control.input_output_response(usvtrack.interop.to_nlsys(s), t, U,
                                          X0=[0, 0, 0, 0.3, 0, 0])
    assert 1e-3 < np.abs(loose.states - ours).max() < 1e-2


def test_to_nlsys_takes_a_vessel_models_name():
    by_name = usvtrack.interop.to_nlsys("cybership2")
    s = usvtrack.load_config("cs2-circle")
    by_scenario = usvtrack.interop.to_nlsys(s)
    x, u = [1.0, 2.0, 0.3, 0.4, -0.05, 0.1], [1.0, 0.2, 0.1, -0.1, 0.05]
    np.testing.assert_array_equal(by_name.updfcn(0.0, x, u), by_scenario.updfcn(0.0, x, u))
    assert by_name.state_labels == ["x", "y", "psi", "u", "v", "r"]


@pytest.mark.parametrize(("model", "u0", "unstable"), [
    ("paper", 0.5, 0.7958), ("supply", 0.5, 0.8000), ("cybership2", 0.2, 0.2220),
    ("cybership2", 0.5, 0.6538), ("otter", 1.0, None), ("otter", 1.5, 0.3494)])
def test_the_straight_run_eigenvalues_of_docs_models(model, u0, unstable):
    """docs/models.md's table: the sway-yaw block of the Jacobian about a straight run at u0
    held by d11(u0) u0 (python-control's numerical linearisation of the compiled model)."""
    comp = usvtrack.REGISTRIES["vessel"].get(model)
    tau_u = float(comp.damping_matrix(comp.params_class(), (u0, 0.0, 0.0))[0, 0] * u0)
    lin = control.linearize(usvtrack.interop.to_nlsys(model), [0, 0, 0, u0, 0, 0],
                            [tau_u, 0, 0, 0, 0])
    lam = np.sort(np.linalg.eigvals(lin.A[4:, 4:]).real)
    if unstable is None:
        assert lam.max() < 0
    else:
        assert lam.max() == pytest.approx(unstable, abs=1e-3)


# ---------------------------------------------------------------- animation, paper-ready outputs
def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "usvtrack", *map(str, args)],
                          capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("anim") / "run"
    p = d.parent / "s.toml"
    p.write_text(_cli("config", "paper-I").stdout.replace("T = 200.0", "T = 5.0"))
    assert _cli("run", p, "--out", d, "--log-every", "10", "--no-figures").returncode == 0
    return d


def test_a_gif_has_the_requested_frames_and_size(run_dir, tmp_path):
    from PIL import Image

    gif = tmp_path / "run.gif"
    r = _cli("animate", run_dir, "--out", gif, "--fps", "5", "--duration", "2", "--width",
             "200", "--height", "150")
    assert r.returncode == 0, r.stderr
    assert "frame 10/10" in r.stderr  # progress is shown
    with Image.open(gif) as im:
        assert im.n_frames == 10 and im.size == (200, 150)
    assert not [p for p in tmp_path.iterdir() if "partial" in p.name]
    bad = _cli("animate", run_dir, "--out", tmp_path / "run.avi")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_figures_in_a_vector_format_and_the_paper_style(tmp_path, fmt):
    out = tmp_path / "o"
    r = _cli("run", "paper-I", "--out", out, "--log-every", "100", "--format", fmt, "--style",
             "paper")
    assert r.returncode == 0, r.stderr
    figs = sorted(p.name for p in out.iterdir() if p.name.startswith("fig"))
    assert figs and all(f.endswith("." + fmt) for f in figs) and len(figs) == 7
    head = (out / f"fig3_position_errors.{fmt}").read_bytes()[:2000]
    assert head.startswith(b"%PDF") if fmt == "pdf" else b"<svg" in head
    if fmt == "svg":
        assert "Serif" in (out / "fig3_position_errors.svg").read_text()


def test_tables_come_as_csv_and_booktabs(tmp_path):
    out = tmp_path / "cmp"
    s = tmp_path / "s.toml"
    s.write_text(_cli("config", "paper-I").stdout.replace("T = 200.0", "T = 2.0"))
    r = _cli("compare", s, "--out", out, "--variants", "paper,no-quantizer", "--no-figures")
    assert r.returncode == 0, r.stderr
    tex = (out / "compare.tex").read_text()
    assert "\\toprule" in tex and "\\bottomrule" in tex and "no-quantizer" in tex
    assert (out / "compare.csv").read_text().startswith("variant,status")
    study = tmp_path / "st.toml"
    study.write_text('[study]\nbase = "paper-I"\nreplicates = 3\n[set]\n"simulation.T" = 0.5\n'
                     '[[vary]]\nfield = "initial.x"\nuniform = [-6.0, -4.0]\n')
    assert _cli("sweep", study, "--out", tmp_path / "sw", "--no-progress").returncode == 0
    assert _cli("sweep", "report", tmp_path / "sw").returncode == 0
    assert "\\midrule" in (tmp_path / "sw" / "report" / "metrics.tex").read_text()
    assert (tmp_path / "sw" / "report" / "status.csv").read_text().startswith("status,cases")
