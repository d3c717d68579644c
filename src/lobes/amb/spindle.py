"""Spindle on two radial AMBs: tool-point FRF, closed-loop state space, modes, sensitivity.

Rotor equations (rotor frame, docs/theory.md §1–4, §9), ``n`` structural coordinates ``q``
(the rigid rotor's four, or a flexible rotor's modal coordinates), bearing forces
``f_b = ks T_b q + ki i``:

    M q̈ + (C + G(Ω)) q̇ + K q = T_bᵀ (ks T_b q + ki i) + T(z_t)ᵀ f_tool
    i = −H(s) K_c(s) T_s q,    H(s) = H_amp(s) H_sens(s) e^{−sτ}

with first-order low passes ``H_amp = ωa/(s + ωa)``, ``H_sens = ωs/(s + ωs)`` (``None``:
ideal) and loop delay ``τ``. ``T_b``, ``T_s`` (4×n) and ``T(z_t)`` (2×n) are the rotor's
station and point maps (:class:`lobes.amb.rotor.RotorModel`); ``C = K = 0`` for a rigid
rotor. Dynamic stiffness
``Z(iω; Ω) = −ω² M + iω (C + G(Ω)) + K − T_bᵀ ks T_b + T_bᵀ ki H K_c T_s``; tool receptance
``T(z_t) Z⁻¹ T(z_t)ᵀ``, mapped to the milling frame by :data:`lobes.amb.rotor.ROTOR_TO_MILLING`.

The controller's law ``K_c`` is built on the rigid rotor's station maps at the bearings and
sensors (what a controller designer assumes); on a flexible rotor it acts on the real
sensor readings, which the bending modes enter too (docs/theory.md §9).

Tool modes (``tool_modes``): the tool's and holder's own modes relative to the spindle
nose, in the milling frame. A light tool, rigidly clamped: its inertia does not load the
rotor, the cutting force passes through it unchanged, so its receptance adds to the
spindle's (springs in series) and its modal states run beside the closed loop's.
"""

from __future__ import annotations

import dataclasses
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import ControlLaw, Controller, ControllerRealization
from lobes.amb.modes import (
    ISO_14839_LIMITS,
    OSCILLATORY,
    Campbell,
    ClosedLoopModes,
    bending_share,
    iso_zone,
    oscillatory_modes,
)
from lobes.amb.pole_residue import low_pass, pade_channels, pole_residue, sum_of_poles
from lobes.amb.rotor import ROTOR_TO_MILLING, Rotor, RotorModel, station_map, to_milling_frame
from lobes.amb.station_loop import station_closure_frf
from lobes.errors import UnstableLoopError
from lobes.structures import ModalStructure, StateSpace
from lobes.units import hz, rpm

__all__ = [
    "ISO_14839_LIMITS",
    "STABILITY_MARGIN",
    "AmbSpindle",
    "Campbell",
    "ClosedLoopModes",
    "iso_zone",
    "kw_correction_frf",
]

CHUNK = 100_000
"""Number of 4×4 complex solves per batch; bounds the memory of the FRF kernels (~50 MB).
An n×n rotor takes ``CHUNK·16/n²`` per batch, the same memory."""

# Closed-loop roots with damping ratio below this are reported unstable (marginal included:
# an undamped mode makes the tool FRF infinite, so lobes are meaningless).
STABILITY_MARGIN = 1e-9


_Ports = tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
]


class _StateLayout:
    """Contiguous blocks of a state vector, in the order given: ``idx[key]`` the slice of
    block ``key``, ``n`` the total size."""

    def __init__(self, sizes: dict[str, int]) -> None:
        self.sizes = sizes
        self.idx: dict[str, slice] = {}
        self._sel: dict[str, NDArray[np.float64]] = {}
        start = 0
        for key, size in sizes.items():
            self.idx[key] = slice(start, start + size)
            start += size
        self.n = start

    def sel(self, key: str) -> NDArray[np.float64]:
        """The (size, n) 0/1 map picking block ``key`` out of the state (built once per
        layout and read-only: a closed loop asks for each a few times)."""
        if key not in self._sel:
            s = np.zeros((self.sizes[key], self.n))
            s[:, self.idx[key]] = np.eye(self.sizes[key])
            s.setflags(write=False)
            self._sel[key] = s
        return self._sel[key]


