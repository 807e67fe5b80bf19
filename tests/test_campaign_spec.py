"""Campaign files: expansion into runs, override texts, polar and random axes, bad files
(exit 2 naming the file and the campaign field, nothing written, nothing flown)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from harness.campaign import CAMPAIGN_ROOT
from harness.campaign.spec import flatten_value, load_campaign, override_text, run_id_of
from harness.cli import main
from harness.preflight import check_mission_start
from harness.scenario import ScenarioError, load_scenario, resolve_scenario_path, validate_scenario

from support import CAMPAIGN_24


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "camp.yaml"
    p.write_text(text)
    return p


def test_24_run_campaign_expands_in_plan_order(tmp_path: Path) -> None:
    c = load_campaign(_write(tmp_path, CAMPAIGN_24))
    assert len(c.runs) == 24
    assert c.varied_columns == ["wind.steady.speed_mps", "wind.steady.from_deg"]
    assert len({r.run_id for r in c.runs}) == 24
    first = c.runs[0]
    assert (first.scenario, first.controller, first.seed) == ("line_crosswind", "l1", 1)
    assert [r.controller for r in c.runs[:4]] == ["l1", "nmpc", "l1", "nmpc"]
    assert [r.seed for r in c.runs[:4]] == [1, 1, 2, 2]
    assert first.varied == {"wind.steady.speed_mps": 0, "wind.steady.from_deg": 0}
    assert c.runs[-1].scenario == "circle_calm" and c.runs[-1].resolved.wind.steady.speed_mps == 6


def test_each_run_is_the_base_scenario_with_its_overrides(tmp_path: Path) -> None:
    """The resolved scenario is what `harness run BASE --set ... --seed --controller` loads."""
    c = load_campaign(_write(tmp_path, CAMPAIGN_24))
    for r in c.runs[::5]:
        alone = load_scenario(r.base_path, [*r.overrides, f"guidance.controller={r.controller}", f"seed={r.seed}"])
        assert alone == r.resolved
        assert run_id_of(alone, r.controller) == r.run_id
        assert r.resolved.guidance.controller == r.controller
        assert r.resolved.duration_s == 8 and r.resolved.wind.turbulence.severity == "light"


def test_a_base_scenario_is_read_as_harness_run_reads_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A relative aircraft folder in a base scenario is taken from that scenario's folder, as
    `harness run` takes it, wherever the campaign file and the working directory are."""
    import shutil

    from harness.resources import AIRCRAFT_ROOT

    plane = tmp_path / "planes" / "techpod"
    shutil.copytree(AIRCRAFT_ROOT / "techpod", plane)
    base = tmp_path / "scenarios" / "own.yaml"
    base.parent.mkdir()
    shipped = yaml.safe_load(resolve_scenario_path("line_calm").read_text())
    base.write_text(yaml.safe_dump({**shipped, "aircraft": "../planes/techpod"}))
    (tmp_path / "camps").mkdir()
    camp = tmp_path / "camps" / "c.yaml"
    camp.write_text(f"name: own\nscenarios: [{base}]\ncontrollers: [l1]\nset: {{duration_s: 5}}\n")
    monkeypatch.chdir(tmp_path / "camps")
    c = load_campaign(camp)
    assert [r.resolved.aircraft for r in c.runs] == [str(plane.resolve())]
    assert c.runs[0].resolved == load_scenario(base, ["duration_s=5", "guidance.controller=l1", "seed=0"])


def test_run_id_changes_with_anything_resolved(tmp_path: Path) -> None:
    c = load_campaign(_write(tmp_path, CAMPAIGN_24))
    scn = c.runs[0].resolved
    other = scn.model_copy(update={"metrics": scn.metrics.model_copy(update={"settle_s": 4.5})})
    assert run_id_of(other, "l1") != run_id_of(scn, "l1")
    assert run_id_of(scn, "nmpc") != run_id_of(scn, "l1")


