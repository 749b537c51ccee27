"""The real-time helpers: bad priorities refused naming them, the collector's pauses counted,
the warm-up objects frozen out of the collector."""

from __future__ import annotations

import gc

import pytest

from wambat.errors import InputError
from wambat.link.realtime import FIFO_MAX, GcPauses, enter_realtime, quiet_collector, set_fifo


@pytest.mark.parametrize("priority", [-1, FIFO_MAX + 1, 2.5])
def test_a_bad_priority_is_refused_naming_it(priority):
    with pytest.raises(InputError, match=f"realtime priority {priority!r}"):
        set_fifo(priority)


def test_priority_zero_changes_nothing():
    assert set_fifo(0) is False
    assert enter_realtime(0) == enter_realtime(0)
    state = enter_realtime(0)
    assert not (state.fifo or state.memory_locked or state.collector_frozen)


def test_gc_pauses_counts_each_generation_and_its_longest_pause():
    with GcPauses() as pauses:
        gc.collect(0)
        gc.collect(2)
    assert pauses.counts[0] >= 1 and pauses.counts[2] >= 1
    assert pauses.longest[2] > 0.0
    summary = pauses.summary()
    assert summary["collections"] == pauses.counts and len(summary["longest_ms"]) == 3
    assert pauses._callback not in gc.callbacks                    # removed on exit


def test_quiet_collector_moves_the_live_objects_out_of_its_view():
    try:
        assert quiet_collector()
        assert gc.get_freeze_count() > 1000                        # the whole warm-up
    finally:
        gc.unfreeze()
