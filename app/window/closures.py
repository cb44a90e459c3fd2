"""The loop-closure list: select a closure (here or by clicking it on the map), reject it, undo.

Rejecting and restoring are operator intent: each becomes an undoable
command on a `QUndoStack` that sends a `RejectClosure` to the worker, which
applies it to the pose graph and re-optimises at once (Ctrl+Z undoes the last
one, Ctrl+Shift+Z redoes it). The list is rebuilt only when the graph's
closures change, never per frame.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QAction, QKeySequence, QUndoCommand, QUndoStack
from PySide6.QtWidgets import QHBoxLayout, QLabel, QListWidget, QListWidgetItem, QPushButton, QVBoxLayout, QWidget

from app.window.graph_commands import RejectClosure

Closure = tuple[int, int, int, bool]  # edge index, from node, to node, rejected


def closure_text(closure: Closure) -> str:
    index, a, b, rejected = closure
    return f"closure {index}: node {a} ↔ {b}" + ("  (rejected)" if rejected else "")


class ClosureCommand(QUndoCommand):
    def __init__(self, panel: ClosurePanel, edge_index: int, rejected: bool) -> None:
        super().__init__(f"{'Reject' if rejected else 'Restore'} loop closure {edge_index}")
        self._panel, self._index, self._rejected = panel, edge_index, rejected

    def redo(self) -> None:
        self._panel.command.emit(RejectClosure(self._index, self._rejected))

    def undo(self) -> None:
        self._panel.command.emit(RejectClosure(self._index, not self._rejected))


class ClosurePanel(QWidget):
    command = Signal(object)  # RejectClosure, for the worker
    selected = Signal(int)  # the edge index selected here (-1: none), for the map to highlight

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.undo_stack = QUndoStack(self)
        self.list = QListWidget()
        self.list.setFocusPolicy(Qt.FocusPolicy.ClickFocus)  # arrow keys stay with teleop
        self.list.currentItemChanged.connect(self._current_changed)
        self.reject_button = QPushButton("Reject")
        self.reject_button.setToolTip("Drop the selected loop closure from the graph and re-optimise")
        self.reject_button.clicked.connect(lambda: self.set_rejected(True))
        self.restore_button = QPushButton("Restore")
        self.restore_button.clicked.connect(lambda: self.set_rejected(False))
        self.hint = QLabel("Select a closure here or click it on the map. Ctrl+Z undoes.")
        self.hint.setWordWrap(True)
        self._closures: list[Closure] = []
        buttons = QHBoxLayout()
        for button in (self.reject_button, self.restore_button):
            button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
            buttons.addWidget(button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.list, 1)
        layout.addLayout(buttons)
        layout.addWidget(self.hint)
        self._update_buttons()

    def undo_actions(self, parent: QWidget) -> tuple[QAction, QAction]:
        undo = self.undo_stack.createUndoAction(parent, "&Undo")
        undo.setShortcut(QKeySequence.StandardKey.Undo)
        redo = self.undo_stack.createRedoAction(parent, "&Redo")
        redo.setShortcut(QKeySequence.StandardKey.Redo)
        return undo, redo

    def show_closures(self, closures: list[Closure]) -> None:
        if closures == self._closures:
            return
        keep = self.current_index()
        self._closures = closures
        self.list.blockSignals(True)
        self.list.clear()
        for closure in closures:
            item = QListWidgetItem(closure_text(closure))
            item.setData(Qt.ItemDataRole.UserRole, closure[0])
            if closure[3]:
                item.setForeground(Qt.GlobalColor.gray)
            self.list.addItem(item)
        self.list.blockSignals(False)
        self.select(keep)

    def current_index(self) -> int:
        item = self.list.currentItem()
        return -1 if item is None else int(item.data(Qt.ItemDataRole.UserRole))

    def select(self, edge_index: int) -> None:
        for row in range(self.list.count()):
            if int(self.list.item(row).data(Qt.ItemDataRole.UserRole)) == edge_index:
                self.list.setCurrentRow(row)
                return
        self.list.setCurrentRow(-1)
        self._update_buttons()

    def set_rejected(self, rejected: bool) -> None:
        """Reject (or restore) the selected closure: an undoable command sent to the worker."""
        index = self.current_index()
        if index < 0 or self._is_rejected(index) == rejected:
            return
        self.undo_stack.push(ClosureCommand(self, index, rejected))

    def reset(self) -> None:
        """A new session or backend: the old graph's commands mean nothing any more."""
        self.undo_stack.clear()
        self.show_closures([])

    def _is_rejected(self, edge_index: int) -> bool:
        return any(c[3] for c in self._closures if c[0] == edge_index)

    def _current_changed(self, *_: object) -> None:
        self._update_buttons()
        self.selected.emit(self.current_index())

    def _update_buttons(self) -> None:
        index = self.current_index()
        self.reject_button.setEnabled(index >= 0 and not self._is_rejected(index))
        self.restore_button.setEnabled(index >= 0 and self._is_rejected(index))
