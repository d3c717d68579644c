"""Sampled-data time simulation of the AMB rotor (docs/theory.md §7, §9), scenarios, metrics.

The controller runs at a sample rate ``f_s`` with a zero-order hold; between samples the
linear plant is advanced exactly with one precomputed ``expm`` (``Φ = e^{A T}``,
``Γ = ∫₀ᵀ e^{A τ} dτ B``). Nonlinear parts (the exact bearing force of Li & Zeng (2023) Eq. (3),
a current limit) enter per step as held inputs: the plant's linear part carries the
linearized force ``ks u + ki i``, the residual ``f(u, i) − ks u − ki i`` at the sample is
held over the step. States (rotor frame, SI):

    [q (n), q̇ (n), z, ż, amplifier currents (4, if any), sensor outputs (4, if any)]

with ``q`` the rotor's structural coordinates (:class:`~lobes.amb.rotor.RotorModel`): the
rigid rotor's four, or a flexible rotor's rigid and bending modal coordinates with their
modal stiffness and damping. Bearings, sensors, tool and the disturbance act at their own
stations through the rotor's point maps; the rotor's gyroscopic matrix couples all of them.

Held inputs: radial current commands (4), axial current (1), radial and axial force
residuals (4 + 1), the external disturbance force at bearing A in x (1). The loop delay
of the spindle is a whole number of samples on the measurement (rounded). Gyroscopics
at the scenario's rotor speed are in ``A``; the rotor speed is constant.

Digital controllers: a linear :class:`~lobes.amb.controllers.ControlLaw` (decentralized PID,
modal decoupling) acts on ``y − w`` with rectangular integration and a backward-difference
derivative (or its derivative filter discretized exactly); its axial loop is an
:class:`~lobes.amb.axial.AxialPD`. An :class:`~lobes.amb.decoupling.OutputFeedbackController` runs
its nonlinear channel law on all five channels and the decoupler ``i = P r − F y``.
With ``hold_compensation`` the decoupler is made to suit the hold: the velocity is
estimated as ``(y_k − y_{k−1})/T + r_{k−1} T/2`` (exact for the decoupled double integrator
under ZOH) and ``F`` acts on the mean position over the coming step,
``y_k + ẏ_k T/2 + r_k T²/6``. Without it, ``F y_k`` held over a step leaves the cancelled
negative stiffness ``λ`` acting on ``y(t) − y_k ≈ ẏ (t − t_k)``: a negative damping
``≈ λ T/2`` per channel (25 1/s for Li & Zeng's (2023) tilt at 10 kHz, more than the PD's
``kd = 20``), see docs/simulation.md.

Series dynamics of a law (controller filters, a transfer-function controller's ``C(s)``)
act on the four radial commands, each element discretized by the bilinear (Tustin)
transform prewarped at its own frequency (:attr:`~lobes.amb.filters.SisoDynamics.prewarp`):
a notch keeps its centre and depth exactly. They start at the steady state of the command
that holds the rotor at its initial position.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from lobes._discretize import hold_integrals
from lobes._threads import single_blas_thread
from lobes.amb.axial import AxialBearing, AxialPD
from lobes.amb.controllers import ControlLaw, Controller, FilteredController
from lobes.amb.decoupling import OutputFeedbackController
from lobes.amb.filters import SisoDynamics, SisoRealization, cascade
from lobes.amb.modes import bending_share
from lobes.amb.rotor import ROTOR_TO_MILLING
from lobes.amb.spindle import AmbSpindle
from lobes.errors import InputError
from lobes.progress import Progress, report
from lobes.sim.metrics import bearing_checks, scenario_metrics, settling_time
from lobes.sim.settings import SCENARIOS, SimulationSettings
from lobes.units import HZ

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "SCENARIOS",
    "TABLE_HEADER",
    "SimulationResult",
    "SimulationSettings",
    "run_simulation",
    "settling_time",
]

TABLE_HEADER = [
    "controller",
    "time_s",
    "x_a_mm",
    "x_b_mm",
    "y_a_mm",
    "y_b_mm",
    "z_mm",
    "i_xa_a",
    "i_xb_a",
    "i_ya_a",
    "i_yb_a",
    "i_z_a",
    "ref_x_a_mm",
    "ref_x_b_mm",
    "ref_y_a_mm",
    "ref_y_b_mm",
    "ref_z_mm",
    "tool_x_mm",
    "tool_y_mm",
    "disturbance_force_n",
]
"""CSV columns of :meth:`SimulationResult.table` (the README ``simulation.csv``, then
references, the tool point in the milling frame and the disturbance force)."""

# Sample rate rule: the fastest linearized closed-loop pole and the fastest open-loop pole
# (the negative stiffness the decoupler cancels between samples) must sit below a tenth
# of the sample rate, |λ| T ≤ 2π/10. Below that a ZOH loop is no longer a faithful model
# of the continuous design (documented in docs/simulation.md).
_SAMPLES_PER_PERIOD = 10.0


@dataclass(frozen=True)
class SimulationResult:
    """Time series of every controller on one scenario, SI, rotor frame unless noted.

    scenario : str
    controllers : tuple of str (n_c,)      names, in input order
    time : ndarray (n,)                    sample times [s]
    displacement : ndarray (n_c, n, 4)     sensed [xA, xB, yA, yB] [m]
    axial : ndarray (n_c, n)               axial displacement z [m]
    current : ndarray (n_c, n, 4)          coil control currents [iA_x, iB_x, iA_y, iB_y] [A]
    axial_current : ndarray (n_c, n)       [A]
    reference : ndarray (n, 5)             desired [xA, xB, yA, yB, z] [m]
    tool : ndarray (n_c, n, 2)             tool point (x, y) in the milling frame [m]
    disturbance_force : ndarray (n,)       external force at bearing A along +x_r [N]
    rotor_speed : float                    [rad/s]
    sample_rate : float                    [Hz]
    metrics : dict name → dict metric → float, keys carry units (see docs/simulation.md)
    warnings : tuple of str                where a run leaves its bearing model's range
                                           (:func:`lobes.sim.metrics.bearing_checks`)
    notes : tuple of str                   what the user should know about that range
    """

    scenario: str
    controllers: tuple[str, ...]
    time: NDArray[np.float64]
    displacement: NDArray[np.float64]
    axial: NDArray[np.float64]
    current: NDArray[np.float64]
    axial_current: NDArray[np.float64]
    reference: NDArray[np.float64]
    tool: NDArray[np.float64]
    disturbance_force: NDArray[np.float64]
    rotor_speed: float
    sample_rate: float
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def plot(self, title: str = "", *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.plot_simulation` of this result (``axes``: its panels' Axes)."""
        from lobes.plot import plot_simulation

        return plot_simulation(self, title, axes=axes)

    def table(self) -> tuple[list[str], list[NDArray[np.generic]]]:
        """``(header, columns)`` for ``simulation.csv``: one row per controller and sample,
        user units (mm, A, N); ``columns[0]`` holds the controller names (str)."""
        n_c, n = len(self.controllers), self.time.size
        mm = 1e3
        cols: list[NDArray[np.generic]] = [
            np.repeat(np.array(self.controllers, dtype=str), n),
            np.tile(self.time, n_c),
        ]
        cols += [(self.displacement[..., j] * mm).ravel() for j in range(4)]
        cols.append((self.axial * mm).ravel())
        cols += [self.current[..., j].ravel() for j in range(4)]
        cols.append(self.axial_current.ravel())
        cols += [np.tile(self.reference[:, j] * mm, n_c) for j in range(5)]
        cols += [(self.tool[..., j] * mm).ravel() for j in range(2)]
        cols.append(np.tile(self.disturbance_force, n_c))
        return list(TABLE_HEADER), cols


