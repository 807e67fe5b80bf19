"""The run log: rows in blocks, horizons spooled to an unlinked temporary file."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from harness.runlog import BLOCK_ROWS, COLUMNS, SPOOL_FLUSH_BYTES, HorizonStore, RunLog


def test_rows_across_blocks_come_back_in_order():
    log = RunLog(capacity=10)
    n = 2 * BLOCK_ROWS + 37
    rows = np.arange(n * len(COLUMNS), dtype=float).reshape(n, len(COLUMNS))
    for r in rows:
        log.append(tuple(r))
    assert len(log) == n
    cols = log.columns()
    assert list(cols) == list(COLUMNS)
    np.testing.assert_array_equal(np.column_stack([cols[c] for c in COLUMNS]), rows)


def test_a_long_run_does_not_reserve_its_whole_log_up_front():
    log = RunLog(capacity=10_000_000)  # a day at 120 Hz
    assert sum(b.nbytes for b in log._blocks) == BLOCK_ROWS * len(COLUMNS) * 8


def test_horizon_store_round_trips_exactly():
    rng = np.random.default_rng(1)
    hs = [rng.normal(size=(k, 2)) * 1e3 for k in (41, 41, 81, 5)]
    store = HorizonStore()
    for h in hs:
        store.append(h)
    assert len(store) == 4 and bool(store)
    for a, b in zip(store, hs):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(store[-1], hs[-1])
    assert [h.shape for h in store[::2]] == [(41, 2), (81, 2)]
    with pytest.raises(IndexError):
        store[4]
    copy = pickle.loads(pickle.dumps(store))
    assert len(copy) == 4 and all(np.array_equal(a, b) for a, b in zip(copy, hs))


def test_horizons_gathered_past_a_flush_and_read_between_appends_come_back_exactly():
    rng = np.random.default_rng(2)
    n = 3 * SPOOL_FLUSH_BYTES // (41 * 16) + 7  # three flushes and a gathered remainder
    hs = [rng.normal(size=(41, 2)) for _ in range(n)]
    store = HorizonStore()
    for i, h in enumerate(hs):
        store.append(h)
        if i % 250 == 0:  # a read in the middle writes what was gathered so far
            np.testing.assert_array_equal(store[i], h)
    assert len(store._pending) < SPOOL_FLUSH_BYTES  # memory holds less than one flush
    assert len(store) == n and all(np.array_equal(a, b) for a, b in zip(store, hs))


def test_run_log_keeps_horizons_out_of_memory():
    log = RunLog()
    for i in range(100):
        log.add_horizon(0.05 * i, np.full((41, 2), float(i)))
    assert list(log.horizons_t_s) == [0.05 * i for i in range(100)]
    assert isinstance(log.horizons_ne, HorizonStore) and log.horizons_ne[57][0, 0] == 57.0
    assert not HorizonStore().__len__()
