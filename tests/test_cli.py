"""The command line contract (README "Commands"): exit codes, messages, nothing written on bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from harness.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scn.yaml"
    p.write_text(text)
    return p


BASE = """name: t
duration_s: 5
mission: {type: circle, radius_m: 60}
"""


@pytest.mark.parametrize("text, field", [
    (BASE + "bogus: 1\n", "bogus"),
    (BASE.replace("duration_s: 5", "duration_s: -5"), "duration_s"),
    (BASE.replace("duration_s: 5", "duration_s: five"), "duration_s"),
    (BASE + "wind: {steady: {east_mps: x}}\n", "wind.steady.east_mps"),
    (BASE.replace("radius_m: 60", "radius_m: 0"), "mission.radius_m"),
    (BASE.replace("radius_m: 60", "radius_m: 10"), "mission.radius_m"),
    ("name: t\nduration_s: 5\nmission: {type: line, start_m: [0, 0], end_m: [0, 0]}\n", "mission"),
    ("name: t\nduration_s: 5\nmission: {type: dubins, waypoints: [[0, 0, 0], [0, 0, 90]]}\n", "mission"),
    ("name: t\nduration_s: 5\nmission: {type: box, size_m: [300, 200], turn_radius_m: 10}\n", "mission.turn_radius_m"),
    ("name: t\nduration_s: 5\ninitial: {north_m: 300}\nmission: {type: line, start_m: [0, 0], end_m: [200, 0]}\n",
     "initial"),
])
def test_bad_scenario_exits_2_naming_file_and_field(tmp_path, capsys, text, field):
    scn = _write(tmp_path, text)
    out = tmp_path / "out"
    rc = main(["run", str(scn), "--out", str(out), "--no-rrd"])
    err = capsys.readouterr().err
    assert rc == 2
    assert str(scn) in err and field in err
    assert not out.exists()


def test_bad_override_names_the_field(tmp_path, capsys):
    scn = _write(tmp_path, BASE)
    rc = main(["run", str(scn), "--out", str(tmp_path / "o"), "--set", "guidance.l1.period_s=-3"])
    assert rc == 2
    assert "guidance.l1.period_s" in capsys.readouterr().err


def test_existing_run_dir_is_not_overwritten(tmp_path, capsys):
    scn = _write(tmp_path, BASE)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("precious")
    rc = main(["run", str(scn), "--controller", "l1", "--out", str(out), "--no-rrd"])
    assert rc == 2
    assert (out / "keep.txt").read_text() == "precious"
    assert not (out / "metrics.json").exists()


@pytest.mark.parametrize("command", [["run", "circle_calm"], ["compare", "circle_calm"], ["reproduce", "--quick"],
                                     ["sysid"]])
def test_an_output_path_that_is_a_file_is_bad_input(tmp_path, capsys, command):
    target = tmp_path / "a_file"
    target.write_text("precious")
    assert main([*command, "--out", str(target)]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert target.read_text() == "precious"


def test_run_overrides_and_list(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", "circle_calm", "--controller", "l1", "--out", str(out), "--no-rrd",
               "--duration", "6", "--set", "guidance.l1.period_s=18"])
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == "l1" and metrics["completed"] is True
    assert abs(metrics["sim_duration_s"] - 6.0) < 0.06
    import yaml

    resolved = yaml.safe_load((out / "scenario.yaml").read_text())
    assert resolved["guidance"]["l1"]["period_s"] == 18
    assert resolved["duration_s"] == 6
    assert main(["list"]) == 0
    assert "loiter_strong_wind" in capsys.readouterr().out


def test_python_dash_m_and_help():
    r = subprocess.run([sys.executable, "-m", "harness", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "compare" in r.stdout and "sysid" in r.stdout
    r = subprocess.run([sys.executable, "-m", "harness", "run", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert "--set" in r.stdout and "--connect" in r.stdout


def test_setpoint_below_the_ground_is_bad_input_and_nothing_is_written(tmp_path, capsys):
    """A setpoint under the ground used to fly into it; now it is refused before flying
    (crashes themselves are injected in tests/test_faults.py)."""
    scn = _write(tmp_path, """name: dive
