"""Parameter panel: built from metadata, live changes reach the worker, TOML save and load."""

from __future__ import annotations

from pathlib import Path

from app.window.main_window import MainWindow
from app.window.param_panel import ParamPanel
from core.params import SECTIONS, SlamParams, field_specs


def test_one_editor_per_field(qtbot) -> None:
    panel = ParamPanel()
    qtbot.addWidget(panel)
    expected = {f"{s.SECTION}.{f.name}" for s in SECTIONS for f in field_specs(s)}
    assert set(panel.editors) == expected
    assert panel.editors["association.gate"].combo is not None
    assert panel.editors["spikes.slope_diff_rad"].slider is not None


def _spike_count_with(window: MainWindow, value: float) -> int:
    latest = window.model.latest
    assert latest is not None
    return len(latest.result.spikes.x_m) if latest.params.spikes.slope_diff_rad == value else -1


def test_spike_threshold_slider_changes_the_next_frames_spikes(qtbot, window: MainWindow) -> None:
    editor = window.params.editors["spikes.slope_diff_rad"]
    assert editor.slider is not None
    editor.slider.setValue(editor.slider.minimum())  # 0.05 rad: nearly every candidate is a spike
    low = editor.value_at(editor.slider.minimum())
    qtbot.waitUntil(lambda: _spike_count_with(window, low) >= 0, timeout=5_000)
    many = _spike_count_with(window, low)
    editor.slider.setValue(editor.slider.maximum())  # 3.1 rad: nothing is sharp enough
    high = editor.value_at(editor.slider.maximum())
    qtbot.waitUntil(lambda: _spike_count_with(window, high) >= 0, timeout=5_000)
    few = _spike_count_with(window, high)
    assert many > few
    assert window.params.params.spikes.slope_diff_rad == high


def test_invalid_combination_is_refused_with_a_reason(qtbot) -> None:
    panel = ParamPanel()
    qtbot.addWidget(panel)
    panel.set_value("depth.band_ceiling_m", 0.1)  # below the band floor? 0.1 > 0.05, fine
    panel.set_value("depth.band_floor_m", 0.5)  # now the floor is above the ceiling
    assert "band_ceiling_m" in panel.message.text()
    assert panel.params.depth.band_floor_m == SlamParams().depth.band_floor_m


def test_save_load_and_reset(qtbot, tmp_path: Path) -> None:
    panel = ParamPanel()
    qtbot.addWidget(panel)
    panel.set_value("spikes.slope_diff_rad", 0.5)
    path = tmp_path / "p.toml"
    with qtbot.waitSignal(panel.file_done, timeout=5_000):
        panel.save_to(path)
    with qtbot.waitSignal(panel.params_changed):
        panel.reset()
    assert panel.params == SlamParams()
    with qtbot.waitSignal(panel.file_done, timeout=5_000):
        panel.load_from(path)
    assert panel.params.spikes.slope_diff_rad == 0.5
    assert panel.editors["spikes.slope_diff_rad"].spin.value() == 0.5  # type: ignore[union-attr]


def test_bad_file_gives_a_reason(qtbot, tmp_path: Path) -> None:
    panel = ParamPanel()
    qtbot.addWidget(panel)
    path = tmp_path / "bad.toml"
    path.write_text("[spikes]\nslope_diff_rad = nan\n")
    with qtbot.waitSignal(panel.file_failed, timeout=5_000) as blocker:
        panel.load_from(path)
    assert "slope_diff_rad" in blocker.args[0]
    assert panel.params == SlamParams()
