"""Choosing the SLAM backend: a toolbar combo box and a SLAM menu, both mirrors of `frontend.backend`.

The parameter panel owns the value; these controls only edit it through the
panel (so the worker hears of it like any other parameter) and follow it when
it changes elsewhere (Load, Defaults, the panel's own combo box). The choices
come from the parameter metadata, so a backend added in `core.params` appears
here without a change.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Qt
from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import QComboBox, QLabel, QMenu, QToolBar, QWidget

from app.window.param_panel import ParamPanel
from core.params import FrontendParams, SlamParams, field_specs

BACKEND_FIELD = "frontend.backend"
BACKEND_LABELS = {"ekf": "EKF (spike + line landmarks)", "hector": "Hector (scan matching)",
                  "rbpf": "RBPF (particle filter, GMapping-style)", "graph": "Pose graph (loop closure)"}


def backend_options() -> tuple[str, ...]:
    spec = next(f for f in field_specs(FrontendParams) if f.name == "backend")
    return tuple(str(o) for o in spec.metadata["options"])


def backend_label(name: str) -> str:
    return BACKEND_LABELS.get(name, name)


class BackendChoice(QObject):
    """The combo box (for a toolbar) and the menu; both follow and edit the panel's parameters."""

    def __init__(self, panel: ParamPanel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._panel = panel
        self.combo = QComboBox()
        self.combo.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # arrow keys stay with teleop
        self.combo.setToolTip("SLAM backend; on a replay, switching re-runs the session from its start")
        self.menu = QMenu("S&LAM")
        self._group = QActionGroup(self)
        self._group.setExclusive(True)
        self.actions: dict[str, QAction] = {}
        for name in backend_options():
            self.combo.addItem(backend_label(name), name)
            action = QAction(backend_label(name), self)
            action.setCheckable(True)
            action.triggered.connect(lambda _=False, n=name: self.choose(n))
            self._group.addAction(action)
            self.menu.addAction(action)
            self.actions[name] = action
        for i, name in enumerate(backend_options()[:9]):
            self.actions[name].setShortcut(f"Ctrl+{i + 1}")
        self.combo.activated.connect(lambda i: self.choose(str(self.combo.itemData(i))))
        panel.params_changed.connect(self._follow)
        self._follow(panel.params)

    @property
    def current(self) -> str:
        return self._panel.params.frontend.backend

    def choose(self, name: str) -> None:
        """The operator's choice: an edit of `frontend.backend` through the panel (validated there)."""
        if name != self.current:
            self._panel.set_value(BACKEND_FIELD, name)
        self._follow(self._panel.params)  # a refused value puts the controls back

    def _follow(self, params: SlamParams) -> None:
        name = params.frontend.backend
        index = self.combo.findData(name)
        if index >= 0 and index != self.combo.currentIndex():
            self.combo.setCurrentIndex(index)
        if name in self.actions and not self.actions[name].isChecked():
            self.actions[name].setChecked(True)

    def add_to(self, toolbar: QToolBar) -> None:
        toolbar.addSeparator()
        toolbar.addWidget(QLabel(" Backend "))
        toolbar.addWidget(self.combo)


def backend_changed(old: SlamParams, new: SlamParams) -> bool:
    return old.frontend.backend != new.frontend.backend
