"""The Plots tab: position, velocity, acceleration and jerk of every planned axis."""

from __future__ import annotations

import numpy as np
import viser.uplot as uplot

from .. import model


class PlotsPanel:
    def __init__(self, gui, session, tab):
        self.plots = {}
        with tab:
            for q in model.QUANTITIES:
                self.plots[q] = gui.add_uplot(
                    data=(np.zeros(2), np.zeros(2)),
                    series=(uplot.Series(label="t"), uplot.Series(label="-")),
                    title=model.TITLES[q],
                    scales={"x": {"time": False}},
                    aspect=1.6,
                )
            self.readout = gui.add_markdown("")

    def show(self, outcome) -> None:
        traj = outcome.traj
        for q, handle in self.plots.items():
            handle.series = self._series(outcome.series[q])
            handle.data = outcome.plots[q]
            handle.title = f"{model.TITLES[q]} ({model.units(traj.space, q, traj.arm)})"

    @staticmethod
    def _series(labels) -> tuple:
        out = [uplot.Series(label="t (s)")]
        for i, label in enumerate(labels):
            if label.endswith("limit"):
                out.append(uplot.Series(label=label, stroke="#999999", width=1, dash=(6, 4)))
            else:
                out.append(
                    uplot.Series(label=label, stroke=model.PALETTE[i % len(model.PALETTE)], width=2)
                )
        return tuple(out)
