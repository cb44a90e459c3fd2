"""The backend switch through the worker, live and on a replay; rbpf drawn live; graph reject/undo/export.

These run the real worker thread on the simulated lab (FAST_TICK_MS) and wait on signals or
conditions, never on fixed sleeps.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from app.window.graph_commands import RejectClosure
from app.window.main_window import MainWindow
from app.window.records import FrameUpdate
from core.backend_view import EDGE_LOOP, EDGE_REJECTED
from core.params import SlamParams
from drivers.sim.drive_script import load_drive


def _latest(window: MainWindow) -> FrameUpdate:
    latest = window.model.latest
    assert latest is not None
    return latest


def _backend_of(window: MainWindow) -> str | None:
    """The backend that produced the latest drawn result: None for the EKF (it reports no BackendView)."""
    latest = window.model.latest
    if latest is None:
        return "none yet"
    view = latest.result.backend
    return None if view is None else view.backend


def _drive_away(qtbot, window: MainWindow, metres: float) -> None:  # type: ignore[no-untyped-def]
    window.session.send_autopilot(load_drive("loop", "lab"))
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.truth is not None
                    and math.hypot(window.model.latest.truth.x_m, window.model.latest.truth.y_m) > metres,
                    timeout=30_000)


def test_live_switch_restarts_mapping_with_the_new_backend(qtbot, window: MainWindow) -> None:  # type: ignore[no-untyped-def]
    _drive_away(qtbot, window, 0.8)
    assert _backend_of(window) is None and _latest(window).params.frontend.backend == "ekf"
    with qtbot.waitSignal(window.session.restarted, timeout=10_000):
        window.backend_features.choice.combo.setCurrentIndex(window.backend_features.choice.combo.findData("hector"))
        window.backend_features.choice.combo.activated.emit(window.backend_features.choice.combo.currentIndex())
    qtbot.waitUntil(lambda: _backend_of(window) == "hector", timeout=10_000)
    first = _latest(window)
    assert first.params.frontend.backend == "hector" and window.params.params.frontend.backend == "hector"
    assert first.truth is not None and math.hypot(first.truth.x_m, first.truth.y_m) < 0.3  # truth re-based here
    assert math.hypot(first.result.pose.x_m, first.result.pose.y_m) < 0.3  # and the new map starts here
    assert "mapping restarts" in window.status.warning.text()
    qtbot.waitUntil(lambda: window.map.quality.isVisible(), timeout=5_000)  # hector reports its match quality
    with qtbot.waitSignal(window.session.restarted, timeout=10_000):
        window.backend_features.choice.actions["ekf"].trigger()  # the SLAM menu
    qtbot.waitUntil(lambda: window.model.latest is not None and _backend_of(window) is None
                    and window.model.latest.params.frontend.backend == "ekf", timeout=10_000)
    qtbot.waitUntil(lambda: not window.map.quality.isVisible(), timeout=5_000)


def test_rbpf_particles_and_best_path_drawn_live(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    window.params.apply(SlamParams().with_value("frontend.backend", "rbpf"))
    from app.window.connect_dialog import ConnectChoice

    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    window.session.send_autopilot(load_drive("loop", "lab"))
    layer = window.map.particle_layer

    def drawn_path() -> int:
        x, _ = layer.best_path.getData()
        return 0 if x is None else len(x)

    qtbot.waitUntil(lambda: drawn_path() >= 2, timeout=60_000)  # the best particle moved on at a filter update
    window.set_paused(True)
    qtbot.waitUntil(lambda: window.session.active and window.status.link.text().endswith("paused"), timeout=5_000)
    window.redraw()
    view = _latest(window).result.backend
    assert view is not None and view.backend == "rbpf" and view.particles is not None and view.best_path is not None
    x, y = layer.particles.getData()
    np.testing.assert_allclose(np.column_stack([x, y]), view.particles[:, :2])
    assert len(x) == window.params.params.rbpf.particles
    path_x, path_y = layer.best_path.getData()
    np.testing.assert_allclose(np.column_stack([path_x, path_y]), view.best_path[:, :2])
    assert window.map.grid.refreshes > 0  # the best particle's grid is under it


def test_switching_backend_on_a_replay_reruns_from_the_start(qtbot, window: MainWindow, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "s.mcap"
    window.start_recording(path)
    qtbot.waitUntil(lambda: _latest(window).sim_time_s > 2.0, timeout=20_000)
    with qtbot.waitSignal(window.session.recording, timeout=10_000, check_params_cb=lambda s: not s.active):
        window.stop_recording()
    window.open_session(path)
    qtbot.waitUntil(lambda: window.replay_path == path and window.model.latest is not None
                    and window.model.latest.sim_time_s > 1.0, timeout=10_000)
    seen: list[tuple[float, str]] = []
    window.session.update_ready.connect(lambda u: seen.append((u.sim_time_s, u.params.frontend.backend)))
    window.backend_features.choice.choose("rbpf")
    # The session starts again from its beginning with the new backend (a frame already in flight when the
    # switch arrived may come first on a loaded machine: wait for the re-run, not for the very first update).
    qtbot.waitUntil(lambda: any(b == "rbpf" and t < 0.5 for t, b in seen), timeout=20_000)
    assert window.replay_path == path and window.replay_bar.isVisible()
    qtbot.waitUntil(lambda: _backend_of(window) == "rbpf", timeout=10_000)


def test_a_graph_command_without_the_graph_backend_is_refused(qtbot, window: MainWindow) -> None:  # type: ignore[no-untyped-def]
    with qtbot.waitSignal(window.session.command_failed, timeout=5_000) as refused:
        window.session.send_graph_command(RejectClosure(0, True))
    assert "graph backend" in refused.args[0]
    assert not window.backend_features.export_graph_to(Path("unused.g2o"))


def _kind(window: MainWindow, edge: int) -> int:
    view = _latest(window).result.backend
    assert view is not None and view.graph_edge_kinds is not None
    return int(view.graph_edge_kinds[edge])


def test_reject_and_undo_a_loop_closure_through_the_worker(qtbot, make_window, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from app.window.connect_dialog import ConnectChoice

    window = make_window(connect=False)
    # Turning on the spot revisits the start view every turn: a loop closure within seconds.
    window.params.apply(SlamParams().with_value("frontend.backend", "graph").with_value("graph.loop_min_age", 5))
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    window.session.send_autopilot(load_drive("rotate", "lab"))
    panel = window.backend_features.closures
    qtbot.waitUntil(lambda: panel.list.count() > 0, timeout=90_000)
    window.set_paused(True)  # the command must show at once, without new frames
    qtbot.waitUntil(lambda: window.status.link.text().endswith("paused"), timeout=5_000)
    assert window.docks["closures"].isVisible()
    assert "χ²" in window.backend_features.graph_label.text()
    edge = int(panel.list.item(0).data(0x0100))  # Qt.UserRole
    assert _kind(window, edge) == EDGE_LOOP
    panel.select(edge)
    assert window.map.graph_layer.selected == edge
    residual = _latest(window).result.backend.residual_after  # type: ignore[union-attr]
    panel.reject_button.click()
    qtbot.waitUntil(lambda: _kind(window, edge) == EDGE_REJECTED, timeout=10_000)
    assert _latest(window).result.backend.residual_after != residual  # type: ignore[union-attr]  # re-optimised
    qtbot.waitUntil(lambda: "(rejected)" in panel.list.item(0).text(), timeout=5_000)
    window.backend_features.undo.trigger()  # Ctrl+Z
    qtbot.waitUntil(lambda: _kind(window, edge) == EDGE_LOOP, timeout=10_000)
    out = tmp_path / "graph.g2o"
    with qtbot.waitSignal(window.backend_features.graph_written, timeout=10_000):
        assert window.backend_features.export_graph_to(out)
    text = out.read_text()
    assert text.count("VERTEX_SE2") == len(_latest(window).result.backend.graph_nodes)  # type: ignore[union-attr, arg-type]
    assert "EDGE_SE2" in text
