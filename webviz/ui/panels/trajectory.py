"""The Trajectory tab: method, space, waypoint mode, timing, limits, tool pitch, playback,
export."""

from __future__ import annotations

import math

import viser

from ...laws import LAWS, METHODS
from .. import model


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
            self.duration = gui.add_number(
                "Duration (s)", 2.0, min=0.01, max=600.0, step=0.01, disabled=True
            )
            self.samples = gui.add_slider("Samples", 10, 5000, 10, 400)
            self.vel = gui.add_number("", 1.0, min=1e-6)
            self.acc = gui.add_number("", 1.0, min=1e-6)
            self.jerk = gui.add_number("", 1.0, min=1e-6)
            self.auto_pitch = gui.add_checkbox("Tool pitch: automatic", True)
            self.pitch = gui.add_slider("Tool pitch (deg)", -180.0, 180.0, 1.0, 0.0, disabled=True)
            self.via_note = gui.add_markdown("")
            self.options = self._option_widgets(gui)
            with gui.add_folder("Playback"):
                self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
                self.time = gui.add_slider("Time (s)", 0.0, 1.0, 0.001, 0.0)
                self.speed = gui.add_slider("Speed", 0.1, 2.0, 0.1, 1.0)
                self.loop = gui.add_checkbox("Loop", True)
                self.readout = gui.add_markdown("")
            self.export = gui.add_button("Download CSV + JSON", icon=viser.Icon.DOWNLOAD)
        self._shown = self.method.value  # the method whose option values the widgets hold
        self._values = {}  # (method, option) -> the value last used with that method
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
            *self.options.values(),
        ):
            w.on_update(lambda _: session.changed())
        self.space.on_update(lambda _: session.on_space())
        self.fastest.on_update(lambda _: self._toggle(self.duration, self.fastest))
        self.auto_pitch.on_update(lambda _: self._toggle(self.pitch, self.auto_pitch))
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

    def set_arm(self, arm) -> None:
        """The pitch controls belong to the seed family's arms only."""
        family = arm.family is not None
        self.auto_pitch.visible = family
        self.pitch.visible = family

    def set_limits(self, space: str, lim: dict, arm) -> None:
        k = model.display_scale(space)
        for w, q in ((self.vel, "vel"), (self.acc, "acc"), (self.jerk, "jerk")):
            w.label = f"{q[0]}max ({model.units(space, q, arm)})"
            w.value = round(lim[q] * k, 6)

    def limits(self, space: str) -> dict:
        k = model.display_scale(space)
        return {"vel": self.vel.value / k, "acc": self.acc.value / k, "jerk": self.jerk.value / k}

    def settings(self, arm) -> model.Settings:
        """The panel (display units) as SI settings."""
        space = self.space.value
        lim = self.limits(space)
        pitch = None
        if arm.family is not None and not self.auto_pitch.value:
            pitch = math.radians(self.pitch.value)
        return model.Settings(
            method=self.method.value,
            space=space,
            via=self.via.value,
            fastest=self.fastest.value,
            duration=float(self.duration.value),
            samples=int(self.samples.value),
            vel=float(lim["vel"]),
            acc=float(lim["acc"]),
            jerk=float(lim["jerk"]),
            pitch=pitch,
            options=tuple((name, w.value) for name, w in self.options.items()),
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