# ------------------------------------------------------------------ plant


@dataclass(frozen=True)
class _Plant:
    """Exact ZOH discretization of the linear plant and the maps the loop needs.

    States ``[q (n_q), q̇ (n_q), z, ż, amplifier currents, sensor outputs]``.
    """

    phi: NDArray[np.float64]
    gamma: NDArray[np.float64]
    n: int
    n_q: int
    amp: slice | None
    sens: slice | None

    @property
    def q(self) -> slice:
        return slice(0, self.n_q)

    @property
    def z(self) -> int:
        return 2 * self.n_q


def _plant(spindle: AmbSpindle, sim: SimulationSettings) -> _Plant:
    rotor, brg = spindle.rotor, spindle.bearings
    n_q = rotor.n_coordinates
    mass = spindle.rigid_rotor.mass
    m_inv = np.linalg.inv(rotor.mass_matrix())
    tb, ts = spindle.bearing_map(), spindle.sensor_map()
    n_amp = 0 if spindle.amplifier_bandwidth is None else 4
    n_sens = 0 if spindle.sensor_bandwidth is None else 4
    q, v, iz = slice(0, n_q), slice(n_q, 2 * n_q), 2 * n_q
    base = 2 * n_q + 2
    n = base + n_amp + n_sens
    amp = slice(base, base + n_amp) if n_amp else None
    sens = slice(base + n_amp, n) if n_sens else None
    n_in = 11
    a = np.zeros((n, n))
    b = np.zeros((n, n_in))
    a[q, v] = np.eye(n_q)
    # bending coordinates: elastic stiffness K and modal damping C (zero for a rigid rotor)
    a[v, q] = m_inv @ (brg.ks * tb.T @ tb - rotor.stiffness_matrix())
    a[v, v] = -m_inv @ (rotor.damping_matrix() + rotor.gyroscopic(sim.rotor_speed))
    drive = brg.ki * m_inv @ tb.T  # current → q̈
    if amp is None:
        b[v, 0:4] = drive
    else:
        wa = float(spindle.amplifier_bandwidth)  # type: ignore[arg-type]
        a[amp, amp] = -wa * np.eye(4)
        b[amp, 0:4] = wa * np.eye(4)
        a[v, amp] = drive
    b[v, 5:9] = m_inv @ tb.T  # radial force residuals [N]
    b[v, 10] = m_inv @ rotor.point_map(brg.a_position).T @ np.array([1.0, 0.0])
    a[iz, iz + 1] = 1.0
    if sim.axial_bearing is not None:
        ax = sim.axial_bearing
        a[iz + 1, iz] = ax.ks / mass
        b[iz + 1, 4] = ax.ki / mass
        b[iz + 1, 9] = 1.0 / mass
    if sens is not None:
        ws = float(spindle.sensor_bandwidth)  # type: ignore[arg-type]
        a[sens, q] = ws * ts
        a[sens, sens] = -ws * np.eye(4)
    phi, gamma = hold_integrals(a, b, 1.0 / sim.sample_rate)
    return _Plant(phi, gamma, n, n_q, amp, sens)


