"""An independent elastic model of a mechanism in Exudyn (finite-element beams).

The compliance module (:mod:`ski_pin.engine.compliance`) resolves the
redundant reactions with Menabrea's theorem on Euler-Bernoulli bars. This
module builds the same machine a second way, in a different engine, from the
same description: every body of the Pinocchio tree at its place at a closed
configuration ``q``, every tree joint and every closure as an Exudyn
``GenericJoint`` that frees only the joint's own axes, and every member the
description declares as a chain of ``ObjectBeamGeometricallyExact`` elements
(two-node, shear-deformable, geometrically exact; Euler-parameter nodes)
between the joints that carry it. Exudyn's static solver then finds the
deformed equilibrium; nothing from the compliance module enters it.

What the two share is the description: the joints, the members' sections,
material and masses. What they do not share is the mechanics: Exudyn has no
notion of a null space, a split or a complementary energy; it solves the
nonlinear equilibrium of beams and rigid bodies under constraints. Agreement
therefore checks the compliance module's equations and quadrature, not the
choice of model (both take the joints as rigid and the bars as the only
elastic parts).

Choices, stated so that a difference can be traced:

- **Shear.** ``shear="euler_bernoulli"`` (default) gives the sections 1000
  times their physical shear stiffness, the Euler-Bernoulli limit the
  compliance module assumes; ``"timoshenko"`` uses ``kappa G A`` with the
  thin-tube (0.5) or solid-circle (0.9) factor, to measure what shear adds.
- **Mesh.** Linear two-node elements converge in bending as ``1/n^2``;
  :func:`mesh_study` states the discretisation error at 8/16/32 elements.
- **Loads.** Gravity of the rigid bodies acts at their centres of mass; a
  member's mass is spread uniformly over its declared mass span and lumped
  to the nodes by the elements' own (linear) shape functions; mass outside
  the member's loaded length (a piston rod's part inside its barrel) acts
  on the nearest end node, with its lever arm.
- **Linearity.** Compliances come from central differences of a +/- load
  pair, so the beams' geometric nonlinearity cancels to second order.
- **Rigid variant.** ``rigid=True`` keeps the members as rigid bodies; with
  redundant closures Exudyn's split of the redundant reactions is then
  arbitrary (its sparse LU picks one), so only actuator forces are compared.

Exudyn is an optional extra: ``pip install ski_pin[exudyn]``.
"""

from ski_pin.validation.exudyn.checks import (
    CHECK_POSES,
    CHECK_WRENCH,
    MESHES,
    MeshStudy,
    cross_check,
    load_scale,
    mesh_study,
    plate_compliance,
    reaction_errors,
    side_poses,
    static_solution,
)
from ski_pin.validation.exudyn.model import (
    ElasticModel,
    StaticSolution,
    available,
    joint_torque,
    quiet_settings,
    version,
)

__all__ = [
    "CHECK_POSES",
    "CHECK_WRENCH",
    "MESHES",
    "ElasticModel",
    "MeshStudy",
    "StaticSolution",
    "available",
    "cross_check",
    "joint_torque",
    "load_scale",
    "mesh_study",
    "plate_compliance",
    "reaction_errors",
    "side_poses",
    "static_solution",
    "version",
    "quiet_settings",
]
