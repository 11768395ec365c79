"""The Waypoints tab: click to add, the list with reachability, the selected waypoint typed in
(mm, or degrees for joint waypoints), reorder / delete, undo / redo (also Ctrl+Z and
Ctrl+Shift+Z), files."""

from __future__ import annotations

import viser

from ..state import EDITS, View

TITLE = "Waypoints"  # the tab's label


class WaypointsPanel:
    def __init__(self, gui, session, tab):
        self.gui, self.session = gui, session
        with tab:
            gui.add_markdown(
                "Click in the scene to add a waypoint on the horizontal plane "
                "at the height below (the tool holds the orientation it has "
                "now). Click a waypoint's ball to select it; drag the selected "
                "waypoint's arrows to move it, or type its values below and press "
                "*Set waypoint*."
            )
            self.click = gui.add_checkbox("Add by clicking", True)
            self.plane = gui.add_slider("Click plane height (m)", 0.0, 1.5, 0.005, 0.25)
            self.list = gui.add_markdown("")
            self.pick = gui.add_dropdown("Selected", ("1",), initial_value="1")
            self.folder = gui.add_folder("Selected waypoint")
            row = gui.add_button_group("Edit", EDITS)
            row.on_click(lambda e: session.edit_waypoints(e.target.value))
            self.undo = gui.add_button(
                "Undo", icon=viser.Icon.ARROW_BACK_UP, disabled=True, hint="Ctrl+Z"
            )
            self.redo = gui.add_button(
                "Redo", icon=viser.Icon.ARROW_FORWARD_UP, disabled=True, hint="Ctrl+Shift+Z"
            )
            self.undo.on_click(lambda _: session.undo())
            self.redo.on_click(lambda _: session.redo())
            self.upload = gui.add_upload_button(
                "Upload waypoints (.yml/.json/.csv)", icon=viser.Icon.UPLOAD
            )
            self.upload.on_upload(
                lambda e: session.upload(e.target.value.name, e.target.value.content)
            )
            self.save = gui.add_button("Download waypoints (.yml)", icon=viser.Icon.DOWNLOAD)
            self.save.on_click(lambda _: session.save_waypoints())
        self.pick.on_update(lambda _: session.quiet or session.select(self.pick.value))
        # the command palette's hotkeys (Cmd on a Mac). Always on: a command enabled only
        # when there is something to undo would miss a key pressed before the page heard so
        self.undo_key = gui.add_command("Undo waypoint edit", hotkey="Z", modifier="cmd/ctrl")
        self.redo_key = gui.add_command("Redo waypoint edit", hotkey="Z", modifier="cmd/ctrl+shift")
        self.undo_key.on_trigger(lambda _: session.undo())
        self.redo_key.on_trigger(lambda _: session.redo())
        self.fields: list = []
        self.set = None

    def set_height(self, z: float) -> None:
        self.plane.value = float(min(max(round(z, 3), self.plane.min), self.plane.max))

    def show(self, view: View) -> None:
        """The list, the picker, the entry and the undo buttons."""
        head = "| # | " + " | ".join(view.columns) + " | |"
        rows = [head, "|---" * (len(view.columns) + 2) + "|"]
        for i, (values, note) in enumerate(zip(view.rows, view.notes)):
            cells = " | ".join(f"{v + 0.0:.{view.decimals}f}" for v in values)
            rows.append(f"| {i + 1} | {cells} | {'✗ ' + note if note else '✓'} |")
        if not view.rows:
            rows.append("| | no waypoints: click in the scene |" + " |" * len(view.columns))
        self.list.content = "\n".join(rows)
        options = tuple(str(i + 1) for i in range(len(view.rows))) or ("-",)
        self.pick.options = options
        self.pick.value = options[min(view.selected, len(options) - 1)]
        self.show_entry(view.fields, view.texts)
        self.undo.disabled = not view.can_undo
        self.redo.disabled = not view.can_redo

    def show_entry(self, fields, texts) -> None:
        """The selected waypoint's values in the entry (its fields rebuilt when their labels
        change: another kind of waypoints, another robot)."""
        if tuple(f.label for f in self.fields) != tuple(fields):
            for f in self.fields:
                f.remove()
            if self.set is not None:
                self.set.remove()
            with self.folder:
                self.fields = [self.gui.add_text(label, "") for label in fields]
                self.set = self.gui.add_button("Set waypoint", icon=viser.Icon.CHECK)
            self.set.on_click(lambda _: self.session.enter_waypoint())
        for f, text in zip(self.fields, texts):
            f.value = text
            f.disabled = not any(texts)
        self.set.disabled = not any(texts)

    def entry_texts(self) -> list[str]:
        return [f.value for f in self.fields]