@pytest.mark.parametrize("value", [0.1, 1e-5, -3, 1e20, [0.5, -2.0], {"speed_mps": 4, "from_deg": 90.0}, True,
                                   "dryden"])
def test_override_text_round_trips(value) -> None:
    key, _, text = override_text("a.b", value).partition("=")
    assert key == "a.b" and yaml.safe_load(text) == value


def test_flatten_value_names_components() -> None:
    assert flatten_value("k", 3) == {"k": 3}
    assert flatten_value("k", [1, 2]) == {"k.0": 1, "k.1": 2}
    assert flatten_value("w", {"s": 1, "v": [0, 9]}) == {"w.s": 1, "w.v.0": 0, "w.v.1": 9}


def test_polar_axis_and_random_draws(tmp_path: Path) -> None:
    text = """name: polar
scenarios: [examples/circle_calm]
controllers: [l1]
set: {duration_s: 5}
grid:
  mission.center_m: {polar: {magnitude: [0, 10], toward_deg: [0, 90, 180]}}
random: {n: 3, seed: 7, keys: {initial.heading_deg: {uniform: [0, 360]}, setpoints.alt_m: {choice: [90, 110]}}}
"""
    c = load_campaign(_write(tmp_path, text))
    # magnitude 0 has no direction: once; then 10 m toward N, E, S; times 3 draws
    assert len(c.runs) == (1 + 3) * 3
    assert c.varied_columns == ["mission.center_m.magnitude", "mission.center_m.toward_deg", "random.draw",
                                "initial.heading_deg", "setpoints.alt_m"]
    centers = {tuple(r.resolved.mission.center_m) for r in c.runs}
    assert centers == {(0.0, 0.0), (10.0, 0.0), (0.0, 10.0), (-10.0, 0.0)}
    east = next(r for r in c.runs if r.varied["mission.center_m.toward_deg"] == 90.0)
    assert east.resolved.mission.center_m == (0.0, 10.0)
    headings = [r.varied["initial.heading_deg"] for r in c.runs[:3]]
    assert all(0 <= h <= 360 for h in headings) and len(set(headings)) == 3
    assert {r.varied["setpoints.alt_m"] for r in c.runs} <= {90, 110}
    # the draws repeat for every grid level, and with the same seed on every load
    assert [r.varied["initial.heading_deg"] for r in c.runs[3:6]] == headings
    assert [r.run_id for r in load_campaign(c.source).runs] == [r.run_id for r in c.runs]
    assert math.isclose(c.runs[0].resolved.initial.heading_deg, headings[0])


def test_vector_uniform_draws_one_column_per_component(tmp_path: Path) -> None:
    text = """name: vec
scenarios: [examples/circle_calm]
controllers: [l1]
random: {n: 4, keys: {mission.center_m: {uniform: [[-5, -5], [5, 5]]}}}
"""
    c = load_campaign(_write(tmp_path, text))
    assert c.varied_columns == ["random.draw", "mission.center_m.0", "mission.center_m.1"]
    for r in c.runs:
        n, e = r.resolved.mission.center_m
        assert (n, e) == (r.varied["mission.center_m.0"], r.varied["mission.center_m.1"])
        assert -5 <= n <= 5 and -5 <= e <= 5


def _grid_plus(line: str) -> str:
    return CAMPAIGN_24.replace("seeds: [1, 2]", f"  {line}\nseeds: [1, 2]")


