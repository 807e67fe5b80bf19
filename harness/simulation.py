"""One run from Python: :func:`simulate` and the scenario loading ``harness run`` and
``harness compare`` share (docs/api.md; the public names are in :mod:`harness.api`).

``harness run`` and ``harness compare`` go through the same functions
(:func:`load_run_scenario`, :func:`check_controller`, :func:`load_compare_scenario`), so a
run flown here and one flown by the command line are the same run: the same scenario,
the same rows of ``timeseries.csv``, the same ``metrics.json``.

Bad input raises :class:`harness.scenario.ScenarioError` (a scenario or campaign that
cannot be flown: names the source and the field) or :class:`harness.errors.BadInput`
(anything else, e.g. an unknown controller), both with the message the command line
prints after ``harness <command>: error:``. Nothing heavy is imported before a function
here is called (``import harness`` stays cheap).
"""

from __future__ import annotations

import copy
import json
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from harness.errors import BadInput

log = logging.getLogger(__name__)

if TYPE_CHECKING:
    import pandas as pd

    from harness.runlog import RunResult
    from harness.scenario import Scenario

#: What :func:`simulate` and :func:`compare` accept as a scenario: a file path, the name of a
#: shipped scenario (``harness list``), or a scenario mapping (the content of a YAML file).
ScenarioLike = Union[str, Path, Mapping[str, Any]]
#: Overrides: a mapping of dotted keys to values (``{"wind.steady.speed_mps": 5}``), or the
#: ``KEY=VALUE`` texts of ``--set`` (the value YAML-typed).
Overrides = Union[Mapping[str, Any], Sequence[str], None]

#: The source named in the messages about a scenario given as a mapping.
MAPPING_SOURCE = "<scenario mapping>"


def _value_text(value: Any) -> str:
    """``value`` as the YAML text ``--set KEY=TEXT`` would give to read back the same value."""
    from harness.scenario import parse_yaml

    if isinstance(value, str):
        try:
            if parse_yaml(value) == value:
                return value
        except Exception:  # noqa: BLE001 - quoted below
            pass
        return json.dumps(value)
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    try:
        return json.dumps(value, allow_nan=False)
    except (TypeError, ValueError):
        raise BadInput(f"overrides: cannot give {value!r} as a scenario value (not a YAML value)") from None