# ------------------------------------------------------------------ digital controllers


class _Digital(Protocol):
    def step(
        self, y: NDArray[np.float64], w: NDArray[np.float64], active: bool
    ) -> NDArray[np.float64]:
        """Currents (5,) [A] from the measurement y (5,) and reference w (5,) [m]."""
        ...


class _DigitalLinear:
    """``i = −K_c(z) (y − w)`` with rectangular integration, derivative on ``y``."""

    def __init__(
        self, law: ControlLaw, axial: AxialPD | None, t: float, y0: NDArray[np.float64]
    ) -> None:
        self.kp, self.ki, self.kd = law.proportional, law.integral, law.derivative
        self.t = t
        self.axial = axial
        self.y_prev = y0.copy()
        self.integral = np.zeros(4)
        wd = law.derivative_filter
        self.alpha = None if wd is None else float(np.exp(-wd * t))
        self.wd = 0.0 if wd is None else wd
        self.filt = y0[:4].copy()  # derivative-filter state x_d, starts at rest

    def step(
        self, y: NDArray[np.float64], w: NDArray[np.float64], active: bool
    ) -> NDArray[np.float64]:
        e = y[:4] - w[:4]
        if self.alpha is None:
            rate = (y[:4] - self.y_prev[:4]) / self.t
        else:
            rate = self.wd * (y[:4] - self.filt)  # s/(1 + s/ωd) y = ωd (y − x_d)
            # exact step of ẋ_d = ωd (y − x_d) with y held
            self.filt = self.alpha * self.filt + (1.0 - self.alpha) * y[:4]
        out = np.zeros(5)
        if active:
            out[:4] = -(self.kp @ e + self.ki @ self.integral + self.kd @ rate)
            self.integral += e * self.t
            if self.axial is not None:
                z_rate = (y[4] - self.y_prev[4]) / self.t
                out[4] = -(self.axial.kp * (y[4] - w[4]) + self.axial.kd * z_rate)
        self.y_prev = y.copy()
        return out


