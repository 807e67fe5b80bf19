"""Guidance laws as plug-ins (controllers/registry.py, harness/guidance_laws.py): the shipped
laws through the registry, and plug-ins registered through the entry-point group
``fw_nmpc_harness.guidance`` by a package made up here (a module and a ``.dist-info`` on
``PYTHONPATH``, as pip would install them): a working one flies and documents its keys,
broken ones are reported once and leave every other law flying."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from controllers import registry
from controllers.registry import ENTRY_POINT_GROUP, PLUGINS_ENV, SHIPPED_LAWS, GuidanceLaw
from harness.errors import BadInput
from harness.plots import controller_color

FAKE_MODULE = '''
"""Made-up guidance laws for the tests."""
import math
from pydantic import BaseModel, ConfigDict, Field
from controllers.guidance.base import Guidance, GuidanceOutput
from controllers.registry import GuidanceLaw


class ConstantBankSettings(BaseModel):
    """A constant bank."""
    model_config = ConfigDict(use_attribute_docstrings=True)
    bank_deg: float = Field(0.0, ge=-30, le=30)
    """The bank reference, deg."""
    spare: float = 1.0
    """A second key, so that the law is tunable."""


class ConstantBank(Guidance):
    name = "constant_bank"

    def step(self, inp):
        return GuidanceOutput(bank_ref_rad=self.clamp_bank(self.bank_rad))


def make(scn):
    g = ConstantBank(scn.guidance.bank_limit_rad)
    g.bank_rad = math.radians(scn.guidance.constant_bank.bank_deg)
    return g


class NoDefault(BaseModel):
    needed: float


LAW = GuidanceLaw("constant_bank", make, ConstantBankSettings, ("bank_deg", "spare"), "#123456", "a constant bank")
NODEFAULT = GuidanceLaw("nodefault", make, NoDefault)
MISNAMED = GuidanceLaw("different", make)
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    """A folder holding the package ``fake_laws`` and its ``.dist-info`` with four entry points:
    a working law, one whose module does not import, one whose settings need a value, and one
    whose name is not its entry point's."""
    root = tmp_path_factory.mktemp("site")
    (root / "fake_laws.py").write_text(FAKE_MODULE)
    (root / "fake_laws_broken.py").write_text("raise ImportError('no module named fake_dependency')\n")
    info = root / "fake_laws-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-laws\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(f"""\
        [{ENTRY_POINT_GROUP}]
        constant_bank = fake_laws:LAW
        broken = fake_laws_broken:LAW
        nodefault = fake_laws:NODEFAULT
        other_name = fake_laws:MISNAMED
        """))
    return root


def _harness(plugin_path: Path, *args: str, cwd: Path, env_extra: dict | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_path), os.environ.get("PYTHONPATH", "")])}
    env.pop(PLUGINS_ENV, None)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "harness", *args], capture_output=True, text=True, cwd=cwd, env=env)


def test_the_shipped_laws_are_registered():
    laws = registry.laws()
    assert list(laws)[:4] == ["nmpc", "l1", "npfg", "scripted"]
    for law in SHIPPED_LAWS:
        assert law.origin == registry.SHIPPED and law.settings_model() is not None
        assert controller_color(law.name) == law.color
    from harness.guidance_gains import SHIPPED_TUNABLE

    assert {law.name: law.tunable for law in SHIPPED_LAWS if law.tunable} == SHIPPED_TUNABLE


def test_unknown_controller_lists_the_registered_laws():
    with pytest.raises(BadInput, match=r"unknown controller 'nope'; available: nmpc, l1, npfg, scripted"):
        registry.check_available("nope")


def test_a_plugin_flies_and_its_keys_are_in_the_schema(plugin_path, tmp_path):
    out = tmp_path / "run"
    p = _harness(plugin_path, "run", "line_crosswind", "--controller", "constant_bank", "--duration", "3",
                 "--set", "guidance.constant_bank.bank_deg=10", "--no-rrd", "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    # each broken plug-in is reported once, naming its package, entry point and error
    for name, error in [("broken", "no module named fake_dependency"), ("nodefault", "every key needs a default"),
                        ("other_name", "the entry point is named 'other_name' but its law 'different'")]:
        lines = [ln for ln in p.stderr.splitlines() if f"plug-in {name!r}" in ln]
        assert len(lines) == 1, p.stderr
        assert "package fake-laws" in lines[0] and f"entry point {name} = " in lines[0] and error in lines[0]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == "constant_bank" and metrics["bank_ref_max_abs_deg"] == pytest.approx(10.0)
    assert metrics["guidance_gains"]["bank_deg"] == 10.0
    assert "constant_bank:" in (out / "scenario.yaml").read_text()
    schema = _harness(plugin_path, "schema", cwd=tmp_path)
    doc = json.loads(schema.stdout)
    props = doc["$defs"]["GuidanceSettings"]["properties"]
    assert "constant_bank" in props and "constant_bank" in props["controller"]["enum"]
    md = _harness(plugin_path, "schema", "--markdown", cwd=tmp_path).stdout
    assert "`guidance.constant_bank.bank_deg`" in md and "The bank reference, deg." in md


def test_a_broken_plugin_is_bad_input_naming_it_and_the_others_still_fly(plugin_path, tmp_path):
    p = _harness(plugin_path, "run", "line_crosswind", "--controller", "broken", "--duration", "3", "--no-rrd",
                 "--out", str(tmp_path / "broken"), cwd=tmp_path)
    assert p.returncode == 2
    err = p.stderr.strip().splitlines()[-1]
    assert err.startswith("harness run: error: ") and "plug-in 'broken' from package fake-laws" in err
    assert "no module named fake_dependency" in err and not (tmp_path / "broken").exists()
    p = _harness(plugin_path, "run", "line_crosswind", "--controller", "l1", "--duration", "3", "--no-rrd",
                 "--out", str(tmp_path / "l1"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    # a run of a shipped law does not change with a plug-in installed: no plug-in section in scenario.yaml
    assert "constant_bank" not in (tmp_path / "l1" / "scenario.yaml").read_text()
    p = _harness(plugin_path, "tune", "broken", cwd=tmp_path)
    assert p.returncode == 2 and "plug-in 'broken'" in p.stderr.splitlines()[-1]
    campaign = tmp_path / "c.yaml"
    campaign.write_text("name: c\nscenarios: [examples/line_crosswind]\ncontrollers: [l1, broken]\n")
    p = _harness(plugin_path, "sweep", str(campaign), "--out", str(tmp_path / "sweep"), cwd=tmp_path)
    err = p.stderr.splitlines()[-1]
    assert p.returncode == 2 and "controllers.1" in err and "plug-in 'broken' from package fake-laws" in err
    assert not (tmp_path / "sweep").exists()


def test_plugins_can_be_switched_off(plugin_path, tmp_path):
    p = _harness(plugin_path, "run", "line_crosswind", "--controller", "constant_bank", "--duration", "3",
                 "--no-rrd", "--out", str(tmp_path / "x"), cwd=tmp_path, env_extra={PLUGINS_ENV: "0"})
    assert p.returncode == 2 and "unknown controller 'constant_bank'" in p.stderr and "plug-in" not in p.stderr


def test_the_checks_of_a_law():
    law = GuidanceLaw("x", lambda scn: None)
    assert registry._check_plugin(law, "x") == law
    assert registry._check_plugin(lambda: law, "x") == law  # a callable returning the law
    with pytest.raises(ValueError, match="not a controllers.registry.GuidanceLaw"):
        registry._check_plugin(42, "x")
    with pytest.raises(ValueError, match="lower-case"):
        registry._check_plugin(GuidanceLaw("Bad-Name", lambda scn: None), "Bad-Name")
    with pytest.raises(ValueError, match="exactly two keys"):
        registry._check_plugin(GuidanceLaw("x", lambda scn: None, tunable=("a",)), "x")