duration_s: 60
initial: {alt_m: 15}
setpoints: {alt_m: -100}
mission: {type: circle, radius_m: 60}
guidance: {controller: l1}
""")
    out = tmp_path / "out"
    rc = main(["run", str(scn), "--out", str(out), "--no-rrd"])
    assert rc == 2
    err = capsys.readouterr().err
    assert str(scn) in err and "setpoints.alt_m" in err and "clearance" in err
    assert not out.exists()


def test_malformed_connect_url_is_bad_input(tmp_path, capsys):
    scn = _write(tmp_path, BASE)
    rc = main(["run", str(scn), "--controller", "l1", "--out", str(tmp_path / "o"), "--connect", "http://nope"])
    assert rc == 2 and "--connect" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_compare_with_a_controller_listed_twice_is_bad_input_and_nothing_is_written(tmp_path, capsys):
    """It flew and wrote DIR/l1/, then refused the second l1 as an existing directory."""
    scn = _write(tmp_path, BASE)
    out = tmp_path / "cmp"
    rc = main(["compare", str(scn), "--controllers", "l1,npfg,l1", "--out", str(out), "--no-rrd", "--no-progress"])
    assert rc == 2
    assert "--controllers lists 'l1' twice" in capsys.readouterr().err
    assert not out.exists()


def test_help_names_every_guidance_law_and_exit_status():
    """The help texts named L1 only (and NMPC + L1 for the reproduction, which flies NPFG too),
    left out exit 130/143 and showed a sysid default directory the command does not use."""
    from harness.cli import build_parser

    parser = build_parser()
    top = " ".join(parser.format_help().split())
    assert "L1 and NPFG" in top and "130/143" in top
    sub = next(a for a in parser._actions if a.dest == "command").choices
    reproduce = " ".join(sub["reproduce"].format_help().split())
    assert "L1 and NPFG" in reproduce and "130/143" in reproduce
    assert "runs/sysid-<aircraft>-<UTC timestamp>/" in " ".join(sub["sysid"].format_help().split())


@pytest.mark.parametrize("airspeed, said", [("50", "50 m/s is above the aircraft's maximum"),
                                            ("-3", "expected a positive"), ("nan", "expected a positive")])
def test_sysid_at_an_airspeed_the_aircraft_cannot_fly_is_bad_input(tmp_path, capsys, airspeed, said):
    """It created the output directory, then failed the trim with a traceback (exit 1)."""
    out = tmp_path / "sysid"
    assert main(["sysid", "--airspeed-mps", airspeed, "--out", str(out)]) == 2
    assert f"--airspeed-mps {float(airspeed):g}: {said}" in capsys.readouterr().err
    assert not out.exists()


def test_compare_refuses_a_controller_the_scenario_cannot_fly_before_anything_is_written(tmp_path, capsys):
    """It flew the NMPC without a mission (40 fallbacks, exit 1); `run --controller nmpc` exits 2."""
    scn = _write(tmp_path, "name: t\nduration_s: 5\nguidance: {controller: scripted}\n")
    out = tmp_path / "cmp"
    rc = main(["compare", str(scn), "--controllers", "scripted,nmpc", "--out", str(out), "--no-rrd", "--no-progress"])
    assert rc == 2
    assert f"{scn}: mission: a mission is required" in capsys.readouterr().err
    assert not out.exists()


def test_a_directory_as_the_scenario_is_bad_input_with_a_hint(tmp_path, capsys):
    run_dir = tmp_path / "flown"
    assert main(["run", "circle_calm", "--controller", "l1", "--duration", "2", "--out", str(run_dir),
                 "--no-rrd"]) == 0
    capsys.readouterr()
    assert main(["run", str(run_dir), "--out", str(tmp_path / "again")]) == 2
    err = capsys.readouterr().err
    assert f"{run_dir}: is a directory, not a scenario file" in err
    assert f"give its scenario.yaml ({run_dir / 'scenario.yaml'})" in err
    assert not (tmp_path / "again").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", str(empty)]) == 2
    err = capsys.readouterr().err
    assert "is a directory, not a scenario file" in err and "give its" not in err


def _closed_pipe_run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``harness ARGS`` with stdout a pipe whose reader is gone before the first line
    (``harness ... | head -1`` at its worst): every write meets EPIPE."""
    import os

    r_fd, w_fd = os.pipe()
    os.close(r_fd)
    try:
        return subprocess.run([sys.executable, "-m", "harness", *args], stdout=w_fd, stderr=subprocess.PIPE,
                              text=True, cwd=cwd, timeout=300)
    finally:
        os.close(w_fd)


