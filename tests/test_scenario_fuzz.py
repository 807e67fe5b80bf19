"""Loader fuzzing (hypothesis): random and mutated scenario documents.

Every document either validates or raises :class:`ScenarioError` naming the file and the
field; nothing else escapes and nothing is written. Documents: every shipped scenario
with one field broken (wrong type, NaN/inf, huge numbers, deep nesting, deleted, unknown
key added), YAML "billion laughs" anchors/aliases and self-referencing aliases, tags
(python objects, custom, binary, timestamps, sets), byte-flipped files, binary garbage,
deeply nested flow text and random text. A smaller sample goes through the CLI
(``harness.cli.main`` in-process): exit 2 with nothing created, or (when the loader
accepts it) a short flight that completes or fails as a run, never a traceback.

Each test prints how many documents it tried and how many distinct kinds of error it
saw (``pytest -s``); a test also fails when its documents hit fewer kinds than expected,
so a strategy that silently degenerates is noticed.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import re
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from harness.cli import main
from harness.outputs import run_dir_complete
from harness.resources import shipped_scenarios
from harness.scenario import MAX_DEPTH, Scenario, ScenarioError, load_scenario

BASE_DOCS: list[dict] = [yaml.safe_load(p.read_text()) for p in shipped_scenarios()]

#: Examples per test (the suite's derandomized profile draws the same ones every run).
N_MUTATED = 2000
N_TEXT = 600
N_CLI = 100
def _fuzz(n: int) -> settings:
    return settings(max_examples=n, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path into a document (containers and leaves)."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out


def _nested(depth: int) -> Any:
    v: Any = 1.0
    for _ in range(depth):
        v = [v]
    return v


BAD_VALUES = st.one_of(
    st.text(max_size=12),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 5e-324, 10**400, -(10**400),
                     2**63, 2**31, -1, 0, 0.0, "", "1e308", "nan", True, False, None, [], {}, "yes"]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(),
    st.booleans(),
    st.none(),
    st.lists(st.one_of(st.integers(), st.floats(), st.text(max_size=3)), max_size=4),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
    st.integers(MAX_DEPTH - 4, 150).map(_nested),
    st.binary(max_size=8),
)


@st.composite
def mutated_docs(draw) -> tuple[dict | Any, tuple, str]:
    """A shipped scenario with one thing broken: ``(document, path, operation)``."""
    doc = copy.deepcopy(draw(st.sampled_from(BASE_DOCS)))
    paths = _paths(doc)
    path = draw(st.sampled_from(paths))
    op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add_key", "whole"]))
    if op == "whole":
        return draw(BAD_VALUES), (), op
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    if op == "replace":
        parent[path[-1]] = draw(BAD_VALUES)
    elif op == "delete":
        del parent[path[-1]]
    else:
        target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else doc
        target[draw(st.text(min_size=1, max_size=10))] = draw(BAD_VALUES)
    return doc, path, op


def _kind(e: ScenarioError) -> str:
    """The kind of an error: its message without values, numbers and positions."""
    msg = re.sub(r"\(got .*\)$", "", e.message)
    msg = re.sub(r"'[^']*'|\"[^\"]*\"", "S", msg)
    msg = re.sub(r"(?<![A-Za-z])-?\d+(\.\d+)?(e[+-]?\d+)?", "N", msg)
    return msg.split(":")[0].split(",")[0].strip()[:60]


class _Stats:
    def __init__(self) -> None:
        self.n = 0
        self.valid = 0
        self.kinds: Counter[str] = Counter()

    def report(self, what: str) -> str:
        return (f"{what}: {self.n} documents, {self.valid} valid, {len(self.kinds)} distinct error kinds: "
                + "; ".join(f"{k} ({n})" for k, n in self.kinds.most_common()))


def _load_bytes(data: bytes, stats: _Stats) -> tuple[Scenario | None, ScenarioError | None, Path]:
    """Write ``data`` to a fresh directory and load it; only ScenarioError may escape.
    Checks that loading wrote nothing."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scn.yaml"
        path.write_bytes(data)
        stats.n += 1
        try:
            scn = load_scenario(path)
        except ScenarioError as e:
            assert e.source == str(path) and str(e).startswith(str(path))
            stats.kinds[_kind(e)] += 1
            return None, e, path
        finally:
            assert [p.name for p in Path(tmp).iterdir()] == ["scn.yaml"]
        stats.valid += 1
        return scn, None, path


def _dump(doc: Any) -> bytes:
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True).encode()


def _field_related(field: str, path: tuple) -> bool:
    """The error names the broken field, one of its parents or children."""
    p = ".".join(str(k) for k in path)
    return field == p or p.startswith(field + ".") or field.startswith(p + ".")


def test_mutated_documents():
    stats = _Stats()
    unrelated: list[tuple[str, tuple]] = []

    @_fuzz(N_MUTATED)
    @given(mutated_docs())
    def check(case):
        doc, path, op = case
        _, err, _ = _load_bytes(_dump(doc), stats)
        if err is None or op != "replace":
            return
        # a value of the wrong kind is reported at its own field (or its parent/child);
        # a value of the right kind may instead trip a cross-field check naming the other field
        assert err.field or path[0] not in Scenario.model_fields, (err, path)
        if not _field_related(err.field, path):
            unrelated.append((err.field, path))

    check()
    print(stats.report("mutated shipped scenarios"))  # noqa: T201 - the fuzz count, shown with -s
    assert stats.n >= N_MUTATED and len(stats.kinds) >= 20
    # cross-field checks: the mission's radii against bank limit and airspeed, the airspeed
    # and altitude envelope (harness/envelope.py), the mission against the controller
    cross = {"mission", "setpoints", "initial", "guidance", "aircraft"}
    assert all(f.split(".")[0] in cross and str(p[0]) in cross for f, p in unrelated), unrelated[:5]


