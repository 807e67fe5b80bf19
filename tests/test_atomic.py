"""Atomic writes: the final name holds a complete file or the previous one, never a part."""

from __future__ import annotations

import pytest

from harness.atomic import atomic_path, is_partial, partial_path, write_text_atomic


def test_success_replaces_in_one_step(tmp_path):
    target = tmp_path / "metrics.json"
    target.write_text("old")
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".json" and is_partial(tmp)
        tmp.write_text("new")
        assert target.read_text() == "old"  # not visible before the rename
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


@pytest.mark.parametrize("exc", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_failure_keeps_the_old_file_and_leaves_no_temporary(tmp_path, exc):
    target = tmp_path / "timeseries.csv"
    target.write_text("old")
    with pytest.raises(type(exc)), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise exc
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.csv"]


def test_partial_names_are_recognisable(tmp_path):
    p = partial_path(tmp_path / "run.rrd")
    assert p.name.startswith(".run.partial-") and p.suffix == ".rrd" and is_partial(p)
    assert not is_partial(tmp_path / "run.rrd")
    write_text_atomic(tmp_path / "a.md", "x")
    assert (tmp_path / "a.md").read_text() == "x"
