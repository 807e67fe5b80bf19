"""Where the shipped data is (``harness/resources.py``): the checkout, a built wheel, and an
aircraft folder of one's own given by path."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

from harness import AIRCRAFT_ROOT, SCENARIO_ROOT
from harness.cli import main
from harness.resources import aircraft_dir, aircraft_problem, anchor_aircraft_path, is_aircraft_name
from harness.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SOURCE_PARTS = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "harness", "controllers",
                "aircraft", "scenarios", "docs")


def test_a_checkout_reads_its_own_top_level_folders():
    assert AIRCRAFT_ROOT == ROOT / "aircraft" and SCENARIO_ROOT == ROOT / "scenarios"
    assert not (ROOT / "harness" / "_data").exists()  # the build hook copies into the wheel only


def test_names_and_paths():
    assert is_aircraft_name("techpod") and not is_aircraft_name("./techpod")
    assert aircraft_dir("techpod") == AIRCRAFT_ROOT / "techpod"
    assert aircraft_dir(str(AIRCRAFT_ROOT / "techpod")) == AIRCRAFT_ROOT / "techpod"
    assert aircraft_problem("techpod", needs_jsbsim=True) is None
    assert "no aircraft folder" in aircraft_problem("no_such_plane", needs_jsbsim=False)
    doc = anchor_aircraft_path({"aircraft": "../planes/mine"}, Path("/data/scenarios"))
    assert doc["aircraft"] == str(Path("/data/planes/mine").resolve())
    assert anchor_aircraft_path({"aircraft": "techpod"}, Path("/x"))["aircraft"] == "techpod"


def _own_aircraft(folder: Path) -> Path:
    """A copy of the Techpod under another name: ``folder/NAME/NAME.xml`` etc."""
    plane = folder / "my_plane"
    shutil.copytree(AIRCRAFT_ROOT / "techpod", plane)
    (plane / "techpod.xml").rename(plane / "my_plane.xml")
    return plane


SCENARIO = """name: own_plane
duration_s: 5
aircraft: {aircraft}
mission: {{type: line, start_m: [0, 0], end_m: [500, 0]}}
guidance: {{controller: l1}}
"""


def test_an_aircraft_folder_of_ones_own_flies_from_a_path_relative_to_the_scenario(tmp_path, monkeypatch):
    plane = _own_aircraft(tmp_path / "planes")
    scn_dir = tmp_path / "scenarios"
    scn_dir.mkdir()
    scn_file = scn_dir / "own.yaml"
    scn_file.write_text(SCENARIO.format(aircraft="../planes/my_plane"))
    monkeypatch.chdir(tmp_path / "planes")  # elsewhere: the path is taken from the file's folder
    out = tmp_path / "run"
    assert main(["run", str(scn_file), "--out", str(out), "--no-rrd", "--no-progress"]) == 0
    resolved = yaml.safe_load((out / "scenario.yaml").read_text())
    assert resolved["aircraft"] == str(plane.resolve())
    assert json.loads((out / "metrics.json").read_text())["completed"] is True
    again = load_scenario(out / "scenario.yaml")  # the resolved file reloads anywhere
    assert again.aircraft == str(plane.resolve())


def test_an_aircraft_folder_without_a_jsbsim_model_is_bad_input(tmp_path, capsys):
    plane = _own_aircraft(tmp_path)
    (plane / "my_plane.xml").unlink()
    scn_file = tmp_path / "own.yaml"
    scn_file.write_text(SCENARIO.format(aircraft="./my_plane"))
    out = tmp_path / "run"
    assert main(["run", str(scn_file), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(scn_file) in err and "aircraft" in err and "my_plane.xml" in err
    assert not out.exists()


@pytest.mark.parametrize("name, text, said", [
    ("autopilot.yaml", "roll: [1, 2\n", "not valid YAML"),
    ("autopilot.yaml", "roll: 3\n", "trim_airspeed_mps: Field required"),
    ("my_plane.xml", "<fdm_config\n", "JSBSim failed to load"),
    ("envelope.yaml", "stall_airspeed_mps: 9.3\nmax_airspeed_mps: fast\n", "max_airspeed_mps"),
    ("roll_model.yaml", "b0: -1\na1: 6\na0: 13\n", "b0"),
    ("roll_model.yaml", "a1: 6\na0: 13\n", "b0"),
])
def test_a_broken_file_in_an_aircraft_folder_is_bad_input(tmp_path, capsys, name, text, said):
    """Each was a traceback with exit 1 (the autopilot and roll-model ones after creating the run
    directory)."""
    plane = _own_aircraft(tmp_path)
    (plane / name).write_text(text)
    scn_file = tmp_path / "own.yaml"
    scn_file.write_text(SCENARIO.format(aircraft="./my_plane"))
    out = tmp_path / "run"
    assert main(["run", str(scn_file), "--out", str(out), "--no-rrd", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{scn_file}: aircraft: " in err and str(plane / name) in err and said in err
    assert not out.exists()


@pytest.mark.parametrize("name, text", [("autopilot.yaml", "roll: [1, 2\n"), ("my_plane.xml", "<fdm_config\n")])
def test_sysid_of_an_aircraft_folder_with_a_broken_file_is_bad_input(tmp_path, capsys, name, text):
    plane = _own_aircraft(tmp_path)
    (plane / name).write_text(text)
    out = tmp_path / "sysid"
    assert main(["sysid", "--aircraft", str(plane), "--out", str(out)]) == 2
    assert str(plane / name) in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a copy of the source tree (the checkout stays untouched), the way
    ``pip install .`` builds one (pip fetches the build requirements into an isolated env)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for part in SOURCE_PARTS:
        p = ROOT / part
        if p.is_dir():
            shutil.copytree(p, src / part, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(p, src / part)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "-w", str(tmp / "dist"), str(src)], check=True, capture_output=True, timeout=300)
    (whl,) = (tmp / "dist").glob("*.whl")
    return whl


def test_the_wheel_carries_every_shipped_aircraft_and_scenario_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for root, prefix in ((AIRCRAFT_ROOT, "harness/_data/aircraft/"), (SCENARIO_ROOT, "harness/_data/scenarios/")):
        shipped = {prefix + p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()
                   and "__pycache__" not in p.parts}
        assert shipped and shipped <= names


def test_an_installed_wheel_lists_and_flies_its_scenarios_from_another_directory(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target)}  # the installed package, not the checkout

    def harness(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "harness", *args], cwd=elsewhere, env=env,
                              capture_output=True, text=True, timeout=300)

    where = subprocess.run([sys.executable, "-c", "import harness; print(harness.SCENARIO_ROOT)"], cwd=elsewhere,
                           env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(where) == target / "harness" / "_data" / "scenarios"
    listed = harness("list")
    assert listed.returncode == 0 and "paper/loiter_strong_wind.yaml" in listed.stdout
    assert "INVALID" not in listed.stdout
    run = harness("run", "loiter_strong_wind", "--controller", "l1", "--duration", "5", "--no-rrd",
                  "--out", "run", "--no-progress")
    assert run.returncode == 0, run.stderr
    metrics = json.loads((elsewhere / "run" / "metrics.json").read_text())
    assert metrics["completed"] is True and metrics["scenario"] == "loiter_strong_wind"


def test_aircraft_yaml_reads_as_the_python_safe_loader_does():
    """The libyaml loader gives the same mappings as PyYAML's own safe loader on every
    shipped aircraft file (and is the one in use where PyYAML has it)."""
    from harness import resources

    files = sorted(Path(resources.aircraft_dir("techpod")).glob("*.yaml"))
    assert len(files) >= 4
    for path in files:
        assert resources.read_aircraft_yaml(path) == yaml.safe_load(path.read_text(encoding="utf-8")), path
    assert issubclass(resources._YAML_LOADER, getattr(yaml, "CSafeLoader", yaml.SafeLoader))


@pytest.mark.parametrize("text, said", [
    ("roll:\n\tp: 1\n", "found character '\\t' that cannot start any token"),
    ("trim_airspeed_mps: 14\nroll: *gains\n", "found undefined alias 'gains'"),
    ("roll: [1, 2\npitch: 3\n", "expected ',' or ']', but got ':'"),
])
def test_a_yaml_error_in_an_aircraft_file_says_what_was_found_and_where(tmp_path, text, said):
    """libyaml's messages leave out the character, alias or token it found: the message is
    PyYAML's own, as before the switch to libyaml, with the file's name and line."""
    from harness import resources

    path = tmp_path / "autopilot.yaml"
    path.write_text(text)
    with pytest.raises(resources.AircraftFileError) as e:
        resources.read_aircraft_yaml(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: not valid YAML") and said in msg and f'in "{path}", line 2' in msg, msg


@pytest.mark.parametrize("name, line", [
    ("autopilot.yaml", "trim_airspeed_mps: 16.0"),
    ("envelope.yaml", "stall_airspeed_mps: 30.0"),
    ("roll_model.yaml", "b0: 1.0"),
    ("guidance.yaml", "l1: {period_s: 3.0, damping: 0.5}"),
])
def test_a_repeated_key_in_an_aircraft_file_is_bad_input(tmp_path, capsys, name, line):
    """A second value for a key was kept silently (the last one won, e.g. a stall speed of
    30 m/s that then refused the scenario's airspeed without naming the file): refused as in
    a scenario file, naming the file, the key and its line."""
    plane = _own_aircraft(tmp_path)
    path = plane / name
    path.write_text(path.read_text() + "\n" + line + "\n")
    scn_file = tmp_path / "own.yaml"
    scn_file.write_text(SCENARIO.format(aircraft="./my_plane"))
    out = tmp_path / "run"
    assert main(["run", str(scn_file), "--out", str(out), "--no-rrd", "--no-progress"]) == 2
    err = capsys.readouterr().err
    key = line.split(":")[0]
    assert str(path) in err and f"found duplicate key '{key}'" in err and f'in "{path}", line' in err, err
    assert not out.exists()


def test_a_merge_key_may_still_override_in_an_aircraft_file(tmp_path):
    from harness import resources

    path = tmp_path / "autopilot.yaml"
    path.write_text("base: &b {p: 1, i: 2}\nroll:\n  <<: *b\n  p: 3\n")
    assert resources.read_aircraft_yaml(path)["roll"] == {"p": 3, "i": 2}