def _billion_laughs(levels: int, width: int, where: str) -> bytes:
    lines = ["x-laughs:", "  l0: &l0 [lol]"]
    for i in range(1, levels):
        lines.append(f"  l{i}: &l{i} [" + ", ".join(f"*l{i - 1}" for _ in range(width)) + "]")
    top = f"*l{levels - 1}"
    base = "name: laughs\nduration_s: 10\nmission: {type: circle, radius_m: 60}\n"
    return ("\n".join(lines) + "\n" + base + f"{where}: {top}\n").encode()


TAGS = ["!!python/object/apply:os.system ['true']", "!!python/name:os.system", "!!python/tuple [1, 2]",
        "!foo bar", "!!binary aGVsbG8=", "!!timestamp 2001-12-14t21:59:43.10-05:00", "!!set {a, b}",
        "!!omap [a: 1, b: 2]", "!!pairs [a: 1]", "!!float nan", "!!float .inf", "!!int 123456789012345678901234567890",
        "!!str 14", "!!null ''", "!!bool yes", "!<tag:yaml.org,2002:str> x", "!!merge <<", "*undefined_alias"]


@st.composite
def yaml_texts(draw) -> bytes:
    """Whole-file strategies: laughs, recursive aliases, tags, byte flips, garbage, nesting."""
    kind = draw(st.sampled_from(["laughs", "recursive", "tag", "flip", "garbage", "nesting", "text"]))
    if kind == "laughs":
        return _billion_laughs(draw(st.integers(2, 12)), draw(st.integers(2, 12)),
                               draw(st.sampled_from(["description", "x-extra", "mission", "wind"])))
    if kind == "recursive":
        return draw(st.sampled_from([b"a: &a [*a]\n", b"&a {name: x, duration_s: 10, b: *a}\n",
                                     b"name: r\nduration_s: 10\nwind: &w {steady: *w}\n",
                                     b"name: r\nduration_s: 10\nmission: &m {type: circle, radius_m: 60, x: [*m]}\n"]))
    if kind == "tag":
        doc = copy.deepcopy(draw(st.sampled_from(BASE_DOCS)))
        leaves = [p for p in _paths(doc) if not isinstance(_get(doc, p), (dict, list))]
        path = draw(st.sampled_from(leaves))
        _set(doc, path, "__TAG__")
        return _dump(doc).replace(b"__TAG__", draw(st.sampled_from(TAGS)).encode())
    if kind == "flip":
        data = bytearray(_dump(draw(st.sampled_from(BASE_DOCS))))
        for _ in range(draw(st.integers(1, 8))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        return bytes(data)
    if kind == "garbage":
        return draw(st.binary(min_size=1, max_size=400))
    if kind == "nesting":
        n = draw(st.integers(20, 3000))  # past the parser's recursion limit (about 1000)
        opener, closer = draw(st.sampled_from([("[", "]"), ("{a: ", "}"), ("- ", "")]))
        if opener == "- ":
            return "".join("  " * i + "- \n" for i in range(min(n, 400))).encode()
        return ("name: deep\nduration_s: 10\ndescription: " + opener * n + "1" + closer * n + "\n").encode()
    return draw(st.text(max_size=300)).encode("utf-8", "surrogatepass")


def _get(doc: Any, path: tuple) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def _set(doc: Any, path: tuple, value: Any) -> None:
    _get(doc, path[:-1])[path[-1]] = value


def test_hostile_yaml_files():
    stats = _Stats()

    @_fuzz(N_TEXT)
    @given(yaml_texts())
    def check(data):
        _load_bytes(data, stats)

    check()
    print(stats.report("hostile YAML files"))  # noqa: T201 - the fuzz count, shown with -s
    assert stats.n >= N_TEXT and len(stats.kinds) >= 10


def test_cli_bad_documents_exit_2_and_write_nothing():
    stats = _Stats()
    flown = Counter()

    @_fuzz(N_CLI)
    @given(st.one_of(mutated_docs().map(lambda c: _dump(c[0])), yaml_texts()))
    def check(data):
        with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
            Path("scn.yaml").write_bytes(data)
            stats.n += 1
            try:
                load_scenario("scn.yaml")
                valid = True
            except ScenarioError as e:
                valid, field = False, e.field
                stats.kinds[_kind(e)] += 1
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                if valid:  # fly briefly with L1: a run's outcome, never a traceback
                    rc = main(["run", "scn.yaml", "--out", "out", "--controller", "l1", "--duration", "0.5",
                               "--no-rrd", "--no-progress"])
                else:
                    rc = main(["run", "scn.yaml", "--out", "out", "--no-progress"])
            if valid:
                stats.valid += 1
                flown[rc] += 1
                assert rc in (0, 1, 2)
                assert run_dir_complete("out") if rc != 2 else not Path("out").exists()
            else:
                assert rc == 2
                msg = err.getvalue()
                assert "scn.yaml" in msg and (field in msg)
                assert sorted(p.name for p in Path(".").iterdir()) == ["scn.yaml"]  # nothing created

    check()
    print(stats.report("CLI sample") + f"; flown exit codes {dict(flown)}")  # noqa: T201 - the fuzz count, shown with -s
    assert stats.n >= N_CLI and len(stats.kinds) >= 8