def test_list_into_a_closed_pipe_exits_0_without_a_traceback(tmp_path):
    """issue 22: `harness list | head -1` ended in a BrokenPipeError traceback, exit 1."""
    r = _closed_pipe_run(["list"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr


def test_run_into_a_closed_pipe_still_flies_and_writes_its_run_directory(tmp_path):
    """A reader that goes away does not stop the run: it completes, writes its outputs and
    exits with the run's own status."""
    scn = _write(tmp_path, BASE + "plant: kinematic\nguidance: {controller: l1}\n")
    out = tmp_path / "out"
    r = _closed_pipe_run(["run", str(scn), "--out", str(out), "--no-rrd", "--no-progress"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert (out / "metrics.json").is_file() and not (out / "INCOMPLETE").exists()


def test_version_is_the_package_metadata(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"harness {version('fw-nmpc-harness')}"


def test_list_shows_the_shipped_campaigns(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "campaigns (harness sweep NAME):" in out
    assert any(line.startswith("wind_rose ") for line in out.splitlines())


def test_sweep_of_an_unknown_campaign_names_the_shipped_ones(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "wind_ros"]) == 2
    err = capsys.readouterr().err
    assert "the shipped campaigns are" in err and "wind_rose" in err and "did you mean 'wind_rose'?" in err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("where", ["file", "set"])
def test_unknown_key_suggests_the_close_one(tmp_path, capsys, where):
    text = BASE + ("guidance: {nmcp: {horizon: 40}}\n" if where == "file" else "")
    scn = _write(tmp_path, text)
    extra = ["--set", "guidance.nmcp.horizon=40"] if where == "set" else []
    assert main(["run", str(scn), "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err
    assert "guidance.nmcp: unknown key; did you mean 'nmpc'?" in err
    assert not (tmp_path / "o").exists()


def test_unknown_key_without_a_close_one_has_no_suggestion(tmp_path, capsys):
    scn = _write(tmp_path, BASE + "zzzzqqq: 1\n")
    assert main(["run", str(scn), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "zzzzqqq: unknown key" in err and "did you mean" not in err


def test_wind_change_after_the_end_is_warned_once_naming_the_field(tmp_path, capsys, caplog):
    """issue 22: a wind change or gust scheduled after the end was accepted silently."""
    scn = _write(tmp_path, BASE + "plant: kinematic\nwind:\n  schedule:\n"
                 "    - {at_s: 2, steady: {north_mps: 1}}\n    - {at_s: 30, steady: {north_mps: 3}}\n"
                 "  gusts: [{start_s: 40, duration_s: 2, east_mps: 3}]\n")
    with caplog.at_level("WARNING"):
        rc = main(["compare", str(scn), "--out", str(tmp_path / "o"), "--no-rrd", "--no-progress",
                   "--controllers", "l1,npfg"])
    assert rc == 0
    late = [r.getMessage() for r in caplog.records if "after the end of the run" in r.getMessage()]
    assert len(late) == 2, late  # once each, not once per controller
    assert any("wind.schedule.1.at_s = 30 s" in m and str(scn) in m for m in late)
    assert any("wind.gusts.0.start_s = 40 s" in m for m in late)
    assert not any("wind.schedule.0" in m for m in late)


@pytest.mark.parametrize("text, extra, said", [
    (BASE + "plant: kinematic\nguidance: {controller: l1}\n", [], "controller l1 (from the scenario file scn.yaml)"),
    (BASE + "plant: kinematic\n", ["--controller", "L1"], "controller l1 (from --controller)"),
    (BASE + "plant: kinematic\n", ["--set", "guidance.controller=npfg"],
     "controller npfg (from --set guidance.controller=npfg)"),
    (BASE + "plant: kinematic\n", [], "controller nmpc (default)"),
])
def test_run_first_line_names_the_controller_and_its_source(tmp_path, capsys, text, extra, said):
    """issue 22: nothing said where the controller came from; --controller NMPC was refused as
    `(from --set guidance.controller=NMPC)`."""
    scn = _write(tmp_path, text)
    rc = main(["run", str(scn), "--out", str(tmp_path / "o"), "--no-rrd", "--no-progress",
               "--duration", "1", *extra])
    assert rc == 0
    assert capsys.readouterr().out.splitlines()[0] == said


def test_unknown_controller_names_the_option(tmp_path, capsys):
    scn = _write(tmp_path, BASE)
    assert main(["run", str(scn), "--out", str(tmp_path / "o"), "--controller", "pid"]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'pid'" in err and "--set" not in err
