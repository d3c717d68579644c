"""A rotor built in ROSS (``ross-rotordynamics``), or any FE code, by its matrices.

:func:`shaft_from_matrices` takes a free-free beam model's mass, stiffness and gyroscopic
matrices over ``[x, y, θx, θy]`` per node and its node positions, and gives the
:class:`lobes.amb.shaft.ShaftModel` that :func:`lobes.amb.flexible.reduce` reduces, exactly
as it reduces lobes's own FE model (docs/theory.md §9). The mass properties follow from the
matrices: the rigid motions' mass, first moment and tilt inertia from ``M``, the polar
inertia from ``G``.

:func:`from_ross` reads those from a ``ross.Rotor``: ROSS orders each node's DOFs
``[x, y, z, α, β, θ]`` (6 per node; 4 in older releases, ``[x, y, α, β]``), with ``α``, ``β``
the rotations about x and y and the same signs as lobes's ``θx``, ``θy`` and ``G``
(``M q̈ + (C + Ω G) q̇ + K q = f``); the axial and torsional DOFs are left out (they do not
couple to the lateral ones). ROSS is not imported here: the function takes the rotor object.
Install it with the optional extra, ``pip install 'lobes[ross]'``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.flexible import FlexibleRotor, reduce
from lobes.amb.modes import whirl_sense
from lobes.amb.shaft import Disk, MassProperties, Material, Section, ShaftModel

__all__ = ["free_free_whirl", "from_ross", "ross_free_free_whirl", "shaft_from_matrices", "to_ross"]

_FREE_FREE = 1e-6
"""``‖K r‖ ≤ this · ‖K‖ ‖r‖`` for every rigid motion ``r``: the model has no supports."""


def _rigid(nodes: NDArray[np.float64], centre: float) -> NDArray[np.float64]:
    """Rigid motions ``[x, y, θx, θy]`` about ``centre`` as nodal DOFs, (4 n, 4)."""
    z = nodes - centre
    n = nodes.size
    phi = np.zeros((n, 4, 4))
    phi[:, 0, 0] = 1.0
    phi[:, 0, 3] = z
    phi[:, 1, 1] = 1.0
    phi[:, 1, 2] = -z
    phi[:, 2, 2] = 1.0
    phi[:, 3, 3] = 1.0
    return phi.reshape(4 * n, 4)


def shaft_from_matrices(
    nodes: ArrayLike, mass: ArrayLike, stiffness: ArrayLike, gyroscopic: ArrayLike
) -> ShaftModel:
    """A free-free FE model given by its matrices.

    nodes : (n,) node positions along the shaft [m], increasing
    mass, stiffness, gyroscopic : (4 n, 4 n) ``M`` [kg, kg m, kg m²], ``K`` [N/m, N, N m/rad],
        ``G`` per unit speed [N m s/rad], DOFs node by node ``[x, y, θx, θy]``, lobes's
        signs (docs/theory.md §1, §9): ``x(z) = x + z θy``, ``y(z) = y − z θx``,
        ``G[θx, θy] = +Jz``.
    Raises ``ValueError`` for inconsistent shapes, a matrix that is not symmetric (``M``,
    ``K``) or skew (``G``), or a model that is not free-free (supports in ``K``: lobes models
    the bearings itself). Positions used later (bearings, sensors, tool) must be nodes.
    """
    z = np.asarray(nodes, dtype=float)
    m, k, g = (np.array(a, dtype=float) for a in (mass, stiffness, gyroscopic))
    n = z.size
    if z.ndim != 1 or n < 2 or not np.all(np.diff(z) > 0):
        raise ValueError("node positions must be at least two, increasing")
    for name, a in (("mass", m), ("stiffness", k), ("gyroscopic", g)):
        if a.shape != (4 * n, 4 * n):
            raise ValueError(f"the {name} matrix must be {4 * n}×{4 * n}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"the {name} matrix has a non-finite entry")
    for name, a, sign in (("mass", m, 1.0), ("stiffness", k, 1.0), ("gyroscopic", g, -1.0)):
        scale = max(float(np.abs(a).max()), 1e-300)
        if float(np.abs(a - sign * a.T).max()) > 1e-9 * scale:
            what = "symmetric" if sign > 0 else "skew-symmetric"
            raise ValueError(f"the {name} matrix must be {what}")
    origin = _rigid(z, 0.0)
    total = float(origin[:, 0] @ m @ origin[:, 0])
    if not total > 0:
        raise ValueError("the mass matrix gives the rotor no mass")
    centre = float(origin[:, 0] @ m @ origin[:, 3]) / total
    rigid = _rigid(z, centre)
    transverse = float(rigid[:, 3] @ m @ rigid[:, 3])
    polar = float(rigid[:, 2] @ g @ rigid[:, 3])
    k_norm = max(float(np.linalg.norm(k, 2)), 1e-300)
    for j in range(4):
        r = rigid[:, j]
        if float(np.linalg.norm(k @ r)) > _FREE_FREE * k_norm * float(np.linalg.norm(r)):
            raise ValueError(
                "the model is not free-free: its stiffness resists a rigid motion (bearings or "
                "supports with stiffness; lobes models the magnetic bearings itself)"
            )
    for a in (z, m, k, g):
        a.setflags(write=False)
    return ShaftModel(
        nodes=z,
        mass=m,
        stiffness=0.5 * (k + k.T),
        gyroscopic=0.5 * (g - g.T),
        section_of_element=np.zeros(n - 1, dtype=np.int64),
        sections=(),
        disks=(),
        material=None,
        properties=MassProperties(total, centre, transverse, polar),
    )


def from_ross(
    rotor: Any,
    max_frequency: float = 0.0,
    damping_ratio: float = 0.005,
    load_positions: Sequence[float] = (),
    offset: float = 0.0,
) -> FlexibleRotor:
    """The :class:`FlexibleRotor` of a ``ross.Rotor``, reduced as lobes's own FE model is
    (:func:`lobes.amb.flexible.reduce`, the same arguments: analysis band [rad/s], modal
    damping ratio [-], load positions [m] for the residual pairs).

    rotor : a ``ross.Rotor`` built free-free (bearing elements, if any, of zero stiffness):
        its ``M()``, ``K(0)``, ``G()`` and ``nodes_pos`` are read.
    offset : [m] added to ROSS's node positions to give lobes's shaft positions (ROSS
        starts its first node at 0).
    Positions given to the spindle (bearings, sensors, tool) and ``load_positions`` must be
    ROSS nodes.
    """
    nodes = np.asarray(rotor.nodes_pos, dtype=float) + float(offset)
    m, k, g = (np.asarray(a, dtype=float) for a in (rotor.M(), rotor.K(0), rotor.G()))
    per_node = m.shape[0] // nodes.size
    if per_node * nodes.size != m.shape[0] or per_node not in (4, 6):
        raise ValueError(
            f"a ROSS rotor has 4 or 6 DOFs per node: {m.shape[0]} DOFs on {nodes.size} nodes"
        )
    lateral = [0, 1, 3, 4] if per_node == 6 else [0, 1, 2, 3]
    dof = (per_node * np.arange(nodes.size)[:, None] + np.array(lateral)[None, :]).ravel()
    pick = np.ix_(dof, dof)
    shaft = shaft_from_matrices(nodes, m[pick], k[pick], g[pick])
    return reduce(shaft, max_frequency, damping_ratio, load_positions=load_positions)


def to_ross(
    material: Material,
    sections: Sequence[Section],
    disks: Sequence[Disk],
    stations: Sequence[float] = (),
    max_element_length: float = 0.005,
) -> Any:
    """The same free-free rotor built in ROSS (needs the ``ross`` extra): Timoshenko shaft
    elements of ROSS's own (shear, rotary inertia, gyroscopics; Cowper's shear coefficient)
    at most ``max_element_length`` [m] long, nodes at every section end, disk and station
    (positions along the shaft [m]), and ROSS disk elements. ROSS's first node is at the
    shaft's rear end: pass ``offset=sections[0].start`` to :func:`from_ross`. Bearings: two
    of zero stiffness (ROSS's modal analysis asks for them), at the shaft's ends."""
    import ross as rs

    lo, hi = sections[0].start, sections[-1].end
    cuts = sorted({lo, hi, *(s.start for s in sections), *(d.position for d in disks), *stations})
    steel = rs.Material(
        name="lobes_material",
        rho=material.density,
        E=material.youngs_modulus,
        Poisson=material.poisson_ratio,
    )
    elements = []
    nodes = [cuts[0]]
    for a, b in itertools.pairwise(cuts):
        mid = 0.5 * (a + b)
        sec = next(s for s in sections if s.start <= mid <= s.end)
        n = max(1, int(np.ceil((b - a) / max_element_length - 1e-9)))
        for _ in range(n):
            elements.append(
                rs.ShaftElement(
                    L=(b - a) / n,
                    idl=sec.inner_diameter,
                    odl=sec.outer_diameter,
                    material=steel,
                    shear_effects=True,
                    rotary_inertia=True,
                    gyroscopic=True,
                )
            )
            nodes.append(nodes[-1] + (b - a) / n)
    at = np.asarray(nodes)

    def node(z: float) -> int:
        return int(np.argmin(np.abs(at - z)))

    disk_elements = [
        rs.DiskElement(n=node(d.position), m=d.mass, Id=d.transverse_inertia, Ip=d.polar_inertia)
        for d in disks
    ]
    bearings = [
        rs.BearingElement(n=0, kxx=0.0, cxx=0.0),
        rs.BearingElement(n=len(nodes) - 1, kxx=0.0, cxx=0.0),
    ]
    return rs.Rotor(elements, disk_elements, bearings)


def free_free_whirl(
    rotor: FlexibleRotor, spin: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The free-free rotor's oscillatory roots at spin ``Ω`` [rad/s]: natural frequencies
    [rad/s], ascending, and their whirl sense in [−1, 1] (+ forward,
    :func:`lobes.amb.modes.whirl_sense`), each shape (n_root,)."""
    n = rotor.n_modal
    m_inv = np.diag(1.0 / np.diag(rotor.modal_mass))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -m_inv @ rotor.modal_stiffness
    a[n:, n:] = -m_inv @ (rotor.modal_damping + float(spin) * rotor.modal_gyroscopic)
    lam, vec = np.linalg.eig(a)
    keep = lam.imag > 1e-6 * max(float(np.abs(lam).max()), 1.0)
    lam, vec = lam[keep], vec[:, keep]
    sense, _ = whirl_sense(rotor, lam, vec, float(spin))
    order = np.argsort(np.abs(lam), kind="stable")
    return np.abs(lam[order]), np.asarray(sense[order], dtype=float)


def ross_free_free_whirl(
    rotor: Any, spin: float, n_modes: int = 60
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """ROSS's own modal analysis (``run_modal``) of ``rotor`` at spin ``Ω`` [rad/s]: the
    lateral modes' damped natural frequencies [rad/s], ascending, and their whirl (+1
    forward, −1 backward, 0 otherwise, ROSS's ``whirl_direction``). A mode is lateral when
    its displacement eigenvector holds more than half of its squared norm in the
    ``x, y, α, β`` DOFs (ROSS's axial and torsional modes are left out)."""
    # dense: ROSS's sparse shift-invert crawls on a free-free (singular) rotor at rest
    mod = rotor.run_modal(speed=float(spin), num_modes=n_modes, sparse=False)
    ndof = int(rotor.ndof)
    per_node = ndof // len(rotor.nodes_pos)
    lateral = np.zeros(ndof, dtype=bool)
    for k in range(len(rotor.nodes_pos)):
        lateral[per_node * k + np.array([0, 1, 3, 4] if per_node == 6 else [0, 1, 2, 3])] = True
    wd = np.asarray(mod.wd, dtype=float)
    # ROSS's frequencies are its first eigenvalues' (num_modes // 2): their columns
    disp = np.abs(np.asarray(mod.evectors)[:ndof, : wd.size]) ** 2
    share = disp[lateral].sum(axis=0) / disp.sum(axis=0)
    sense = np.array(
        [{"Forward": 1.0, "Backward": -1.0}.get(str(w), 0.0) for w in mod.whirl_direction()]
    )
    keep = (share > 0.5) & (wd > 1.0)
    order = np.argsort(wd[keep], kind="stable")
    return wd[keep][order], sense[keep][order]
