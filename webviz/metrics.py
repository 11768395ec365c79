"""How a trajectory uses its limits, and how smooth it is.

``metrics``: exact peaks, percentages of the limits, violations, impulses.
``quality``: integrated squared jerk (Flash & Hogan 1985, "The coordination of arm movements",
J. Neurosci. 5(7)), log dimensionless jerk (Hogan & Sternad 2009, "Sensitivity of smoothness
measures to movement duration, amplitude, and arrests", J. Motor Behavior 41(6);
Balasubramanian et al. 2015, "On the analysis of movement smoothness", J. NeuroEng. Rehab.
12:112), spectral arc length SPARC (Balasubramanian et al. 2012, "A robust and sensitive
metric for quantifying movement smoothness", IEEE T-BME 59(8); and 2015), path lengths and
the deviation from the straight segments between waypoints.

Peaks come from the law itself (exact maxima of each piecewise polynomial, not the samples).
Where a derivative jumps (the velocity of ``linear`` at its waypoints, the acceleration of
``trapezoid`` at its blends, a cubic's acceleration at its ends against the rest before and
after) the next derivative is an impulse: it is reported as impulsive, at the time it occurs,
rather than as a finite peak.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory
from .verdict import Violation, sort_violations

QUANTITIES = ("vel", "acc", "jerk")
RTOL = 1e-9  # a peak counts as over its limit beyond this relative margin
STILL = 1e-12  # a jump in position below this (rad or m) is rounding, never an impulse


@dataclass(frozen=True, eq=False)
class Metrics:
    """Per-axis peaks (exact) and their share of the limits, in the planned space, and the
    verdict's violations.

    ``peak[q]``, ``peak_time[q]``, ``percent[q]`` are (D,) arrays for q in vel / acc / jerk
    (finite parts; where the derivative below jumps the quantity is an impulse: ``impulsive[q]``
    (D,) bool). ``violations``: every excess of every limit along the whole motion
    (``traj.verdict``: the planned limits, the robot's joint range and rates, the ground), each
    with ``describe()``. ``continuity`` is the highest derivative order that is continuous
    everywhere, the ends included (at rest before and after). ``joint_peak[q]`` and
    ``joint_percent[q]`` (dof,) give the joints' peaks against the robot's limits, for the
    quantities the robot has limits for (its speed always).
    """

    duration: float
    axis_names: tuple[str, ...]
    peak: dict
    peak_time: dict
    percent: dict
    impulsive: dict
    violations: tuple[Violation, ...]
    continuity: int
    joint_peak: dict
    joint_percent: dict

    @property
    def exceeded(self) -> bool:
        return bool(self.violations)

    def summary(self) -> str:
        """One line: duration and peak speed per axis as % of its limit."""
        parts = ", ".join(f"{n} {p:.0f}%" for n, p in zip(self.axis_names, self.percent["vel"]))
        return f"duration {self.duration:.4g} s; peak speed {parts}"


def _jumps(traj: Trajectory, nu: int) -> np.ndarray:
    """Jumps (time, axis, size) of the law's nu-th derivative, less rounding noise: a jump
    below 1e-9 of that derivative's limit (for nu >= 1), or a position jump below STILL, is
    not a jump (a joint that does not move is never impulsive)."""
    jumps = traj.law.jumps(nu)
    if len(jumps):
        floor = STILL if nu == 0 else 1e-9 * traj.limits[nu][jumps[:, 1].astype(int)]
        jumps = jumps[jumps[:, 2] > floor]
    return jumps


def metrics(traj: Trajectory) -> Metrics:
    """Peaks, limit usage and violations of ``traj`` (exact, from its law and its verdict)."""
    law = traj.law
    D = traj.dim
    peak, peak_time, percent, impulsive = {}, {}, {}, {}
    sampled: list[Violation] = []
    continuity = 3
    for order, name in enumerate(QUANTITIES, start=1):
        limit = traj.limits[order]
        if law is not None:
            value, when = law.peaks(order)
            jumps = _jumps(traj, order - 1)
        else:  # read from a file: the samples are all there is
            data = (traj.vel, traj.acc, traj.jerk)[order - 1]
            i = np.abs(data).argmax(axis=0)
            value, when = np.abs(data)[i, np.arange(D)], traj.t[i]
            jumps = np.zeros((0, 3))
            for d in np.nonzero(value > limit * (1 + RTOL))[0]:
                sampled.append(
                    Violation(
                        name,
                        traj.axis_names[d],
                        int(d),
                        float(when[d]),
                        float(when[d]),
                        float(when[d]),
                        float(value[d]),
                        float(limit[d]),
                    )
                )
        peak[name], peak_time[name] = value, when
        percent[name] = 100.0 * value / limit
        imp = np.zeros(D, dtype=bool)
        if len(jumps):  # the derivative below jumps: this one is an impulse
            continuity = min(continuity, order - 2)
            imp[jumps[:, 1].astype(int)] = True
        impulsive[name] = imp
    if law is not None and len(_jumps(traj, 3)):
        continuity = min(continuity, 2)
    joint_peak, joint_percent = {}, {}
    verdict = traj.verdict
    if verdict is not None:
        robot = verdict.joint_limits
        for name in QUANTITIES:
            lim = robot.get(name)
            if lim is None:
                continue
            if traj.space == "joint":
                value = peak[name]
            elif name in verdict.joint_peaks:
                value = verdict.joint_peaks[name][0]
            else:
                continue
            joint_peak[name] = value
            joint_percent[name] = 100.0 * value / lim
    violations = verdict.violations if verdict is not None else sort_violations(sampled)
    return Metrics(
        traj.duration,
        traj.axis_names,
        peak,
        peak_time,
        percent,
        impulsive,
        tuple(violations),
        max(continuity, 0),
        joint_peak,
        joint_percent,
    )


# ----------------------------------------------------------------------------- smoothness

#: Samples of the speed profile for LDLJ and SPARC: fixed, so that both are exactly
#: invariant under duration scaling (the sampling rate scales with the motion).
SMOOTHNESS_SAMPLES = 2000
#: SPARC's cut-off frequency for a trajectory, in cycles over its duration: fc = 20 / T (10 Hz
#: for a 2 s motion, the reference's value for human reaching). A cut-off fixed in Hz would make
#: SPARC depend on the duration for motions whose spectrum reaches it.
SPARC_CYCLES = 20.0


def integrated_squared_jerk(traj: Trajectory) -> float:
    """ISJ = sum over axes of the integral of jerk^2 over the motion (Flash & Hogan, 1985).

    Exact from the law (each piece's jerk polynomial squared and integrated). Impulses (a
    jump in acceleration) are not included: metrics reports them separately. Rest-to-rest
    over a distance D in time T: cubic 144 D^2/T^5, quintic 720 D^2/T^5 (the minimum of any
    rest-to-rest motion), septic 1120 D^2/T^5.
    """
    if traj.law is None:
        return float(np.sum(np.trapezoid(np.asarray(traj.jerk) ** 2, traj.t, axis=0)))
    c = traj.law.derivative_coefficients(3)  # (m, k, D)
    h = np.diff(traj.law.x)
    k = c.shape[1]
    e = np.add.outer(np.arange(k), np.arange(k)) + 1  # (k, k): exponents i + j + 1
    H = h[:, None, None] ** e / e  # (m, k, k): integral of tau^(i+j) over [0, h]
    return float(np.einsum("mid,mij,mjd->", c, H, c))


def dimensionless_jerk(speed, fs: float) -> float:
    """Dimensionless jerk of a speed profile sampled at fs (Hogan & Sternad, 2009), as in
    Balasubramanian et al. 2015's reference code: -(T^3 / v_peak^2) * integral of (d2v/dt2)^2,
    with T = len(speed) / fs and the second derivative by second differences."""
    v = np.asarray(speed, dtype=float)
    dt = 1.0 / fs
    peak = np.abs(v).max()
    if peak == 0:
        return 0.0
    d2 = np.diff(v, 2) / dt**2
    return float(-((len(v) * dt) ** 3) / peak**2 * np.sum(d2**2) * dt)


def log_dimensionless_jerk(speed, fs: float) -> float:
    """LDLJ = -ln |dimensionless jerk| (Balasubramanian et al., 2015). Higher is smoother."""
    dj = abs(dimensionless_jerk(speed, fs))
    return float("inf") if dj == 0 else float(-np.log(dj))


def sparc(speed, fs: float, padlevel: int = 4, fc: float = 10.0, amp_th: float = 0.05) -> float:
    """Spectral arc length of a speed profile (Balasubramanian et al. 2012, 2015): minus the
    length of the normalised magnitude spectrum's curve, in normalised frequency, up to the
    last frequency below fc whose magnitude reaches amp_th. Closer to 0 is smoother."""
    v = np.asarray(speed, dtype=float)
    nfft = int(2 ** (np.ceil(np.log2(len(v))) + padlevel))
    f = np.arange(nfft) * (fs / nfft)
    mag = np.abs(np.fft.fft(v, nfft))
    if mag.max() == 0:
        return 0.0
    mag = mag / mag.max()
    below = f <= fc
    f, mag = f[below], mag[below]
    above = np.nonzero(mag >= amp_th)[0]
    f, mag = f[above[0] : above[-1] + 1], mag[above[0] : above[-1] + 1]
    if len(f) < 2:
        return 0.0
    return float(-np.sum(np.hypot(np.diff(f) / (f[-1] - f[0]), np.diff(mag))))


def speed_profile(traj: Trajectory, samples: int = SMOOTHNESS_SAMPLES):
    """(speed, fs): the planned-space speed |vel| at evenly spaced times, and its rate, with
    one sample of rest before and after: the motion is embedded in rest, so a start or stop
    with a jump in speed or acceleration (linear, cubic, trapezoid) counts against its LDLJ as
    it should (in the limit of fine sampling an impulse makes LDLJ -inf; at this fixed
    sampling it shows as a very low value, the same for every method)."""
    if traj.law is not None:
        t = np.linspace(0.0, traj.duration, samples)
        vel = traj.law(t, 1)
    else:
        t, vel = np.asarray(traj.t), np.asarray(traj.vel)
    speed = np.concatenate([[0.0], np.linalg.norm(vel, axis=1), [0.0]])
    return speed, (len(t) - 1) / traj.duration


def path_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def deviation(points: np.ndarray, waypoints: np.ndarray) -> float:
    """Largest distance from ``points`` (N, d) to the polyline through ``waypoints`` (K, d)."""
    a, b = waypoints[:-1], waypoints[1:]
    ab = b - a
    ab2 = np.maximum((ab**2).sum(axis=1), 1e-300)
    s = np.clip(np.einsum("nkd,kd->nk", points[:, None, :] - a[None], ab) / ab2, 0.0, 1.0)
    closest = a[None] + s[..., None] * ab[None]
    return float(np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=-1)).min(axis=1).max())


@dataclass(frozen=True)
class Quality:
    """How smooth and how direct a motion is (see the functions above for the definitions).

    ``isj`` planned-space units^2 / s^5; ``ldlj`` and ``sparc`` dimensionless (higher, closer
    to 0, is smoother); ``path_length`` in the planned space; ``tool_path_length`` (m) and
    ``max_deviation`` (m, the tool path's largest distance from the straight segments between
    the waypoints' tool positions).
    """

    isj: float
    ldlj: float
    sparc: float
    path_length: float
    tool_path_length: float
    max_deviation: float


def quality(traj: Trajectory) -> Quality:
    speed, fs = speed_profile(traj)
    tool = np.asarray(traj.tool)
    if traj.space == "task":
        tool_waypoints = np.asarray(traj.waypoints)
    elif traj.arm is not None and len(traj.waypoints):
        from .kinematics import fk

        tool_waypoints = fk(traj.arm, traj.waypoints)[:, :3, 3]
    else:
        tool_waypoints = tool[[0, -1]]
    return Quality(
        isj=integrated_squared_jerk(traj),
        ldlj=log_dimensionless_jerk(speed, fs),
        sparc=sparc(speed, fs, fc=SPARC_CYCLES / traj.duration),
        path_length=path_length(np.asarray(traj.pos)),
        tool_path_length=path_length(tool),
        max_deviation=deviation(tool, tool_waypoints),
    )