@dataclass(frozen=True)
class AmbSpindle:
    """A rotor on two radial AMBs with a tool on the axis.

    rotor : RotorModel                             rigid :class:`Rotor` or flexible
                                                   :class:`lobes.amb.flexible.FlexibleRotor`
    bearings : Bearings
    sensor_a_position, sensor_b_position : float   axial sensor positions [m]
    tool_position : float                          axial tool-point position [m]

    Axial positions (bearings, sensors, tool) are the rotor's own: from the centre of mass
    for a rigid rotor, along the shaft for a flexible one.
    amplifier_bandwidth : float | None             current-amplifier corner ωa [rad/s]
    sensor_bandwidth : float | None                sensor corner ωs [rad/s]
    loop_delay : float                             loop delay τ [s]
    tool_modes : ModalStructure | None             tool and holder modes relative to the
                                                   spindle nose, milling frame (module doc)
    """

    rotor: RotorModel
    bearings: Bearings
    sensor_a_position: float
    sensor_b_position: float
    tool_position: float
    amplifier_bandwidth: float | None = None
    sensor_bandwidth: float | None = None
    loop_delay: float = 0.0
    tool_modes: ModalStructure | None = None

    def __post_init__(self) -> None:
        sa, sb = self.sensor_a_position, self.sensor_b_position
        if not (np.isfinite(sa) and np.isfinite(sb)):
            raise ValueError("sensor positions must be finite")
        if sa == sb:
            raise ValueError(f"sensors A and B are at the same axial position {sa} m")
        if not np.isfinite(self.tool_position):
            raise ValueError("tool position must be finite")
        for name, w in (("amplifier", self.amplifier_bandwidth), ("sensor", self.sensor_bandwidth)):
            if w is not None and not (np.isfinite(w) and w > 0):
                raise ValueError(f"{name} bandwidth must be positive [rad/s], got {w}")
        if not (np.isfinite(self.loop_delay) and self.loop_delay >= 0):
            raise ValueError(f"loop delay must be non-negative [s], got {self.loop_delay}")

    @classmethod
    def collocated(
        cls,
        rotor: RotorModel,
        bearings: Bearings,
        tool_position: float,
        amplifier_bandwidth: float | None = None,
        sensor_bandwidth: float | None = None,
        loop_delay: float = 0.0,
        tool_modes: ModalStructure | None = None,
    ) -> AmbSpindle:
        """Sensors at the bearings."""
        return cls(
            rotor,
            bearings,
            bearings.a_position,
            bearings.b_position,
            tool_position,
            amplifier_bandwidth,
            sensor_bandwidth,
            loop_delay,
            tool_modes,
        )

    # ------------------------------------------------------------------ geometry, loop

    @property
    def rigid_rotor(self) -> Rotor:
        """The rigid rotor of the same mass properties (the rotor itself if rigid)."""
        return self.rotor.rigid_rotor()

    @property
    def flexible(self) -> bool:
        """The rotor has bending coordinates."""
        return bool(np.any(self.rotor.bending))

    def sensor_map(self) -> NDArray[np.float64]:
        """``T_s``: ``q`` → sensed ``[xA, xB, yA, yB]`` [m], shape (4, n)."""
        return self.rotor.station_map(self.sensor_a_position, self.sensor_b_position)

    def bearing_map(self) -> NDArray[np.float64]:
        """``T_b``: ``q`` → bearing displacements ``[xA, xB, yA, yB]`` [m], shape (4, n)."""
        return self.rotor.station_map(self.bearings.a_position, self.bearings.b_position)

    def rigid_bearings(self) -> Bearings:
        """The bearings at their positions from the centre of mass (the rigid rotor's
        frame, where controllers are designed); ``bearings`` itself for a rigid rotor."""
        a, b = self.bearings.a_position, self.bearings.b_position
        za, zb = float(self.rotor.rotor_frame(a)), float(self.rotor.rotor_frame(b))
        if (za, zb) == (a, b):
            return self.bearings
        return dataclasses.replace(self.bearings, a_position=za, b_position=zb)

    def rigid_sensor_map(self) -> NDArray[np.float64]:
        """The rigid rotor's ``T_s`` (4, 4) at the sensors, from the centre of mass: the
        map a controller assumes (:meth:`sensor_map` for a rigid rotor)."""
        za = float(self.rotor.rotor_frame(self.sensor_a_position))
        zb = float(self.rotor.rotor_frame(self.sensor_b_position))
        return station_map(za, zb)

    def law(self, controller: Controller) -> ControlLaw:
        """The controller's 4×4 law ``K_c(s)`` for this geometry (rigid-rotor maps)."""
        return controller.law(self.rigid_bearings(), self.rigid_sensor_map())

    def loop_filter(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``H(iω) = H_amp H_sens e^{−iωτ}`` [-], shape of ``omega`` [rad/s]."""
        w = np.asarray(omega, dtype=float)
        return (
            low_pass(w, self.amplifier_bandwidth)
            * low_pass(w, self.sensor_bandwidth)
            * np.exp(-1j * w * self.loop_delay)
        )

    def _stiffness_parts(
        self, controller: Controller, omega: NDArray[np.float64]
    ) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.complex128]]:
        """``Z0(ω)`` (n_w, n, n) without gyroscopics, ``G(1)`` (n, n), ``K_c(iω)`` (n_w, 4, 4)."""
        tb, ts = self.bearing_map(), self.sensor_map()
        kc = self.law(controller).transfer(omega)
        h = self.loop_filter(omega)[:, None, None]
        z0 = (
            -(omega**2)[:, None, None] * self.rotor.mass_matrix()
            - self.bearings.ks * tb.T @ tb
            + self.bearings.ki * tb.T @ (h * kc) @ ts
        )
        if self.flexible:
            c, k = self.rotor.damping_matrix(), self.rotor.stiffness_matrix()
            z0 = z0 + (1j * omega[:, None, None] * c + k)
        return z0, self.rotor.gyroscopic(1.0), kc

    @staticmethod
    def _solve(
        z0: NDArray[np.complex128],
        g1: NDArray[np.float64],
        omega: NDArray[np.float64],
        speed: NDArray[np.float64],
        left: NDArray[np.complex128],
        right: NDArray[np.complex128],
    ) -> NDArray[np.complex128]:
        """``left Z⁻¹ right`` for ``Z = Z0(ω) + iωΩ G(1)``, shape (n_Ω, n_w, p, k).

        left broadcasts to (n_w, p, n), right to (n_w, n, k). Batched in blocks of at
        most :data:`CHUNK` 4×4 solves' memory.
        """
        n_w = omega.size
        left = np.broadcast_to(left, (n_w, *left.shape[-2:]))
        right = np.broadcast_to(right, (n_w, *right.shape[-2:]))
        out = np.empty((speed.size, n_w, left.shape[-2], right.shape[-1]), dtype=complex)
        chunk = max(1, CHUNK * 16 // g1.shape[-1] ** 2)
        w_step = min(n_w, chunk) or 1
        s_step = max(1, chunk // max(n_w, 1))
        for w0 in range(0, n_w, w_step):
            ws = slice(w0, w0 + w_step)
            for s0 in range(0, speed.size, s_step):
                ss = slice(s0, s0 + s_step)
                z = z0[None, ws] + (1j * speed[ss, None] * omega[None, ws])[..., None, None] * g1
                rhs = np.broadcast_to(right[ws], (*z.shape[:2], *right.shape[-2:]))
                x = np.linalg.solve(z, rhs)
                out[ss, ws] = left[ws] @ x
        return out

    # ------------------------------------------------------------------ frequency domain

    def point_frf(
        self,
        controller: Controller,
        omega: ArrayLike,
        rotor_speed: ArrayLike,
        output_position: float,
        input_position: float,
        frame: str = "milling",
    ) -> NDArray[np.complex128]:
        """Receptance from a force at ``input_position`` to the displacement at
        ``output_position`` [m], shape (n_Ω, n_w, 2, 2) complex [m/N].

        omega : (n_w,) [rad/s]; rotor_speed : (n_Ω,) or scalar [rad/s];
        frame : 'milling' (x_m = x_r, y_m = −y_r) or 'rotor'.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        z0, g1, _ = self._stiffness_parts(controller, w)
        left = self.rotor.point_map(output_position).astype(complex)
        right = self.rotor.point_map(input_position).T.astype(complex)
        g = self._solve(z0, g1, w, speed, left, right)
        if frame == "rotor":
            return g
        if frame != "milling":
            raise ValueError(f"frame must be 'milling' or 'rotor', got {frame!r}")
        return to_milling_frame(g)

    def tool_frf(
        self, controller: Controller, omega: ArrayLike, rotor_speed: ArrayLike
    ) -> NDArray[np.complex128]:
        """Tool-point FRF in the milling frame, shape (n_Ω, n_w, 2, 2) complex [m/N].

        omega : (n_w,) [rad/s]; rotor_speed : (n_Ω,) or scalar [rad/s]. The spindle-nose
        receptance plus that of the tool modes, if any.
        """
        g = self._spindle_frf(controller, omega, rotor_speed)
        if self.tool_modes is not None:
            g = g + self.tool_modes.frf(np.atleast_1d(np.asarray(omega, dtype=float)))
        return g

    def _spindle_frf(
        self, controller: Controller, omega: ArrayLike, rotor_speed: ArrayLike
    ) -> NDArray[np.complex128]:
        """Closed-loop receptance at ``tool_position`` without the tool modes (tool_frf)."""
        z = self.tool_position
        if self.loop_delay > 0 and self.flexible:
            return self._station_closure(controller, omega, rotor_speed)
        if self.loop_delay > 0:
            # e^{−iωτ} has no finite pole–residue form: solve Z(iω) per frequency.
            return self.point_frf(controller, omega, rotor_speed, z, z)
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        out = np.empty((speed.size, w.size, 2, 2), dtype=complex)
        # The static point ω = 0 stays with the solves: they keep its structural zeros
        # exact (the pole sum leaves ~1e-15 of round-off) and an integrator's K_c(0) = ∞.
        static = w == 0
        has_static = bool(static.any())
        moving = w[~static] if has_static else w
        a0, a1, b, c = self._closed_loop(controller, pade_order=1)
        for k, spin in enumerate(speed):
            modal = pole_residue(a0 + spin * a1, b, c)
            if modal is None:  # nearly defective: fall back to the exact solves
                out[k] = self.point_frf(controller, w, spin, z, z)[0]
            elif has_static:
                out[k, ~static] = sum_of_poles(*modal, moving)
                out[k, static] = self.point_frf(controller, w[static], spin, z, z)[0]
            else:  # no masked copy of the (n_w, 2, 2) result
                out[k] = sum_of_poles(*modal, moving)
        return out

    def _station_closure(
        self, controller: Controller, omega: ArrayLike, rotor_speed: ArrayLike
    ) -> NDArray[np.complex128]:
        """:meth:`_spindle_frf` of a flexible rotor with a loop delay: the structure's
        pole–residue receptances closed at the stations (:mod:`lobes.amb.station_loop`),
        not an n×n solve per frequency. The static point and any speed whose eigenvectors
        are too ill-conditioned go to :meth:`point_frf`."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        z = self.tool_position
        static = w == 0
        moving = w[~static]
        loop = self.bearings.ki * (
            self.loop_filter(moving)[:, None, None] * self.law(controller).transfer(moving)
        )
        maps = (self.rotor.point_map(z), self.sensor_map(), self.bearing_map())
        g, failed = station_closure_frf(self.rotor, maps, self.bearings.ks, loop, moving, speed)
        out = np.empty((speed.size, w.size, 2, 2), dtype=complex)
        out[:, ~static] = g
        if static.any():
            out[:, static] = self.point_frf(controller, w[static], speed, z, z, frame="rotor")
        if failed.any():
            out[failed] = self.point_frf(controller, w, speed[failed], z, z, frame="rotor")
        return to_milling_frame(out)

    def output_sensitivity(
        self, controller: Controller, omega: ArrayLike, rotor_speed: ArrayLike
    ) -> NDArray[np.complex128]:
        """Output sensitivity ``S_o = (I + P K_c)⁻¹`` at the sensors, (n_Ω, n_w, 4, 4) [-].

        ``P = H T_s Z_ol⁻¹ T_bᵀ ki`` is the plant from current command to sensed output
        (amplifier, sensor and delay included), ``Z_ol = −ω²M + iωG − T_bᵀ ks T_b``.
        ``S_o[j, j]`` is what ISO 14839-3 measures: a disturbance injected at the sensor
        output of axis ``j``, all loops closed. Evaluated as
        ``I − H T_s Z⁻¹ T_bᵀ ki K_c`` (push-through identity) so that the open-loop
        poles, on the imaginary axis for a gyroscopically stabilized rotor, do no harm.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        if self.loop_delay == 0:
            # A finite state space (no delay): ``S_o = I + Cs (sI − A)⁻¹ Bs`` in pole–residue
            # form, one eigen-decomposition per rotor speed instead of a solve per frequency.
            a0, a1, _, _, bs, cs = self.closed_loop_ports(controller, pade_order=1)
            if np.isfinite(bs).all():
                out = np.empty((speed.size, w.size, 4, 4), dtype=complex)
                for k, spin in enumerate(speed):
                    modal = pole_residue(a0 + spin * a1, bs, cs)
                    if modal is None:
                        out[k] = self._sensitivity_solved(controller, w, spin[None])[0]
                    else:
                        out[k] = np.eye(4) + sum_of_poles(*modal, w)
                return out
        return self._sensitivity_solved(controller, w, speed)

    def _sensitivity_solved(
        self, controller: Controller, w: NDArray[np.float64], speed: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """:meth:`output_sensitivity` by a 4×4 solve per frequency and rotor speed."""
        z0, g1, kc = self._stiffness_parts(controller, w)
        h = self.loop_filter(w)[:, None, None]
        left = h * self.sensor_map()
        right = self.bearings.ki * self.bearing_map().T @ kc
        return np.eye(4) - self._solve(z0, g1, w, speed, left, right)

    def sensitivity_peaks(
        self, controller: Controller, rotor_speed: ArrayLike, omega: ArrayLike
    ) -> NDArray[np.float64]:
        """Peak ``|S_o[j, j]|`` over ``omega`` [rad/s] per sensed axis ``[xA, xB, yA, yB]``.

        Shape ``(4,)`` for a scalar ``rotor_speed`` [rad/s], else (n_Ω, 4). The diagonal of
        the output sensitivity matrix (see :meth:`output_sensitivity`); grade with
        :func:`iso_zone`. The peak is only as good as the ``omega`` grid.
        """
        s = self.output_sensitivity(controller, omega, rotor_speed)
        peaks = np.abs(np.diagonal(s, axis1=-2, axis2=-1)).max(axis=1)
        return np.asarray(peaks[0] if np.ndim(rotor_speed) == 0 else peaks, dtype=float)

    # ------------------------------------------------------------------ state space

    def _closed_loop(
        self, controller: Controller, pade_order: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``A(Ω) = A0 + Ω A1``, ``B``, ``C`` of the closed loop (milling-frame tool port).

        States, in order: q (n), q̇ (n), sensor filter (4, if any), Padé delay (4·order, if
        τ > 0), controller (integrators, derivative filters), amplifier (4, if any).
        """
        a0, a1, b, c, _, _ = self.closed_loop_ports(controller, pade_order)
        return a0, a1, b, c

    def closed_loop_ports(self, controller: Controller, pade_order: int = 6) -> _Ports:
        """``(A0, A1, B, C, Bs, Cs)``: the closed loop ``A(Ω) = A0 + Ω A1`` [SI], shape
        (n, n) each, with two ports. Tool: force (2,) [N] in by ``B`` (n, 2), displacement
        [m] out by ``C`` (2, n), milling frame, tool modes excluded. Sensitivity: a
        disturbance ``d`` [m] added to the controller's input by ``Bs`` (n, 4), that
        input out by ``Cs`` (4, n), so ``S_o(s) = I + Cs (sI − A)⁻¹ Bs``
        (:meth:`output_sensitivity`; the filters are scalar per axis and commute).

        The sensitivity port needs a filtered derivative: a pure one would differentiate
        ``d``. States as in ``_closed_loop``.
        """
        m_inv = np.linalg.inv(self.rotor.mass_matrix())
        tb = self.bearing_map()
        ks, ki = self.bearings.ks, self.bearings.ki
        real = self.law(controller).realization()
        pade = pade_channels(self.loop_delay, pade_order) if self.loop_delay > 0 else None
        n_q = self.rotor.n_coordinates
        lay = _StateLayout(
            {
                "q": n_q,
                "v": n_q,
                "sens": 0 if self.sensor_bandwidth is None else 4,
                "pade": 0 if pade is None else pade[0].shape[0],
                "ctrl": real.a.shape[0],
                "amp": 0 if self.amplifier_bandwidth is None else 4,
            }
        )
        n, idx, sel = lay.n, lay.idx, lay.sel
        a0 = np.zeros((n, n))
        a0[idx["q"]] = sel("v")
        y = self._controller_input(a0, lay, pade)
        # ẏ = y·Ẋ uses only the rows of q, sensor and Padé states, filled above, which do
        # not depend on the current: a pure derivative is a state feedback here.
        y_dot = y @ a0
        current = self._coil_current(a0, lay, real, y, y_dot)
        a0[idx["v"]] = m_inv @ (ks * tb.T @ tb @ sel("q") + ki * tb.T @ current)
        if self.flexible:
            elastic = self.rotor.stiffness_matrix() @ sel("q")
            a0[idx["v"]] -= m_inv @ (elastic + self.rotor.damping_matrix() @ sel("v"))
        a1 = np.zeros((n, n))
        a1[idx["v"]] = -m_inv @ self.rotor.gyroscopic(1.0) @ sel("v")
        t_tool = self.rotor.point_map(self.tool_position)
        b = np.zeros((n, 2))
        b[idx["v"]] = m_inv @ t_tool.T @ ROTOR_TO_MILLING.T
        c = ROTOR_TO_MILLING @ t_tool @ sel("q")
        return a0, a1, b, c, self._disturbance_input(lay, real, m_inv), y

    def _controller_input(
        self,
        a0: NDArray[np.float64],
        lay: _StateLayout,
        pade: tuple[NDArray[np.float64], ...] | None,
    ) -> NDArray[np.float64]:
        """The controller input ``y`` (after sensor filter and delay) as a map from the
        state, (4, n) [m per state unit]; fills the sensor and Padé rows of ``a0``.
        ``pade``: :func:`pade_channels` (A, B, C, D of the four channels), None: no delay."""
        idx, sel = lay.idx, lay.sel
        ts = self.sensor_map()
        if self.sensor_bandwidth is None:
            y_s = ts @ sel("q")
        else:
            ws = self.sensor_bandwidth
            a0[idx["sens"]] = ws * (ts @ sel("q") - sel("sens"))
            y_s = sel("sens")
        if pade is None:
            return y_s
        pa, pb, pc, pd = pade  # the four channels' Padé realizations, block by block
        a0[idx["pade"]] = pa @ sel("pade") + pb @ y_s
        return pc @ sel("pade") + pd @ y_s

    def _coil_current(
        self,
        a0: NDArray[np.float64],
        lay: _StateLayout,
        real: ControllerRealization,
        y: NDArray[np.float64],
        y_dot: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The coil current as a map from the state, (4, n) [A per state unit], from the
        controller input ``y`` and its rate ``y_dot``; fills the controller and amplifier
        rows of ``a0``."""
        idx, sel = lay.idx, lay.sel
        if real.a.shape[0]:
            a0[idx["ctrl"]] = real.a @ sel("ctrl") + real.b @ y
        i_cmd = -(real.c @ sel("ctrl") + real.d @ y + real.e @ y_dot)
        if self.amplifier_bandwidth is None:
            return i_cmd
        wa = self.amplifier_bandwidth
        a0[idx["amp"]] = wa * (i_cmd - sel("amp"))
        return sel("amp")

    def _disturbance_input(
        self, lay: _StateLayout, real: ControllerRealization, m_inv: NDArray[np.floating[Any]]
    ) -> NDArray[np.float64]:
        """``Bs`` (n, 4): a disturbance added to the controller input enters like ``y``,
        the controller states through ``real.b``, the command through ``real.d``; all nan
        with a pure derivative (no finite sensitivity port, see
        :meth:`closed_loop_ports`)."""
        bs = np.zeros((lay.n, 4))
        bs[lay.idx["ctrl"]] = real.b
        if self.amplifier_bandwidth is None:
            bs[lay.idx["v"]] = -m_inv @ (self.bearings.ki * self.bearing_map().T @ real.d)
        else:
            bs[lay.idx["amp"]] = -self.amplifier_bandwidth * real.d
        if np.any(real.e):
            bs = np.full((lay.n, 4), np.nan)
        return bs

    def state_space(
        self, controller: Controller, rotor_speed: float, pade_order: int = 6
    ) -> StateSpace:
        """Closed loop as ``ẋ = A x + B f``, ``u = C x``: tool force ``f`` [N] in, tool
        displacement ``u`` [m] out, both in the milling frame; ``rotor_speed`` [rad/s].

        The loop delay becomes a Padé approximant of ``pade_order`` per axis
        (``control.pade``); the other elements are exact. Tool modes, if any, are modal
        states after the closed loop's, driven by the same force, their displacement
        added to the output.
        """
        a0, a1, b, c = self._closed_loop(controller, pade_order)
        ss = StateSpace(a0 + float(rotor_speed) * a1, b, c)
        if self.tool_modes is None:
            return ss
        tool = self.tool_modes.state_space()
        n, m = ss.a.shape[0], tool.a.shape[0]
        a = np.zeros((n + m, n + m))
        a[:n, :n], a[n:, n:] = ss.a, tool.a
        return StateSpace(a, np.vstack([ss.b, tool.b]), np.hstack([ss.c, tool.c]))

    # ------------------------------------------------------------------ modes

    def _blas(self) -> AbstractContextManager[Any]:
        """One BLAS thread for a flexible rotor's eigenproblems (~100 states, one per rotor
        speed): on a busy 2-core machine BLAS threads made them ~20× slower (measured)."""
        return threadpool_limits(limits=1, user_api="blas") if self.flexible else nullcontext()

    def poles(
        self, controller: Controller, rotor_speed: ArrayLike, pade_order: int = 6
    ) -> NDArray[np.complex128]:
        """Poles of :meth:`state_space` [rad/s], shape (n_Ω, n), at each rotor speed
        (n_Ω,) [rad/s]: the closed loop's, then the tool modes' (which do not move)."""
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        a0, a1, _, _ = self._closed_loop(controller, pade_order)
        with self._blas():
            lam = np.linalg.eigvals(a0 + speed[:, None, None] * a1).astype(complex)
        if self.tool_modes is None:
            return lam
        tool = np.linalg.eigvals(self.tool_modes.state_space().a).astype(complex)
        return np.concatenate([lam, np.broadcast_to(tool, (speed.size, tool.size))], axis=1)

    def _eig(
        self, controller: Controller, rotor_speed: ArrayLike, pade_order: int
    ) -> tuple[NDArray[np.float64], NDArray[np.complex128], NDArray[np.complex128]]:
        speed = np.atleast_1d(np.asarray(rotor_speed, dtype=float))
        a0, a1, _, _ = self._closed_loop(controller, pade_order)
        with self._blas():
            lam, vec = np.linalg.eig(a0 + speed[:, None, None] * a1)
        return speed, lam, vec

    def oscillatory_roots(
        self, controller: Controller, rotor_speed: float, pade_order: int = 6
    ) -> NDArray[np.complex128]:
        """Roots λ [rad/s] of the oscillatory closed-loop modes at ``rotor_speed`` [rad/s]
        (upper half plane), by ascending |λ|: :meth:`closed_loop_modes` without the whirl
        analysis (which costs a scipy import and a basis rotation for repeated roots)."""
        _, lam, _ = self._eig(controller, rotor_speed, pade_order)
        lam = lam[0][lam[0].imag > OSCILLATORY * np.abs(lam[0])]
        return np.asarray(lam[np.argsort(np.abs(lam), kind="stable")])

    def natural_frequencies(
        self, controller: Controller, rotor_speed: float, pade_order: int = 6
    ) -> NDArray[np.float64]:
        """Natural frequencies |λ| [rad/s] of the oscillatory closed-loop modes, ascending."""
        return np.abs(self.oscillatory_roots(controller, rotor_speed, pade_order))

    def closed_loop_modes(
        self, controller: Controller, rotor_speed: float, pade_order: int = 6
    ) -> ClosedLoopModes:
        """Oscillatory closed-loop modes at ``rotor_speed`` [rad/s].

        Roots with damping ratio ≥ 0.99 (filter, amplifier, sensor, integrator, Padé or
        over-damped) are left out; :meth:`check_stable` checks every root. Repeated roots
        (at ``Ω = 0``, or isotropic translation under modal decoupling) are split into one
        forward and one backward circular whirl.
        """
        speed, lam, vec = self._eig(controller, rotor_speed, pade_order)
        return oscillatory_modes(self.rotor, lam[0], vec[0], float(speed[0]))

    def campbell(
        self, controller: Controller, rotor_speeds: ArrayLike, pade_order: int = 6
    ) -> Campbell:
        """Oscillatory closed-loop modes at each of ``rotor_speeds`` (n_speed,) [rad/s]; on a
        flexible rotor those up to its model's band (``rotor.max_frequency``) only."""
        speed, lam, vec = self._eig(controller, rotor_speeds, pade_order)
        # one small eigenproblem per speed (already batched above), not per frequency
        modes = [
            oscillatory_modes(self.rotor, lam[k], vec[k], float(speed[k]))
            for k in range(speed.size)
        ]
        top = self.rotor.max_frequency
        keep = [md.natural_frequency <= top for md in modes]
        n_mode = max((int(np.count_nonzero(k)) for k in keep), default=0)
        shape = (speed.size, n_mode)
        freq, nat, zeta = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
        whirl = np.full(shape, "", dtype="<U8")
        bending = np.zeros(shape, dtype=bool)
        for k, (md, sel) in enumerate(zip(modes, keep, strict=True)):
            n = int(np.count_nonzero(sel))
            freq[k, :n], nat[k, :n], zeta[k, :n] = (
                md.damped_frequency[sel],
                md.natural_frequency[sel],
                md.damping_ratio[sel],
            )
            whirl[k, :n] = np.asarray(md.whirl)[sel]
            bending[k, :n] = md.bending[sel]
        return Campbell(speed, freq, nat, zeta, whirl, bending=bending, max_frequency=top)

    def check_stable(
        self, controller: Controller, rotor_speed: ArrayLike, name: str, pade_order: int = 6
    ) -> None:
        """Raise :class:`UnstableLoopError` (for controller ``name``) if the closed loop has a root
        with damping ratio ≤ 1e-9 at any of ``rotor_speed`` [rad/s] (delay as Padé)."""
        speed, lam, vec = self._eig(controller, rotor_speed, pade_order)
        mag = np.abs(lam)
        zeta = np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 0.0)
        bad = zeta <= STABILITY_MARGIN
        if not bad.any():
            return
        zeta_bad = np.where(bad, zeta, np.inf)
        k_speed, k_mode = np.unravel_index(np.argmin(zeta_bad), zeta.shape)
        f_hz = hz(float(mag[k_speed, k_mode]))
        kind = "mode"
        if self.flexible:
            share = bending_share(self.rotor, vec[k_speed][:, [k_mode]])[0]
            kind = "bending mode" if share > 0.5 else "main-class mode"
        raise UnstableLoopError(
            name,
            f"closed loop unstable at {rpm(float(speed[k_speed])):g} rpm: {kind} at "
            f"{f_hz:.1f} Hz has damping ratio {zeta[k_speed, k_mode]:.3g}",
        )


def kw_correction_frf(
    spindle: AmbSpindle,
    controller: Controller,
    omega: ArrayLike,
    rotor_speed: ArrayLike,
    kw: float,
) -> NDArray[np.complex128]:
    """Qiao & Tang's (2020) tool FRF (Eqs. 31–33), to reproduce the paper; prefer ``tool_frf``.

    The paper applies the cutting force at bearing B and takes the tool displacement as
    ``x_cw = kw x_mB`` (its dynamic chip is ``Δe = [kw Δx_B, Δy_B]``, y unscaled):
    ``G = diag(kw, 1) G_B`` with ``G_B`` the bearing-B point receptance, milling frame,
    shape (n_Ω, n_w, 2, 2) [m/N]. The paper gives ``kw`` [-] no derivation or value.
    """
    zb = spindle.bearings.b_position
    g = spindle.point_frf(controller, omega, rotor_speed, zb, zb)
    return np.diag([kw, 1.0]) @ g
