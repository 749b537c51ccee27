"""The second-contact study's strike table (`wambat.studies.second_contacts`) on two
hand-made episode records: angle errors wrapped, centre error, speed ratio, per cause."""

from __future__ import annotations

import math

import pytest

from wambat.studies.second_contacts import by_cause, strike_errors


def _episode(index, cause, angle_true, angle_plan, v_true, v_plan, dx=0.0):
    return {"index": index, "plans": 3, "outcome": {"failure_cause": cause},
            "impact": {"time": 0.702, "object_before": {"angle": angle_true,
                                                        "position": [0.3 + dx, 0.5]},
                       "object_after": {"velocity": v_true, "spin": -90.0}},
            "last_plan": {"t_star": 0.700, "object_at_t_star": {"angle": angle_plan,
                                                                "position": [0.3, 0.5]},
                          "velocity_after": v_plan, "spin_after": -40.0}}


def test_strike_errors_and_the_table_by_cause():
    eps = [_episode(0, None, 0.01, 0.0, [3.0, 4.0], [3.0, 4.0]),
           _episode(1, "second_contact", -2.9, 2.9, [0.6, 0.8], [3.0, 4.0], dx=0.02),
           {"index": 2, "plans": 0, "outcome": {"failure_cause": "second_contact"},
            "impact": {"time": 0.7}, "last_plan": None}]          # never planned: left out
    rows = strike_errors(eps)
    assert [r["index"] for r in rows] == [0, 1]
    assert rows[1]["angle_error_deg"] == pytest.approx(math.degrees(2 * math.pi - 5.8))
    assert rows[1]["centre_error_mm"] == pytest.approx(20.0)
    assert rows[0]["contact_after_t_star_ms"] == pytest.approx(2.0)
    table = by_cause(rows)
    assert table["hit"]["n"] == 1 and table["hit"]["angle_error_over_10deg"] == 0
    assert table["second_contact"]["speed_ratio_min"] == pytest.approx(0.2)
    assert table["second_contact"]["angle_error_over_10deg"] == 1
