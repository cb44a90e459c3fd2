"""Landmark logs (MRCLAM, Victoria Park) replayed in a real window, on small synthetic MRCLAM folders."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.window.connect_dialog import ConnectChoice
from app.window.landmark_log import LandmarkLogData, LandmarkLogSource, sighting_batches, surveyed_in_map
from app.window.log_options import LogOptions, read_log
from app.window.log_replay import CANCELLED
from app.window.main_window import MainWindow
from core.params import SlamParams
from core.records import Landmark
from drivers.logs.mrclam import MrclamReader
from drivers.logs.records import LandmarkTruth

sys.path.insert(0, str(Path(__file__).parent))
from mrclam_circuit import POSTS, write_circuit  # noqa: E402

VICTORIA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "victoria-park" / "ufastslam_preextracted"


def _open(qtbot, window: MainWindow, path: Path, options: LogOptions) -> None:  # type: ignore[no-untyped-def]
    with qtbot.waitSignal(window.log_replay.loaded, timeout=20_000):
        window.log_replay.open_log(path, options)


def test_a_mrclam_robot_replays_like_slamdesk_log(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    folder = write_circuit(tmp_path / "circuit")
    window = make_window()  # on the simulated lab
    before = window.params.params
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)  # as fast as possible
    progress: list[str] = []
    window.log_replay.progress.connect(progress.append)
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000):
        _open(qtbot, window, folder, LogOptions(robot=1, association="ids"))
    assert progress and progress[0] == "reading circuit robot 1"
    data = read_log(folder, LogOptions(robot=1))
    assert isinstance(data, LandmarkLogData) and data.association == "ids"
    stamps, _, _ = window.model.stamped_poses()
    assert stamps == [b.stamp_s for b in data.batches]  # one pose per batch of simultaneous sightings
    latest = window.model.latest
    assert latest is not None and len(latest.result.landmarks) == len(POSTS)
    assert latest.params.association.gate == "mahalanobis" and latest.params.ekf.odometry_scales == "estimated"
    assert window.status.link.text() == "Link: end of session"
    window.redraw()
    x, _ = window.map.surveyed.getData()
    assert x is not None and len(x) == len(POSTS)  # every surveyed post, drawn
    surveyed = np.asarray(latest.surveyed_xy)  # type: ignore[attr-defined]
    mapped = {lm.landmark_id: (lm.x_m, lm.y_m) for lm in latest.result.landmarks}
    for (subject, _), xy in zip(POSTS.items(), surveyed, strict=True):
        assert np.hypot(*(np.array(mapped[subject]) - xy)) < 0.15  # aligned onto the map
    assert not window.depth_view.placeholder.isHidden() and "No depth" in window.depth_view.placeholder.text()
    assert not window.slice_pane.showing_pane and "No scan in this log" in window.slice_pane.text.text()
    assert window.status.source.text().startswith("Source: log circuit robot 1 (mrclam")
    with qtbot.waitSignal(window.exported, timeout=20_000):
        assert window.export_to(tmp_path / "window")
    assert main(["log", str(folder), "--robot", "1", "--association", "ids", "--quiet",
                 "--out", str(tmp_path / "cli")]) == 0
    for name in ("trajectory_est.tum", "trajectory_odom.tum"):  # the window and the command line agree
        assert (tmp_path / "window" / name).read_text() == (tmp_path / "cli" / name).read_text()
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):  # back to the lab: the operator's params
        window.connect_source(ConnectChoice("sim", "lab", 1))
    assert window.params.params == before and window.slice_pane.showing_pane
    assert window.depth_view.placeholder.isHidden()


def test_our_association_places_the_surveyed_posts_too(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    folder = write_circuit(tmp_path / "circuit", robots=(1,))
    window = make_window(connect=False)
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000):
        _open(qtbot, window, folder, LogOptions(association="ours"))  # the folder's one robot
    latest = window.model.latest
    assert latest is not None and latest.params.frontend.backend == "ekf"
    assert len(latest.result.landmarks) == len(POSTS)  # as `slamdesk log --association ours` maps them
    assert latest.surveyed_xy is not None and latest.surveyed_xy.shape == (len(POSTS), 2)  # type: ignore[attr-defined]
    assert "association ours" in window.status.source.text()


def test_seek_restarts_and_another_backend_is_refused(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    folder = write_circuit(tmp_path / "circuit", robots=(1,))
    window = make_window(connect=False)
    _open(qtbot, window, folder, LogOptions())
    qtbot.waitUntil(lambda: window.model.latest is not None, timeout=10_000)
    window.replay_bar.play.setChecked(False)
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000,
                          check_params_cb=lambda u: u.result.frame_index == 0 and u.sim_time_s >= 30.0):
        window.session.send_seek(30.0)
    with qtbot.waitSignal(window.session.opened, timeout=10_000):  # the re-run the refusal causes
        window.backend_features.choice.choose("hector")
    assert window.params.params.frontend.backend == "ekf"
    assert "it runs the landmark EKF" in window.status.warning.toolTip()
    assert window.log_replay.landmark_log is not None


def test_bad_requests_are_messages_and_the_lab_keeps_running(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    folder = write_circuit(tmp_path / "circuit", seconds=5.0)
    window = make_window()
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=20_000) as failed:
        window.log_replay.open_log(folder)  # two robots, none chosen
    assert "holds robots 1, 2: choose one" in failed.args[0]
    box = window.log_replay.error_box
    assert box is not None and box.isVisible() and "choose one" in box.text()
    box.accept()
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=20_000) as failed:
        window.log_replay.open_log(folder, LogOptions(robot=1, fov_deg=57.0))
    assert "crop laser scans" in failed.args[0]
    window.log_replay.error_box.accept()  # type: ignore[union-attr]
    window.log_replay.open_log(folder, LogOptions(robot=1))
    with qtbot.waitSignal(window.log_replay.load_failed, timeout=5_000) as failed:
        window.log_replay.cancel_read()  # before the read can report back: its result is dropped
    assert failed.args[0] == CANCELLED and window.log_replay.progress_box is None
    assert "cancelled" in window.status.warning.toolTip()
    before = window.model.version
    qtbot.waitUntil(lambda: window.model.version > before + 5, timeout=10_000)  # the lab still runs
    assert window.replay_path is None and window.model.source.name.startswith("simulated")  # type: ignore[union-attr]


def test_batches_group_simultaneous_sightings_with_the_odometry_before(tmp_path: Path) -> None:
    folder = write_circuit(tmp_path / "circuit", robots=(1,), seconds=10.0)
    reader = MrclamReader(folder, 1)
    records = list(reader.messages())
    batches = list(sighting_batches(records))
    sightings = [r for r in records if type(r).__name__ == "LandmarkSighting"]
    assert sum(len(b.ids) for b in batches) == len(sightings)
    assert len(batches) == len({s.stamp_s for s in sightings})
    assert all(len(set(b.ranges_m.shape)) == 1 and b.has_ids for b in batches)
    assert batches[1].odom is not None and batches[1].odom.stamp_s == pytest.approx(batches[1].stamp_s)
    data = read_log(folder)
    assert isinstance(data, LandmarkLogData) and data.times_s[0] == 0.0
    source = LandmarkLogSource(data)
    first = source.tick()
    assert first.batch == data.batches[0] and first.association == "ids" and first.frame.depth_mm.size == 0
    source.seek(5.0)
    assert source.tick().batch.stamp_s - data.batches[0].stamp_s >= 5.0  # type: ignore[union-attr]


def test_surveyed_landmarks_are_moved_onto_the_map() -> None:
    truth = [LandmarkTruth(i, x, y) for i, (x, y) in POSTS.items()]
    yaw, shift = 0.7, np.array([1.5, -0.5])
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    moved = {i: R @ np.array(xy) + shift for i, xy in POSTS.items()}
    mapped = [Landmark(i, *moved[i], 0.01, 0.0, 0.01, 5) for i in (6, 8, 9)]  # three seen so far
    xy = surveyed_in_map(mapped, {}, "ids", truth)
    assert xy is not None
    assert np.allclose(xy, [moved[i] for i in POSTS], atol=1e-9)  # the unseen ones too
    assert surveyed_in_map(mapped[:1], {}, "ids", truth) is None  # one match places nothing
    ours = [Landmark(40 + k, *moved[i], 0.01, 0.0, 0.01, 5) for k, i in enumerate((6, 8, 9))]
    labels = {40: {6: 9, 7: 1}, 41: {8: 4}, 42: {9: 7}}  # our ids -> the dataset ids their sightings carried
    assert np.allclose(surveyed_in_map(ours, labels, "ours", truth), xy)  # type: ignore[arg-type]


def test_the_command_line_checks_the_log_options(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    folder = write_circuit(tmp_path / "circuit", seconds=5.0)
    assert main(["--log", str(folder), "--robot", "9"]) == 2
    assert "no robot 9 (robots 1, 2)" in capsys.readouterr().err
    assert main(["--log", str(folder), "--robot", "1", "--range-m", "0.6:6"]) == 2
    assert "crop laser scans" in capsys.readouterr().err
    assert main(["--robot", "1"]) == 2
    assert "--robot: only with --log PATH" in capsys.readouterr().err


@pytest.mark.skipif(not VICTORIA.is_dir(), reason="Victoria Park is not in ../shared/data")
def test_victoria_park_has_no_ids_for_the_ids_association() -> None:
    with pytest.raises(ValueError, match="has no landmark ids"):
        read_log(VICTORIA.parent, LogOptions(association="ids"))


def test_the_landmark_parameters_are_slamdesk_logs() -> None:
    from app.commands.log import LANDMARK_DEFAULTS
    from app.window.landmark_log import landmark_params

    params = landmark_params(SlamParams().with_value("frontend.backend", "hector"))
    assert params != SlamParams() and params.frontend.backend == "ekf"
    for assignment in LANDMARK_DEFAULTS:  # each is in force: applying it again changes nothing
        assert params.with_override(assignment) == params
