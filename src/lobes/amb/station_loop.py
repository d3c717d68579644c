"""Tool FRF of a flexible rotor's AMB loop by closing it at the stations (docs/theory.md §9).

The loop's dynamic stiffness ``Z = Z_s + T_bᵀ W T_s`` (n×n, :mod:`lobes.amb.spindle`) is a
structure ``Z_s = −ω²M + iω(C + ΩG) + K − ks T_bᵀT_b`` closed through four bearing axes by
``W(iω) = ki H(iω) K_c(iω)``. The structure is a finite state space for every loop delay, so
its receptances between the stations come from one eigen-decomposition per rotor speed
(:func:`lobes.amb.pole_residue.pole_residue`), and the loop closes by a 4×4 solve per
frequency, however many modal coordinates the rotor has.

The open structure has the bearings' negative stiffness: real poles and, spinning, rigid
modes with no damping at all, which a pole sum cannot be trusted near. So a fictitious
collocated spring and damper ``S(s) = k0 + d0 s`` per bearing axis is added to it and taken
away again in the loop: ``Z = (Z_s + T_bᵀ S T_b) + T_bᵀ [W, −S] [T_s; T_b]``. With
``R = P (Z_s + T_bᵀ S T_b)⁻¹ Qᵀ`` from the forces at the tool and bearings to the
displacements at the tool, sensors and bearings, and ``V = [W, −S]`` on the last eight,

    G_tool = R_tt − R_tb (I + V R_mb)⁻¹ V R_mt      (Woodbury's identity, exact)

where ``m`` are the eight measured rows. The result does not depend on ``S``: it only has
to make the stabilized structure well damped.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lobes._threads import single_blas_thread
from lobes.amb.pole_residue import pole_residue, sum_of_poles
from lobes.amb.rotor import RotorModel

__all__ = ["station_closure_frf"]


def _stabilizer(rotor: RotorModel, ks: float) -> tuple[float, float]:
    """``(k0 [N/m], d0 [N s/m])`` per bearing axis: twice the negative stiffness (a net
    +ks) and the rigid rotor's critical damping at ``ω0 = sqrt(2 ks/m)``."""
    m = rotor.rigid_rotor().mass
    return 2.0 * ks, float(np.sqrt(2.0 * ks * m))


@single_blas_thread  # one small eigenproblem and many 4×4 solves per speed
def station_closure_frf(
    rotor: RotorModel,
    maps: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    ks: float,
    loop: NDArray[np.complex128],
    omega: NDArray[np.float64],
    speed: NDArray[np.float64],
) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
    """Rotor-frame tool receptance [m/N], shape (n_Ω, n_w, 2, 2), and a mask (n_Ω,) of the
    speeds it could not give (eigenvectors too ill-conditioned: solve those directly).

    rotor : the structure (:class:`lobes.amb.rotor.RotorModel`)
    maps : ``(T_t (2, n), T_s (4, n), T_b (4, n))``, tool, sensor and bearing maps
    ks : bearing negative stiffness [N/m]
    loop : ``W(iω) = ki H K_c``, (n_w, 4, 4) [N/m]: bearing force ``−W y`` for sensed ``y``
    omega : (n_w,) [rad/s], no 0 where ``W`` is infinite; speed : (n_Ω,) [rad/s]
    """
    tt, ts, tb = maps
    n = rotor.n_coordinates
    k0, d0 = _stabilizer(rotor, ks)
    m_inv = np.linalg.inv(rotor.mass_matrix())
    stiff = rotor.stiffness_matrix() + (k0 - ks) * tb.T @ tb
    damp = rotor.damping_matrix() + d0 * tb.T @ tb
    a0 = np.zeros((2 * n, 2 * n))
    a0[:n, n:] = np.eye(n)
    a0[n:, :n] = -m_inv @ stiff
    a0[n:, n:] = -m_inv @ damp
    a1 = np.zeros((2 * n, 2 * n))
    a1[n:, n:] = -m_inv @ rotor.gyroscopic(1.0)
    b = np.zeros((2 * n, 6))
    b[n:] = m_inv @ np.vstack([tt, tb]).T
    c = np.zeros((10, 2 * n))
    c[:, :n] = np.vstack([tt, ts, tb])
    # V = [W, −S] on the measured rows [y_s; u_b], per frequency
    v = np.zeros((omega.size, 4, 8), dtype=complex)
    v[:, :, :4] = loop
    v[:, :, 4:] = -(k0 + 1j * omega * d0)[:, None, None] * np.eye(4)
    out = np.empty((speed.size, omega.size, 2, 2), dtype=complex)
    failed = np.zeros(speed.size, dtype=bool)
    eye = np.eye(4)
    for k, spin in enumerate(speed):
        modal = pole_residue(a0 + spin * a1, b, c)
        if modal is None:
            failed[k] = True
            continue
        r = sum_of_poles(*modal, omega)  # (n_w, 10, 6)
        r_tt, r_tb = r[:, :2, :2], r[:, :2, 2:]
        r_mt, r_mb = r[:, 2:, :2], r[:, 2:, 2:]
        x = np.linalg.solve(eye + v @ r_mb, v @ r_mt)  # (n_w, 4, 2)
        out[k] = r_tt - r_tb @ x
    return out, failed
