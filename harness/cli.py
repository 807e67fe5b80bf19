"""Command line: ``harness run | compare | sysid | reproduce | list | schema | sweep | tune`` (README "Commands").

Exit status 0 on success, 2 on bad input (one message naming file and field, nothing
written), 1 on a failed run (partial outputs written, the reason in ``metrics.json``),
130 / 143 after SIGINT / SIGTERM (what was flown so far is written, see
:mod:`harness.interrupt`).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import textwrap
from pathlib import Path

from harness import SCENARIO_ROOT
from harness.errors import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, BadInput  # noqa: F401 (re-exported)
from harness.scenario import resolve_scenario_path  # noqa: F401 (re-exported: older callers import it from here)

log = logging.getLogger("harness")

#: The distribution whose metadata ``harness --version`` reports.
DISTRIBUTION = "fw-nmpc-harness"


def package_version() -> str:
    """The installed version of :data:`DISTRIBUTION` (``importlib.metadata``), or
    ``unknown`` when the package runs from a checkout that was never installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown"


class PipeSafeStdout:
    """``sys.stdout`` that survives its reader going away (``harness run ... | head -1``).

    A write or flush that meets a closed pipe (:class:`BrokenPipeError`) points the file
    descriptor at ``os.devnull`` (Python's documented recipe) and drops the text, so the
    command carries on: a run still flies to its end and writes its run directory, and the
    exit status stays the command's own (0, or 1 for a failed run) instead of a traceback.
    Everything else is delegated to the wrapped stream.

    Parameters
    ----------
    stream : the text stream to wrap (the process's ``sys.stdout``)
    """

    def __init__(self, stream) -> None:
        self._stream = stream
        self.reader_gone = False

    def write(self, text: str) -> int:
        """Write ``text``; a closed reader silences this and every later write."""
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._silence()
            return len(text)

    def flush(self) -> None:
        """Flush; a closed reader silences the stream."""
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._silence()

    def _silence(self) -> None:
        self.reader_gone = True
        _stdout_to_devnull(self._stream)  # what is still buffered goes there at the next flush

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario YAML file, or the name of a shipped one (see `harness list`)")
    p.add_argument("--duration", type=float, metavar="S", help="override duration_s")
    p.add_argument("--seed", type=int, metavar="N", help="override the turbulence/noise seed")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="A.B=V",
                   help="override any scenario key with a YAML-typed value, e.g. "
                        "--set guidance.nmpc.horizon=80 --set wind.steady.east_mps=-8 (repeatable)")
    p.add_argument("--no-rrd", action="store_true", help="do not write the rerun recording")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty output directory")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    viewer = p.add_mutually_exclusive_group()
    viewer.add_argument("--spawn", action="store_true", help="also open a rerun viewer and stream to it")
    viewer.add_argument("--connect", metavar="URL",
                        help="also stream live to a running rerun viewer/server, "
                             "e.g. rerun+http://127.0.0.1:9876/proxy")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="harness",
        description="JSBSim Techpod path-following harness: fly scenario files with the lateral NMPC "
                    "of Stastny et al. 2017 or PX4's L1 and NPFG guidance, write run directories (CSV, metrics, PNG, "
                    "rerun), compare controllers, identify the closed-loop roll model, reproduce the paper.",
        epilog="Exit status: 0 ok, 1 run failed (partial outputs written), 2 bad input, 130/143 stopped "
               "by SIGINT/SIGTERM (what was flown so far is written).")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-vv for debug)")
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}",
                        help="print the installed version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="fly one scenario, write a run directory, print a summary",
                       description="Fly one scenario and write a run directory: scenario.yaml (resolved), "
                                   "timeseries.csv, metrics.json, summary.png, run.rrd.")
    _add_scenario_args(p)
    p.add_argument("--controller", help="guidance law (nmpc, l1, npfg, scripted; any case); overrides "
                                        "guidance.controller")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="run directory (default runs/<scenario>-<controller>-<UTC timestamp>/)")

    p = sub.add_parser("compare", help="fly one scenario with several controllers and compare",
                       description="Fly the same scenario per controller: DIR/<controller>/ run directories, "
                                   "compare.json, compare.md, compare.png and one compare.rrd with all.")
    _add_scenario_args(p)
    p.add_argument("--controllers", default="nmpc,l1,npfg", help="comma-separated list (default nmpc,l1,npfg)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output directory (default runs/compare-<scenario>-<UTC timestamp>/)")

    p = sub.add_parser("sysid", help="identify the closed-loop roll model mu_r -> mu from 2-1-1 manoeuvres",
                       description="Fly 2-1-1 bank-reference manoeuvres through the autopilot in JSBSim, fit "
                                   "ARX models of several orders, validate by simulation on held-out "
                                   "manoeuvres, convert the 2nd-order model to b0/(s^2 + a1 s + a0).")
    p.add_argument("--aircraft", default="techpod",
                   help="a shipped aircraft or the path of an aircraft folder (default techpod)")
    p.add_argument("--airspeed-mps", type=float, default=14.0,
                   help="airspeed the manoeuvres are flown at, m/s (default 14)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output directory (default runs/sysid-<aircraft>-<UTC timestamp>/)")
    p.add_argument("--write", action="store_true", help="install the model as aircraft/<aircraft>/roll_model.yaml")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty output directory")

    p = sub.add_parser("reproduce", help="fly the paper suite and write REPORT.md with claim verdicts",
                       description="Reproduce the claims of Stastny et al. 2017: the strong-wind loiter "
                                   "simulation study (the NMPC's own model as plant, N = 40/80, with and "
                                   "without the plan-change penalty), calm-air loiter/box/Dubins missions "
                                   "on the JSBSim Techpod with the NMPC, L1 and NPFG (tuned and PX4 gains), "
                                   "the strong-wind loiter on JSBSim, and the closed-loop roll "
                                   "identification. Writes REPORT.md "
                                   "(verdict table, one section per claim with its rule, evidence and "
                                   "figure), report.json, figures/, a run directory per case under "
                                   "cases/ and sysid/. About 30 s on 2 cores; --quick leaves out the weight "
                                   "sensitivity runs.",
                       epilog="Exit status: 0 every run completed (whatever the verdicts), 1 some run "
                              "failed (the report marks its claims 'not evaluated'), 2 bad input, 130/143 "
                              "stopped by SIGINT/SIGTERM (the cases flown so far are reported).")
    p.add_argument("--out", type=Path, metavar="DIR", help="output directory (default runs/reproduce-<UTC timestamp>/)")
    p.add_argument("--quick", action="store_true",
                   help="only the paper's weights (no harness-default simulation set, no flight-weight runs)")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty output directory")
    p.add_argument("--no-rrd", action="store_true", help="do not write rerun recordings")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")

    sub.add_parser("list", help="list the shipped scenarios and campaigns")

    p = sub.add_parser("schema", help="print the scenario file's JSON Schema (for an editor's YAML language server)",
                       description="Print the JSON Schema of scenario files, generated from the validating "
                                   "models; e.g. harness schema > scenario.schema.json. --markdown prints "
                                   "the reference of docs/scenario-format.md instead.")
    p.add_argument("--markdown", action="store_true", help="print the Markdown reference instead")

    from harness.campaign.cli import add_sweep_arguments

    p = sub.add_parser("sweep", help="a campaign: many runs over winds, seeds, missions, controllers, with statistics",
                       description="Fly every run of a campaign file (base scenarios x controllers x grid and/or "
                                   "random draws over scenario keys x seeds) on local processes or a Dask cluster; "
                                   "write runs.csv/runs.parquet (one row per run), summary.md, summary.json and "
                                   "figures/ (docs/campaigns.md).",
                       epilog="Exit status: 0 every run completed, 1 some run failed (rows say why), 2 bad input, "
                              "130/143 stopped by SIGINT/SIGTERM (tables of the finished runs written; --resume "
                              "finishes).")
    add_sweep_arguments(p)

    from harness.campaign.cli import add_tune_arguments

    p = sub.add_parser("tune", help="tune a guidance law's two tuned keys on the training scenarios",
                       description="Search the period x damping of a baseline guidance law (l1, npfg), or the "
                                   "NMPC's tracking_weight_scale x disturbance_tau_s (nmpc), on the "
                                   "training scenarios of scenarios/tuning/ as a campaign (local processes or a "
                                   "Dask cluster), score every candidate against the reference defaults (PX4's; "
                                   "the NmpcSettings defaults for nmpc) and write "
                                   "tuning.csv/json/md and objective.png; --write installs the choice as the "
                                   "aircraft's guidance.yaml (docs/tuning.md).",
                       epilog="Exit status: 0 a choice was made, 1 no choice possible (failed runs), 2 bad input "
                              "(nothing written), 130/143 stopped (run again with --out DIR to finish).")
    add_tune_arguments(p)
    return parser


