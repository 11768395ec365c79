"""The plots, beside the 3D view: position, velocity, acceleration and jerk of every planned
axis against time, with the playback's time cursor; and the Limits tab beside them.

They live in a panel of their own docked on the right, so all four stay on screen while the
controls (the main panel, docked left) are used. The time cursor costs one number per frame:
the server writes the playback time into one small element and the page's script
(``webviz/ui/lab.js``) moves every chart's cursor there; the plots' data are sent only when
the plan changes.
"""

from __future__ import annotations

import html

import numpy as np
import viser

from .. import model
from ..profiles import axis_size
from .limits import LimitsPanel

WIDTH = 430  # px: four plots and the controls fit beside a 3D view at 1400 x 900
HEIGHT = 112  # px per chart (its title and legend come on top)
GREY = "#b0b0b0"


class PlotsPanel:
    def __init__(self, gui, session):
        self.plots = {}
        self._last: tuple | None = None  # (outcome, stale reason) shown
        self._clock_t: float | None = None
        self.panel = gui.add_panel()
        with self.panel.add_tab("Plots", viser.Icon.CHART_DOTS):
            self.note = gui.add_html("")
            gui.add_html(
                '<div style="font-size:0.75em;color:#666">Dashed: limits (the joint range on '
                f'the position plot). <span style="color:{model.BAD}">Red band</span>: a limit '
                "is broken (see Limits). The cursor: the playback time.</div>"
            )
            self.clock = gui.add_html(_clock(0.0))
            for q in model.QUANTITIES:
                self.plots[q] = gui.add_uplot(
                    data=(np.zeros(2), np.zeros(2)),
                    series=({"label": "t (s)"}, {"label": "-"}),
                    title=model.TITLES[q],
                    scales={"x": {"time": False}, "bad": {"range": (0.0, 1.0)}},
                    axes=_axes(62),
                    legend={"live": True},
                    height=HEIGHT,
                )
            self.readout = gui.add_markdown("")
        with self.panel.add_tab("Limits", viser.Icon.ALERT_TRIANGLE):
            self.limits = LimitsPanel(gui, session)
        self.panel.dock_right()
        self.panel.set_width(WIDTH)

    def show(self, outcome, stale: str = "") -> None:
        """Draw ``outcome``'s plots; with ``stale`` (why the settings on screen have no plan),
        greyed under a note that they are the last good plan's."""
        if self._last is not None and self._last[0] is outcome and self._last[1] == stale:
            return
        fresh = self._last is None or self._last[0] is not outcome
        self._last = (outcome, stale)
        traj = outcome.traj
        for q, handle in self.plots.items():
            handle.series = self._series(outcome.series[q], grey=bool(stale))
            if fresh:
                data = outcome.plots[q]
                axes = _axes(axis_size(data[1:], most=170))  # the widest tick label fits, with "-"
                if handle.axes != axes:
                    handle.axes = axes
                handle.data = data
            unit = model.units(traj.space, q, traj.arm)
            handle.title = f"{model.TITLES[q]} ({unit})" + (" · last good plan" if stale else "")
        self.note.content = stale_note(outcome, stale)
        self.limits.show(outcome, stale)

    def time(self, t: float) -> None:
        """Move the time cursor (only when it moved by a displayable amount)."""
        t = round(float(t), 4)
        if t != self._clock_t:
            self._clock_t = t
            self.clock.content = _clock(t)

    @staticmethod
    def _series(specs, grey: bool = False) -> tuple:
        out = [{"label": "t (s)"}]
        for spec in specs:
            s = {"label": spec["label"], "stroke": spec["stroke"], "width": spec["width"]}
            s["points"] = {"show": False}
            for key in ("dash", "scale", "fill", "fillTo"):
                if key in spec:
                    s[key] = spec[key]
            if grey and "fill" not in spec:
                s["stroke"] = GREY
            out.append(s)
        return tuple(out)


def _axes(y_size: int) -> tuple:
    """The time axis (its ticks, values and label stacked in 22 + 13 px without overlap: short
    ticks, a small gap), and a y axis ``y_size`` px wide."""
    return (
        {
            "label": "t (s)",
            "size": 22,
            "ticks": {"size": 4},
            "gap": 2,
            "labelSize": 13,
            "labelGap": 1,
            "labelFont": "bold 11px sans-serif",
            "font": "11px sans-serif",
        },
        {"size": y_size, "space": 18, "font": "11px sans-serif"},
    )


def _clock(t: float) -> str:
    return f'<div data-webviz-time="{t:.4f}" style="display:none"></div>'


def stale_note(outcome, stale: str) -> str:
    """HTML: nothing for the current plan; else a red note naming the last good plan shown and
    why there is no current one."""
    if not stale:
        return ""
    traj = outcome.traj
    return (
        f'<div style="color:{model.BAD};font-size:0.85em;padding:0.2em 0">⚠ Not the current '
        f"settings: {html.escape(stale)}<br>Shown greyed: the last good plan ({traj.method}, "
        f"{traj.space} space, {traj.duration:.3f} s).</div>"
    )
