"""File > Open log's options: the dialog, lenient reading and the Kinect-like crop of a laser log in the window."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QDialogButtonBox

from app.cli import main
from app.window.log_options import MRCLAM, VICTORIA, LogKind, LogOptions, check, parse_options, probe, read_log
from app.window.log_options_dialog import LogOptionsDialog
from app.window.log_source import LogData

EXCERPT = Path(__file__).resolve().parents[1] / "data" / "intel_excerpt.clf"


def _broken_excerpt(tmp_path: Path) -> tuple[Path, int]:
    """The intel excerpt with one FLASER line made malformed; the line number (1-based)."""
    lines = EXCERPT.read_text(encoding="latin-1").splitlines()
    bad_line = next(i for i, line in enumerate(lines) if line.startswith("FLASER") and i > 20)
    lines[bad_line] = lines[bad_line].replace("FLASER 180 ", "FLASER 180 x", 1)
    bad = tmp_path / "broken.clf"
    bad.write_text("\n".join(lines) + "\n", encoding="latin-1")
    return bad, bad_line + 1


def _mrclam_layout(folder: Path, robots: tuple[int, ...]) -> Path:
    """Only the names `probe` looks at: a MRCLAM folder's listing."""
    folder.mkdir()
    for name in ["Barcodes.dat", "Landmark_Groundtruth.dat"] + [f"Robot{r}_Odometry.dat" for r in robots]:
        (folder / name).write_text("")
    return folder


def test_options_are_parsed_and_checked_against_the_log(tmp_path: Path) -> None:
    assert parse_options(None, None, True, " 57 ", "0.6:6") == LogOptions(None, None, True, 57.0, (0.6, 6.0))
    assert parse_options(None, None, False, "", "") == LogOptions()
    with pytest.raises(ValueError, match="--fov-deg: expected an angle in degrees"):
        parse_options(None, None, False, "wide", "")
    with pytest.raises(ValueError, match=r"--fov-deg: expected an angle in \(0, 360\]"):
        parse_options(None, None, False, "0", "")
    with pytest.raises(ValueError, match="--range-m: expected 0 <= MIN < MAX"):
        parse_options(None, None, False, "", "6:1")
    folder = _mrclam_layout(tmp_path / "ds", (1, 3))
    kind = probe(folder)
    assert kind == LogKind(MRCLAM, (1, 3), True, True) and probe(EXCERPT).kind == "laser"
    check(folder, kind, LogOptions(robot=3, association="ours"))
    with pytest.raises(ValueError, match="holds robots 1, 3: choose one"):
        check(folder, kind, LogOptions())
    with pytest.raises(ValueError, match="has no landmark ids"):
        check(tmp_path, LogKind(VICTORIA), LogOptions(association="ids"))
    with pytest.raises(ValueError, match="are for landmark logs"):
        check(EXCERPT, probe(EXCERPT), LogOptions(robot=1))
    with pytest.raises(ValueError, match="not a dataset folder"):
        probe(tmp_path)


