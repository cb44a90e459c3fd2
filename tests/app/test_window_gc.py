"""While a window is open, cycles are collected on the GUI thread only (a collection on the SLAM worker or the
file pool that frees Qt objects deadlocks the window); closing the last window gives collection back to gc."""

from __future__ import annotations

import gc
import threading

from app.window.main_window import MainWindow


class Cycle:
    def __init__(self, freed_on: list[int]) -> None:
        self.me = self
        self.freed_on = freed_on

    def __del__(self) -> None:
        self.freed_on.append(threading.get_ident())


def test_cycles_made_on_another_thread_are_freed_on_the_gui_thread(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window: MainWindow = make_window(connect=False)
    assert not gc.isenabled()
    freed_on: list[int] = []
    maker = threading.Thread(target=lambda: [Cycle(freed_on) for _ in range(3000)])  # well past gen 0's threshold
    maker.start()
    maker.join()
    assert freed_on == []  # the thread that made the garbage did not collect it
    qtbot.waitUntil(lambda: len(freed_on) == 3000, timeout=5_000)
    assert set(freed_on) == {threading.get_ident()}  # the GUI thread's timer did
    window.close()
    assert gc.isenabled()