BAD = [
    # (campaign text, campaign field named in the message)
    (CAMPAIGN_24.replace("wind.steady: [", "wind.steady_typo: ["), "grid.wind.steady_typo"),
    (_grid_plus("guidance.l1.no_such_gain: [1, 2]"), "grid.guidance.l1.no_such_gain"),
    (CAMPAIGN_24.replace("{speed_mps: 6, from_deg: 200}", "{speed_mps: -6, from_deg: 200}"), "grid.wind.steady"),
    (CAMPAIGN_24.replace("metrics.settle_s: 4", "metrics.settle_s: -4"), "set.metrics.settle_s"),
    (CAMPAIGN_24.replace("controllers: [l1, nmpc]", "controllers: [l1, npfg_typo]"), "controllers.1"),
    (CAMPAIGN_24.replace("examples/circle_calm", "examples/no_such"), "scenarios.1"),
    (CAMPAIGN_24.replace("seeds: [1, 2]", "seeds: [1, -2]"), "seeds.1"),
    (CAMPAIGN_24 + "keep: everything\n", "keep"),
    (CAMPAIGN_24 + "bogus: 1\n", "bogus"),
    (CAMPAIGN_24.replace("name: t24", "name: T 24"), "name"),
    (_grid_plus("seed: [1, 2]"), "grid.seed"),
    (_grid_plus("duration_s: []"), "grid.duration_s"),
    (CAMPAIGN_24 + "random: {n: 2, keys: {duration_s: {uniform: [9, 3]}}}\n", "random.keys.duration_s.uniform"),
    (CAMPAIGN_24 + "random: {n: 2, keys: {wind.steady: {choice: [{}]}}}\n", "random.keys.wind.steady"),  # also in grid
    # toward_deg missing
    (_grid_plus("mission.center_m: {polar: {magnitude: [1], toward: [0]}}"), "grid.mission.center_m.polar.toward_deg"),
    (CAMPAIGN_24.replace("[{speed_mps: 0, from_deg: 0},", "[{speed_mps: 4, from_deg: 90},"), "scenarios.0"),
    # a YAML boolean is no number (``seeds: [true, 2]`` flew seed 1)
    (CAMPAIGN_24.replace("seeds: [1, 2]", "seeds: [true, 2]"), "seeds"),
    (CAMPAIGN_24 + "random: {n: on, keys: {initial.heading_deg: {uniform: [0, 1]}}}\n", "random.n"),
    (_grid_plus("mission.center_m: {polar: {magnitude: [1, yes], toward_deg: [0]}}"),
     "grid.mission.center_m.polar.magnitude"),
    (_grid_plus("initial.bank_deg: [yes, no]"), "grid.initial.bank_deg"),
    # a start past the end of the line (what `harness run` refuses): the key varying initial, else mission
    (_grid_plus("initial.north_m: [0, 1400]"), "grid.initial.north_m"),
    (_grid_plus("mission: [{type: line, start_m: [-300, 0], end_m: [-100, 0]}]"), "grid.mission"),
]


