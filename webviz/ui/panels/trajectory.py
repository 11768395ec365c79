"""The Trajectory tab: method, space, waypoint mode, timing, limits, tool pitch, playback,
export."""

from __future__ import annotations

import math

import viser

from ...errors import WebvizError
from ...laws import LAWS, METHODS
from .. import model

EXPORTS = {  # the export choices -> their file names
    "CSV + JSON sidecar": ("trajectory.csv", "trajectory.json"),
    "ROS 2 JointTrajectory (.yaml)": ("trajectory.yaml",),
    "NumPy (.npz)": ("trajectory.npz",),
    "Replay, one HTML file": ("replay.html",),
}
START = ("the Arm tab's pose", "the ready pose", "move from the Arm tab's pose")
LIMITS = (1e-6, 1e9)  # what plan() accepts, SI


def shown(value: float) -> str:
    """How a limit is written in its box: 6 significant digits (the value used stays the
    exact one behind it until the box is edited: see TrajectoryPanel.limits)."""
    return f"{value:.6g}"


def parse_number(text: str, name: str, lo: float, hi: float) -> float:
    """A number typed into a box (any Python float syntax: 2e2, 1e-3, 0.5), within [lo, hi];
    else a WebvizError naming the box, the text and the range."""
    text = str(text).strip()
    try:
        value = float(text.replace("\u2212", "-"))  # (the typographic minus too)
    except ValueError:
        raise WebvizError(f"{name} = {text!r} is not a number") from None
    if not math.isfinite(value) or not lo <= value <= hi:
        raise WebvizError(f"{name} = {text} must be within {lo:g} .. {hi:g}")
    return value


