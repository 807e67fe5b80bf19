"""Where the shipped aircraft and scenarios are, and how a scenario names an aircraft.

The repository keeps ``aircraft/`` and ``scenarios/`` at its top level. A wheel (``pip
install .``, a git URL, a built wheel) ships copies of both inside the package as
``harness/_data/aircraft`` and ``harness/_data/scenarios`` (``setup.py`` copies them when it
builds); they are found through :mod:`importlib.resources`. An editable install or a
checkout on ``PYTHONPATH`` has no ``_data`` folder and reads the checkout's own folders, so
an edited scenario or a re-identified roll model takes effect at once.

A scenario's ``aircraft`` key is either the name of a shipped aircraft (a folder of the
aircraft root, ``techpod``) or a path to an aircraft folder of the user's own: a folder
``NAME/`` holding ``NAME.xml`` (JSBSim), ``Engines/``, ``autopilot.yaml`` and optionally
``roll_model.yaml`` (see ``docs/scenario-format.md``).
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

#: A shipped aircraft is named by its folder; anything else is read as a path.
AIRCRAFT_NAME_RE = re.compile(r"^[A-Za-z0-9_-]+$")


def _package_data() -> Path | None:
    """``harness/_data`` of an installed wheel, or None in a checkout."""
    data = resources.files("harness") / "_data"
    if data.is_dir() and (data / "aircraft").is_dir():
        return Path(str(data))
    return None


#: Root of the checkout when the package runs from one (editable install, PYTHONPATH);
#: in an installed wheel it is the ``site-packages`` folder and holds no project files.
PROJECT_ROOT: Path = Path(__file__).resolve().parent.parent

#: Folder of the shipped aircraft and scenarios: the wheel's package data, else the checkout.
DATA_ROOT: Path = _package_data() or PROJECT_ROOT
AIRCRAFT_ROOT: Path = DATA_ROOT / "aircraft"
SCENARIO_ROOT: Path = DATA_ROOT / "scenarios"
#: Shipped campaign files (``harness sweep wind_rose``): under the scenario root, not scenarios.
CAMPAIGN_ROOT: Path = SCENARIO_ROOT / "campaigns"


def named_file(text: str, root: Path) -> Path | None:
    """``text`` as an existing file path, else ``root / text`` or ``root / text.yaml``; None if neither is a file."""
    p = Path(text)
    if p.is_file():
        return p
    for cand in (root / text, root / f"{text}.yaml"):
        if cand.is_file():
            return cand
    return None


def shipped_scenarios() -> list[Path]:
    """Every shipped scenario file (``*.yaml`` under :data:`SCENARIO_ROOT`, campaigns excluded), sorted."""
    return sorted(p for p in SCENARIO_ROOT.rglob("*.yaml") if not p.is_relative_to(CAMPAIGN_ROOT))


def shipped_campaigns() -> list[Path]:
    """Every shipped campaign file (``*.yaml`` in :data:`CAMPAIGN_ROOT`), sorted."""
    return sorted(CAMPAIGN_ROOT.glob("*.yaml")) if CAMPAIGN_ROOT.is_dir() else []


def is_aircraft_name(aircraft: str) -> bool:
    """True when ``aircraft`` names a shipped aircraft folder rather than giving a path."""
    return bool(AIRCRAFT_NAME_RE.fullmatch(aircraft))


def aircraft_dir(aircraft: str) -> Path:
    """The aircraft folder a scenario's ``aircraft`` value means.

    Parameters
    ----------
    aircraft : a shipped aircraft name (``techpod``: ``AIRCRAFT_ROOT / techpod``) or a path
        to an aircraft folder (absolute, or relative to the current directory; scenario
        files anchor relative paths at their own folder, see :func:`anchor_aircraft_path`).

    Returns
    -------
    Path
        The folder (not checked to exist).
    """
    if is_aircraft_name(aircraft):
        return AIRCRAFT_ROOT / aircraft
    return Path(aircraft).expanduser().resolve()


def aircraft_problem(aircraft: str, needs_jsbsim: bool) -> str | None:
    """Why ``aircraft`` cannot be flown (None when it can).

    A folder must exist; the JSBSim plant also needs ``<folder>/<folder name>.xml`` and the
    autopilot's ``autopilot.yaml``.
    """
    folder = aircraft_dir(aircraft)
    if not folder.is_dir():
        return f"no aircraft folder {folder}"
    if needs_jsbsim:
        for need in (folder / f"{folder.name}.xml", folder / "autopilot.yaml"):
            if not need.is_file():
                return f"aircraft folder {folder} has no {need.name}"
    return None


class AircraftFileError(ValueError):
    """A file of an aircraft folder (``envelope.yaml``, ``roll_model.yaml``,
    ``autopilot.yaml``, the JSBSim model) that cannot be used; the message names the file
    and what is wrong."""


class _UniqueKeys:
    """Mixin of a PyYAML loader refusing a mapping that repeats a key.

    YAML requires the keys of a mapping to be unique; PyYAML's loaders keep the last value
    silently, so a second ``wind:`` block would replace the first without a word. Keys
    brought in by a merge (``<<: *anchor``) may still be overridden, as YAML defines."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:  # an unhashable key: the base loader reports it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {key!r}", key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