class _DigitalDecoupled:
    """Output-feedback decoupling with its nonlinear channel law on five channels."""

    def __init__(
        self,
        ctrl: OutputFeedbackController,
        spindle: AmbSpindle,
        axial: AxialBearing | None,
        t: float,
        y0: NDArray[np.float64],
    ) -> None:
        # designed on the rigid rotor's maps, as check and sweep linearize it
        dec = ctrl.decoupling(spindle.rigid_bearings(), spindle.rigid_sensor_map())
        self.f, self.p = dec.feedback, dec.compensation
        m = spindle.rigid_rotor.mass
        # axial channel: z̈ = (ksz z + kiz iz)/m → F_z = ksz/kiz, P_z = m/kiz
        self.fz = 0.0 if axial is None else axial.ks / axial.ki
        self.pz = 0.0 if axial is None else m / axial.ki
        self.channel = ctrl.channel
        self.hold = ctrl.hold_compensation
        self.t = t
        self.y_prev = y0.copy()
        self.r_prev = np.zeros(5)

    def step(
        self, y: NDArray[np.float64], w: NDArray[np.float64], active: bool
    ) -> NDArray[np.float64]:
        t = self.t
        rate = (y - self.y_prev) / t
        if self.hold:
            rate = rate + self.r_prev * (t / 2.0)
        r = self.channel.acceleration(w - y, -rate)  # reference taken piecewise constant
        y_eff = y + rate * (t / 2.0) + r * (t * t / 6.0) if self.hold else y
        out = np.empty(5)
        out[:4] = self.p @ r[:4] - self.f @ y_eff[:4]
        out[4] = self.pz * r[4] - self.fz * y_eff[4]
        self.y_prev = y.copy()
        self.r_prev = r if active else np.zeros(5)
        return out if active else np.zeros(5)


def _tustin(part: SisoDynamics, t: float, where: str) -> SisoRealization:
    """Bilinear transform ``s = k (z − 1)/(z + 1)`` of ``part``, ``k = ω0/tan(ω0 t/2)``
    at its prewarp frequency ω0 (``2/t`` without one), sample period ``t`` [s]."""
    from scipy.signal import cont2discrete

    w0 = part.prewarp
    if w0 is not None and w0 * t / 2.0 >= np.pi / 2.0:
        raise InputError(
            where,
            f"a filter at {w0 / HZ:.1f} Hz is at or above the Nyquist frequency "
            f"{0.5 / t:.1f} Hz of the sample rate: raise simulation.sample_rate_hz",
        )
    k = 2.0 / t if w0 is None else w0 / np.tan(w0 * t / 2.0)
    a, b, c, d = part.realization()
    if a.shape[0] == 0:
        return a, b, c, d
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), 2.0 / k, method="bilinear")
    return (
        np.asarray(ad, dtype=float),
        np.asarray(bd, dtype=float),
        np.asarray(cd, dtype=float),
        np.asarray(dd, dtype=float),
    )


def _discrete_series(series: tuple[SisoDynamics, ...], t: float, where: str) -> SisoRealization:
    """The product of ``series``, each element by :func:`_tustin`, as one discrete
    realization."""
    return cascade([_tustin(p, t, where) for p in series])


class _DigitalSeries:
    """``base``'s four radial commands through discrete series dynamics (axis by axis)."""

    def __init__(self, base: _Digital, series: SisoRealization, u_eq: NDArray[np.float64]) -> None:
        self.base = base
        self.a, self.b, self.c, self.d = series
        n = self.a.shape[0]
        self.x: NDArray[np.float64] = np.zeros((n, 4))
        if n and np.any(u_eq):
            # start in steady state for the held equilibrium command, if there is one
            lhs = np.eye(n) - self.a
            if np.linalg.cond(lhs) < 1e12:
                self.x = np.asarray(np.linalg.solve(lhs, self.b @ u_eq[None, :]), dtype=float)

    def step(
        self, y: NDArray[np.float64], w: NDArray[np.float64], active: bool
    ) -> NDArray[np.float64]:
        out = self.base.step(y, w, active)
        if active:
            u = out[:4].copy()
            out[:4] = (self.c @ self.x)[0] + self.d[0, 0] * u
            self.x = self.a @ self.x + self.b @ u[None, :]
        return out


