"""coefficient_bias: Table 2's e_d biases the velocity at t* with the drawn e_d, the online
estimate removes it; `pair` counts discordant throws and fits the miss's slope."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from wambat.config import load_object
from wambat.errors import InputError
from wambat.studies.coefficient_bias import pair, velocity_bias


def test_table2_velocity_error_follows_the_drawn_e_d_and_online_removes_it():
    off = velocity_bias("pingpong", 14, 4, online=False)
    on = velocity_bias("pingpong", 14, 4, online=True)
    assert [r.index for r in off] == [r.index for r in on] and len(off) >= 3
    for a, b in zip(off, on, strict=True):
        assert a.u_e_d == b.u_e_d and a.adoptions == 0
        if abs(a.u_e_d) > 0.03:      # more drag than believed: the estimate flies too fast
            assert np.sign(a.last_error[0]) == -np.sign(a.u_e_d)
            assert abs(b.last_error[0]) < 0.5 * abs(a.last_error[0])
        assert abs(b.e_d_ratio - 1.0) < 0.03 and b.adoptions >= 1
        assert math.isnan(a.e_d_ratio) is False and a.converged_frames > 10


def test_bad_arguments_name_the_value():
    with pytest.raises(InputError, match="rings"):
        velocity_bias("rings")
    with pytest.raises(InputError, match="belief"):
        velocity_bias("pingpong", belief=0.0)


def _folder(tmp_path, name, successes, misses, u):
    e_d = load_object("pingpong").e_d
    d = tmp_path / name
    d.mkdir()
    lines = [json.dumps({"index": i, "object": {"name": "pingpong"},
                         "true_coefficients": {"e_d": e_d * (1 + x / 100)},
                         "outcome": {"success": s, "miss": m,
                                     "failure_cause": None if s else "prediction_error"}})
             for i, (s, m, x) in enumerate(zip(successes, misses, u, strict=True))]
    (d / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    return d


def test_pair_counts_discordant_throws_and_fits_the_slope(tmp_path):
    u = [-8.0, -3.0, 0.0, 4.0, 9.0]
    off_miss = [0.016 * x + 0.001 for x in u]
    off = _folder(tmp_path, "off", [False, True, True, True, False], off_miss, u)
    on = _folder(tmp_path, "on", [True, True, False, True, True], [0.002] * 5, u)
    s = pair(off, on)
    assert s.hits == (3, 4) and s.throws == 5 and (s.gained, s.lost) == (2, 1)
    assert s.p_value == pytest.approx(1.0)
    assert s.miss_slope[0] == pytest.approx(0.016) and s.miss_slope[1] == pytest.approx(0.0)
    assert s.causes == ({"prediction_error": 2}, {"prediction_error": 1})
    other = _folder(tmp_path, "other", [True] * 5, [0.0] * 5, [1.0] * 5)
    with pytest.raises(InputError, match="same throws"):
        pair(off, other)


def test_pair_with_one_drawn_e_d_has_no_slope(tmp_path):
    """With the coefficients' noise off every throw draws Table 2's e_d: no slope (NaN), the
    counts still paired."""
    u = [0.0] * 5
    off = _folder(tmp_path, "off", [False, True, True, False, False], [0.2, 0.0, 0.01, 0.3, 0.1], u)
    on = _folder(tmp_path, "on", [True, True, True, False, False], [0.0, 0.0, 0.01, 0.3, 0.1], u)
    s = pair(off, on)
    assert s.hits == (2, 3) and (s.gained, s.lost) == (1, 0)
    assert math.isnan(s.miss_slope[0]) and math.isnan(s.miss_slope[1])
