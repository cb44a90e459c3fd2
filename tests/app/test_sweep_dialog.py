"""Tools > Sweep: runs in the background, fills the heatmap and contact sheet, applies the best setting."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QApplication

from app.window.sweep_dialog import SweepDialog, SweepSource, open_sweep_dialog
from core.params import SlamParams


def small_dialog(qtbot, tmp_path: Path) -> SweepDialog:  # type: ignore[no-untyped-def]
    base = SlamParams().with_value("association.min_sightings", 2)  # a base the best setting must keep
    dialog = SweepDialog(base, SweepSource("sim", "lab", 1), out_dir=tmp_path / "sweep")
    qtbot.addWidget(dialog)
    dialog.first.choose("spikes.slope_diff_rad", 0.3, 1.2, 2)
    dialog.second.choose("association.l", 0.01, 0.2, 2)
    dialog.seconds.setValue(1.5)
    dialog.workers.setValue(2)
    dialog.show()
    return dialog


def test_sweep_runs_in_the_background_and_applies_the_best(qtbot, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    dialog = small_dialog(qtbot, tmp_path)
    with qtbot.waitSignal(dialog.sweep_finished, timeout=90_000):
        dialog.start()
        assert dialog.running  # start returned at once: the GUI thread is free while the runs go on
        QApplication.processEvents()
        assert not dialog.run_button.isEnabled() and dialog.stop_button.isEnabled()
    assert len(dialog.tasks) == 4
    assert sorted(r.status for r in dialog.results.values()) == ["ok"] * 4
    assert dialog.progress.value() == 4 and "4 done, 0 failed, 0 left" in dialog.status.text()
    heat, sheet = dialog.heatmap_label.pixmap(), dialog.sheet_label.pixmap()
    assert heat.width() > 150 and sheet.width() >= 2 * 128 and sheet.height() >= 2 * 128
    best = dialog.best_overrides()
    assert set(best) == {"spikes.slope_diff_rad", "association.l"}
    with qtbot.waitSignal(dialog.best_params, timeout=1000) as applied:
        dialog.apply_button.click()
    params = applied.args[0]
    assert isinstance(params, SlamParams)
    assert params.spikes.slope_diff_rad == best["spikes.slope_diff_rad"]
    assert params.association.l == best["association.l"]
    assert params.association.min_sightings == 2
    dialog.resize(1200, 900)
    assert dialog.grab().save("/tmp/sweep_dialog.png")


def test_a_second_run_reads_the_finished_runs_back(qtbot, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    dialog = small_dialog(qtbot, tmp_path)
    dialog.first.choose("spikes.slope_diff_rad", 0.3, 1.2, 1)
    dialog.second.choose(None)
    with qtbot.waitSignal(dialog.sweep_finished, timeout=60_000):
        dialog.start()
    first = dict(dialog.results)
    with qtbot.waitSignal(dialog.sweep_finished, timeout=30_000):
        dialog.start()
    assert dialog.results.keys() == first.keys() and all(r.cached for r in dialog.results.values())


def test_tools_menu_opens_the_dialog_on_the_window_source(make_window, qtbot) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    action = window.actions_by_name["sweep"]
    assert action.shortcut().toString() == "Ctrl+Shift+W"
    action.trigger()
    dialog = window.findChild(SweepDialog)
    assert dialog is not None and dialog.isVisible()
    assert dialog.source == SweepSource("sim", window.last_choice().world, window.last_choice().seed)
    with qtbot.waitSignal(window.params.params_changed, timeout=1000):
        dialog.best_params.emit(window.params.params.with_value("spikes.slope_diff_rad", 0.7))
    assert window.params.params.spikes.slope_diff_rad == 0.7
    assert open_sweep_dialog(window) is not dialog  # an idle dialog is rebuilt on the current source
