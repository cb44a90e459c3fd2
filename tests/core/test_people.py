"""Person segmentation on depth alone: parameters, scores, purity, motion compensation, a short lab run.

The long precision/recall and mapping runs of issue 6 are in tests/drivers/kinect/test_people_accuracy.py
(marked `accuracy`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.people import (
    MaskScore,
    PeopleModel,
    PeopleParams,
    human_mask_scores,
    resolve_method,
    segment_people,
)
from core.records import Pose2D
from drivers.sim.lab import SimLab
from drivers.sim.world import compile_world, load_world

ROOM = {
    "name": "test-room",
    "start": {"x_m": 0.5, "y_m": 2.0, "yaw_deg": 0.0},
    "wall": [{"points": [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [0.0, 0.0]]}],
    "pillar": [{"center": [2.6, 2.9], "size_m": 0.25}],
}


def room(walking: bool) -> dict:
    tree = dict(ROOM)
    if walking:  # across the view, 2 m ahead
        tree["person"] = [{"player": 1, "path": [[2.5, 1.2], [2.5, 2.6]], "speed_mps": 0.6}]
    return tree


def run(lab: SimLab, frames: int, omega: float = 0.0, params: PeopleParams | None = None,
        pose: Pose2D | None = None, skip: int = 0) -> tuple[MaskScore, PeopleModel]:
    params = params or PeopleParams()
    model, score = PeopleModel(), MaskScore()
    for i in range(frames):
        tick = lab.tick(0.0, omega)
        camera = pose if pose is not None else tick.truth.pose
        model, seg = segment_people(model, tick.frame.depth_mm, lab.intrinsics, camera, 0.40,
                                    tick.frame.stamp_s, params)
        assert seg.mask.shape == (480, 640) and seg.mask.dtype == np.bool_
        if i >= skip:
            assert tick.frame.player_index is not None
            score = score.plus(*human_mask_scores(np.asarray(seg.mask), tick.frame.player_index > 0))
    return score, model


def test_parameters_are_validated_by_name() -> None:
    with pytest.raises(ValueError, match="people.cell_m"):
        PeopleParams(cell_m=math.nan)
    with pytest.raises(ValueError, match="people.max_width_m"):
        PeopleParams(min_width_m=0.5, max_width_m=0.4)
    with pytest.raises(ValueError, match="people.method"):
        PeopleParams(method="kinect")


def test_method_resolution() -> None:
    assert resolve_method("auto", True) == "sdk" and resolve_method("auto", False) == "segment"
    assert resolve_method("sdk", False) == "segment"  # people are blanked whatever the backend
    assert resolve_method("segment", True) == "segment" and resolve_method("off", True) == "off"
    with pytest.raises(ValueError):
        resolve_method("nite", True)


def test_scores_count_pixels() -> None:
    truth = np.zeros((4, 4), dtype=bool)
    truth[:2, :2] = True
    predicted = np.zeros((4, 4), dtype=bool)
    predicted[:2, 1:3] = True
    assert human_mask_scores(predicted, truth) == (2, 2, 2)
    score = MaskScore().plus(2, 2, 2).plus(6, 0, 2)
    assert score.precision == pytest.approx(0.8) and score.recall == pytest.approx(8 / 12)
    assert math.isnan(MaskScore().precision)
    with pytest.raises(ValueError):
        human_mask_scores(predicted, truth[:3])


def test_a_walking_person_is_found_and_the_pillar_is_not() -> None:
    lab = SimLab(compile_world(room(walking=True)), seed=2)
    score, model = run(lab, 90, skip=30)  # the first second builds the background
    assert score.precision >= 0.9 and score.recall >= 0.85, score
    assert model.frames == 90 and len(model.tracks) >= 1


def test_robot_motion_is_compensated() -> None:
    """Turning in place in an empty room: with the true pose nothing moves; with a frozen pose the room does."""
    score, _ = run(SimLab(compile_world(room(walking=False)), seed=4), 45, omega=0.8)
    assert score.fp == 0
    frozen = Pose2D(0.5, 2.0, 0.0)
    wrong, _ = run(SimLab(compile_world(room(walking=False)), seed=4), 45, omega=0.8, pose=frozen)
    assert wrong.fp > 0  # the check can fail: without compensation the turning room looks like motion


def test_segmentation_is_pure_and_repeatable() -> None:
    lab = SimLab(compile_world(room(walking=True)), seed=5)
    ticks = [lab.tick(0.0, 0.0) for _ in range(30)]
    params = PeopleParams()

    def replay() -> tuple[PeopleModel, list[np.ndarray]]:
        model, masks = PeopleModel(), []
        for t in ticks:
            before = model.evidence.copy()
            new, seg = segment_people(model, t.frame.depth_mm, lab.intrinsics, t.truth.pose, 0.4,
                                      t.frame.stamp_s, params)
            np.testing.assert_array_equal(model.evidence, before)  # the old model is never changed
            assert not new.evidence.flags.writeable and not seg.mask.flags.writeable
            model = new
            masks.append(np.asarray(seg.mask))
        return model, masks

    (m1, a), (m2, b) = replay(), replay()
    np.testing.assert_array_equal(m1.evidence, m2.evidence)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert sum(int(x.sum()) for x in a) > 0


def evidence_at(model: PeopleModel, x_m: float, y_m: float) -> int:
    ix = int((x_m - model.origin_x_m) // model.cell_m)
    iy = int((y_m - model.origin_y_m) // model.cell_m)
    return int(model.evidence[iy, ix])


def test_the_background_follows_a_long_drive() -> None:
    """Far from where the grid started, the grid moves under the camera and keeps what it knew."""
    params = PeopleParams(grid_size_m=12.0)
    depth = np.full((480, 640), 3000, dtype=np.uint16)  # a wall 3 m ahead, seen from x = 0 facing +x
    k = SimLab(load_world("lab"), seed=1).intrinsics
    model = PeopleModel()
    for i in range(3):
        model, _ = segment_people(model, depth, k, Pose2D(0.0, 0.0, 0.0), 0.4, 0.1 * i, params)
    assert evidence_at(model, 3.02, 0.0) == 3 and evidence_at(model, 1.5, 0.0) == -3
    # Driven to x = 2 and turned around, the camera sees a wall at x = -1; the old wall at x = 3 is behind it.
    far, _ = segment_people(model, depth, k, Pose2D(2.0, 0.0, math.pi), 0.4, 0.4, params)
    assert far.origin_x_m > model.origin_x_m and far.evidence.shape == model.evidence.shape
    assert evidence_at(far, 3.02, 0.0) == 3  # the same world cell, at a new index
    assert max(evidence_at(far, -1.02, 0.0), evidence_at(far, -0.98, 0.0)) == 1  # the new wall, once


def test_shape_mismatch_is_an_error() -> None:
    k = SimLab(load_world("lab"), seed=1).intrinsics
    with pytest.raises(ValueError, match="does not match"):
        segment_people(PeopleModel(), np.zeros((240, 320), dtype=np.uint16), k, Pose2D(0, 0, 0), 0.4, 0.0,
                       PeopleParams())


def test_lab_standing_still_short() -> None:
    """Six seconds of the lab with both people walking, scored after the first two (the long runs are accuracy
    tests, scored from the first frame)."""
    score, _ = run(SimLab(load_world("lab"), seed=1), 180, skip=60)
    assert score.precision >= 0.9 and score.recall >= 0.8, score
