"""Straight elastic bars: sections, internal-force diagrams, deformations.

A :class:`Segment` is an Euler-Bernoulli beam along the z axis of a body
frame (shear deformation neglected), loaded at one end by a known wrench and
along its length by its own distributed gravity and d'Alembert inertia
load. That load is linear along the bar, so every integral here has a closed
form or is exact with 5-point Gauss-Legendre quadrature wherever the bar's
mass spans the segment (the integrands are polynomials of degree <= 6 there;
:mod:`ski_pin.engine.compliance` cuts a bar where its mass ends).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "COMPONENTS",
    "Segment",
    "Stiffness",
    "compatible_coefficients",
    "end_deformation",
    "energy_inner",
    "internal_forces",
]

#: Gauss-Legendre points on [-1, 1] (exact for polynomials of degree <= 9).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)
#: Internal-force components, in the member frame: axial force N (tension
#: positive), shears Vx, Vy, bending moments Mx, My and torque T.
COMPONENTS: tuple[str, ...] = ("N", "Vx", "Vy", "Mx", "My", "T")


@dataclass(frozen=True)
class Stiffness:
    """Section stiffnesses of a straight bar.

    Attributes
    ----------
    EA
        Axial stiffness [N].
    EI
        Bending stiffness about either transverse axis [N m^2].
    GJ
        Torsional stiffness [N m^2].
    """

    EA: float
    EI: float
    GJ: float

    @classmethod
    def of(cls, section, E: float, G: float) -> Stiffness:
        """Stiffnesses of a section and the moduli E, G [Pa].

        ``section`` has ``area`` [m^2], ``second_moment`` and
        ``polar_moment`` [m^4].
        """
        return cls(
            E * section.area, E * section.second_moment, G * section.polar_moment
        )

    @property
    def compliance(self) -> NDArray[np.float64]:
        """Diagonal compliance per unit length for (N, Vx, Vy, Mx, My, T).

        Shear is rigid (Euler-Bernoulli), so its entries are zero.
        """
        return np.array([1 / self.EA, 0.0, 0.0, 1 / self.EI, 1 / self.EI, 1 / self.GJ])


@dataclass(frozen=True)
class Segment:
    """A straight beam segment along the z axis of a body frame.

    Attributes
    ----------
    name
        Member name.
    z_start, z_end
        Extent along the body frame's z axis [m], ``z_start < z_end``.
    stiffness
        Section stiffnesses.
    known_end
        ``"start"`` or ``"end"``: the end whose wrench is given (the other
        end's follows from equilibrium).
    mass_start, mass_end, line_density
        The member's own mass, uniform [kg/m] over ``[mass_start, mass_end]``.
    """

    name: str
    z_start: float
    z_end: float
    stiffness: Stiffness
    known_end: str = "start"
    mass_start: float = 0.0
    mass_end: float = 0.0
    line_density: float = 0.0

    @property
    def length(self) -> float:
        """[m]."""
        return self.z_end - self.z_start

    def stations(self, n: int | None = None) -> NDArray[np.float64]:
        """Gauss-Legendre points (default) or ``n`` evenly spaced stations [m]."""
        if n is None:
            return self.z_start + 0.5 * self.length * (_GL_X + 1.0)
        return np.linspace(self.z_start, self.z_end, n)

    @property
    def weights(self) -> NDArray[np.float64]:
        """Quadrature weights of :meth:`stations` [m]."""
        return 0.5 * self.length * _GL_W


def _ez_cross(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``e_z x v`` along the last axis."""
    out = np.zeros_like(v)
    out[..., 0], out[..., 1] = -v[..., 1], v[..., 0]
    return out


def internal_forces(
    seg: Segment,
    wrench: NDArray[np.float64],
    z_wrench: float,
    stations: NDArray[np.float64],
    load0: NDArray[np.float64] | None = None,
    load1: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Internal forces (N, Vx, Vy, Mx, My, T) at ``stations``.

    Parameters
    ----------
    seg
        The segment.
    wrench
        ``(6,)`` or ``(K, 6)`` [force; moment] applied to the member at its
        known end, at the point ``z_wrench`` on the axis, in the body frame
        (K load cases at once).
    z_wrench
        Where ``wrench``'s moment is taken [m].
    stations
        ``(S,)`` positions along z [m], or ``(K, S)`` per case.
    load0, load1
        Distributed load per unit mass ``p(z) = load0 + z load1`` [N/kg] in
        body axes (gravity minus classical acceleration), ``(3,)`` for every
        case or ``(K, 3)`` per case; ``None`` for none.

    Returns
    -------
    ``(S, 6)`` or ``(K, S, 6)``.

    Notes
    -----
    The internal wrench at a section is the one the far part exerts on the
    known-end part: minus the resultant, about the section point, of the
    known-end wrench and the distributed load between the end and the
    section. ``N`` is positive in tension.
    """
    W = np.atleast_2d(wrench)
    s = np.asarray(stations, dtype=float)
    K = W.shape[0]
    s2 = np.broadcast_to(s, (K, s.shape[-1]))  # (K, S): per-case stations allowed
    f, m = W[:, None, :3], W[:, None, 3:]
    F = np.broadcast_to(f, (K, s2.shape[1], 3)).copy()
    M = m + (z_wrench - s2)[..., None] * _ez_cross(f)
    if load0 is not None and load1 is not None and seg.line_density > 0.0:
        if seg.known_end == "start":
            a = np.full(s2.shape, seg.mass_start)
            b = np.clip(s2, seg.mass_start, seg.mass_end)
        else:
            a = np.clip(s2, seg.mass_start, seg.mass_end)
            b = np.full(s2.shape, seg.mass_end)
        mu = seg.line_density
        i0, i1, i2 = b - a, 0.5 * (b * b - a * a), (b**3 - a**3) / 3.0
        # loads: (3,) for every case or (K, 3) per case
        L0 = np.atleast_2d(load0)[:, None, :]
        L1 = np.atleast_2d(load1)[:, None, :]
        F += mu * (i0[..., None] * L0 + i1[..., None] * L1)
        # moment about the section point: integral (z - s) ez x p(z) dz
        lever = (i1 - s2 * i0)[..., None] * L0 + (i2 - s2 * i1)[..., None] * L1
        M += mu * _ez_cross(lever)
    sign = 1.0 if seg.known_end == "start" else -1.0  # outward normal +z / -z
    out = -np.concatenate([sign * F[..., 2:3], F[..., :2], M], axis=-1)
    return out[0] if np.ndim(wrench) == 1 else out


def energy_inner(seg: Segment, a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """``integral a^T C b dx`` over the segment for fields at the Gauss stations."""
    return float(np.sum(seg.weights[:, None] * seg.stiffness.compliance * a * b))


def end_deformation(seg: Segment, field: NDArray[np.float64]) -> NDArray[np.float64]:
    """Relative deformation of the far end ``(6,)`` from a field at Gauss stations.

    Returns (elongation dL [m], tip deflections dx, dy [m], rotations rx, ry
    [rad], twist [rad]) of the end opposite the known end, relative to it, in
    the body frame (Euler-Bernoulli, the known end clamped).
    """
    z, w = seg.stations(), seg.weights
    C = seg.stiffness.compliance
    eps = field[:, 0] * C[0]
    kx, ky = field[:, 3] * C[3], field[:, 4] * C[4]
    tw = field[:, 5] * C[5]
    far = seg.z_end if seg.known_end == "start" else seg.z_start
    lever = far - z  # signed distance from the station to the far end
    dL = np.sum(w * eps)
    # curvature about x bends the axis towards -y: dy = -kx * lever; about y: dx
    dx = np.sum(w * ky * lever)
    dy = -np.sum(w * kx * lever)
    return np.array([dL, dx, dy, np.sum(w * kx), np.sum(w * ky), np.sum(w * tw)])


def compatible_coefficients(
    segments: Sequence[Segment],
    base: Sequence[NDArray[np.float64]],
    directions: Sequence[Sequence[NDArray[np.float64]]],
    rcond: float = 1e-12,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Minimise the complementary energy over the redundant directions.

    Parameters
    ----------
    segments
        The members.
    base
        Per segment, the internal-force field ``(S, 6)`` of the particular
        (e.g. minimum-norm) solution at the Gauss stations.
    directions
        Per redundant direction i, per segment, the field of a unit move along
        that direction.
    rcond
        Directions that store no energy (``H`` singular) keep ``c = 0``.

    Returns
    -------
    c : ``(k,)`` coefficients, H : ``(k, k)`` energy matrix.
    """
    k = len(directions)
    H = np.zeros((k, k))
    g = np.zeros(k)
    for s, seg in enumerate(segments):
        for i in range(k):
            g[i] += energy_inner(seg, directions[i][s], base[s])
            for j in range(i, k):
                H[i, j] += energy_inner(seg, directions[i][s], directions[j][s])
    H = np.triu(H) + np.triu(H, 1).T
    c = -np.linalg.pinv(H, rcond=rcond) @ g
    return c, H


def _end_deformations(
    seg: Segment,
    z: NDArray[np.float64],
    w: NDArray[np.float64],
    far: NDArray[np.float64],
    field: NDArray[np.float64],
) -> NDArray[np.float64]:
    """:func:`end_deformation` of ``(N, S, 6)`` fields, stations ``z``, weights ``w``.

    ``far (N,)`` is the far end's position along the axis [m].
    """
    C = seg.stiffness.compliance
    eps, tw = field[..., 0] * C[0], field[..., 5] * C[5]
    kx, ky = field[..., 3] * C[3], field[..., 4] * C[4]
    lever = far[:, None] - z  # signed distance from the station to the far end
    return np.stack(
        [
            np.sum(w * eps, axis=1),
            np.sum(w * ky * lever, axis=1),
            -np.sum(w * kx * lever, axis=1),
            np.sum(w * kx, axis=1),
            np.sum(w * ky, axis=1),
            np.sum(w * tw, axis=1),
        ],
        axis=1,
    )