def _unwrapped(ctrl: Controller) -> Controller:
    """The controller inside any :class:`FilteredController` layers."""
    while isinstance(ctrl, FilteredController):
        ctrl = ctrl.controller
    return ctrl


def _digital(
    name: str,
    ctrl: Controller,
    spindle: AmbSpindle,
    sim: SimulationSettings,
    y0: NDArray[np.float64],
    active0: bool,
) -> _Digital:
    t = 1.0 / sim.sample_rate
    law = spindle.law(ctrl)
    inner = _unwrapped(ctrl)
    base: _Digital
    if isinstance(inner, OutputFeedbackController):
        base = _DigitalDecoupled(inner, spindle, sim.axial_bearing, t, y0)
    else:
        axial = None
        if sim.axial_bearing is not None:
            axial = AxialPD.from_target(
                spindle.rigid_rotor.mass, sim.axial_bearing, *sim.axial_target
            )
        base = _DigitalLinear(law.without_series(), axial, t, y0)
    if not law.series:
        return base
    # the command that holds the rotor at y0 with the reference there: 0 for a linear law,
    # −F y0 for a decoupler
    u_eq = copy.deepcopy(base).step(y0, y0, True)[:4] if active0 else np.zeros(4)
    return _DigitalSeries(base, _discrete_series(law.series, t, f"controllers.{name}"), u_eq)


# ------------------------------------------------------------------ checks


def _fastest_pole(spindle: AmbSpindle, ctrl: Controller, sim: SimulationSettings) -> float:
    """Largest |λ| [rad/s] of the linearized closed loop (without the loop delay, which the
    loop applies exactly in whole samples) and of the open-loop plant. On a flexible rotor
    the bending-class roots are left out: the plant is exact between samples, so a bending
    mode above the rule's limit is what a real digital controller sees of it too."""
    undelayed = dataclasses.replace(spindle, loop_delay=0.0)
    a_cl = undelayed.state_space(ctrl, sim.rotor_speed).a
    if spindle.flexible:
        lam_all, vec = np.linalg.eig(a_cl)
        lam = np.abs(lam_all[bending_share(spindle.rotor, vec) <= 0.5])
    else:
        lam = np.abs(np.linalg.eigvals(a_cl))
    rotor = spindle.rigid_rotor
    tb = spindle.rigid_bearings().station_map()
    k_open = spindle.bearings.ks * tb.T @ tb
    w_open = np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(rotor.mass_matrix(), k_open))))
    fast = max(float(lam.max()), float(w_open.max()))
    if sim.axial_bearing is not None:
        ax = sim.axial_bearing
        fast = max(fast, float(np.sqrt(ax.ks / rotor.mass)))
        inner = _unwrapped(ctrl)
        if isinstance(inner, OutputFeedbackController):
            kp, kd = inner.channel.linear_gains()
            fast = max(fast, float(np.abs(np.roots([1.0, kd, kp])).max()))
        else:
            fast = max(fast, sim.axial_target[0])
    return fast


def _check_sample_rate(name: str, fast: float, sim: SimulationSettings) -> None:
    need = _SAMPLES_PER_PERIOD * fast / HZ
    if sim.sample_rate < need:
        raise InputError(
            "simulation.sample_rate_hz",
            f"{sim.sample_rate:g} Hz is too low for controller {name!r}: its fastest loop "
            f"pole is {fast / HZ:.1f} Hz, sample at {need:.0f} Hz or more",
        )


# ------------------------------------------------------------------ scenarios


