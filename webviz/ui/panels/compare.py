"""The Compare tab: the methods ticked, planned on the same waypoints, space and limits."""

from __future__ import annotations

from ...laws import METHODS
from .. import model


class ComparePanel:
    def __init__(self, gui, session, tab):
        with tab:
            gui.add_markdown(
                "Compare methods on the current waypoints, space and limits; "
                "their tool paths are drawn in the scene."
            )
            self.boxes = {}
            for m in METHODS:
                box = gui.add_checkbox(f"compare {m}", False)
                box.on_update(lambda _: session.quiet or session.request_replan())
                self.boxes[m] = box
            self.table = gui.add_html(model.compare_table([]))

    def methods(self) -> list[str]:
        return [m for m, box in self.boxes.items() if box.value]

    def show(self, rows) -> None:
        self.table.content = model.compare_table(rows)