def _check_connect(args) -> None:
    from harness.recording import check_connect_url

    if getattr(args, "connect", None):
        try:
            check_connect_url(args.connect)
        except ValueError as e:
            raise BadInput(str(e)) from None


def _load(args, controller: str | None = None, trim: bool = True):
    from harness.simulation import load_run_scenario

    _check_connect(args)
    return load_run_scenario(args.scenario, controller=controller, seed=args.seed, duration_s=args.duration,
                             overrides=list(args.overrides), trim=trim)


def _cmd_run(args) -> int:
    from harness.compare import format_summary
    from harness.outputs import default_out_dir, prepare_out_dir, write_run_dir
    from harness.simulation import fly

    chosen = args.controller.strip().lower() if args.controller else None
    if chosen is not None:
        _check_controller(chosen)  # before the scenario, so the message names the option
    scn = _load(args, chosen)
    controller = scn.guidance.controller
    _check_controller(controller)
    out = prepare_out_dir(args.out or default_out_dir(scn.name, controller), force=args.force, marker=True)
    print(f"controller {controller} ({controller_source(args, chosen)})", flush=True)
    result = fly(scn, progress=False if args.no_progress else None)
    metrics = write_run_dir(result.run, scn, out, rrd=not args.no_rrd, spawn=args.spawn, connect_url=args.connect)
    print(format_summary(metrics))
    print(f"run directory: {out}")
    return EXIT_OK if metrics["completed"] else EXIT_FAILED


