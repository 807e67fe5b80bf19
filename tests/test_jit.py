"""numba as the compiler: the cache of a function that calls into other files is keyed on
their sources too; the switch and the label."""

from __future__ import annotations

import importlib.util
import sys

import numba
import pytest

from harness import jit
from harness.estimation import navigation, pipeline, wind
from harness.sensors import suite

pytestmark = pytest.mark.skipif(not jit.ENABLED, reason="numba's JIT is disabled")


def _module(path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_a_callee_file_change_changes_the_cache_key(tmp_path):
    callee = tmp_path / "fw_jit_callee.py"
    callee.write_text("from harness.jit import jit\n\n@jit()\ndef f(x):\n    return x + 1.0\n")
    mod = _module(callee, "fw_jit_callee")

    def g(x):
        return mod.f(x) * 2.0

    compiled = jit.jit(calls=(mod,))(g)
    assert compiled(1.0) == 4.0
    sig, codegen = compiled.signatures[0], compiled.targetctx.codegen()
    key = compiled._cache._index_key(sig, codegen)
    callee.write_text(callee.read_text().replace("1.0", "2.0"))
    again = jit.jit(calls=(mod,))(g)
    assert again._cache._index_key(sig, codegen) != key
    # without callees: numba's own cache
    assert isinstance(jit.jit()(g), numba.core.registry.CPUDispatcher)


def test_the_pipeline_step_is_keyed_on_the_three_definitions():
    assert isinstance(pipeline.step._cache, jit._CacheWithCallees)
    assert pipeline.step._cache._callees_digest == jit._sources_digest(
        (suite, navigation, wind, sys.modules["harness.frames"]))


def _scaled(x, k):
    return x * k


def test_entry_point_calls_the_compiled_code():
    compiled = jit.jit()(_scaled)
    fast = jit.entry_point(compiled, 1.0, 1.0)
    assert len(compiled.signatures) == 1  # compiled before the first call
    assert fast is not compiled and fast(1.5, 2.0) == 3.0
    assert jit.IMPLEMENTATION == "numba"
