"""What a newcomer's mistakes are told: one line, the field, the range, the nearest name."""

from __future__ import annotations

import subprocess
import sys

import pytest

import usvtrack


@pytest.mark.parametrize(("text", "says"), [
    ("[controller]\nk2 = inf\n", "controller.k2 = inf: must be a finite number > 0"),
    ("[controller]\nk2 = nan\n", "controller.k2 = nan: must be a finite number > 0"),
    ('[vesel]\nmodel = "paper"\nm11 = 2.0\n',
     "vesel = (a table): unknown section (did you mean 'vessel'?); allowed: scenario, vessel"),
    ("[controller]\nk22 = 3.0\n", "controller.k22 = 3.0: unknown key (did you mean 'k2'?)"),
    ('[sensor]\nkind = "gnss"\nlatncy = 0.01\n',
     "sensor.latncy = 0.01: unknown key (did you mean 'latency'?)"),
])
def test_a_mistake_in_a_file_is_one_line_naming_it(tmp_path, text, says):
    f = tmp_path / "s.toml"
    f.write_text(text)
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and not (tmp_path / "o").exists()
    assert r.stderr.count("\n") == 1 and says in r.stderr, r.stderr
    assert "{" not in r.stderr  # a table is not printed as a dict


def test_replace_with_an_unknown_field_lists_the_fields():
    sim = usvtrack.paper_scenario("I").simulation
    with pytest.raises(usvtrack.ConfigError) as e:
        sim.replace(TT=3.0)
    assert str(e.value) == ("simulation.TT = 3.0: unknown field (did you mean 'T'?); fields: "
                            "Ts, T, log_every, divergence_bound")
    assert sim.replace(T=3.0).T == 3.0


@pytest.mark.parametrize(("path", "says"), [
    ("distrubance.k_d", "unknown section 'distrubance' (did you mean 'disturbance'?)"),
    ("disturbance.kd", "unknown field of disturbance 'sinusoid' (did you mean 'k_d'?)"),
    ("controler.k1", "unknown section 'controler' (did you mean 'controller'?)"),
])
def test_a_mistyped_dotted_path_names_the_unknown_part(path, says):
    with pytest.raises(usvtrack.ConfigError) as e:
        usvtrack.paper_scenario("I").set(path, 0.1)
    assert says in str(e.value)


def test_a_study_names_the_unknown_section_of_its_dotted_path(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[study]\nname = "s"\nbase = "paper-I"\n[[vary]]\nfield = "distrubance.k_d"\n'
                 'values = [0.0, 0.1]\n')
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", str(f), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "unknown section 'distrubance' (did you mean 'disturbance'?)" in r.stderr


def test_a_mistyped_preset_gets_the_nearest_name(tmp_path):
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", "papr-I", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "did you mean 'paper-I'?" in r.stderr


def test_components_name_shows_one_component_whole():
    """Every declared parameter, with its declared default, unit and range, and the signals."""
    import dataclasses

    from usvtrack.models.sensor import GnssSensor

    r = subprocess.run([sys.executable, "-m", "usvtrack", "components", "gnss"],
                       capture_output=True, text=True, check=True)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("sensor gnss: ") and '[sensor] kind = "gnss"' in r.stdout
    for f in dataclasses.fields(GnssSensor.params_class):
        line = next(x for x in lines if x.strip().startswith(f"{f.name} = "))
        assert line.strip().startswith(f"{f.name} = {f.default!r}"), line
        if f.metadata["unit"]:
            assert f"[{f.metadata['unit']}]" in line
        assert "range" in line
    assert "signals: " + ", ".join(GnssSensor.signal_names) in r.stdout
    both = subprocess.run([sys.executable, "-m", "usvtrack", "components", "ideal"],
                          capture_output=True, text=True, check=True).stdout
    assert {"link ideal:", "thruster ideal:", "sensor ideal:"} <= {
        x.split(" (")[0][:len(x.split(":")[0]) + 1] for x in both.splitlines() if ":" in x}
    bad = subprocess.run([sys.executable, "-m", "usvtrack", "components", "gnsss"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "did you mean 'gnss'?" in bad.stderr
    assert bad.stderr.count("\n") == 1


def test_switching_a_component_in_a_file_names_every_key_left_behind(tmp_path):
    """[reference] kind = "target" changed to "circle", the target's keys left in the table:
    one message names all of them, whose they are and what the circle takes."""
    f = tmp_path / "s.toml"
    f.write_text('[reference]\nkind = "circle"\nR = 4.0\nU_d = 0.5\nx_d0 = 1.0\npsi_d0 = 0.1\n')
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / "o").exists()
    assert ("unknown keys of reference 'circle': remove U_d, x_d0, psi_d0 (parameters of "
            "reference 'target'") in r.stderr
    circle = usvtrack.REGISTRIES["reference"].get("circle").params_class.field_names()
    assert f"allowed keys: {', '.join(circle)}" in r.stderr
    f.write_text('[reference]\nkind = "circle"\nR = 4.0\n')  # what the message asked for
    r = subprocess.run([sys.executable, "-m", "usvtrack", "run", str(f), "--out",
                        str(tmp_path / "o"), "--no-figures"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr


def test_a_sweep_never_writes_beside_other_outputs(tmp_path):
    """A run's directory is not a study's: sweep refuses it, with or without --force-new, and
    names no --overwrite it does not have."""
    run, study = tmp_path / "run", tmp_path / "st.toml"
    assert subprocess.run([sys.executable, "-m", "usvtrack", "run", "paper-I", "--out", str(run),
                           "--no-figures"], capture_output=True).returncode == 0
    before = sorted(p.name for p in run.iterdir())
    study.write_text('[study]\nname = "s"\nbase = "paper-I"\nseed = 1\n[set]\n'
                     '"simulation.T" = 0.1\n[[vary]]\nfield = "initial.x"\nvalues = [-5.0]\n')
    for extra in ([], ["--force-new"]):
        r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", str(study), "--out",
                            str(run), *extra], capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert "exists and is not empty" in r.stderr and "--overwrite" not in r.stderr
        assert sorted(p.name for p in run.iterdir()) == before
    r = subprocess.run([sys.executable, "-m", "usvtrack", "sweep", str(study), "--out",
                        str(tmp_path / "new")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
