"""Named data for the compiled autopilot: records built from nested mappings, read and written
by dotted name, the same in the compiled and the interpreted representation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.autopilot import load_gains
from controllers.autopilot import record as rec

VALUES = {"dt_s": 0.5, "gains": {"p": 1, "rate": {"i": 2.0}}, "state": {"integ": math.nan}}


@pytest.fixture(params=["compiled", "interpreted"])
def data(request, monkeypatch):
    monkeypatch.setattr(rec, "JIT", request.param == "compiled")
    return rec.record(VALUES)


def test_a_record_reads_and_writes_by_dotted_name(data):
    assert rec.get_field(data, "gains.rate.i") == 2.0
    assert rec.get_field(data, "gains.p") == 1.0  # every value a float
    rec.set_field(data, "gains.rate.i", 3.5)
    rec.set_field(rec.record(VALUES), "dt_s", 9.0)  # another record: this one keeps its value
    assert rec.flatten(data) == pytest.approx({"dt_s": 0.5, "gains.p": 1.0, "gains.rate.i": 3.5,
                                               "state.integ": math.nan}, nan_ok=True)
    assert list(rec.flatten(data, "gains")) == ["p", "rate.i"]


def test_a_part_handed_on_is_a_view_of_the_record(data):
    part = rec.node(data, "gains.rate")
    if isinstance(part, np.void):
        part["i"] = 7.0
    else:
        part.i = 7.0
    assert rec.get_field(data, "gains.rate.i") == 7.0


def test_the_dtype_follows_the_gains_dataclass_by_name():
    """The compiled form of the gains is built from the dataclass's fields: nothing to count."""
    gains = load_gains()
    dtype = rec.dtype_of(gains.model_dump())
    assert dtype.names == tuple(type(gains).model_fields)
    assert dtype["tecs"].names == tuple(type(gains.tecs).model_fields)
    assert dtype.isalignedstruct
    # one dtype object per layout (numba's dispatcher recognises arguments by it)
    assert rec.dtype_of(load_gains().model_dump()) is dtype
