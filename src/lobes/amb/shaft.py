"""Beam finite elements of a flexible rotor: Timoshenko shaft elements and rigid disks.

Each node carries ``[x, y, θx, θy]`` [m, m, rad, rad] in the rotor frame of
docs/theory.md §1, so that a rigid motion reads ``x(z) = x + z θy``, ``y(z) = y − z θx``:
the slopes are ``dx/dz = θy`` and ``dy/dz = −θx``. Node ``n``'s DOFs are ``4n .. 4n+3``.

The element (Nelson (1980), "A finite rotating shaft element using Timoshenko beam
theory", J. Mech. Des. 102; Friswell et al. (2010), *Dynamics of Rotating Machines*, §5.4)
interpolates the deflection ``w`` and the section rotation ``ψ`` of each plane with the
static solution of Timoshenko's beam (constant shear, linear bending moment), so the
stiffness is exact for end loads and rigid motions are reproduced exactly. The matrices are
integrated from those shape functions by 4-point Gauss quadrature (exact: polynomials of
degree ≤ 6), all elements at once:

    M = ∫ ρA Nwᵀ Nw + ρI Nψᵀ Nψ dz                translational and rotary inertia
    K = ∫ EI Nψ'ᵀ Nψ' + κGA (Nw' − Nψ)ᵀ (Nw' − Nψ) dz
    G = ∫ ρIp (Nθxᵀ Nθy − Nθyᵀ Nθx) dz            Ip = 2I for a circular section

with ``M q̈ + (C + Ω G) q̇ + K q = f`` for a spin ``Ω`` [rad/s] about +z. ``G`` has the
rigid rotor's sign (``G[θx, θy] = +Jz``, :meth:`lobes.amb.rotor.Rotor.gyroscopic`). The
shear coefficient of a hollow circular section is Cowper's (1966), "The shear coefficient
in Timoshenko's beam theory", J. Appl. Mech. 33 (:func:`shear_coefficient`).

Axial positions here are along the shaft's own axis (``s``, + towards the tool); the
centre of mass is computed (:class:`MassProperties`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DEFAULT_ELEMENTS",
    "Disk",
    "MassProperties",
    "Material",
    "Section",
    "ShaftModel",
    "build_shaft",
    "element_matrices",
    "mass_properties",
    "shear_coefficient",
]

DEFAULT_ELEMENTS = 40
"""Default mesh: elements at most (shaft length)/40 long, and every section in at least two;
the first four bending frequencies of a stepped spindle shaft are then within 0.1% of the
converged mesh. They converge at second order in the element length (the element's shear
force is constant along it), so halving the elements divides that error by four."""

# 4-point Gauss–Legendre on [0, 1]: exact for polynomials of degree ≤ 7.
_G_X, _G_W = np.polynomial.legendre.leggauss(4)
_XI = 0.5 * (_G_X + 1.0)
_WEIGHT = 0.5 * _G_W

# DOFs of a two-node element, [x1, y1, θx1, θy1, x2, y2, θx2, θy2], seen by each plane's
# [w1, ψ1, w2, ψ2]: the xz plane has (w, ψ) = (x, θy), the yz plane (y, −θx).
_X_PLANE = np.zeros((4, 8))
_X_PLANE[[0, 1, 2, 3], [0, 3, 4, 7]] = 1.0
_Y_PLANE = np.zeros((4, 8))
_Y_PLANE[[0, 1, 2, 3], [1, 2, 5, 6]] = [1.0, -1.0, 1.0, -1.0]


@dataclass(frozen=True)
class Material:
    """Isotropic, linear elastic shaft material.

    youngs_modulus : float   E [Pa]
    density : float          ρ [kg/m³]
    poisson_ratio : float    ν [-], in (−1, 0.5)
    """

    youngs_modulus: float
    density: float
    poisson_ratio: float

    def __post_init__(self) -> None:
        _positive("Young's modulus", self.youngs_modulus)
        _positive("density", self.density)
        if not (np.isfinite(self.poisson_ratio) and -1 < self.poisson_ratio < 0.5):
            raise ValueError(f"Poisson's ratio must lie in (-1, 0.5), got {self.poisson_ratio}")

    @property
    def shear_modulus(self) -> float:
        """``G = E / (2 (1 + ν))`` [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Section:
    """A hollow (or solid: ``inner_diameter = 0``) cylindrical length of shaft.

    start, end : float        axial positions along the shaft [m], start < end
    outer_diameter : float    [m]
    inner_diameter : float    [m], 0 ≤ inner < outer
    """

    start: float
    end: float
    outer_diameter: float
    inner_diameter: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.start) and np.isfinite(self.end) and self.start < self.end):
            raise ValueError(f"a section must start before it ends, got {self.start}..{self.end}")
        _positive("outer diameter", self.outer_diameter)
        if not (
            np.isfinite(self.inner_diameter) and 0 <= self.inner_diameter < self.outer_diameter
        ):
            raise ValueError(
                f"inner diameter {self.inner_diameter} must be ≥ 0 and below the outer "
                f"{self.outer_diameter}"
            )

    @property
    def length(self) -> float:
        """[m]"""
        return self.end - self.start

    @property
    def area(self) -> float:
        """Cross-section area A [m²]."""
        return np.pi / 4 * (self.outer_diameter**2 - self.inner_diameter**2)

    @property
    def area_moment(self) -> float:
        """Second moment of area about a diameter I [m⁴]; the polar one is 2I."""
        return np.pi / 64 * (self.outer_diameter**4 - self.inner_diameter**4)


