"""The generated scenario reference and the JSON Schema (``harness/schema_doc.py``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import Field

from controllers.registry import PLUGINS_ENV
from harness import SCENARIO_ROOT
from harness.cli import main
from harness.resources import shipped_scenarios
from harness.scenario import Scenario, _Model, load_scenario
from harness.schema_doc import DOC_PATH, scenario_json_schema, scenario_markdown

ROOT = Path(__file__).resolve().parent.parent


def test_checked_in_reference_is_current():
    # the shipped laws only: an installed guidance-law plug-in adds its section to the schema
    env = {**os.environ, PLUGINS_ENV: "0"}
    printed = subprocess.run([sys.executable, "-m", "harness", "schema", "--markdown"], capture_output=True,
                             text=True, check=True, env=env).stdout
    assert (ROOT / DOC_PATH).read_text() == printed, (
        f"{DOC_PATH} is stale: regenerate it with `{PLUGINS_ENV}=0 harness schema --markdown > {DOC_PATH}`")


def _key_paths(obj, prefix=""):
    """Dotted key paths of a resolved scenario mapping (list items as ``[]``)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            path = f"{prefix}.{k}" if prefix else k
            yield path
            yield from _key_paths(v, path)
    elif isinstance(obj, list):
        for v in obj:
            yield from _key_paths(v, prefix + "[]")


SHIPPED = shipped_scenarios()


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(SCENARIO_ROOT)) for p in SHIPPED])
def test_every_key_of_a_resolved_shipped_scenario_is_documented(path):
    doc = scenario_markdown()
    resolved = load_scenario(path).resolved_dict()
    missing = [k for k in _key_paths(resolved) if f"| `{k}` |" not in doc]
    assert not missing


def _properties(schema):
    defs = schema["$defs"]
    yield "Scenario", schema
    yield from defs.items()


def test_every_field_has_a_description():
    schema = scenario_json_schema()
    bare = [f"{name}.{key}" for name, s in _properties(schema)
            for key, prop in s.get("properties", {}).items() if not prop.get("description")]
    assert not bare, f"fields without a docstring under them: {bare}"


class _Sensor(_Model):
    """A model added later."""

    rate_hz: float = Field(default=5.0, gt=0)
    """Sample rate, Hz."""


class _Extended(Scenario):
    sensors: list[_Sensor] = Field(default_factory=list)
    """Sensors on board."""
    latency_ms: float | str = 0.0
    """Latency, ms, or "measured"."""


def test_a_model_added_later_is_documented_without_touching_the_generator():
    doc = scenario_markdown(_Extended)
    assert "| `sensors` | list of mapping (see `sensors[]`) | `[]` |  | Sensors on board. |" in doc
    assert "## `sensors[]`" in doc and "A model added later." in doc
    assert "| `sensors[].rate_hz` | number | `5.0` | > 0 | Sample rate, Hz. |" in doc
    assert "| `latency_ms` | number or string | `0.0` |" in doc


def test_schema_command_prints_the_models_json_schema(capsys):
    assert main(["schema"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == Scenario.model_json_schema()
    assert printed["additionalProperties"] is False
    assert set(printed["required"]) == {"name", "duration_s"}


def test_schema_markdown_command_prints_the_reference(capsys):
    assert main(["schema", "--markdown"]) == 0
    assert capsys.readouterr().out == scenario_markdown()
