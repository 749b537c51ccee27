"""Task tables kept between consecutive cycles (`reuse.TableReuse`): when they are reused,
and that the plans made with them pass the independent re-check of every constraint."""

from __future__ import annotations

import numpy as np

from tests.planning.helpers import READY, planner, true_state
from tests.planning.test_planner import recheck
from wambat.planning import Plan, Replanner
from wambat.planning.reuse import TableReuse
from wambat.planning.task_table import TaskTable

PERIOD = 1 / 142   # [s] camera frame


def _table(spin=(-1.0, 1.0), top=0.8) -> TaskTable:
    return TaskTable(alpha=np.linspace(0.1, top, 4), spin=np.linspace(*spin, 3),
                     speed=np.ones((4, 3)), sight=0.1)


def test_a_table_is_reused_only_nearby_and_when_it_covers_the_range():
    kept = TableReuse(shift=1e-3)
    p = np.array([0.3, 0.4])
    kept.store("region", p, _table())
    assert kept.lookup("region", p + [6e-4, 6e-4], (-0.5, 0.9), 0.7) is not None
    assert kept.lookup("region", p + [8e-4, 8e-4], (-0.5, 0.9), 0.7) is None     # 1.1 mm
    assert kept.lookup("coarse", p, (-0.5, 0.9), 0.7) is None                    # kind
    assert kept.lookup("region", p, (-1.2, 0.9), 0.7) is None                    # spin
    assert kept.lookup("region", p, (-0.5, 0.9), 0.9) is None                    # angle
    assert (kept.hits, kept.lookups) == (1, 5)
    q = p + [0.1, 0.0]
    kept.store("region", q, _table(top=np.pi / 2 - 1e-3))     # angles above the cap
    assert kept.lookup("region", q, (-0.5, 0.9), 3.1) is not None
    for k in range(40):                                     # the oldest tables are dropped
        kept.store("region", p + [1.0 + k, 0.0], _table())
    assert len(kept.entries) == 16 and kept.lookup("region", p, (0, 0), 0.5) is None


def test_plans_of_consecutive_frames_reusing_tables_pass_the_recheck(arm):
    """Ten frames of the dumbbell's flight in both modes: later frames (the same t*, p(t*)
    within 1 mm) reuse the tables of the first, and every plan still meets all sixteen
    constraints."""
    for mode in ("region", "paper"):
        pl = planner(arm, "dumbbell", "pins", 2.6, mode=mode)
        loop = Replanner(pl, READY)
        for k in range(10):
            t0 = 0.2 + k * PERIOD
            state = true_state("dumbbell", t0, batting_point=(0.40, 0.60))
            arm_state = loop.arm_at(t0)
            plan = loop.cycle(state, t0)
            assert isinstance(plan, Plan), plan
            recheck(plan, pl, arm_state)
        assert pl.tables is not None and pl.tables.hits >= 8, (mode, pl.tables)
        assert pl.tables.lookups >= 10          # every cycle asks, the first one misses


def test_without_reuse_no_table_is_kept(arm):
    pl = planner(arm, "pingpong", reuse_shift=0.0)
    assert pl.tables is None


def test_kept_picks_the_latest_entry_the_norm_accepts():
    """`kept`'s shortcut (entries beyond `shift` along an axis skipped) gives the reference
    rule's entry: the latest of the kind with ‖p − p_entry‖ (np.hypot) ≤ shift."""
    rng = np.random.default_rng(5)
    shift = 1e-3
    reuse = TableReuse(shift)
    for i in range(16):                  # entries 0.3–1.6 mm apart, two kinds, distinct tables
        reuse.store("coarse" if i % 3 else "region",
                    np.array([0.3, 0.4]) + rng.uniform(-1.6e-3, 1.6e-3, 2), _table(top=0.5 + i))
    agree = found = 0
    for _ in range(4000):
        p = np.array([0.3, 0.4]) + rng.uniform(-2.5e-3, 2.5e-3, 2)
        for kind in ("coarse", "region"):
            want = next((e.table for e in reversed(reuse.entries) if e.kind == kind
                         and float(np.hypot(*(p - e.position))) <= shift), None)
            got = reuse.kept(kind, p)
            assert got is want
            agree += 1
            found += want is not None
    assert 0 < found < agree