def test_the_dialog_offers_what_fits_the_log(qtbot, settings, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    dialog = LogOptionsDialog(settings)
    qtbot.addWidget(dialog)
    ok = dialog.buttons.button(QDialogButtonBox.StandardButton.Ok)
    assert not ok.isEnabled()  # no path yet
    dialog.path.setText(str(EXCERPT))
    assert dialog.fov.isEnabled() and dialog.range.isEnabled()
    assert not dialog.robot.isEnabled() and not dialog.association.isEnabled() and ok.isEnabled()
    dialog.path.setText(str(_mrclam_layout(tmp_path / "ds", (1, 2, 4))))
    assert [dialog.robot.itemData(i) for i in range(dialog.robot.count())] == [1, 2, 4]
    assert dialog.robot.isEnabled() and dialog.association.isEnabled() and not dialog.fov.isEnabled()
    assert "MRCLAM" in dialog.kind.text() and "surveyed" in dialog.kind.text()
    victoria = tmp_path / "vp"
    victoria.mkdir()
    (victoria / "ObservationAngle.txt").write_text("")
    dialog.path.setText(str(victoria))
    model = dialog.association.model()
    assert not model.item(0).isEnabled() and dialog.association.currentData() == "ours"  # type: ignore[attr-defined]
    assert not dialog.robot.isEnabled()
    dialog.path.setText(str(tmp_path / "nothing-here"))
    assert not ok.isEnabled() and "no such log file or folder" in dialog.kind.text()


def test_the_dialog_refuses_a_bad_crop_and_hands_on_a_good_one(qtbot, settings) -> None:  # type: ignore[no-untyped-def]
    dialog = LogOptionsDialog(settings)
    qtbot.addWidget(dialog)
    chosen: list[tuple[Path, LogOptions]] = []
    dialog.chosen.connect(lambda path, options: chosen.append((path, options)))
    dialog.path.setText(str(EXCERPT))
    dialog.range.setText("6:1")
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert not chosen and "--range-m" in dialog.error.text()
    dialog.range.setText("0.6:6")
    dialog.fov.setText("57")
    dialog.lenient.setChecked(True)
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert chosen == [(EXCERPT, LogOptions(None, None, True, 57.0, (0.6, 6.0)))]
    again = LogOptionsDialog(settings)  # the last choices are remembered
    qtbot.addWidget(again)
    assert again.path.text() == str(EXCERPT) and again.fov.text() == "57" and again.lenient.isChecked()


def test_a_lenient_cropped_log_replays_like_slamdesk_log(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    bad, line = _broken_excerpt(tmp_path)
    with pytest.raises(ValueError, match=f"broken.clf:{line}"):
        read_log(bad)
    data = read_log(bad, LogOptions(lenient=True, fov_deg=57.0, range_m=(0.6, 6.0)))
    assert isinstance(data, LogData) and data.skipped_lines == 1 and len(data.steps) == 130
    angles = np.concatenate([np.asarray(scan.angles_rad) for scan, _, _ in data.steps])
    ranges = np.concatenate([np.asarray(scan.ranges_m) for scan, _, _ in data.steps])
    assert np.all(np.abs(angles) <= np.radians(28.5) + 1e-9)
    assert not np.any((np.isfinite(ranges)) & ((ranges < 0.6) | (ranges > 6.0)))  # outside: +-inf
    window = make_window(connect=False)
    window.replay_bar.speed.setCurrentIndex(window.replay_bar.speed.count() - 1)
    window.log_replay.action.trigger()  # File > Open log: the dialog
    dialog = window.log_replay.options_dialog
    assert dialog is not None and dialog.isVisible()
    dialog.path.setText(str(bad))
    dialog.lenient.setChecked(True)
    dialog.fov.setText("57")
    dialog.range.setText("0.6:6")
    with qtbot.waitSignal(window.session.run_complete, timeout=60_000), \
            qtbot.waitSignal(window.log_replay.loaded, timeout=20_000):
        dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert "1 bad lines skipped" in window.status.source.text()
    assert len(window.model.stamped_poses()[0]) == 130
    with qtbot.waitSignal(window.exported, timeout=20_000):
        assert window.export_to(tmp_path / "window")
    assert main(["log", str(bad), "--backend", "hector", "--lenient", "--fov-deg", "57", "--range-m", "0.6:6",
                 "--quiet", "--out", str(tmp_path / "cli")]) == 0
    for name in ("trajectory_est.tum", "trajectory_odom.tum"):
        assert (tmp_path / "window" / name).read_text() == (tmp_path / "cli" / name).read_text()


def test_the_command_line_refuses_log_options_that_do_not_fit(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["--log", str(EXCERPT), "--robot", "1"]) == 2
    assert "are for landmark logs" in capsys.readouterr().err
    assert main(["--log", str(EXCERPT), "--fov-deg", "400"]) == 2
    assert "--fov-deg: expected an angle in (0, 360]" in capsys.readouterr().err
    assert main(["--session", str(EXCERPT), "--log", str(EXCERPT)]) == 2
    assert "open one recording at a time" in capsys.readouterr().err
