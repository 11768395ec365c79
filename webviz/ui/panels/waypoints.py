"""The Waypoints tab: click to add, the list with reachability, reorder / delete, files."""

from __future__ import annotations

import viser

from ..state import EDITS


class WaypointsPanel:
    def __init__(self, gui, session, tab):
        with tab:
            gui.add_markdown(
                "Click in the scene to add a waypoint on the horizontal plane "
                "at the height below (the tool holds the orientation it has "
                "now); drag a waypoint's arrows to move it."
            )
            self.click = gui.add_checkbox("Add by clicking", True)
            self.plane = gui.add_slider("Click plane height (m)", 0.0, 1.5, 0.005, 0.25)
            self.list = gui.add_markdown("")
            self.pick = gui.add_dropdown("Selected", ("1",), initial_value="1")
            row = gui.add_button_group("Edit", EDITS)
            row.on_click(lambda e: session.edit_waypoints(e.target.value))
            self.upload = gui.add_upload_button(
                "Upload waypoints (.yml/.json/.csv)", icon=viser.Icon.UPLOAD
            )
            self.upload.on_upload(
                lambda e: session.upload(e.target.value.name, e.target.value.content)
            )
            self.save = gui.add_button("Download waypoints (.yml)", icon=viser.Icon.DOWNLOAD)
            self.save.on_click(lambda _: session.save_waypoints())
        self.pick.on_update(lambda _: session.quiet or session.select(self.pick.value))

    def set_height(self, z: float) -> None:
        self.plane.value = float(min(max(round(z, 3), self.plane.min), self.plane.max))

    def show(self, points, flags, selected: int) -> None:
        rows = ["| # | x (m) | y (m) | z (m) | |", "|---|---|---|---|---|"]
        for i, (p, ok) in enumerate(zip(points, flags)):
            rows.append(
                f"| {i + 1} | {p[0]:.3f} | {p[1]:.3f} | {p[2]:.3f} | "
                f"{'✓' if ok else '✗ unreachable'} |"
            )
        if not points:
            rows.append("| | no waypoints: click in the scene | | | |")
        self.list.content = "\n".join(rows)
        options = tuple(str(i + 1) for i in range(len(points))) or ("-",)
        self.pick.options = options
        self.pick.value = options[min(selected, len(options) - 1)]
