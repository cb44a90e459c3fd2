"""Issue 6 in the simulator: segmentation against the player index, and maps without people.

Marked `accuracy`: the default suite skips them; `.ci/run` runs them as a
separate step (`python -m pytest -m accuracy`). Precision and recall are
summed over all frames, from the first one (the background starts empty).
"""

from __future__ import annotations

import pytest

from drivers.kinect.evaluate import run_people_sim

pytestmark = pytest.mark.accuracy


LONG = pytest.mark.timeout(1800)  # a loop drive with mapping takes minutes on a loaded machine


@LONG
@pytest.mark.parametrize("pose", ["truth", "slam"])
def test_standing_still(pose: str) -> None:
    run = run_people_sim(None, 60.0, pose=pose)
    assert run.precision >= 0.9 and run.recall >= 0.9, run


@LONG
def test_loop_drive_with_the_true_pose() -> None:
    run = run_people_sim("loop")
    assert run.precision >= 0.8 and run.recall >= 0.8, run


@LONG
def test_loop_drive_segmented_with_the_slam_pose_maps_no_people() -> None:
    run = run_people_sim("loop", pose="slam", mapping=True)
    assert run.precision >= 0.8 and run.recall >= 0.8, run
    assert run.landmarks >= 10 and run.landmarks_on_paths == 0, run


@LONG
def test_loop_drive_with_the_sdk_player_index_maps_no_people() -> None:
    run = run_people_sim("loop", mask="sdk", mapping=True)
    assert run.landmarks >= 10 and run.landmarks_on_paths == 0, run