class UniqueKeySafeLoader(_UniqueKeys, yaml.SafeLoader):
    """PyYAML's (Python) safe loader, refusing a repeated mapping key: scenario and campaign
    files, and the messages of a bad aircraft file."""


_YAML_LOADER = (type("UniqueKeyCSafeLoader", (_UniqueKeys, yaml.CSafeLoader), {})
                if hasattr(yaml, "CSafeLoader") else UniqueKeySafeLoader)
"""libyaml's safe loader where PyYAML has it (several times faster: every run reads the
aircraft's autopilot, envelope, roll model and guidance files), else the Python one; either
refuses a repeated mapping key."""


def _python_loader_error(path: Path, error: yaml.YAMLError) -> yaml.YAMLError:
    """The error PyYAML's Python loader gives for the file libyaml refused with ``error``:
    its messages name what libyaml's leave out (the tab or the alias it found, the token
    it got) and quote the line. Only on the error path; ``error`` if it reads the file."""
    if _YAML_LOADER is UniqueKeySafeLoader:
        return error
    try:
        with open(path, encoding="utf-8") as f:  # a stream: its marks name the file
            yaml.load(f, Loader=UniqueKeySafeLoader)  # noqa: S506 - a safe loader
    except yaml.YAMLError as e:
        return e
    except (OSError, UnicodeDecodeError):
        pass
    return error


def read_aircraft_yaml(path: Path) -> dict:
    """The mapping of a YAML file of an aircraft folder (safe loader, keys unique; an empty
    file is ``{}``).

    Raises
    ------
    AircraftFileError
        the file cannot be read, is not YAML or not a mapping
    """
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.load(f, Loader=_YAML_LOADER)  # noqa: S506 - a safe loader
    except (OSError, UnicodeDecodeError) as e:
        raise AircraftFileError(f"{path}: cannot be read: {e}") from None
    except yaml.YAMLError as e:
        raise AircraftFileError(f"{path}: not valid YAML: {_python_loader_error(path, e)}") from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise AircraftFileError(f"{path}: expected a mapping of keys to values")
    return doc


def anchor_aircraft_path(doc: dict, base_dir: Path) -> dict:
    """Make a relative aircraft path of a raw scenario mapping absolute, from ``base_dir``.

    A scenario file's ``aircraft: ../my_plane`` means the folder beside the file, wherever
    the command runs; the resolved ``scenario.yaml`` then records the absolute path.
    Names of shipped aircraft and absolute paths are left alone. Returns ``doc`` (changed
    in place).
    """
    value = doc.get("aircraft")
    if isinstance(value, str) and value and not is_aircraft_name(value):
        p = Path(value).expanduser()
        if not p.is_absolute():
            doc["aircraft"] = str((base_dir / p).resolve())
    return doc