@pytest.mark.parametrize("text, field", BAD)
def test_bad_campaign_exits_2_naming_file_and_field(tmp_path: Path, capsys: pytest.CaptureFixture, text: str,
                                                    field: str) -> None:
    camp = _write(tmp_path, text)
    out = tmp_path / "out"
    rc = main(["sweep", str(camp), "--out", str(out), "--jobs", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert f"{camp}: {field}:" in err
    assert not out.exists()


def _message(call, arg) -> tuple[str, str]:
    with pytest.raises(ScenarioError) as e:
        call(arg)
    return e.value.field, e.value.message


def test_campaign_fields_are_reported_in_the_scenario_fields_words(tmp_path: Path) -> None:
    """A refused value, an unknown key and a missing key read the same in a campaign field as in a scenario field."""
    scenario = {"name": "t", "duration_s": 10, "mission": {"type": "circle", "radius_m": 60}}
    pairs = [
        (CAMPAIGN_24.replace("seeds: [1, 2]", "seeds: [1, -2]"), "seeds.1", {**scenario, "seed": -2}, "seed"),
        (CAMPAIGN_24 + "bogus: 1\n", "bogus", {**scenario, "bogus": 1}, "bogus"),
        (_grid_plus("mission.center_m: {polar: {magnitude: [1]}}"), "grid.mission.center_m.polar.toward_deg",
         {k: v for k, v in scenario.items() if k != "duration_s"}, "duration_s"),
    ]
    for text, campaign_field, doc, scenario_field in pairs:
        in_campaign = _message(load_campaign, _write(tmp_path, text))
        in_scenario = _message(validate_scenario, doc)
        assert in_campaign[0] == campaign_field and in_scenario[0] == scenario_field
        assert in_campaign[1] == in_scenario[1]
    assert in_campaign[1] == "required key is missing"


def test_a_start_past_the_end_names_the_base_scenario_its_field_and_the_combination(tmp_path: Path) -> None:
    """The combination ``harness run`` would refuse (harness/preflight.py) is refused up front
    in the campaign's words: the message is the preflight's own, then where it came from."""
    with pytest.raises(ScenarioError) as e:
        load_campaign(_write(tmp_path, _grid_plus("initial.north_m: [0, 1400]")))
    base = resolve_scenario_path("examples/line_crosswind")
    alone = load_scenario(base, ["initial.north_m=1400"])
    with pytest.raises(ScenarioError) as direct:
        check_mission_start(alone, str(base))
    assert e.value.field == "grid.initial.north_m"
    # the first offending combination in plan order: calm wind, north 1400
    assert e.value.message == (f"{direct.value.message} ({base}: initial (with wind.steady.speed_mps=0, "
                               "wind.steady.from_deg=0, initial.north_m=1400))")


def test_unknown_grid_key_fails_before_any_run(tmp_path: Path) -> None:
    """Only the last base scenario refuses the key: still nothing is flown or written."""
    text = _grid_plus("mission.radius_m: [60]").replace("examples/circle_calm", "examples/box")
    with pytest.raises(ScenarioError) as e:
        load_campaign(_write(tmp_path, text))
    assert e.value.field == "grid.mission.radius_m"
    assert "line_crosswind.yaml: mission.radius_m" in str(e.value)


def test_shipped_wind_rose_expands() -> None:
    c = load_campaign(CAMPAIGN_ROOT / "wind_rose.yaml")
    assert c.spec.controllers == ["nmpc", "l1", "npfg"]
    assert {r.scenario for r in c.runs} == {"loiter_strong_wind", "box"}
    speeds = sorted({r.varied["wind.steady.speed_mps"] for r in c.runs})
    assert speeds[0] == 0 and speeds[-1] == 12
    assert len({r.varied["wind.steady.from_deg"] for r in c.runs}) == 8
    # the calm case is one flight whatever its direction: flown once per scenario, seed and controller
    assert len(c.runs) == 2 * ((len(speeds) - 1) * 8 + 1) * 3 * 3
    assert c.collapsed == 2 * 7 * 3 * 3
    assert all(r.resolved.wind.turbulence is not None for r in c.runs)


def test_shipped_estimate_error_expands_into_magnitude_x_direction(tmp_path: Path) -> None:
    """The wind-estimate error campaign expands into magnitude x direction errors on both
    missions; the same polar grid works on any 2-vector key (here a mission's centre)."""
    path = CAMPAIGN_ROOT / "estimate_error.yaml"
    c = load_campaign(path)
    assert len({r.scenario for r in c.runs}) == 2
    assert len(c.runs) == (1 + 3 * 8) * 3 * 2 * 3
    _check_polar(c, "estimation.wind_error_ne_mps", lambda r: r.resolved.estimation.wind_error_ne_mps)
    doc = yaml.safe_load(path.read_text().replace("estimation.wind_error_ne_mps", "mission.center_m"))
    doc["scenarios"] = ["examples/circle_calm"]  # a mission with a centre
    c = load_campaign(_write(tmp_path, yaml.safe_dump(doc)))
    _check_polar(c, "mission.center_m", lambda r: r.resolved.mission.center_m)


def _check_polar(c, key: str, vector) -> None:
    assert c.varied_columns[:2] == [f"{key}.magnitude", f"{key}.toward_deg"]
    mags = {r.varied[f"{key}.magnitude"] for r in c.runs}
    dirs = {r.varied[f"{key}.toward_deg"] for r in c.runs}
    assert 0.0 in mags and len(mags) >= 3 and len(dirs) == 8
    for r in c.runs:
        m, d = r.varied[f"{key}.magnitude"], r.varied[f"{key}.toward_deg"]
        n, e = vector(r)
        assert math.isclose(n, m * math.cos(math.radians(d)), abs_tol=1e-9)
        assert math.isclose(e, m * math.sin(math.radians(d)), abs_tol=1e-9)


@pytest.mark.parametrize("raw, message", [
    (b"name: t\ndescription: caf\xe9\nscenarios: [examples/line_calm]\ncontrollers: [l1]\n", "not UTF-8 text"),
    (b"name: t\nscenarios: [examples/line_calm]\ncontrollers: [l1]\ndescription: '" + b"x" * (1 << 20) + b"'\n",
     "larger than 1048576 bytes; not a campaign file"),
    (b"name: t\nscenarios: [examples/line_calm]\ncontrollers: [l1]\ncontrollers: [npfg]\n", "not valid YAML"),
])
def test_campaign_file_is_read_like_a_scenario_file(tmp_path: Path, capsys: pytest.CaptureFixture, raw: bytes,
                                                   message: str) -> None:
    """Not UTF-8, oversized or a key given twice: exit 2 naming the file (not a traceback, not the
    last value silently), nothing written."""
    camp = tmp_path / "camp.yaml"
    camp.write_bytes(raw)
    out = tmp_path / "out"
    rc = main(["sweep", str(camp), "--out", str(out), "--jobs", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert f"{camp}: {message}" in err
    assert not out.exists()


def test_a_wind_change_after_the_end_is_warned_once_per_campaign(tmp_path: Path, caplog) -> None:
    """issue 22: a campaign whose duration ends before a scheduled wind change flies it silently
    without the change; the warning names the field, once for all the runs."""
    text = CAMPAIGN_24.replace("set: {duration_s: 8,", "set: {duration_s: 8, wind.schedule: "
                               "[{at_s: 20, steady: {north_mps: 2}}],")
    with caplog.at_level("WARNING"):
        c = load_campaign(_write(tmp_path, text))
    assert len(c.runs) == 24
    late = [r.getMessage() for r in caplog.records if "after the end of the run" in r.getMessage()]
    assert len(late) == 1 and "wind.schedule.0.at_s = 20 s" in late[0] and "camp.yaml" in late[0]


def test_flight_key_is_what_the_run_flies(tmp_path: Path) -> None:
    """issue 22: the calm case of a wind rose, once per direction, counted as independent pairs."""
    from harness.campaign.spec import flight_key

    base = load_scenario(resolve_scenario_path("examples/box"))

    def with_wind(steady: dict) -> object:
        wind = base.wind.model_copy(update={"steady": type(base.wind.steady)(**steady)})
        return base.model_copy(update={"wind": wind})

    calm = [with_wind({"speed_mps": 0.0, "from_deg": d}) for d in (0.0, 45.0, 270.0)]
    assert len({flight_key(s, "l1") for s in calm}) == 1
    assert len({run_id_of(s, "l1") for s in calm}) == 3
    assert flight_key(with_wind({"north_mps": 0.0, "east_mps": 0.0}), "l1") == flight_key(calm[0], "l1")
    assert flight_key(with_wind({"speed_mps": 4.0, "from_deg": 360.0}), "l1") == \
        flight_key(with_wind({"speed_mps": 4.0, "from_deg": 0.0}), "l1")
    assert flight_key(with_wind({"speed_mps": 4.0, "from_deg": 90.0}), "l1") != \
        flight_key(with_wind({"speed_mps": 4.0, "from_deg": 0.0}), "l1")
    assert flight_key(calm[0], "l1") != flight_key(calm[0], "npfg")