def controller_source(args, chosen: str | None) -> str:
    """Where ``harness run``'s controller came from, as its first output line says it:
    ``from --controller``, ``from --set guidance.controller=X`` (the last such override),
    ``from the scenario file NAME.yaml`` or ``default`` (``GuidanceSettings.controller``)."""
    from harness.scenario import read_scenario_doc

    if chosen is not None:
        return "from --controller"
    given = [o for o in args.overrides if o.split("=", 1)[0].strip() == "guidance.controller"]
    if given:
        return f"from --set {given[-1]}"
    path = resolve_scenario_path(args.scenario)
    guidance = read_scenario_doc(path).get("guidance")
    if isinstance(guidance, dict) and guidance.get("controller") is not None:
        return f"from the scenario file {path.name}"
    return "default"


def _cmd_compare(args) -> int:
    from harness.compare import run_comparison
    from harness.simulation import load_compare_scenario

    controllers = [c.strip().lower() for c in args.controllers.split(",") if c.strip()]
    _check_connect(args)
    scn = load_compare_scenario(args.scenario, controllers, seed=args.seed, duration_s=args.duration,
                                overrides=list(args.overrides))
    return run_comparison(scn, controllers, args.out, force=args.force, rrd=not args.no_rrd,
                          spawn=args.spawn, connect_url=args.connect,
                          progress=False if args.no_progress else None)


