"""The Limits tab (beside the plots): each axis's peak against its limit, every violation,
what binds."""

from __future__ import annotations

from .. import model


class LimitsPanel:
    def __init__(self, gui, session):
        self.stale = gui.add_html("")
        self.table = gui.add_html("")
        self.violations = gui.add_html("")
        self.limiting = gui.add_markdown("")

    def show(self, outcome, stale: str = "") -> None:
        from .plots import stale_note

        self.stale.content = stale_note(outcome, stale)
        self.table.content = model.limits_table(outcome)
        self.violations.content = model.violations_text(outcome)
        self.limiting.content = model.limiting_text(outcome)