@dataclass(frozen=True)
class Disk:
    """A rigid body fixed on the shaft (motor rotor, laminations, tool holder).

    position : float            axial position of its centre along the shaft [m]
    mass : float                [kg]
    transverse_inertia : float  about its own centre, about a diameter [kg m²]
    polar_inertia : float       about the spin axis [kg m²]
    """

    position: float
    mass: float
    transverse_inertia: float
    polar_inertia: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.position):
            raise ValueError("disk position must be finite")
        for name, v in (
            ("disk mass", self.mass),
            ("disk transverse inertia", self.transverse_inertia),
            ("disk polar inertia", self.polar_inertia),
        ):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be non-negative and finite, got {v}")


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties of shaft and disks.

    mass : float                 [kg]
    centre_of_mass : float       axial position along the shaft [m]
    transverse_inertia : float   about the centre of mass, about a diameter [kg m²]
    polar_inertia : float        about the spin axis [kg m²]
    """

    mass: float
    centre_of_mass: float
    transverse_inertia: float
    polar_inertia: float


@dataclass(frozen=True)
class ShaftModel:
    """Finite-element model of a free-free rotor (no bearing stiffness).

    nodes : ndarray, shape (n_node,)                 node positions along the shaft [m]
    mass : ndarray, shape (4 n_node, 4 n_node)       M [kg, kg m, kg m²]
    stiffness : ndarray, shape (4 n_node, 4 n_node)  K [N/m, N, N m/rad]
    gyroscopic : ndarray, shape (4 n_node, 4 n_node) G for Ω = 1 rad/s, skew [N m s/rad]
    section_of_element : ndarray of int, shape (n_node − 1,)   index into ``sections``
    sections : tuple of Section
    disks : tuple of Disk
    material : Material | None                        None: a model given by its matrices
                                                     (:func:`lobes.amb.ross.shaft_from_matrices`),
                                                     no sections; positions must be nodes
    properties : MassProperties

    DOFs node by node ``[x, y, θx, θy]``; ``M q̈ + (C + Ω G) q̇ + K q = f``.
    """

    nodes: NDArray[np.float64]
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    gyroscopic: NDArray[np.float64]
    section_of_element: NDArray[np.int64]
    sections: tuple[Section, ...]
    disks: tuple[Disk, ...]
    material: Material | None
    properties: MassProperties

    @property
    def n_dof(self) -> int:
        """4 per node."""
        return 4 * self.nodes.size

    def node_index(self, position: float) -> int:
        """The node at ``position`` [m] (to 1e-9 of the shaft length); ``ValueError`` if none."""
        tol = 1e-9 * (self.nodes[-1] - self.nodes[0])
        k = int(np.argmin(np.abs(self.nodes - position)))
        if abs(self.nodes[k] - position) > tol:
            raise ValueError(f"no node at {position} m")
        return k

    def rigid_modes(self) -> NDArray[np.float64]:
        """The rigid rotor's motions ``q = [x, y, θx, θy]`` about the centre of mass as
        nodal DOFs, shape (4 n_node, 4): node at ``s`` moves by ``T(s − s_c) q`` and turns
        by ``θ``. ``rigid_modesᵀ M rigid_modes = diag(m, m, J, J)`` exactly (the shape
        functions reproduce rigid motions)."""
        z = self.nodes - self.properties.centre_of_mass
        n = self.nodes.size
        phi = np.zeros((n, 4, 4))
        phi[:, 0, 0] = 1.0
        phi[:, 0, 3] = z
        phi[:, 1, 1] = 1.0
        phi[:, 1, 2] = -z
        phi[:, 2, 2] = 1.0
        phi[:, 3, 3] = 1.0
        return phi.reshape(4 * n, 4)

    def displacement_map(self, position: float) -> NDArray[np.float64]:
        """``[x(s), y(s)]`` [m] at ``position`` ``s`` [m] from the nodal DOFs, shape
        (2, 4 n_node): the element's own interpolation (exact at the nodes)."""
        s = float(position)
        lo, hi = self.nodes[0], self.nodes[-1]
        tol = 1e-9 * (hi - lo)
        if not (lo - tol <= s <= hi + tol):
            raise ValueError(f"position {s} m is off the shaft ({lo:g}..{hi:g} m)")
        if self.material is None:  # no element interpolation to use: nodes only
            k = self.node_index(s)
            out = np.zeros((2, self.n_dof))
            out[0, 4 * k], out[1, 4 * k + 1] = 1.0, 1.0
            return out
        e = int(np.clip(np.searchsorted(self.nodes, s, side="right") - 1, 0, self.nodes.size - 2))
        length = self.nodes[e + 1] - self.nodes[e]
        xi = np.clip((s - self.nodes[e]) / length, 0.0, 1.0)
        sec = self.sections[int(self.section_of_element[e])]
        phi = _shear_parameter(self.material, sec, np.array([length]))
        nw, _, _, _ = _shape_functions(np.array([xi]), np.array([length]), phi)
        row = nw[0, 0]  # (4,) over [w1, ψ1, w2, ψ2]
        out = np.zeros((2, self.n_dof))
        out[0, 4 * e : 4 * e + 8] = row @ _X_PLANE
        out[1, 4 * e : 4 * e + 8] = row @ _Y_PLANE
        return out


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


