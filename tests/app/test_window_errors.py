"""A failing device or pipeline is shown, stops the robot and leaves the app running."""

from __future__ import annotations

from app.window.connect_dialog import ConnectChoice
from app.window.records import Link
from app.window.source import SimSource, SourceTick
from app.window.worker import SourceFactory


class FailingSource(SimSource):
    """The simulated lab that breaks after a few frames, recording every command it gets."""

    commands: list[tuple[float, float]] = []

    def __init__(self, fail_after: int) -> None:
        super().__init__("lab", 1)
        self._left = fail_after
        FailingSource.commands = []

    def tick(self, v_mps: float, omega_radps: float) -> SourceTick:
        FailingSource.commands.append((v_mps, omega_radps))
        self._left -= 1
        if self._left < 0:
            raise OSError("serial port vanished")
        return super().tick(v_mps, omega_radps)

    def stop(self) -> None:
        FailingSource.commands.append((0.0, 0.0))
        super().stop()


def _failing(choice: ConnectChoice) -> SourceFactory | None:
    return (lambda: FailingSource(fail_after=20)) if choice.kind == "sim" else None


def test_worker_error_is_shown_and_stops_the_robot(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(sources=_failing)
    window.teleop.press("forward")
    with qtbot.waitSignal(window.session.failed, timeout=10_000) as blocker:
        pass
    assert "serial port vanished" in blocker.args[0]
    qtbot.waitUntil(lambda: window.banner.isVisible(), timeout=2_000)
    assert "serial port vanished" in window.banner.text.text()
    assert "error" in window.status.link.text()
    assert FailingSource.commands[-1] == (0.0, 0.0)
    assert any(v > 0 for v, _ in FailingSource.commands)  # it really was driving
    assert window.teleop.held == frozenset()
    # The app lives on: a new connection runs again.
    window._sources = lambda choice: lambda: SimSource("lab", 2)  # type: ignore[assignment]
    with qtbot.waitSignal(window.session.update_ready, timeout=10_000):
        window.connect_source(ConnectChoice("sim", "lab", 2))
    qtbot.waitUntil(lambda: Link.RUNNING in window.status.link.text(), timeout=5_000)


def test_source_that_cannot_open_is_reported(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    def broken() -> SimSource:
        raise OSError("no such world file")

    window = make_window(sources=lambda choice: broken, connect=False)
    with qtbot.waitSignal(window.session.failed, timeout=5_000):
        window.connect_source(ConnectChoice("sim", "lab", 1))
    qtbot.waitUntil(lambda: "no such world file" in window.banner.text.text(), timeout=2_000)


def test_hardware_choice_says_unavailable(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    assert not window.connect_source(ConnectChoice("hardware"))
    assert window.banner.isVisible() and "not available" in window.banner.text.text()