def _references(
    spindle: AmbSpindle, sim: SimulationSettings, time: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """References (n, 5) [m], disturbance force (n,) [N], initial sensed y0 (5,) [m]."""
    n = time.size
    ref = np.zeros((n, 5))
    force = np.zeros(n)
    y0 = np.zeros(5)
    if sim.scenario == "step":
        ref[:, 0] = sim.step_size
        ref[:, 4] = sim.axial_step
    elif sim.scenario == "disturbance":
        ref[:, :4] = sim.level
        y0[:4] = sim.level
        # pulse that alone would move bearing A of the free rotor by d: d = a F τ²/2
        tb = spindle.rigid_bearings().station_map()
        accel = float((tb @ np.linalg.inv(spindle.rigid_rotor.mass_matrix()) @ tb.T)[0, 0])
        amplitude = 2.0 * sim.disturbance_displacement / (accel * sim.disturbance_duration**2)
        on = (time >= sim.disturbance_time - 1e-12) & (
            time < sim.disturbance_time + sim.disturbance_duration - 1e-12
        )
        force[on] = amplitude
    elif sim.scenario == "tracking":
        ref[:, :4] = sim.level
        wave = np.where(np.sin(sim.tracking_frequency * time) >= 0.0, 1.0, -1.0)
        ref[:, 1] = sim.tracking_mean + sim.tracking_amplitude * wave
        y0[:4] = ref[0, :4]
    else:  # startup
        y0[:4] = sim.startup_offset
    return ref, force, y0


# ------------------------------------------------------------------ the loop


def _simulate_one(
    name: str,
    ctrl: Controller,
    spindle: AmbSpindle,
    sim: SimulationSettings,
    plant: _Plant,
    time: NDArray[np.float64],
    ref: NDArray[np.float64],
    force: NDArray[np.float64],
    y0: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """States (n, n_x), currents (n, 5) [A] for one controller."""
    brg, ts, tb = spindle.bearings, spindle.sensor_map(), spindle.bearing_map()
    q, iz = plant.q, plant.z
    n = time.size
    x = np.zeros(plant.n)
    # a flexible rotor starts straight: the rigid coordinates alone give the sensed y0
    x[0:4] = np.linalg.solve(ts[:, :4], y0[:4])
    x[iz] = y0[4]
    if plant.sens is not None:
        x[plant.sens] = y0[:4]
    delay = round(spindle.loop_delay * sim.sample_rate)
    on_from = sim.switch_on_time if sim.scenario == "startup" else -np.inf
    digital = _digital(name, ctrl, spindle, sim, y0, bool(time[0] >= on_from - 1e-12))
    states = np.empty((n, plant.n))
    currents = np.empty((n, 5))
    u = np.zeros(11)
    meas_hist = np.tile(y0, (delay + 1, 1))  # ring buffer of measurements (loop delay)
    phi, gamma = plant.phi, plant.gamma
    limit = sim.current_limit
    nonlinear = sim.nonlinear_bearing
    ax = sim.axial_bearing
    for k in range(n):
        states[k] = x
        y_now = np.empty(5)
        y_now[:4] = x[plant.sens] if plant.sens is not None else ts @ x[q]
        y_now[4] = x[iz]
        meas_hist[k % (delay + 1)] = y_now
        y_meas = meas_hist[(k + 1) % (delay + 1)] if delay else y_now
        i_cmd = digital.step(y_meas, ref[k], time[k] >= on_from - 1e-12)
        if limit is not None:
            i_cmd = np.clip(i_cmd, -limit, limit)
        if not np.all(np.isfinite(i_cmd)):
            raise InputError(f"controllers.{name}", f"the loop diverged at t = {time[k]:.4g} s")
        i_act = i_cmd[:4] if plant.amp is None else x[plant.amp]
        currents[k, :4] = i_act
        currents[k, 4] = i_cmd[4]
        u[0:5] = i_cmd
        if nonlinear:
            ub = tb @ x[q]
            try:
                u[5:9] = brg.force(ub, i_act) - brg.linear_force(ub, i_act)
                if ax is not None:
                    u[9] = float(ax.force(x[iz], i_cmd[4]) - ax.linear_force(x[iz], i_cmd[4]))
            except ValueError:
                raise InputError(
                    f"controllers.{name}", f"the rotor touches down at t = {time[k]:.4g} s"
                ) from None
        u[10] = force[k]
        x = phi @ x + gamma @ u
    return states, currents, ts


def _check_run(
    spindle: AmbSpindle, controllers: dict[str, Controller], sim: SimulationSettings
) -> None:
    """Raise ``InputError`` for no controller, a nonlinear run without magnet data or a
    sample rate too low for a controller's loop (see :func:`run_simulation`)."""
    if not controllers:
        raise InputError("controllers", "give at least one controller to simulate")
    if sim.nonlinear_bearing and spindle.bearings.magnet is None:
        raise InputError(
            "simulation.nonlinear_bearing",
            "the exact bearing force needs the magnet design (air gap, bias current, ...)",
        )
    for name, ctrl in controllers.items():
        _check_sample_rate(name, _fastest_pole(spindle, ctrl, sim), sim)
        _discrete_series(spindle.law(ctrl).series, 1.0 / sim.sample_rate, f"controllers.{name}")


@single_blas_thread
def run_simulation(
    spindle: AmbSpindle,
    controllers: dict[str, Controller],
    sim: SimulationSettings,
    progress: Progress | None = None,
) -> SimulationResult:
    """Simulate every controller on ``sim``'s scenario; see the module docstring.

    spindle : AmbSpindle (rotor, radial bearings, sensors, tool point, loop dynamics)
    controllers : name → Controller (DecentralizedPID, ModalDecoupling,
                  OutputFeedbackController, TransferFunctionController, any of them in a
                  FilteredController, or any object with ``law``)
    sim : SimulationSettings (SI; :func:`lobes.config.build.settings_from_config` makes
          one from a config)
    progress : optional ``progress(done, total, label)`` per controller (:mod:`lobes.progress`)
    Raises :class:`~lobes.errors.InputError` for a bad setting, a sample rate below ten
    samples per period of the fastest loop pole, a nonlinear run without magnet data, a
    touchdown or a diverging loop.
    """
    _check_run(spindle, controllers, sim)
    n = round(sim.duration * sim.sample_rate) + 1
    time = np.arange(n) / sim.sample_rate
    ref, force, y0 = _references(spindle, sim, time)
    plant = _plant(spindle, sim)
    keep = slice(None, None, sim.output_every)
    t_tool = ROTOR_TO_MILLING @ spindle.rotor.point_map(spindle.tool_position)
    disp, axial, cur, axc, tool = [], [], [], [], []
    magnet = spindle.bearings.magnet
    tb = spindle.bearing_map()
    q, iz = plant.q, plant.z
    warnings: list[str] = []
    notes: list[str] = []
    for name, ctrl in controllers.items():
        states, currents, ts = _simulate_one(name, ctrl, spindle, sim, plant, time, ref, force, y0)
        w, nt = bearing_checks(
            name, time, currents[:, :4], states[:, q] @ tb.T,
            None if magnet is None else magnet.bias_current,
            None if magnet is None else magnet.air_gap,
            sim.current_limit, sim.nonlinear_bearing,
        )  # fmt: skip
        warnings += w
        notes += nt
        disp.append(states[:, q] @ ts.T)
        axial.append(states[:, iz])
        cur.append(currents[:, :4])
        axc.append(currents[:, 4])
        tool.append(states[:, q] @ t_tool.T)
        report(progress, len(tool), len(controllers), "AMB simulation: controllers")
    names = tuple(controllers)
    result = SimulationResult(
        scenario=sim.scenario,
        controllers=names,
        time=time[keep],
        displacement=np.stack(disp)[:, keep],
        axial=np.stack(axial)[:, keep],
        current=np.stack(cur)[:, keep],
        axial_current=np.stack(axc)[:, keep],
        reference=ref[keep],
        tool=np.stack(tool)[:, keep],
        disturbance_force=force[keep],
        rotor_speed=sim.rotor_speed,
        sample_rate=sim.sample_rate,
        metrics={
            nm: scenario_metrics(sim, time, d, a, ref, tl)
            for nm, d, a, tl in zip(names, disp, axial, tool, strict=True)
        },
        warnings=tuple(warnings),
        notes=tuple(notes),
    )
    return result
