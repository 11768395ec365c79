"""The Limits tab: each axis's peak against its limit, every violation, what binds."""

from __future__ import annotations

from .. import model


class LimitsPanel:
    def __init__(self, gui, session, tab):
        with tab:
            self.table = gui.add_html("")
            self.violations = gui.add_html("")
            self.limiting = gui.add_markdown("")

    def show(self, outcome) -> None:
        self.table.content = model.limits_table(outcome)
        self.violations.content = model.violations_text(outcome)
        self.limiting.content = model.limiting_text(outcome)
