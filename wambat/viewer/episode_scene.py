"""The scene of a simulated episode (`wambat.sim.episode`): what the simulated world did.

An episode's record (one line of `episodes.jsonl`: `Episode.record()`) and its time series
(`EpisodeSeries`) give the arm's actual angles at the 500 Hz control ticks, the object's true
centre and its estimate at the camera frames, the strike (time t*, contact point, normal, the
object's state before and after) and the target with its position. The scene starts at the
first tick whose reference leaves the ready pose (the first switch time t_a) and ends with the
series; the object's centre between frames is interpolated linearly, and after t* the post-
impact flight is integrated from the strike's state (eq. (35), the true coefficients e_d, e_m
of the episode's world; the true flight's spin decay is left out). θ_o turns at the strike's
spin before and after t*. A throw that was never struck is shown without a strike.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from wambat.errors import InputError
from wambat.viewer.adapters import NoSwing, place_target
from wambat.viewer.scene import KNOT, FlightPath, SwingScene

__all__ = ["load_episode", "scene_from_episode"]

_LEAD = 0.01     # [s] shown before the first switch
_MOVED = 1e-9    # [rad] a reference that moved this much from the ready pose has switched


def load_episode(folder: Path | str, index: int | None = None) -> tuple[dict, Any]:
    """The record and series of episode `index` (default: the first) of a campaign's --out.

    Reads folder/episodes.jsonl and the series file the record names (JSON of
    `EpisodeSeries.to_dict()`, or .npz with the same names), relative to the folder.
    Raises InputError naming what is missing.
    """
    from wambat.sim.episode import EpisodeSeries

    path = Path(folder) / "episodes.jsonl"
    if not path.is_file():
        raise InputError(f"episode folder {str(folder)!r} has no episodes.jsonl")
    records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    chosen = [r for r in records if index is None or r.get("index") == index]
    if not chosen:
        raise InputError(f"episode index = {index!r} is not in {str(path)!r} "
                         f"(indices {[r.get('index') for r in records][:20]})")
    record = chosen[0]
    name = record.get("series_file")
    if not name:
        raise InputError(f"episode {record.get('index')!r} of {str(path)!r} names no series_file")
    series_path = Path(folder) / name
    if not series_path.is_file():
        raise InputError(f"series_file {str(series_path)!r} of episode {record.get('index')!r} "
                         f"does not exist")
    if series_path.suffix == ".npz":
        with np.load(series_path) as data:
            arrays = {k: np.asarray(data[k]) for k in EpisodeSeries.__dataclass_fields__}
    else:
        raw = json.loads(series_path.read_text())
        arrays = {k: np.asarray(raw[k], dtype=float) for k in EpisodeSeries.__dataclass_fields__}
    return record, EpisodeSeries(**arrays)


def scene_from_episode(record: Mapping, series: Any, arm: Any) -> SwingScene | NoSwing:
    """The scene of one episode: `record` = `Episode.record()`, `series` = its `EpisodeSeries`.

    An episode without a strike gives a scene without one (the arm as it moved, the object's
    true flight as the camera saw it, θ_o drawn as 0 since the series holds no true angle).
    """
    from wambat.config import load_object
    from wambat.perception.appearance import appearance

    index = record.get("index")
    tick_t = np.asarray(series.tick_t, float)
    frames = np.asarray(series.frame_t, float)
    if len(tick_t) < 2 or len(frames) < 2:
        return NoSwing(f"episode {index!r} has fewer than two recorded ticks or frames")
    impact = record.get("impact") or None
    t_star = None if impact is None else float(impact["time"])
    ref = np.asarray(series.ref_angle, float)
    moved = np.nonzero(np.any(np.abs(ref - ref[0]) > _MOVED, axis=-1))[0]
    t_first = tick_t[moved[0]] - _LEAD if moved.size else frames[0]
    t_last = tick_t[-1] if impact is not None else min(tick_t[-1], frames[-1])
    t = np.arange(max(t_first, tick_t[0]), t_last + KNOT / 2, KNOT)
    phi = np.stack([np.interp(t, tick_t, np.asarray(series.arm_angle, float)[:, k])
                    for k in range(2)], axis=-1)
    obj = load_object(record["object"]["name"])
    seen = frames <= (t_star if t_star is not None else np.inf)
    est = np.asarray(series.estimate_position, float)
    ok = seen & np.all(np.isfinite(est), axis=-1)
    if ok.sum() < 2:
        return NoSwing(f"episode {index!r} has fewer than two estimates before the strike")
    target = record["target"]
    true_p = np.asarray(series.object_position, float)
    unstruck = SwingScene(
        t=t, phi=phi, object_position=np.stack([np.interp(t, frames, true_p[:, k])
                                                for k in range(2)], axis=-1),
        object_angle=np.zeros(len(t)), t_star=None, contact_point=None, contact_normal=None,
        side=1, appearance=appearance(obj),
        target=place_target(target["name"], float(target["position"][0])),
        incoming=FlightPath(frames[ok], est[ok], label="estimates at the frames"),
        outgoing=None, source=f"episode {index} (seed {record.get('seed')})")
    if impact is None:
        return unstruck
    return _struck(unstruck, record, impact, obj, frames[seen], true_p[seen], arm)


def _struck(unstruck: SwingScene, record: Mapping, impact: Mapping, obj: Any,
            frames: np.ndarray, true_p: np.ndarray, arm: Any) -> SwingScene:
    """The scene with the strike: the true centre up to t*, then the flight from its state."""
    from wambat.model.flight import simulate_reference

    t, t_star = unstruck.t, float(impact["time"])
    coeff = record.get("true_coefficients", {})
    e_d, e_m = float(coeff.get("e_d", obj.e_d)), float(coeff.get("e_m", obj.e_m))
    before, after = impact["object_before"], impact["object_after"]
    s_after = np.arange(0.0, max(t[-1] - t_star, 0.0) + 0.5 + KNOT / 2, KNOT)
    p_after, _ = simulate_reference(np.array(after["position"]), np.array(after["velocity"]),
                                    float(after["spin"]), e_d, e_m, s_after)
    pos = np.empty((len(t), 2))
    early = t <= t_star
    for k in range(2):
        pos[early, k] = np.interp(t[early], np.append(frames, t_star),
                                  np.append(true_p[:, k], before["position"][k]))
        pos[~early, k] = np.interp(t[~early] - t_star, s_after, p_after[:, k])
    angle = np.where(early, before["angle"] + before["spin"] * (t - t_star),
                     after["angle"] + after["spin"] * (t - t_star))
    normal = np.asarray(impact["normal"], float)
    phi_star = unstruck.phi[max(int(np.searchsorted(t, t_star)) - 1, 0)]
    return replace(
        unstruck, object_position=pos, object_angle=angle, t_star=t_star,
        contact_point=np.asarray(impact["contact_point"], float),
        contact_normal=normal / np.linalg.norm(normal), side=_side(arm, phi_star, normal),
        outgoing=FlightPath(t_star + s_after, p_after, label="simulated post-impact flight"))


def _side(arm: Any, phi: np.ndarray, normal: np.ndarray) -> int:
    """The bat face whose outward normal is nearest the strike's normal (+1 front, −1 back)."""
    return 1 if float(arm.normal(phi, 1) @ normal) >= float(arm.normal(phi, -1) @ normal) else -1
