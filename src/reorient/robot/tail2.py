"""A two-axis tail: yaw and pitch joints in series behind a 3-D body (a new appendage type).

Tailed robots that steer in two axes carry their tail on a two-joint hinge: a *yoke* turns
about the body's ``z`` axis at the hinge ``P = [-l_B, 0, 0]`` (joint ``tail_yaw``), and the
tail turns about the yoke's ``y`` axis through the same point (joint ``tail_pitch``); at zero
angles the tail points aft along body ``-x`` with its CoM ``l_T`` from ``P``:

    p_T(psi, theta) = P - l_T Rz(psi) Ry(theta) e_x = P - l_T [c_psi c_theta, s_psi c_theta, -s_theta].

The yaw stroke turns the body about ``z`` (yaw), the pitch stroke about the body's ``y``
(pitch) and, with the tail swung sideways, about ``x`` (roll). This file is the whole of the
appendage: its parameters, the analytic locked inertia from raw per-body kinematics (an
independent route to what Pinocchio computes from :meth:`RobotSpec.to_urdf`), and the
:class:`~reorient.robot.RobotSpec` that carries it to the plant, MuJoCo and the controllers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reorient._validate import (
    finite,
    finite_array,
    inertia_matrix,
    instance,
    positive,
    typed_args,
    typed_fields,
)
from reorient.errors import InvalidParameterError
from reorient.models.contracts import BodyKinematics, ReducedModel
from reorient.motor import Motor
from reorient.robot.parts import AppendageGroup, Joint, Link
from reorient.robot.spec import RobotSpec
from reorient.rotations import rot_y, rot_z

#: joint names, in series from the body
YAW_JOINT, PITCH_JOINT = "tail_yaw", "tail_pitch"
_EX, _EY, _EZ = np.eye(3)


@dataclass(frozen=True, eq=False)
class TwoAxisTailParams:
    """A 3-D body with a yaw-pitch tail (module docstring); SI units.

    ``body_inertia``, ``yoke_inertia`` and ``tail_inertia`` are about each part's own CoM in
    its own axes (the yoke's CoM is at the hinge, the tail's ``l_T`` aft of it).
    """

    body_mass: float = 1.2
    body_inertia: np.ndarray = field(default_factory=lambda: np.diag([2.61e-3, 4.36e-3, 6.25e-3]))
    yoke_mass: float = 0.03
    yoke_inertia: np.ndarray = field(default_factory=lambda: np.diag([4e-6, 4e-6, 4e-6]))
    tail_mass: float = 0.15
    tail_inertia: np.ndarray = field(default_factory=lambda: np.diag([2e-6, 3e-4, 3e-4]))
    l_B: float = 0.10
    l_T: float = 0.25
    yaw_limits: tuple[float, float] = (-np.pi / 2, np.pi / 2)
    pitch_limits: tuple[float, float] = (-np.pi / 3, np.pi / 3)
    yaw_motor: Motor = field(default_factory=lambda: Motor.from_output(0.6, 25.0))
    pitch_motor: Motor = field(default_factory=lambda: Motor.from_output(0.6, 25.0))

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("body_mass", "yoke_mass", "tail_mass", "l_T"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "l_B", finite("l_B", self.l_B))
        total = self.body_mass + self.yoke_mass + self.tail_mass
        if not math.isfinite(total):
            heaviest = max(("body_mass", "yoke_mass", "tail_mass"), key=lambda n: getattr(self, n))
            raise InvalidParameterError(heaviest, getattr(self, heaviest), "small enough that the "
                                        "total mass (body, yoke and tail) is finite")
        for name in ("l_B", "l_T"):  # m L^2 enters the locked inertia
            value = getattr(self, name)
            if not math.isfinite(total * value * value):
                raise InvalidParameterError(name, value, f"small enough that (total mass) x {name}^2 "
                                            f"is finite (total mass {total:g} kg)")
        object.__setattr__(self, "body_inertia", inertia_matrix("body_inertia", self.body_inertia,
                                                                definite=True))
        for name in ("yoke_inertia", "tail_inertia"):
            object.__setattr__(self, name, inertia_matrix(name, getattr(self, name)))
        for name in ("yaw_limits", "pitch_limits"):
            lo, hi = (finite(f"{name}.lower", getattr(self, name)[0]),
                      finite(f"{name}.upper", getattr(self, name)[1]))
            if not lo < 0.0 < hi:
                raise InvalidParameterError(name, getattr(self, name), "lower < 0 < upper")
            object.__setattr__(self, name, (lo, hi))
        for name in ("yaw_motor", "pitch_motor"):
            if not isinstance(getattr(self, name), Motor):
                raise InvalidParameterError(name, getattr(self, name), "a reorient.motor.Motor")


def body_kinematics(p: TwoAxisTailParams, phi: np.ndarray) -> BodyKinematics:
    """Bodies ``[body, yoke, tail]``, joints ``[psi, theta]`` (yaw, pitch) at ``phi``.

    ``p_T = P - l_T Rz(psi) Ry(theta) e_x``; its derivatives
    ``dp_T/dpsi = -l_T e_z x (Rz Ry e_x)`` and ``dp_T/dtheta = -l_T Rz (e_y x Ry e_x)``;
    the yoke spins at ``psi_dot e_z`` and the tail at ``psi_dot e_z + theta_dot Rz(psi) e_y``.
    """
    instance("p", p, TwoAxisTailParams)
    return _body_kinematics(p, finite_array("phi", phi, (2,)))


def _body_kinematics(p: TwoAxisTailParams, phi: np.ndarray) -> BodyKinematics:
    """:func:`body_kinematics` of a checked ``(2,)`` float ``phi`` (NaN propagates: the reduced
    model's kernel)."""
    psi, theta = (float(v) for v in phi)
    Rz, Ry = rot_z(psi), rot_y(theta)
    RT = Rz @ Ry
    hinge = np.array([-p.l_B, 0.0, 0.0])
    aft = RT @ _EX
    masses = np.array([p.body_mass, p.yoke_mass, p.tail_mass])
    pos = np.array([np.zeros(3), hinge, hinge - p.l_T * aft])
    dpos = np.zeros((3, 3, 2))
    dpos[2, :, 0] = -p.l_T * np.cross(_EZ, aft)
    dpos[2, :, 1] = -p.l_T * Rz @ np.cross(_EY, Ry @ _EX)
    spin = np.zeros((3, 3, 2))
    spin[1:, :, 0] = _EZ
    spin[2, :, 1] = Rz @ _EY
    inertias = np.array([p.body_inertia, Rz @ p.yoke_inertia @ Rz.T, RT @ p.tail_inertia @ RT.T])
    rho = pos - masses @ pos / masses.sum()
    drho = dpos - np.einsum("k,kij->ij", masses, dpos) / masses.sum()
    return BodyKinematics(masses, rho, drho, inertias, spin)


class TwoAxisTail(ReducedModel):
    """Reduced model ``H^B = A omega + B [psi_dot, theta_dot]`` of the two-axis tail, from raw
    per-body kinematics (:func:`body_kinematics`)."""

    appendage_names = (YAW_JOINT, PITCH_JOINT)

    def __init__(self, params: TwoAxisTailParams) -> None:
        if not isinstance(params, TwoAxisTailParams):
            raise InvalidParameterError("params", params, "a TwoAxisTailParams")
        self.params = params

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        return _body_kinematics(self.params, self._check_phi(phi)).locked_inertia()


@typed_args
def two_axis_tail(params: TwoAxisTailParams | None = None) -> RobotSpec:
    """The robot as a :class:`~reorient.robot.spec.RobotSpec`: ``body`` (root), ``tail_yoke``
    on ``tail_yaw`` (about ``z`` at the hinge), ``tail`` on ``tail_pitch`` (about the yoke's
    ``y``), each joint its own appendage group with its motor and stops."""
    p = TwoAxisTailParams() if params is None else params
    links = (Link("body", p.body_mass, inertia=p.body_inertia),
             Link("tail_yoke", p.yoke_mass, inertia=p.yoke_inertia),
             Link("tail", p.tail_mass, (-p.l_T, 0.0, 0.0), p.tail_inertia))

    def joint(name: str, parent: str, child: str, xyz: tuple[float, float, float],
              axis: tuple[float, float, float], limits: tuple[float, float], motor: Motor) -> Joint:
        return Joint(name, "revolute", parent, child, xyz=xyz, axis=axis, lower=limits[0],
                     upper=limits[1], effort=motor.torque_limit,
                     velocity=motor.output_no_load_speed)

    joints = (joint(YAW_JOINT, "body", "tail_yoke", (-p.l_B, 0.0, 0.0), (0.0, 0.0, 1.0),
                    p.yaw_limits, p.yaw_motor),
              joint(PITCH_JOINT, "tail_yoke", "tail", (0.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                    p.pitch_limits, p.pitch_motor))
    return RobotSpec("two_axis_tail", links, joints, "body",
                     (AppendageGroup(YAW_JOINT, (YAW_JOINT,), motor=p.yaw_motor),
                      AppendageGroup(PITCH_JOINT, (PITCH_JOINT,), motor=p.pitch_motor)))
