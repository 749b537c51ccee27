"""`python -m wambat.studies.chain_variants --json` prints JSON with the floor's keys."""

from __future__ import annotations

import json

from wambat.paths import TEST_DATA_DIR
from wambat.studies import chain_variants


def test_the_variants_study_prints_json_with_the_floor(tmp_path, capsys, monkeypatch):
    """Two variants on 3 topspin flights: every plan time's row, the Cramér–Rao floor per
    flight as numbers (its (2, 2) covariances once broke the JSON)."""
    src = TEST_DATA_DIR / "real-ball-flights" / "mn5008_topspin.hdf5"
    (tmp_path / src.name).symlink_to(src)
    monkeypatch.setattr(chain_variants, "DEFAULT_FLIGHT_DIR", tmp_path)
    real = chain_variants.run_variants
    monkeypatch.setattr(chain_variants, "run_variants",
                        lambda names, limit=None: real(names, tmp_path, limit))
    assert chain_variants.main(["--variants", "default,white_noise,batch_map", "--limit", "3",
                                "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["default"]["mn5008_topspin"]
    assert [r["t_plan"] for r in rows] == [0.10, 0.15, 0.20]
    assert len(rows[1]["crb_floor_flights"]) == 3
    assert all(f["rms_m"] >= f["crb_rms_m"] > 0 for f in rows[1]["crb_floor_flights"])
    assert out["white_noise"]["mn5008_topspin"][1]["mean_nees"] > 0
    # the MAP estimator is the EKF's estimate once the EKF has settled (measured on these 3
    # flights: 0.15 s 7.35 / 7.33 mm, 0.20 s 5.36 / 5.35; at 0.10 s 4.56 / 2.27, the EKF
    # still carrying its diffuse start's linearization with a prior from 2 flights)
    batch = out["batch_map"]["mn5008_topspin"]
    for a, b in zip(rows[1:], batch[1:], strict=True):
        assert abs(a["median_error_m"] - b["median_error_m"]) < 1e-3, (a, b)
