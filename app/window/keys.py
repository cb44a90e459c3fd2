"""Keyboard teleop: arrows / WASD drive while held, Space stops, focus loss releases everything."""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import QAbstractSpinBox, QApplication, QComboBox, QLineEdit, QWidget

from app.window.teleop import TeleopController

Key = Qt.Key
KEY_DIRECTIONS: dict[int, str] = {
    Key.Key_Up.value: "forward", Key.Key_W.value: "forward",
    Key.Key_Down.value: "back", Key.Key_S.value: "back",
    Key.Key_Left.value: "left", Key.Key_A.value: "left",
    Key.Key_Right.value: "right", Key.Key_D.value: "right",
}
_TEXT_INPUTS = (QLineEdit, QAbstractSpinBox, QComboBox)


class TeleopKeys(QObject):
    """An application event filter, active only while `window` is the active window."""

    def __init__(self, controller: TeleopController, window: QWidget) -> None:
        super().__init__(window)
        self._controller = controller
        self._window = window
        self.enabled = True  # off during a replay: nothing to drive

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        kind = event.type()
        deactivated = kind in (QEvent.Type.ApplicationDeactivate, QEvent.Type.WindowDeactivate)
        if deactivated and watched is self._window:
            self._controller.stop()  # dead-man: a lost key-release must not keep the robot driving
            return False
        if kind not in (QEvent.Type.KeyPress, QEvent.Type.KeyRelease) or not isinstance(event, QKeyEvent):
            return False
        if not self.enabled or not self._applies():
            return False
        return self._handle(event, kind == QEvent.Type.KeyPress)

    def _applies(self) -> bool:
        active = QApplication.activeWindow()
        if active is not None and active is not self._window:
            return False
        return not isinstance(QApplication.focusWidget(), _TEXT_INPUTS)

    def _handle(self, event: QKeyEvent, pressed: bool) -> bool:
        key = int(event.key())
        if key == Key.Key_Space.value:
            if pressed and not event.isAutoRepeat():
                self._controller.stop()
            return True
        direction = KEY_DIRECTIONS.get(key)
        if direction is None or event.modifiers() & ~Qt.KeyboardModifier.KeypadModifier:
            return False
        if not event.isAutoRepeat():
            if pressed:
                self._controller.press(direction)
            else:
                self._controller.release(direction)
        return True