class TrajectoryPanel:
    def __init__(self, gui, session, tab):
        self.session = session
        lim = session.state.limits["joint"]
        arm = session.state.arm
        with tab:
            self.method = gui.add_dropdown(
                "Method", METHODS, initial_value="quintic", hint="every method of webviz.METHODS"
            )
            self.space = gui.add_dropdown(
                "Space",
                ("joint", "task"),
                initial_value="joint",
                hint="interpolate joint values, or the tool",
            )
            self.via = gui.add_dropdown("At waypoints", ("stop", "pass"), initial_value="stop")
            self.fastest = gui.add_checkbox("As fast as limits allow", True)
            self.duration = gui.add_text(
                "Duration (s)", "2", disabled=True, hint="seconds, 0.01 .. 600 (2e2 is 200)"
            )
            self.samples = gui.add_slider("Samples", 10, 5000, 10, 400)
            self.vel = gui.add_text("vmax", "1", hint="a number: 90, 1.5, 2e2")
            self.acc = gui.add_text("amax", "1", hint="a number: 90, 1.5, 2e2")
            self.jerk = gui.add_text("jmax", "1", hint="a number: 90, 1.5, 2e2")
            self.start = gui.add_dropdown(
                "Start pose",
                START,
                initial_value=START[0],
                hint="the arm configuration plans start from (its IK branch, its tool's "
                "orientation); 'move from' also makes the motion start there",
            )
            self.auto_pitch = gui.add_checkbox("Tool pitch: automatic", True)
            self.pitch = gui.add_slider("Tool pitch (deg)", -180.0, 180.0, 0.1, 0.0, disabled=True)
            self.via_note = gui.add_markdown("")
            self.options = self._option_widgets(gui)
            with gui.add_folder("Playback"):
                self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
                self.time = gui.add_slider("Time (s)", 0.0, 1.0, 0.001, 0.0)
                self.speed = gui.add_slider("Speed", 0.1, 2.0, 0.1, 1.0)
                self.loop = gui.add_checkbox("Loop", True)
                self.readout = gui.add_markdown("")
            self.export_format = gui.add_dropdown(
                "Export as",
                tuple(EXPORTS),
                initial_value=next(iter(EXPORTS)),
                hint="the same files as webviz plan --out writes (and webviz replay)",
            )
            self.export = gui.add_button("Download", icon=viser.Icon.DOWNLOAD)
        self._shown = self.method.value  # the method whose option values the widgets hold
        self._values = {}  # (method, option) -> the value last used with that method
        self._si = {}  # limit -> (the text shown, its SI value): shown values stay exact
        self._pitch = None  # (the slider value shown, the exact pitch in rad) in use
        self._duration = None  # the last good duration typed (s)
        self.set_limits("joint", lim, arm)
        self.set_arm(arm)
        self._show_options()
        self.method.on_update(lambda _: (self._show_options(), session.changed()))
        for w in (
            self.via,
            self.samples,
            self.vel,
            self.acc,
            self.jerk,
            self.duration,
            self.pitch,
            self.start,
            *self.options.values(),
        ):
            w.on_update(lambda _: session.changed())
        self.space.on_update(lambda _: session.on_space())
        self.fastest.on_update(lambda _: self._toggle(self.duration, self.fastest))
        self.auto_pitch.on_update(lambda _: self._auto_pitch())
        self.play.on_click(lambda _: session.toggle_play())
        self.time.on_update(lambda _: session.quiet or session.seek(self.time.value))
        self.export.on_click(lambda _: session.export())

    @staticmethod
    def _option_widgets(gui) -> dict:
        """One widget per option of any law (the registry's), shown for the laws that take it."""
        out = {}
        for law in LAWS.values():
            for o in law.options:
                if o.name in out:
                    continue
                owners = ", ".join(m for m, other in LAWS.items() if other.option(o.name))
                hint = f"{o.help} ({owners})"
                if o.choices:
                    out[o.name] = gui.add_dropdown(
                        o.name, o.choices, initial_value=o.default, hint=hint
                    )
                else:
                    out[o.name] = gui.add_number(
                        o.name, o.default, min=o.minimum, max=o.maximum, step=1, hint=hint
                    )
        return out

    def _show_options(self) -> None:
        """The widgets of the method's own options, each at the value last used with this
        method (else its default) and within its range; the others hidden."""
        for name, w in self.options.items():
            if LAWS[self._shown].option(name) is not None:
                self._values[(self._shown, name)] = w.value
        self._shown = method = self.method.value
        law = LAWS[method]
        with self.session.silently():
            for name, w in self.options.items():
                o = law.option(name)
                w.visible = o is not None
                if o is None:
                    continue
                if not o.choices:
                    w.min, w.max = o.minimum, o.maximum
                w.value = self._values.get((method, name), o.default)

    def _toggle(self, widget, auto) -> None:
        widget.disabled = auto.value
        self.session.changed()

    def _auto_pitch(self) -> None:
        """Unticking keeps the pitch in use (the last plan's, exactly), not 0."""
        st = self.session.state
        if not self.auto_pitch.value and st.outcome is not None:
            pitch = st.outcome.traj.options.get("pitch")
            if pitch is not None:
                with self.session.silently():
                    self.pitch.value = round(math.degrees(pitch), 1)
                self._pitch = (self.pitch.value, float(pitch))
        self._toggle(self.pitch, self.auto_pitch)

    def set_arm(self, arm) -> None:
        """The pitch controls belong to the seed family's arms only."""
        family = arm.family is not None
        self.auto_pitch.visible = family
        self.pitch.visible = family

    def _limit_boxes(self):
        return (self.vel, "vel"), (self.acc, "acc"), (self.jerk, "jerk")

    def set_limits(self, space: str, lim: dict, arm) -> None:
        """Show the SI limits ``lim`` of ``space`` in display units (kept exact: see limits)."""
        k = model.display_scale(space)
        for w, q in self._limit_boxes():
            w.label = f"{q[0]}max ({model.units(space, q, arm)})"
            text = shown(lim[q] * k)
            self._si[q] = (text, float(lim[q]))
            w.value = text

    def limits(self, space: str) -> dict:
        """The boxes' limits, SI. A box still showing what set_limits wrote gives back the
        exact SI value (10 rad/s² stays 10, not 10.00000357 from degrees); a box holding
        anything but a number within 1e-6 .. 1e9 is refused: WebvizError, and the box shows
        its last good value again."""
        k = model.display_scale(space)
        out = {}
        for w, q in self._limit_boxes():
            text, si = self._si.get(q, (None, None))
            if str(w.value).strip() == text:
                out[q] = si
                continue
            try:
                value = parse_number(w.value, w.label, LIMITS[0] * k, LIMITS[1] * k)
            except WebvizError:
                if text is not None:
                    with self.session.silently():
                        w.value = text
                raise
            self._si[q] = (shown(value), value / k)
            with self.session.silently():
                w.value = shown(value)
            out[q] = value / k
        return out

    def _checked(self, widget, name: str, lo: float, hi: float, fallback: float) -> float:
        """A number widget's value, refused outside [lo, hi] (typed past its slider or box):
        the widget is set back to ``fallback`` and a WebvizError says why."""
        value = float(widget.value)
        if math.isfinite(value) and lo <= value <= hi:
            return value
        with self.session.silently():
            widget.value = fallback
        raise WebvizError(f"{name} = {value:g} must be within {lo:g} .. {hi:g}")

    def settings(self, arm) -> model.Settings:
        """The panel (display units) as SI settings."""
        space = self.space.value
        lim = self.limits(space)
        pitch = None
        if arm.family is not None and not self.auto_pitch.value:
            deg = self._checked(self.pitch, "Tool pitch (deg)", -180.0, 180.0, 0.0)
            exact = self._pitch
            pitch = exact[1] if exact is not None and exact[0] == deg else math.radians(deg)
        samples = self._checked(self.samples, "Samples", 10, 5000, 400)
        duration = self._duration if self._duration is not None else 2.0
        if not self.fastest.value:
            try:
                duration = parse_number(self.duration.value, "Duration (s)", 0.01, 600.0)
            except WebvizError:
                with self.session.silently():
                    self.duration.value = shown(duration)
                raise
            self._duration = duration
        return model.Settings(
            method=self.method.value,
            space=space,
            via=self.via.value,
            fastest=self.fastest.value,
            duration=duration,
            samples=int(round(samples)),
            vel=float(lim["vel"]),
            acc=float(lim["acc"]),
            jerk=float(lim["jerk"]),
            pitch=pitch,
            options=tuple((name, w.value) for name, w in self.options.items()),
            start=("arm", "ready", "from_arm")[START.index(self.start.value)],
        )

    def show(self, outcome, settings, play_t: float) -> None:
        traj = outcome.traj
        note = ""
        if outcome.via != settings.via:
            note = f"{traj.method} offers only via = {outcome.via}"
        if settings.pitch is None and "pitch" in traj.options:
            note += (
                "; " if note else ""
            ) + f"tool pitch {math.degrees(traj.options['pitch']):.0f} deg (automatic)"
        self.via_note.content = note
        self.time.max = max(traj.duration, 1e-3)
        self.time.step = max(traj.duration / 1000.0, 1e-4)
        self.time.value = min(play_t, self.time.max)

    def playing(self, on: bool) -> None:
        self.play.label = "Pause" if on else "Play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if on else viser.Icon.PLAYER_PLAY
