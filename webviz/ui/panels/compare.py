"""The Compare tab: the methods ticked, planned on the same waypoints, space and limits; their
velocity and acceleration overlaid (``webviz.ui.profiles``) and a table of their metrics."""

from __future__ import annotations

import html
import time

import numpy as np
import viser.uplot as uplot

from ...laws import METHODS
from .. import model, profiles

COLOURS_NOTE = (
    "In the scene: **orange**, the current plan's tool path; **red**, where it breaks a "
    "limit; the **yellow dot**, now. Each compared path has its row's colour, named at its end."
)
SHOW_PROGRESS_AFTER = 0.2  # s into a compare before "computing k of n…" shows (no flicker)


class ComparePanel:
    def __init__(self, gui, session, tab):
        self.session = session
        self.rows: list = []  # the rows shown
        self._html = model.compare_table([])
        self._started = None  # when the compare under way began (see progress)
        with tab:
            gui.add_markdown(
                "Compare methods on the current waypoints, space and limits; "
                "their tool paths are drawn in the scene."
            )
            self.colours = gui.add_markdown(COLOURS_NOTE)
            self.boxes = {}
            for m in METHODS:
                box = gui.add_checkbox(f"compare {m}", False)
                box.on_update(lambda _: session.quiet or session.request_replan())
                self.boxes[m] = box
            self.profile = gui.add_dropdown(
                "Profile of",
                (profiles.TOOL_SPEED,),
                initial_value=profiles.TOOL_SPEED,
                visible=False,
            )
            self.profile.on_update(lambda _: session.quiet or self.redraw())
            self.charts = {
                q: gui.add_uplot(
                    data=(np.zeros(2), np.zeros(2)),
                    series=(uplot.Series(label="t (s)"), uplot.Series(label="-")),
                    title=model.TITLES[q],
                    scales={"x": {"time": False}},
                    legend={"live": False},
                    aspect=1.4,
                    visible=False,
                )
                for q in profiles.QUANTITIES
            }
            self.table = gui.add_html(self._html)

    def methods(self) -> list[str]:
        return [m for m, box in self.boxes.items() if box.value]

    def show(self, rows) -> None:
        """New rows: the table, the profile choices, the overlay charts."""
        self.rows = list(rows)
        self._started = None
        self._html = model.compare_table(self.rows)
        self.table.content = self._html
        first = next((r.outcome.traj for r in self.rows if r.outcome is not None), None)
        if first is not None:
            options = profiles.choices(first)
            if tuple(self.profile.options) != options:
                keep = self.profile.value
                with self.session.silently():
                    self.profile.options = options
                    self.profile.value = keep if keep in options else profiles.TOOL_SPEED
        self.draw_profiles(self.rows)

    def redraw(self) -> None:
        """Another profile chosen: redraw from the stored rows (no planning)."""
        s = self.session
        with s.lock:
            with s.target.atomic():
                self.draw_profiles(s.state.compared)

    def draw_profiles(self, rows) -> None:
        p = profiles.profiles(rows, self.profile.value)
        self.profile.visible = p is not None
        for q, chart in self.charts.items():
            if p is None:
                chart.visible = False
                continue
            data = p.data(q)
            series = (uplot.Series(label="t (s)"),) + tuple(
                uplot.Series(label=m, stroke=c, width=2) for m, c in zip(p.methods, p.colors)
            )
            axes = (
                {"label": "t (s)"},
                {"label": p.units[q], "size": profiles.axis_size(data[1:])},
            )
            if chart.series != series:
                chart.series = series
            if chart.axes != axes:
                chart.axes = axes
            chart.title = p.titles[q]
            chart.data = data
            chart.visible = True

    def progress(self, k: int, n: int) -> None:
        """Method k of n is being planned: after SHOW_PROGRESS_AFTER s, a line over the
        table (whose rows are from before the edit) says so."""
        now = time.monotonic()
        if self._started is None:
            self._started = now
        if now - self._started < SHOW_PROGRESS_AFTER:
            return
        self.table.content = progress_html(self._html, k, n)

    def mark_stale(self, reason: str) -> None:
        """No plan for the current settings: the rows (and paths) are the last good ones."""
        if self.methods():
            self.table.content = (
                f'<p style="font-size:0.8em;color:{model.BAD};margin:0 0 0.3em">⚠ Not the '
                f"current settings ({html.escape(reason)}): the rows and paths below are the "
                f'last good plan\'s.</p><div style="opacity:0.5">{self._html}</div>'
            )

    def done(self) -> None:
        """The compare under way was abandoned (a newer request supersedes it)."""
        self._started = None
        self.table.content = self._html


def progress_html(table: str, k: int, n: int) -> str:
    """The table's HTML under a "computing k of n…" line, its stale rows dimmed."""
    return (
        f'<p style="font-size:0.8em;margin:0 0 0.3em"><b>computing {k} of {n}…</b></p>'
        f'<div style="opacity:0.5">{table}</div>'
    )
