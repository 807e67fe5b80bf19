"""rerun recording (``docs/run-directory.md``): entities and rows read back from the ``.rrd``, the CLI
verifier, the blueprint, compare prefixes, and live streaming to a loopback receiver.

No viewer is ever started: the live tests run ``rerun --save FILE`` (a headless gRPC
receiver that writes what it gets to disk) bound to 127.0.0.1 on a free port.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import subprocess
import time
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from harness.recording import (
    APP_ID,
    TIMELINE,
    build_blueprint,
    check_connect_url,
    close_recording,
    log_run,
    open_recording,
    record_comparison,
    record_run,
    rerun_executable,
)
from harness.runlog import RunResult

from test_metrics import circle_run

REQUIRED = ("world/path", "world/trajectory", "world/aircraft", "world/wind", "world/nmpc/horizon",
            "errors/xtrack_m", "errors/course_err_deg", "bank/bank_rad", "bank/bank_ref_rad",
            "energy/airspeed_mps", "energy/alt_m", "solver/solve_ms")


@pytest.fixture(autouse=True)
def _strict_rerun() -> Iterator[None]:
    """Misused rerun APIs raise instead of logging a warning."""
    rr.set_strict_mode(True)
    yield


def read_rrd(path: Path) -> dict[str, dict[str, list]]:
    """entity path (no leading /) -> {"static": [chunks], "temporal": [chunks]}."""
    out: dict[str, dict[str, list]] = defaultdict(lambda: {"static": [], "temporal": []})
    for ch in RrdReader(path).stream().to_chunks():
        out[ch.entity_path.lstrip("/")]["static" if ch.is_static else "temporal"].append(ch)
    return out


def temporal_rows(chunks: dict[str, list]) -> int:
    return sum(c.num_rows for c in chunks["temporal"])


def column(chunks: list, name: str) -> list:
    """Values of one column over chunks: times as int64 ns, component batches as lists."""
    vals: list = []
    for c in chunks:
        rb = c.to_record_batch()
        col = rb.column(name)
        if name == TIMELINE:
            col = col.cast("int64")
        vals += col.to_pylist()
    return vals


@pytest.fixture(scope="module")
def nmpc_run() -> RunResult:
    return circle_run(duration_s=12.0, settle_s=5.0)


@pytest.fixture(scope="module")
def run_rrd(nmpc_run: RunResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    rr.set_strict_mode(True)
    return record_run(nmpc_run, tmp_path_factory.mktemp("rrd") / "run.rrd")


def test_entities_and_row_counts(run_rrd: Path, nmpc_run: RunResult) -> None:
    ents = read_rrd(run_rrd)
    n = len(nmpc_run.columns["t_s"])
    for e in REQUIRED:
        assert e in ents, e
    assert ents["world/path"]["temporal"] == [] and len(ents["world/path"]["static"]) == 1
    for e in ("world/trajectory", "world/aircraft", "world/wind", "errors/xtrack_m", "errors/course_err_deg",
              "bank/bank_rad", "bank/bank_ref_rad", "energy/airspeed_mps", "energy/alt_m", "solver/solve_ms"):
        assert temporal_rows(ents[e]) == n, e
    assert temporal_rows(ents["world/nmpc/horizon"]) == len(nmpc_run.horizons_ne)
    assert temporal_rows(ents["bank/limit_pos_rad"]) == 2


def test_batched_not_per_step(run_rrd: Path) -> None:
    ents = read_rrd(run_rrd)
    # send_columns puts a whole series in one (or a few) chunks, not one chunk per step
    assert len(ents["errors/xtrack_m"]["temporal"]) <= 2
    assert len(ents["world/trajectory"]["temporal"]) <= 2


def test_values_and_sim_time(run_rrd: Path, nmpc_run: RunResult) -> None:
    ents = read_rrd(run_rrd)
    c = nmpc_run.columns
    xt = ents["errors/xtrack_m"]["temporal"]
    t_ns = np.array(column(xt, TIMELINE))
    np.testing.assert_array_equal(t_ns, np.round(c["t_s"] * 1e9).astype(np.int64))
    np.testing.assert_allclose(column(xt, "Scalars:scalars"), c["xtrack_m"][:, None])
    pos = np.array([p[0] for p in column(ents["world/trajectory"]["temporal"], "Points3D:positions")])
    np.testing.assert_allclose(pos, np.column_stack([c["east_m"], c["north_m"], c["alt_m"]]), atol=1e-4)
    strips = column(ents["world/nmpc/horizon"]["temporal"], "LineStrips3D:strips")
    assert all(len(row) == 1 and len(row[0]) == 41 for row in strips)
    for k in (0, len(strips) // 2, len(strips) - 1):  # each solve's prediction, east/north on the map
        np.testing.assert_allclose(np.array(strips[k][0])[:, :2], nmpc_run.horizons_ne[k][:, ::-1], atol=1e-3)
    path_strips = column(ents["world/path"]["static"], "LineStrips3D:strips")[0]
    radii = np.hypot(*np.array(path_strips[0])[:, :2].T)
    np.testing.assert_allclose(radii, 60.0, rtol=1e-6)  # the loiter, sampled, on the map


def test_rerun_cli_verifies_the_file(run_rrd: Path) -> None:
    p = subprocess.run([rerun_executable(), "rrd", "verify", str(run_rrd)], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr


def test_recording_identity_and_blueprint(run_rrd: Path) -> None:
    reader = RrdReader(run_rrd)
    assert [s.application_id for s in reader.recordings()] == [APP_ID]
    (bp,) = reader.blueprints()
    chunks = list(reader.stream(store=bp).to_chunks())
    views = [c for c in chunks if "ViewBlueprint:class_identifier" in c.to_record_batch().schema.names]
    classes = column(views, "ViewBlueprint:class_identifier")
    classes = [c[0] for c in classes]
    names = [n[0] for n in column(views, "ViewBlueprint:display_name")]
    assert classes.count("3D") == 1 and "map (top-down, north up)" in names
    for view in ("cross-track: truth, as guidance knew it [m]", "estimate errors [m, m/s]", "course error [deg]",
                 "bank, bank ref, limits [rad]", "airspeed [m/s]",
                 "altitude [m]", "solve time [ms]"):
        assert classes[names.index(view)] == "TimeSeries", view
    queries = " ".join(str(q) for q in column([c for c in chunks if c.entity_path.endswith("/ViewContents")],
                                               "ViewContents:query"))
    for e in REQUIRED[5:]:
        assert f"/{e}" in queries or f"/{e.split('/')[0]}/**" in queries, e
    assert any(c.entity_path.endswith("/EyeControls3D") for c in chunks)


def test_compare_puts_each_controller_under_its_prefix(tmp_path: Path) -> None:
    runs = {"nmpc": circle_run(duration_s=6.0), "l1": circle_run(duration_s=6.0, controller="l1", horizons=False)}
    ents = read_rrd(record_comparison(runs, tmp_path / "compare.rrd"))
    assert not any(e.startswith(("world", "errors", "bank")) for e in ents)
    for prefix in runs:
        for e in ("world/path", "world/trajectory", "errors/xtrack_m", "bank/bank_ref_rad"):
            assert f"{prefix}/{e}" in ents
        assert temporal_rows(ents[f"{prefix}/errors/xtrack_m"]) == 120
    assert "nmpc/world/nmpc/horizon" in ents and "l1/world/nmpc/horizon" not in ents
    assert "l1/solver/solve_ms" not in ents  # L1 reports no solve times (all NaN): nothing logged


def test_connect_url_is_checked() -> None:
    assert check_connect_url("rerun+http://127.0.0.1:9876/proxy")
    with pytest.raises(ValueError, match="proxy"):
        check_connect_url("http://127.0.0.1:9876")
    with pytest.raises(ValueError):
        open_recording(None, build_blueprint({"": circle_run(duration_s=1.0)}))


# --------------------------------------------------------------------------- live
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for_port(port: int, timeout_s: float = 20.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return
        except OSError:
            time.sleep(0.05)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port}")


def wait_for_rows(path: Path, ent: str, rows: int, timeout_s: float = 20.0) -> int:
    """Poll a file another process is writing until ``ent`` has ``rows`` temporal rows."""
    t0, got = time.monotonic(), 0
    while time.monotonic() - t0 < timeout_s:
        if path.is_file() and path.stat().st_size:
            try:
                got = temporal_rows(read_rrd(path).get(ent, {"temporal": []}))
            except Exception:  # noqa: BLE001 - a partially written message; read again
                got = 0
            if got >= rows:
                return got
        time.sleep(0.1)
    return got


def listening_addresses(pid: int) -> set[str]:
    p = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, timeout=10)
    return {line.split()[3].rsplit(":", 1)[0] for line in p.stdout.splitlines() if f"pid={pid}," in line}


@pytest.fixture
def receiver(tmp_path: Path) -> Iterator[tuple[str, Path, int]]:
    """A headless ``rerun --save`` gRPC receiver on loopback: (url, its file, pid)."""
    port, out = free_port(), tmp_path / "received.rrd"
    proc = subprocess.Popen([rerun_executable(), "--save", str(out), "--bind", "127.0.0.1", "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for_port(port)
        yield f"rerun+http://127.0.0.1:{port}/proxy", out, proc.pid
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_live_stream_arrives_while_the_file_is_written(receiver: tuple[str, Path, int], tmp_path: Path,
                                                       nmpc_run: RunResult) -> None:
    url, received, pid = receiver
    assert listening_addresses(pid) <= {"127.0.0.1"}
    n = len(nmpc_run.columns["t_s"])
    local = tmp_path / "run.rrd"
    rec = open_recording(local, build_blueprint({"": nmpc_run}), connect_url=url)
    try:
        log_run(rec, nmpc_run)
        rec.flush(timeout_sec=10)
        # the recording is still open (the local file has no footer yet) and the server has the data
        assert wait_for_rows(received, "errors/xtrack_m", n) == n
    finally:
        close_recording(rec)
    here, there = read_rrd(local), read_rrd(received)
    for e in ("world/trajectory", "errors/xtrack_m", "bank/bank_rad", "world/nmpc/horizon"):
        assert temporal_rows(there[e]) == temporal_rows(here[e]) > 0, e
    assert "world/path" in there


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_spawn_starts_the_viewer_on_loopback(tmp_path: Path, nmpc_run: RunResult) -> None:
    """``spawn`` path with a stand-in executable: the arguments the viewer gets bind it to
    127.0.0.1, and the data reaches it. (The stand-in is the headless receiver.)"""
    port, got, args, pidfile = free_port(), tmp_path / "viewer.rrd", tmp_path / "args.txt", tmp_path / "pid"
    fake = tmp_path / "fake_viewer.sh"
    fake.write_text(f'#!/bin/sh\necho "$@" > {args}\necho $$ > {pidfile}\n'
                    f'exec {rerun_executable()} --save {got} "$@"\n')
    fake.chmod(0o755)
    rec = None
    try:
        rec = open_recording(None, build_blueprint({"": nmpc_run}), spawn=True, viewer_port=port,
                             viewer_executable=str(fake))
        log_run(rec, nmpc_run)
        close_recording(rec)
        assert "--bind 127.0.0.1" in args.read_text() and f"--port={port}" in args.read_text()
        assert listening_addresses(int(pidfile.read_text())) <= {"127.0.0.1"}
        assert wait_for_rows(got, "errors/xtrack_m", len(nmpc_run.columns["t_s"])) == len(nmpc_run.columns["t_s"])
    finally:
        if pidfile.is_file():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pidfile.read_text()), signal.SIGINT)


def test_unreachable_server_is_skipped_and_the_file_is_complete(tmp_path: Path, nmpc_run: RunResult,
                                                                caplog: pytest.LogCaptureFixture) -> None:
    local, url = tmp_path / "run.rrd", f"rerun+http://127.0.0.1:{free_port()}/proxy"
    with caplog.at_level(logging.WARNING, logger="harness.recording"):
        t0 = time.monotonic()
        record_run(nmpc_run, local, connect_url=url)
        assert time.monotonic() - t0 < 5.0, "an absent server must not stall the run"
        assert record_run(nmpc_run, None, connect_url=url) is None
    assert any("nothing listens" in r.getMessage() for r in caplog.records)
    assert temporal_rows(read_rrd(local)["errors/xtrack_m"]) == len(nmpc_run.columns["t_s"])
    p = subprocess.run([rerun_executable(), "rrd", "verify", str(local)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr


def test_what_guidance_knew_is_recorded_beside_the_truth(run_rrd: Path, nmpc_run: RunResult) -> None:
    ents = read_rrd(run_rrd)
    n = len(nmpc_run.columns["t_s"])
    for e in ("world/estimate", "world/wind_estimate", "errors/est_xtrack_m", "estimate/pos_err_m",
              "estimate/wind_err_mps"):
        assert temporal_rows(ents[e]) == n, e
    est = np.array([p[0] for p in column(ents["world/estimate"]["temporal"], "Points3D:positions")])
    np.testing.assert_allclose(est[:, 1], nmpc_run.columns["est_north_m"], rtol=1e-6)
    np.testing.assert_allclose(column(ents["estimate/pos_err_m"]["temporal"], "Scalars:scalars"),
                               [[0.3]] * n, rtol=1e-9)
    (text,) = column(ents["info/knowledge"]["static"], "TextDocument:text")
    assert text[0] == "nmpc: guidance knew: truth"


def test_horizon_strips_of_equal_and_unequal_lengths() -> None:
    """Equal-length horizons go to rerun as one (M, K, 3) array, others as a list: same points."""
    from harness.recording import _enu, _horizon_strips

    rng = np.random.default_rng(3)
    block = [rng.normal(size=(5, 2)) for _ in range(4)]
    alt = np.array([10.0, 11.0, 12.0, 13.0])
    fast = _horizon_strips(block, alt)
    assert isinstance(fast, np.ndarray) and fast.shape == (4, 5, 3)
    for h, a, got in zip(block, alt, fast):
        np.testing.assert_array_equal(got, _enu(h[:, 0], h[:, 1], a))
    mixed = _horizon_strips([*block[:3], rng.normal(size=(3, 2))], alt)
    assert isinstance(mixed, list) and [m.shape for m in mixed] == [(5, 3)] * 3 + [(3, 3)]
    np.testing.assert_array_equal(mixed[1], fast[1])


def _blueprint_chunks(rrd: Path) -> list:
    reader = RrdReader(rrd)
    (bp,) = reader.blueprints()
    return list(reader.stream(store=bp).to_chunks())


def _view_component(chunks: list, view_id: str, archetype: str, field: str):
    (c,) = [c for c in chunks if c.entity_path == f"{view_id}/{archetype}"]
    return column([c], f"{archetype}:{field}")[0]


def test_the_map_is_north_up_east_right(run_rrd: Path, nmpc_run: RunResult) -> None:
    """issue 22: rerun's map showed north down and east left (compare.png turned 180 degrees).
    The map's coordinates are x = east, y = north, z = up, and its camera is above the
    track, off the vertical to the south by a clear angle, looking north and down with +z up:
    the pose rerun's web viewer draws north up and east right (an eye a hair off the vertical
    was drawn turned 180 degrees)."""
    ents = read_rrd(run_rrd)
    c = nmpc_run.columns
    pos = np.array([p[0] for p in column(ents["world/trajectory"]["temporal"], "Points3D:positions")])
    np.testing.assert_allclose(pos[:, 0], c["east_m"], atol=1e-4)  # x: east
    np.testing.assert_allclose(pos[:, 1], c["north_m"], atol=1e-4)  # y: north
    (coords,) = column(ents[""]["static"] if "" in ents else ents["/"]["static"], "ViewCoordinates:xyz")
    assert coords == rr.ViewCoordinates.RFU.as_arrow_array().to_pylist()  # x right, y forward, z up
    chunks = _blueprint_chunks(run_rrd)
    (eye_chunk,) = [ch for ch in chunks if ch.entity_path.endswith("/EyeControls3D")]
    view_id = eye_chunk.entity_path.rsplit("/", 1)[0]
    eye = np.array(_view_component(chunks, view_id, "EyeControls3D", "position")[0])
    target = np.array(_view_component(chunks, view_id, "EyeControls3D", "look_target")[0])
    up = np.array(_view_component(chunks, view_id, "EyeControls3D", "eye_up")[0])
    np.testing.assert_allclose(up, [0.0, 0.0, 1.0])
    height = eye[2] - target[2]
    assert height > 0  # above, looking down
    assert eye[0] == pytest.approx(target[0])  # no east-west offset: east stays right
    south = target[1] - eye[1]
    assert 0.05 * height < south < 0.3 * height  # south of the target, clearly off the vertical


def test_course_error_is_wrapped_degrees_with_gaps_at_the_wrap() -> None:
    from harness.recording import course_error_deg

    t = np.arange(6.0)
    chi = np.radians([170.0, 179.0, -179.0, -170.0, 190.0, 10.0])  # 190 deg is -170
    tt, deg = course_error_deg(t, chi)
    np.testing.assert_allclose(deg[~np.isnan(deg)], [170, 179, -179, -170, -170, 10], atol=1e-9)
    assert np.isnan(deg[2]) and tt[2] == 1.5  # the jump 179 -> -179 is a gap, not a line
    assert np.all(np.abs(np.diff(deg[~np.isnan(deg)][2:])) <= 180)
    assert len(deg) == 7


def test_every_view_is_legible_and_what_guidance_knew_is_shown(tmp_path: Path) -> None:
    """issue 22: seven stacked plots of ~90 px with legends over the data, info/knowledge in no
    view. Time series sit in two tab groups (half the height each); each plot's y range
    leaves its top free for the legend (top-right corner); a text view per run shows
    info/knowledge."""
    from harness.recording import LEGEND_ROW_PX, PLOT_HEIGHT_PX

    runs = {"nmpc": circle_run(duration_s=6.0), "l1": circle_run(duration_s=6.0, controller="l1", horizons=False),
            "npfg": circle_run(duration_s=6.0, controller="npfg", horizons=False)}
    rrd = record_comparison(runs, tmp_path / "compare.rrd")
    chunks = _blueprint_chunks(rrd)
    views = [ch for ch in chunks if "ViewBlueprint:class_identifier" in ch.to_record_batch().schema.names]
    kinds = {ch.entity_path: column([ch], "ViewBlueprint:class_identifier")[0][0] for ch in views}
    names = {ch.entity_path: column([ch], "ViewBlueprint:display_name")[0][0] for ch in views}
    contents = {ch.entity_path.rsplit("/", 1)[0]: " ".join(str(q) for q in column([ch], "ViewContents:query"))
                for ch in chunks if ch.entity_path.endswith("/ViewContents")}
    text_views = [v for v, k in kinds.items() if k == "TextDocument"]
    assert sorted(contents[v] for v in text_views) == sorted(f"['+ /{p}/info/knowledge']" for p in runs)
    tabs = [ch for ch in chunks if "ContainerBlueprint:active_tab" in ch.to_record_batch().schema.names]
    assert len(tabs) == 2
    series = [v for v, k in kinds.items() if k == "TimeSeries"]
    assert len(series) == 7
    ents = read_rrd(rrd)
    for v in series:
        assert _view_component(chunks, v, "PlotLegend", "corner") == [rrb.Corner2D.RightTop.value]
        (lo, hi), = _view_component(chunks, v, "ScalarAxis", "range")
        shown = [q.strip("'+ /[]") for q in contents[v].split(",")]
        data = [np.array(column(ents[e]["temporal"], "Scalars:scalars"), dtype=float).ravel()
                for e in shown if e in ents and ents[e]["temporal"]]
        top = max(np.nanmax(d) for d in data)
        entries = len(data)
        free = (hi - top) / (hi - lo)  # the share of the plot above the highest sample
        assert free >= min(0.55, (LEGEND_ROW_PX * entries) / PLOT_HEIGHT_PX), names[v]
        assert lo <= min(np.nanmin(d) for d in data), names[v]


@pytest.mark.parametrize("min_free", [0, 1 << 62], ids=["file sink", "in memory"])
def test_both_ways_of_writing_the_file_hold_the_same_recording(min_free: int, nmpc_run: RunResult,
                                                               tmp_path: Path, monkeypatch) -> None:
    """With room on the disk rerun's streaming file sink writes ``run.rrd`` (flat memory on long
    runs); with less than ``FILE_SINK_MIN_FREE_BYTES`` free it is encoded in memory and written
    by the harness (a full disk is then an error, not a hang). Both hold the same entities and rows."""
    import harness.recording as recording

    monkeypatch.setattr(recording, "FILE_SINK_MIN_FREE_BYTES", min_free)
    used: list[str] = []
    real = recording._record_to_file
    monkeypatch.setattr(recording, "_record_to_file", lambda *a, **k: used.append("memory") or real(*a, **k))
    ents = read_rrd(record_run(nmpc_run, tmp_path / "run.rrd"))
    assert used == ([] if min_free == 0 else ["memory"])
    n = len(nmpc_run.columns["t_s"])
    for e in ("world/trajectory", "errors/xtrack_m", "bank/bank_ref_rad", "solver/solve_ms"):
        assert temporal_rows(ents[e]) == n, e
    assert temporal_rows(ents["world/nmpc/horizon"]) == len(nmpc_run.horizons_ne)