def override_texts(overrides: Overrides) -> list[str]:
    """The ``--set KEY=VALUE`` texts of ``overrides`` (a mapping of dotted keys to values, or
    the texts themselves)."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{k}={_value_text(v)}" for k, v in overrides.items()]
    if isinstance(overrides, (str, bytes)):
        raise BadInput("overrides: expected a mapping of dotted keys to values, or a list of KEY=VALUE texts")
    return [str(t) for t in overrides]


def check_controller(name: str) -> None:
    """Raise :class:`BadInput` unless ``name`` is a registered guidance law (the message lists them)."""
    from controllers.registry import check_available

    check_available(name)


def load_run_scenario(scenario: ScenarioLike, *, controller: str | None = None, seed: int | None = None,
                      duration_s: float | None = None, overrides: Overrides = None,
                      trim: bool = True) -> Scenario:
    """The validated scenario ``harness run`` would fly (overrides applied in the order
    ``overrides``, then ``controller``, ``duration_s``, ``seed``, as the command line's
    ``--set``, ``--controller``, ``--duration``, ``--seed``).

    With ``trim`` the mission start and the trim of the initial state are checked too (what
    ``harness run`` refuses before it writes anything).

    Raises
    ------
    ScenarioError
        the file, the mapping or an override cannot be flown.
    BadInput
        the scenario argument or the overrides have the wrong type.
    """
    from harness.scenario import load_scenario, resolve_scenario_path, scenario_from_doc

    texts = override_texts(overrides)
    if controller:
        texts.append(f"guidance.controller={controller}")
    if duration_s is not None:
        texts.append(f"duration_s={_value_text(float(duration_s))}")
    if seed is not None:
        texts.append(f"seed={_value_text(seed)}")
    if isinstance(scenario, Mapping):
        from harness.resources import anchor_aircraft_path

        source = MAPPING_SOURCE
        doc = anchor_aircraft_path(copy.deepcopy(dict(scenario)), Path.cwd())
        scn = scenario_from_doc(doc, source, texts)
    elif isinstance(scenario, (str, Path)):
        path = resolve_scenario_path(str(scenario))
        source = str(path)
        scn = load_scenario(path, texts)
    else:
        raise BadInput(f"scenario: expected a path, a shipped scenario's name or a mapping, "
                       f"not {type(scenario).__name__}")
    if trim:  # the last load of a command: its warnings are shown once
        for warning in scn.late_wind_warnings():
            log.warning("%s: %s", source, warning)
        from harness.preflight import check_mission_start, check_trim

        check_mission_start(scn, source)  # a mission over before it starts is bad input
        check_trim(scn, source)  # a state JSBSim cannot trim is bad input, found before anything exists
    return scn


@dataclass
class SimulationResult:
    """One flown run: what ``harness run`` writes, in memory.

    Attributes
    ----------
    scenario : Scenario
        The resolved scenario that was flown (``scenario.yaml`` of the run directory).
    run : RunResult
        The runner's in-memory result (columns, path, NMPC horizons, failure).
    """

    scenario: Scenario
    run: RunResult

    @property
    def completed(self) -> bool:
        """True when the run reached its duration or finished its mission."""
        return bool(self.run.completed)

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        """The rows of ``timeseries.csv``: one per guidance step, its columns in its order, every
        value a float64 (units in the column names; docs/run-directory.md). Equal, value for
        value, to the CSV read with ``pandas.read_csv(path, float_precision="round_trip")``."""
        import numpy as np
        import pandas as pd

        from harness.runlog import COLUMNS

        cols = self.run.columns
        n = len(cols["t_s"])
        return pd.DataFrame({k: np.asarray(cols[k], dtype=float)[:n] for k in COLUMNS}, columns=list(COLUMNS))

    @cached_property
    def metrics(self) -> dict[str, Any]:
        """The ``metrics.json`` document (docs/metrics.md)."""
        from harness.metrics import compute_metrics

        return compute_metrics(self.run)

    def write(self, path: str | Path, *, rrd: bool = True, force: bool = False) -> Path:
        """Write the run directory ``harness run --out PATH`` writes (``scenario.yaml``,
        ``timeseries.csv``, ``metrics.json``, ``summary.png`` and, with ``rrd``, ``run.rrd``).

        Parameters
        ----------
        path : the run directory (created; an existing non-empty one is refused unless ``force``)
        rrd : write the rerun recording ``run.rrd``
        force : replace the files of an earlier run in ``path``

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        OutputExistsError, OutputNotWritableError, NotADirectoryError
            as ``harness run --out``.
        """
        from harness.outputs import prepare_out_dir, write_run_dir

        out = prepare_out_dir(path, force=force, marker=True)
        write_run_dir(self.run, self.scenario, out, rrd=rrd)
        return out


def fly(scn: Scenario, *, progress: bool | None = False) -> SimulationResult:
    """Fly a validated scenario with its ``guidance.controller`` (nothing written)."""
    from harness.runner import RunOptions
    from harness.runner import simulate as run_simulation

    return SimulationResult(scn, run_simulation(scn, options=RunOptions(progress=progress)))


def simulate(scenario: ScenarioLike, controller: str | None = None, seed: int | None = None,
             overrides: Overrides = None, *, progress: bool = False) -> SimulationResult:
    """Fly one scenario, as ``harness run`` does, and return the result in memory.

    Parameters
    ----------
    scenario : str, Path or mapping
        A scenario file, the name of a shipped scenario (``harness list``, e.g.
        ``"loiter_strong_wind"``) or a scenario mapping (the content of a YAML file).
    controller : str, optional
        Guidance law (``--controller``): a registered name (``nmpc``, ``l1``, ``npfg``,
        ``scripted`` or a plug-in's); default ``guidance.controller`` of the scenario.
    seed : int, optional
        Turbulence and sensor-noise seed (``--seed``).
    overrides : mapping or list of str, optional
        Dotted scenario keys to values, as ``--set KEY=VALUE``, e.g.
        ``{"wind.steady.speed_mps": 5, "duration_s": 10}`` (m/s, s: the units of the keys,
        docs/scenario-format.md).
    progress : bool
        Show a progress bar (off by default).

    Returns
    -------
    SimulationResult
        ``.timeseries`` (DataFrame), ``.metrics`` (dict), ``.scenario``, ``.write(path)``.

    Raises
    ------
    ScenarioError
        the scenario or an override cannot be flown (the message ``harness run`` prints).
    BadInput
        an unknown controller, arguments of the wrong type.
    """
    if controller is not None:  # as --controller: any case, checked before the scenario
        controller = str(controller).strip().lower()
        check_controller(controller)
    scn = load_run_scenario(scenario, controller=controller, seed=seed, overrides=overrides)
    check_controller(scn.guidance.controller)
    return fly(scn, progress=progress)



def load_compare_scenario(scenario: ScenarioLike, controllers: Sequence[str], *, seed: int | None = None,
                          duration_s: float | None = None, overrides: Overrides = None) -> Scenario:
    """Check the controllers of a comparison (registered, none twice, each flyable on the
    scenario: what ``harness run --controller c`` refuses) and return the scenario."""
    if not controllers:
        raise BadInput("--controllers is empty")
    for c in controllers:
        check_controller(c)
        if list(controllers).count(c) > 1:  # its second run would find the first one's directory
            raise BadInput(f"--controllers lists {c!r} twice")
        load_run_scenario(scenario, controller=c, seed=seed, duration_s=duration_s, overrides=overrides, trim=False)
    return load_run_scenario(scenario, seed=seed, duration_s=duration_s, overrides=overrides)
