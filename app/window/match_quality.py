"""The match-quality indicator: how well the last scan matched, and a warning when it is degenerate.

A scan-matching backend reports a match score (0..1) and a degeneracy
(0 well constrained .. 1 some direction unconstrained: a corridor seen through
57 degrees constrains nothing along it). The label shows both and turns to a
warning colour with the reason when the backend flags the match degenerate,
so the operator sees why the map drifts. Also the pose graph's last
optimisation (chi-square before and after). Text only changes a few times a
second, except that a change of state (good, degenerate, unmatched) shows at once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from PySide6.QtWidgets import QLabel, QWidget

from core.backend_view import EDGE_LOOP, EDGE_REJECTED, BackendView

DEGENERATE_TEXT = "degenerate scan: the map may drift along the corridor"
UNMATCHED_TEXT = "scan not matched: too few returns or no map yet"
STYLES = {
    "good": "color: white; background: #2e7d4a; padding: 1px 6px; border-radius: 3px;",
    "degenerate": "color: black; background: #ffb000; padding: 1px 6px; border-radius: 3px; font-weight: bold;",
    "unmatched": "color: white; background: #8a5a00; padding: 1px 6px; border-radius: 3px;",
}
REFRESH_S = 0.2


def quality_state(view: BackendView) -> str:
    if not view.matched:
        return "unmatched"
    return "degenerate" if view.degenerate else "good"


def _number(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.2f}"


def quality_text(view: BackendView) -> str:
    numbers = f"match {_number(view.match_score)} · degeneracy {_number(view.degeneracy)}"
    state = quality_state(view)
    if state == "degenerate":
        return f"⚠ {DEGENERATE_TEXT} ({numbers})"
    if state == "unmatched":
        return f"{UNMATCHED_TEXT}"
    extra = f" · N_eff {view.neff:.0f}" if view.backend == "rbpf" and math.isfinite(view.neff) else ""
    return f"{view.backend}: {numbers}{extra}"


def graph_text(view: BackendView) -> str:
    """Nodes, closures and the last optimisation's chi-square, before -> after."""
    nodes = 0 if view.graph_nodes is None else len(view.graph_nodes)
    kinds = np.zeros(0, dtype=np.uint8) if view.graph_edge_kinds is None else np.asarray(view.graph_edge_kinds)
    loops, rejected = int(np.sum(kinds == EDGE_LOOP)), int(np.sum(kinds == EDGE_REJECTED))
    closures = f"{loops} loop{'' if loops == 1 else 's'}" + (f" ({rejected} rejected)" if rejected else "")
    if math.isfinite(view.residual_before) and math.isfinite(view.residual_after):
        residual = f"χ² {view.residual_before:.4g} → {view.residual_after:.4g}"
    else:
        residual = "not optimised yet"
    return f"graph: {nodes} nodes, {closures}, {residual}"


class QualityLabel(QLabel):
    """Hidden for the EKF (no scan matching); otherwise the match quality in a coloured box."""

    def __init__(self, parent: QWidget | None = None, clock: Callable[[], float] = time.perf_counter) -> None:
        super().__init__(parent)
        self._clock = clock
        self._state = ""
        self._shown_at = -math.inf
        self.hide()

    @property
    def state(self) -> str:
        """"" (hidden), "good", "degenerate" or "unmatched"."""
        return self._state

    def show_view(self, view: BackendView | None) -> None:
        if view is None:
            if self._state:
                self._state = ""
                self.hide()
            return
        state = quality_state(view)
        now = self._clock()
        if state == self._state and now - self._shown_at < REFRESH_S:
            return
        self._shown_at = now
        self.setText(quality_text(view))
        self.setToolTip(quality_text(view) + ("\nThe scan constrains no translation along some direction "
                                              "(a long corridor or a bare wall): trust the map less here."
                                              if state == "degenerate" else ""))
        if state != self._state:
            self.setStyleSheet(STYLES[state])
            self._state = state
            self.show()


class GraphLabel(QLabel):
    """The pose graph's size and last residual; hidden for the other backends."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.hide()

    def show_view(self, view: BackendView | None) -> None:
        if view is None or view.backend != "graph":
            self.hide()
            return
        text = graph_text(view)
        if text != self.text():
            self.setText(text)
        self.show()