def shear_coefficient(poisson_ratio: ArrayLike, diameter_ratio: ArrayLike) -> NDArray[np.float64]:
    """Timoshenko shear coefficient κ [-] of a hollow circular section, Cowper (1966):

    ``κ = 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²)``, ``m = d_i/d_o`` [-]

    (solid: ``6(1+ν)/(7+6ν)``, 0.886 at ν = 0.3; thin tube: ``2(1+ν)/(4+3ν)``).
    """
    nu = np.asarray(poisson_ratio, dtype=float)
    m2 = np.asarray(diameter_ratio, dtype=float) ** 2
    a = (1 + m2) ** 2
    return np.asarray(6 * (1 + nu) * a / ((7 + 6 * nu) * a + (20 + 12 * nu) * m2))


def _shear_parameter(
    material: Material, section: Section, length: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``Φ = 12 EI / (κ G A L²)`` [-] of elements of ``length`` [m] in ``section``."""
    kappa = shear_coefficient(
        material.poisson_ratio, section.inner_diameter / section.outer_diameter
    )
    ei = material.youngs_modulus * section.area_moment
    kga = kappa * material.shear_modulus * section.area
    return np.asarray(12 * ei / (kga * length**2))


def _shape_functions(
    xi: NDArray[np.float64], length: NDArray[np.float64], phi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Timoshenko interpolation of one plane at ``xi`` (n_g,) for elements of ``length``
    and ``phi`` (n_el,): ``Nw``, ``dNw/dz``, ``Nψ``, ``dNψ/dz``, each (n_el, n_g, 4) over
    ``[w1, ψ1, w2, ψ2]`` (Friswell et al. (2010) §5.4.3)."""
    x = xi[None, :]
    L = length[:, None]
    p = phi[:, None]
    d = 1.0 + p
    x2, x3 = x * x, x * x * x
    nw = np.stack(
        [
            (1 - 3 * x2 + 2 * x3 + p * (1 - x)) / d,
            L * (x - 2 * x2 + x3 + p * (x - x2) / 2) / d,
            (3 * x2 - 2 * x3 + p * x) / d,
            L * (-x2 + x3 + p * (x2 - x) / 2) / d,
        ],
        axis=-1,
    )
    dnw = np.stack(
        [
            (-6 * x + 6 * x2 - p) / (L * d),
            (1 - 4 * x + 3 * x2 + p * (1 - 2 * x) / 2) / d,
            (6 * x - 6 * x2 + p) / (L * d),
            (-2 * x + 3 * x2 + p * (2 * x - 1) / 2) / d,
        ],
        axis=-1,
    )
    npsi = np.stack(
        [
            6 * (x2 - x) / (L * d),
            (1 - 4 * x + 3 * x2 + p * (1 - x)) / d,
            -6 * (x2 - x) / (L * d),
            (-2 * x + 3 * x2 + p * x) / d,
        ],
        axis=-1,
    )
    dnpsi = np.stack(
        [
            6 * (2 * x - 1) / (L * L * d),
            (-4 + 6 * x - p) / (L * d),
            -6 * (2 * x - 1) / (L * L * d),
            (-2 + 6 * x + p) / (L * d),
        ],
        axis=-1,
    )
    return nw, dnw, npsi, dnpsi


def element_matrices(
    length: ArrayLike,
    rho_a: ArrayLike,
    rho_i: ArrayLike,
    ei: ArrayLike,
    kappa_ga: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """One plane's Timoshenko element matrices over ``[w1, ψ1, w2, ψ2]``, each (n_el, 4, 4).

    length : (n_el,) [m]; rho_a : ρA [kg/m]; rho_i : ρI [kg m]; ei : EI [N m²];
    kappa_ga : κGA [N]. Returns ``(M_translational, M_rotary, K, R)`` with ``R = ∫ Nψᵀ Nψ dz``
    [m] (the rotary mass is ``ρI R``, the gyroscopic coupling ``2 ρI R``).
    """
    L = np.atleast_1d(np.asarray(length, dtype=float))
    ra, ri = np.asarray(rho_a, dtype=float), np.asarray(rho_i, dtype=float)
    eiv, kga = np.asarray(ei, dtype=float), np.asarray(kappa_ga, dtype=float)
    phi = 12 * eiv / (kga * L**2)
    nw, dnw, npsi, dnpsi = _shape_functions(_XI, L, phi)
    wl = _WEIGHT[None, :] * L[:, None]  # (n_el, n_g) quadrature weights [m]
    gamma = dnw - npsi
    mt = np.einsum("eg,egi,egj->eij", wl, nw, nw) * ra[..., None, None]
    r = np.einsum("eg,egi,egj->eij", wl, npsi, npsi)
    kb = np.einsum("eg,egi,egj->eij", wl, dnpsi, dnpsi) * eiv[..., None, None]
    ks = np.einsum("eg,egi,egj->eij", wl, gamma, gamma) * kga[..., None, None]
    return mt, r * ri[..., None, None], kb + ks, r


def mass_properties(
    sections: Sequence[Section], disks: Sequence[Disk], density: float
) -> MassProperties:
    """Mass, centre of mass, transverse and polar inertia of the sections (density ρ
    [kg/m³]) and disks, in closed form (a cylinder's ``J = ρ(I L + A L³/12)`` about its
    middle, parallel axes to the centre of mass)."""
    m_s = np.array([density * s.area * s.length for s in sections])
    z_s = np.array([0.5 * (s.start + s.end) for s in sections])
    j_s = np.array(
        [density * (s.area_moment * s.length + s.area * s.length**3 / 12) for s in sections]
    )
    jp_s = np.array([2 * density * s.area_moment * s.length for s in sections])
    m_d = np.array([d.mass for d in disks])
    z_d = np.array([d.position for d in disks])
    mass = float(m_s.sum() + m_d.sum())
    zc = float((m_s @ z_s + m_d @ z_d) / mass)
    jt = float(
        j_s.sum()
        + m_s @ (z_s - zc) ** 2
        + sum(d.transverse_inertia for d in disks)
        + m_d @ (z_d - zc) ** 2
    )
    jp = float(jp_s.sum() + sum(d.polar_inertia for d in disks))
    return MassProperties(mass, zc, jt, jp)


def _mesh(
    sections: Sequence[Section], stations: Sequence[float], max_length: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Node positions and each element's section: nodes at every section end and station,
    each interval between them cut into equal elements of at most ``max_length``, and
    every section into at least two."""
    lo, hi = sections[0].start, sections[-1].end
    tol = 1e-9 * (hi - lo)
    nodes: list[float] = []
    owner: list[int] = []
    for k, sec in enumerate(sections):
        inside = sorted(s for s in stations if sec.start + tol < s < sec.end - tol)
        breaks = [sec.start, *inside, sec.end]
        merged = [breaks[0]]
        for b in breaks[1:]:
            if b - merged[-1] > tol:
                merged.append(b)
            else:
                merged[-1] = b
        n_min = 2 if len(merged) == 2 else 1
        for a, b in itertools.pairwise(merged):
            n = max(n_min, int(np.ceil((b - a) / max_length - 1e-9)))
            nodes.extend(np.linspace(a, b, n + 1)[:-1].tolist())
            owner.extend([k] * n)
    nodes.append(hi)
    return np.array(nodes), np.array(owner, dtype=np.int64)


def _check_sections(sections: Sequence[Section]) -> None:
    if not sections:
        raise ValueError("a shaft needs at least one section")
    span = sections[-1].end - sections[0].start
    for k in range(1, len(sections)):
        gap = sections[k].start - sections[k - 1].end
        if abs(gap) > 1e-9 * span:
            what = "overlaps" if gap < 0 else "leaves a gap after"
            raise ValueError(
                f"section {k} (from {sections[k].start:g} m) {what} section {k - 1} "
                f"(to {sections[k - 1].end:g} m); sections must be contiguous, in order"
            )


def build_shaft(
    material: Material,
    sections: Sequence[Section],
    disks: Sequence[Disk] = (),
    stations: Sequence[float] = (),
    max_element_length: float | None = None,
) -> ShaftModel:
    """Assemble the free-free FE model of ``sections`` (contiguous, in order) and ``disks``.

    stations : positions along the shaft [m] that must be nodes (bearings, sensors, tool);
    disks are nodes too. max_element_length [m]: default (shaft length)/:data:`DEFAULT_ELEMENTS`.
    ``ValueError`` names what is off the shaft or inconsistent.
    """
    sections = tuple(sections)
    disks = tuple(disks)
    _check_sections(sections)
    lo, hi = sections[0].start, sections[-1].end
    tol = 1e-9 * (hi - lo)
    for s in stations:
        if not (np.isfinite(s) and lo - tol <= s <= hi + tol):
            raise ValueError(f"station at {s:g} m is off the shaft ({lo:g}..{hi:g} m)")
    for d in disks:
        if not lo - tol <= d.position <= hi + tol:
            raise ValueError(f"disk at {d.position:g} m is off the shaft ({lo:g}..{hi:g} m)")
    h = (hi - lo) / DEFAULT_ELEMENTS if max_element_length is None else float(max_element_length)
    _positive("max element length", h)
    nodes, owner = _mesh(sections, [*stations, *(d.position for d in disks)], h)

    length = np.diff(nodes)
    area = np.array([s.area for s in sections])[owner]
    moment = np.array([s.area_moment for s in sections])[owner]
    ratio = np.array([s.inner_diameter / s.outer_diameter for s in sections])[owner]
    kappa = shear_coefficient(material.poisson_ratio, ratio)
    rho = material.density
    mt, mr, kp, r = element_matrices(
        length,
        rho * area,
        rho * moment,
        material.youngs_modulus * moment,
        kappa * material.shear_modulus * area,
    )
    px, py = _X_PLANE, _Y_PLANE

    def both(a: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.einsum("ai,eab,bj->eij", px, a, px) + np.einsum("ai,eab,bj->eij", py, a, py)
        return np.asarray(out, dtype=float)

    m_el = both(mt + mr)
    k_el = both(kp)
    # ∫ρIp (Nθxᵀ Nθy − Nθyᵀ Nθx), Nθy = Nψ Px, Nθx = −Nψ Py, ρIp = 2ρI
    g_pat = np.einsum("ai,eab,bj->eij", px, r, py)
    g_el = (2 * rho * moment)[:, None, None] * (g_pat - np.swapaxes(g_pat, 1, 2))

    n = 4 * nodes.size
    dofs = 4 * np.arange(length.size)[:, None] + np.arange(8)[None, :]
    rows = np.broadcast_to(dofs[:, :, None], m_el.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], m_el.shape).ravel()

    def assemble(el: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros(n * n)
        np.add.at(out, rows * n + cols, el.ravel())
        return out.reshape(n, n)

    mass, stiff, gyro = assemble(m_el), assemble(k_el), assemble(g_el)
    for d in disks:
        k = int(np.argmin(np.abs(nodes - d.position)))
        i = 4 * k
        mass[i, i] += d.mass
        mass[i + 1, i + 1] += d.mass
        mass[i + 2, i + 2] += d.transverse_inertia
        mass[i + 3, i + 3] += d.transverse_inertia
        gyro[i + 2, i + 3] += d.polar_inertia
        gyro[i + 3, i + 2] -= d.polar_inertia
    # symmetric to round-off by construction; make it exact for the eigen-solvers
    mass = 0.5 * (mass + mass.T)
    stiff = 0.5 * (stiff + stiff.T)
    gyro = 0.5 * (gyro - gyro.T)
    for a in (nodes, mass, stiff, gyro, owner):
        a.setflags(write=False)
    return ShaftModel(
        nodes,
        mass,
        stiff,
        gyro,
        owner,
        sections,
        disks,
        material,
        mass_properties(sections, disks, rho),
    )