def _cmd_sysid(args) -> int:
    from harness.sysid.cli import run_sysid

    return run_sysid(aircraft=args.aircraft, airspeed_mps=args.airspeed_mps, out=args.out,
                     write=args.write, force=args.force)


def _cmd_reproduce(args) -> int:
    from harness.reproduce import run_reproduction

    return run_reproduction(args.out, quick=args.quick, force=args.force, rrd=not args.no_rrd,
                            progress=False if args.no_progress else None)


def _cmd_list(args) -> int:  # noqa: ARG001
    from harness.resources import shipped_campaigns, shipped_scenarios
    from harness.scenario import ScenarioError, load_scenario, read_yaml_file

    for path in shipped_scenarios():  # campaign files are not scenarios (harness sweep)
        rel = path.relative_to(SCENARIO_ROOT)
        try:
            scn = load_scenario(path)
            first_line = scn.description.strip().splitlines()[0] if scn.description.strip() else ""
            desc = f"{scn.mission.type if scn.mission else 'no mission':9s} {scn.duration_s:6.0f} s  {first_line}"
        except ScenarioError as e:
            desc = f"INVALID: {e}"
        print(f"{str(rel):45s} {desc}")
    campaigns = shipped_campaigns()
    if campaigns:
        print()
        print("campaigns (harness sweep NAME):")
    for path in campaigns:
        try:
            text = str((read_yaml_file(path, "campaign")[0] or {}).get("description", "")).strip()
        except (ScenarioError, AttributeError):
            text = "INVALID: not a campaign mapping"
        print(f"{path.stem:45s} {textwrap.shorten(text, 100, placeholder=' ...')}")
    return EXIT_OK


def _cmd_schema(args) -> int:
    from harness.schema_doc import print_schema

    return print_schema(markdown=args.markdown)


def _cmd_sweep(args) -> int:
    from harness.campaign.cli import run_sweep

    return run_sweep(args)


def _cmd_tune(args) -> int:
    from harness.campaign.cli import run_tune

    return run_tune(args)


def _check_controller(name: str) -> None:
    from harness.simulation import check_controller

    check_controller(name)


COMMANDS = {"run": _cmd_run, "compare": _cmd_compare, "sysid": _cmd_sysid,
            "reproduce": _cmd_reproduce, "list": _cmd_list, "schema": _cmd_schema, "sweep": _cmd_sweep,
            "tune": _cmd_tune}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``harness`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    from harness.atomic import OutputWriteError
    from harness.interrupt import AbortNow, graceful_interrupt
    from harness.outputs import OutputExistsError, OutputNotWritableError
    from harness.scenario import ScenarioError

    stdout = sys.stdout
    sys.stdout = PipeSafeStdout(stdout)  # a reader that goes away must not end the command
    try:
        with graceful_interrupt() as stop:
            status = COMMANDS[args.command](args)
        sys.stdout.flush()
        if stop.requested:
            print(f"harness {args.command}: interrupted; what was done so far is written", file=sys.stderr)
            return stop.exit_status
        return status
    except BrokenPipeError:  # a pipe closed under a stream other than stdout's wrapper: the recipe
        _stdout_to_devnull(stdout)
        return EXIT_OK
    except (ScenarioError, BadInput, OutputExistsError, OutputNotWritableError, NotADirectoryError) as e:
        print(f"harness {args.command}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OutputWriteError as e:  # a full disk after the work: one line, what was kept, exit 1
        print(f"harness {args.command}: {e}", file=sys.stderr)
        return EXIT_FAILED
    except AbortNow as e:
        print(f"harness {args.command}: {e}", file=sys.stderr)
        return e.exit_status
    except KeyboardInterrupt:  # a SIGINT outside the handler's reach
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        sys.stdout = stdout


def _stdout_to_devnull(stream) -> None:
    """Point ``stream``'s descriptor at ``os.devnull`` so the flush at exit cannot fail
    (nothing to do for a stream without a descriptor, e.g. a test's capture)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stream.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
