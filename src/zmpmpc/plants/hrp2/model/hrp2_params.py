"""The one parameter source of the HRP-2-class model.

This is **not** the maker's HRP-2 model (that file is licensed to owners only). It is an
HRP-2-*class* model authored from the published numbers collected in
``/work/shared/hrp2/PARAMETERS.md`` (Kaneko et al., "Humanoid robot HRP-2", ICRA 2004; the
JRL walking pattern generator's leg numbers). Every number below carries a comment:

* ``[PUB §x]``  published, from the named section of PARAMETERS.md;
* ``[APPROX §x]`` listed as approximate in PARAMETERS.md (we take the listed value);
* ``[OURS]``    our choice, with the reason.

:mod:`zmpmpc.plants.hrp2.model.build` turns :func:`default_params` into both the MJCF and the URDF, so the
two files cannot drift. This module imports only the standard library and numpy.

Frames: world z up, x forward, y left. Every joint frame is parallel to the waist frame at the
zero configuration (straight legs, arms down), so a joint axis is one of the unit axes.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

Vec3 = tuple[float, float, float]

#: The 30 actuated joints, in the HRP-2 joint-id order (right leg, left leg, chest, head,
#: right arm with gripper, left arm with gripper). [PUB "Whole robot": 6+6 legs, 2 chest,
#: 2 head, 6+1 per arm; leg order from "Legs and feet"; names HRP-2-like, OURS.]
JOINT_NAMES: tuple[str, ...] = (
    "RLEG_HIP_Y", "RLEG_HIP_R", "RLEG_HIP_P", "RLEG_KNEE", "RLEG_ANKLE_P", "RLEG_ANKLE_R",
    "LLEG_HIP_Y", "LLEG_HIP_R", "LLEG_HIP_P", "LLEG_KNEE", "LLEG_ANKLE_P", "LLEG_ANKLE_R",
    "CHEST_Y", "CHEST_P",
    "HEAD_Y", "HEAD_P",
    "RARM_SHOULDER_P", "RARM_SHOULDER_R", "RARM_SHOULDER_Y", "RARM_ELBOW",
    "RARM_WRIST_Y", "RARM_WRIST_P", "RHAND",
    "LARM_SHOULDER_P", "LARM_SHOULDER_R", "LARM_SHOULDER_Y", "LARM_ELBOW",
    "LARM_WRIST_Y", "LARM_WRIST_P", "LHAND",
)

#: Frame names PlaCo needs (HumanoidRobot looks for ``trunk``, ``left_foot``, ``right_foot``).
TRUNK_LINK = "trunk"  # the waist link is the root and is named ``trunk`` [OURS]
#: the left sole frame (PlaCo)
LEFT_FOOT = "left_foot"
#: the right sole frame (PlaCo)
RIGHT_FOOT = "right_foot"
IMU_FRAME = "imu"


# ----------------------------------------------------------------------------- published
@dataclass(frozen=True)
class LegGeometry:
    """Leg and foot dimensions [PUB "Legs and feet"], metres."""

    hip_y_from_waist: float = 0.060  # waist -> hip yaw joint, y = +/-0.060 [PUB]
    hip_y_offset: float = 0.035  # hip yaw -> hip roll/pitch, a further y = +/-0.035 [PUB]
    thigh: float = 0.300  # hip pitch -> knee [PUB]
    shank: float = 0.300  # knee -> ankle pitch [PUB]
    ankle_height: float = 0.105  # ankle joint above the sole; ankle over the sole centre [PUB]
    sole_length: float = 0.2172  # sole x extent [PUB]
    sole_width: float = 0.138  # sole y extent [PUB]


@dataclass(frozen=True)
class UpperBodyGeometry:
    """Upper-body offsets [PUB "Upper body"], metres, each in its parent joint frame."""

    chest_from_waist: Vec3 = (0.032, 0.0, 0.3507)  # [PUB]
    head_from_chest: Vec3 = (-0.007, 0.0, 0.2973)  # [PUB]
    shoulder_from_chest: Vec3 = (0.008, 0.250, 0.181)  # right side mirrors y [PUB]
    upper_arm: float = 0.25  # shoulder -> elbow [PUB]
    forearm: float = 0.25  # elbow -> wrist [PUB]
    gripper_from_wrist: Vec3 = (0.0219, 0.0, -0.095)  # [PUB]
    imu_in_chest: Vec3 = (-0.13, 0.0, 0.118)  # IMU in the chest (pitch) frame [PUB]


@dataclass(frozen=True)
class HalfSitting:
    """The half-sitting posture [PUB "Half-sitting posture"], degrees."""

    leg: tuple[float, ...] = (0.0, 0.0, -26.0, 50.0, -24.0, 0.0)  # same both legs [PUB]
    chest: tuple[float, float] = (0.0, 0.0)  # [PUB]
    head: tuple[float, float] = (0.0, 0.0)  # [PUB]
    # shoulder P, R, Y, elbow, wrist Y, wrist P, gripper; the left roll is mirrored [PUB]
    right_arm: tuple[float, ...] = (15.0, -10.0, 0.0, -30.0, 0.0, 0.0, 10.0)
    left_arm: tuple[float, ...] = (15.0, 10.0, 0.0, -30.0, 0.0, 0.0, 10.0)
    waist_height: float = 0.6487  # = 0.105 + 0.3 cos 26deg + 0.3 cos 24deg [PUB], a check
    com_height_range: tuple[float, float] = (0.807, 0.814)  # published walking work [PUB]

    def degrees(self) -> tuple[float, ...]:
        """Joint angles in :data:`JOINT_NAMES` order, degrees."""
        return (*self.leg, *self.leg, *self.chest, *self.head, *self.right_arm, *self.left_arm)


# ------------------------------------------------------------------ approximate / ours
@dataclass(frozen=True)
class MassSplit:
    """Link masses, kg. The group totals are [APPROX "Approximate"]: waist 9.3, each leg 9.8
    (hip yaw+roll 1.9, thigh 2.8, shank 2.8, ankle 0.9, foot 1.4), torso 11.2, head 2.8, each
    arm 7.6. Those sum to 58.1 kg; we take the torso as 11.1 kg so the total is the published
    58 kg [OURS]. The split inside a group is [OURS]."""

    waist: float = 9.3  # [APPROX]
    hip_yaw: float = 0.95  # hip yaw + roll = 1.9 [APPROX], split evenly [OURS]
    hip_roll: float = 0.95
    thigh: float = 2.8  # [APPROX]
    shank: float = 2.8  # [APPROX]
    ankle: float = 0.9  # ankle pitch link [APPROX]
    foot: float = 1.2  # ankle roll link above the F/T sensor; foot 1.4 [APPROX] = 1.2 + 0.2
    sole_plate: float = 0.2  # sole plate below the F/T sensor [OURS; light, like the real one]
    chest_yaw_link: float = 1.0  # torso 11.1 = 1.0 + 10.1 [OURS]
    chest: float = 10.1
    head_yaw_link: float = 0.3  # head 2.8 = 0.3 + 2.5 [APPROX total, OURS split]
    head: float = 2.5
    # arm 7.6 [APPROX] = 1.3 + 0.6 + 1.9 + 1.5 + 0.9 + 0.8 + 0.6 [OURS split]
    shoulder_pitch_link: float = 1.3
    shoulder_roll_link: float = 0.6
    upper_arm: float = 1.9
    forearm: float = 1.5
    wrist_yaw_link: float = 0.9
    wrist_pitch_link: float = 0.8
    gripper: float = 0.6

    def total(self) -> float:
        leg = (self.hip_yaw + self.hip_roll + self.thigh + self.shank + self.ankle + self.foot
               + self.sole_plate)
        arm = (self.shoulder_pitch_link + self.shoulder_roll_link + self.upper_arm + self.forearm
               + self.wrist_yaw_link + self.wrist_pitch_link + self.gripper)
        return (self.waist + 2 * leg + self.chest_yaw_link + self.chest + self.head_yaw_link
                + self.head + 2 * arm)


@dataclass(frozen=True)
class MassPlacement:
    """Link CoM positions in the link (joint) frame, metres [OURS]: motors sit near the joints,
    so limb CoMs are nearer the proximal joint; the waist and chest carry the electronics and
    batteries high and at the back. ``chest_com`` is solved so the half-sitting CoM height is
    0.810 m (inside the published 0.807-0.814 m) and the CoM lies over the sole centres (x within
    0.1 mm); see ``docs/model.md``."""

    waist_com: Vec3 = (-0.030, 0.0, 0.170)
    thigh_com: Vec3 = (0.0, 0.0, -0.080)
    shank_com: Vec3 = (0.0, 0.0, -0.090)
    foot_com: Vec3 = (0.0, 0.0, -0.070)
    chest_com: Vec3 = (-0.0860, 0.0, 0.2311)
    head_com: Vec3 = (0.005, 0.0, 0.120)
    upper_arm_com: Vec3 = (0.0, 0.0, -0.070)
    forearm_com: Vec3 = (0.0, 0.0, -0.070)
    wrist_pitch_com: Vec3 = (0.0, 0.0, -0.040)
    gripper_com: Vec3 = (0.0, 0.0, -0.040)


@dataclass(frozen=True)
class JointRanges:
    """Joint ranges in degrees for the RIGHT side; the left side mirrors roll and yaw ranges.

    Hip yaw is [PUB] (right -45/+30, left -30/+45); hip pitch, hip roll, knee, ankle pitch and
    ankle roll are [APPROX] (recalled from the 2004 paper, not verified); the rest [OURS],
    generous ranges of the usual HRP-2 order."""

    hip_y: tuple[float, float] = (-45.0, 30.0)  # [PUB]
    hip_r: tuple[float, float] = (-35.0, 20.0)  # [APPROX]
    hip_p: tuple[float, float] = (-125.0, 42.0)  # [APPROX]
    knee: tuple[float, float] = (0.0, 150.0)  # [APPROX]
    ankle_p: tuple[float, float] = (-75.0, 42.0)  # [APPROX]
    ankle_r: tuple[float, float] = (-20.0, 35.0)  # [APPROX]
    chest_y: tuple[float, float] = (-45.0, 45.0)  # [OURS]
    chest_p: tuple[float, float] = (-5.0, 60.0)  # [OURS]
    head_y: tuple[float, float] = (-45.0, 45.0)  # [OURS]
    head_p: tuple[float, float] = (-30.0, 45.0)  # [OURS]
    shoulder_p: tuple[float, float] = (-180.0, 60.0)  # [OURS]
    shoulder_r: tuple[float, float] = (-95.0, 10.0)  # [OURS]
    shoulder_y: tuple[float, float] = (-90.0, 90.0)  # [OURS]
    elbow: tuple[float, float] = (-135.0, 0.0)  # [OURS]
    wrist_y: tuple[float, float] = (-90.0, 90.0)  # [OURS]
    wrist_p: tuple[float, float] = (-90.0, 90.0)  # [OURS]
    hand: tuple[float, float] = (-16.0, 60.0)  # [OURS]
    hip_yaw_speed: float = 3.54  # rad/s [PUB]; other joints use ``default_speed``
    default_speed: float = 4.0  # rad/s [OURS]


@dataclass(frozen=True)
class ServoGroup:
    """A position servo: torque = kp (q_ref - q) - kv dq, |torque| <= effort [OURS]."""

    kp: float  # N m / rad
    kv: float  # N m s / rad
    armature: float  # reflected rotor inertia, kg m^2
    effort: float  # torque limit, N m


@dataclass(frozen=True)
class Servos:
    """Servo gains and armature per joint group [OURS].

    Armature: HRP-2's joints are DC servo motors driving harmonic drive gears (Kaneko et al.
    2004). Our estimate (not published): leg reductions of order 1:100-1:300 and rotor inertias
    of order 1e-5 kg m^2, so J_r N^2 ~ 0.1-1 kg m^2; we take 0.5 for hip roll/pitch and knee,
    0.3 for hip yaw and ankles, less for the lighter, lower-ratio upper body.
    Gains: stiff position servos. With the leg armature plus link inertia (~1 kg m^2 for a swing
    leg) kp = 5000 N m/rad gives ~11 Hz, and kv = 120 damps it (zeta ~ 0.8); the sag under the
    half-sitting knee load (~40 N m) is < 0.5 deg. kv is integrated implicitly (implicitfast) and
    kp dt^2 / J << 1 for every group, so 1 ms steps are stable.
    """

    hip_yaw: ServoGroup = ServoGroup(kp=4000.0, kv=100.0, armature=0.3, effort=200.0)
    leg: ServoGroup = ServoGroup(kp=5000.0, kv=120.0, armature=0.5, effort=400.0)
    ankle: ServoGroup = ServoGroup(kp=5000.0, kv=100.0, armature=0.3, effort=300.0)
    chest: ServoGroup = ServoGroup(kp=3000.0, kv=80.0, armature=0.3, effort=300.0)
    head: ServoGroup = ServoGroup(kp=200.0, kv=5.0, armature=0.02, effort=30.0)
    shoulder: ServoGroup = ServoGroup(kp=1000.0, kv=25.0, armature=0.1, effort=150.0)
    elbow: ServoGroup = ServoGroup(kp=800.0, kv=20.0, armature=0.1, effort=120.0)
    wrist: ServoGroup = ServoGroup(kp=200.0, kv=4.0, armature=0.02, effort=50.0)
    hand: ServoGroup = ServoGroup(kp=50.0, kv=1.0, armature=0.005, effort=20.0)


@dataclass(frozen=True)
class Contact:
    """Sole contact [OURS]. A box sole of the published footprint: MuJoCo's box-plane and
    box-box colliders put contacts at the sole corners / the part resting on a tile, so the
    support polygon is the real rectangle, and it shrinks over an edge. ``solref`` time constant
    5 ms (>= 2 timesteps, the MuJoCo stability rule) keeps static sinking to about a millimetre."""

    friction: float = 1.0  # sliding friction coefficient (rubber sole on carpet)
    solref: tuple[float, float] = (0.005, 1.0)  # time constant s, damping ratio
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    sole_thickness: float = 0.02  # m, the collision box height above the sole plane


@dataclass(frozen=True)
class FootBush:
    """The rubber bush between the ankle and the sole, as three passive MJCF joints of the sole
    body (a vertical slide, then roll about x, then pitch about y, all anchored at the sole centre
    on the ground, in the sensor frame above the bush), each a spring-damper
    tau_i = -k_i q_i - b_i q_i' (MuJoCo joint ``stiffness``, ``damping``, ``springref = 0``).
    Each attribute is a (vertical, roll, pitch) triple.

    Attributes:
        stiffness: k [N/m, N m/rad, N m/rad].
        damping: b [N s/m, N m s/rad, N m s/rad].
        armature: added inertia of the bush's own degrees of freedom [kg, kg m^2, kg m^2] [OURS].
            The sole plate alone (0.2 kg, 3.2e-4 / 7.9e-4 kg m^2 about the joint) would put the sole's
            own mode on the bush, omega = sqrt(k / (m + armature)), at omega dt = 0.45 (vertical) and
            0.87-1.37 (roll, pitch) for ``compliant`` at 1 ms, and 2.2 / 1.8-2.8 for ``stiff``. Measured
            (docs/model.md, the standing robot at 1 ms): ``compliant`` with omega dt = 0.21 still
            rocks the sole at 25 Hz (a numerical limit cycle, +-70 mm of ZMP, which 0.5 ms steps do
            not show); omega dt <= 0.15 is quiet, so (1.0 kg, 0.03, 0.03 kg m^2) gives 0.18, 0.14, 0.14.
            ``stiff`` (little damping) is quiet at (11 kg, 0.028, 0.028): 0.30, 0.29, 0.29.
            The armature acts only on the relative motion of the sole and the ankle (a diagonal entry
            of the mass matrix), not on the robot's weight or the static deflection; against the
            robot on its bush (58 kg, about 38 kg m^2 about the sole) it is small.
    """

    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float]
    armature: tuple[float, float, float]

    def omega_dt(self, sole_mass: float, sole_inertia: tuple[float, float], dt: float) -> tuple[float, ...]:
        """omega_i dt of the sole's own bush modes, omega_i = sqrt(k_i / (m_i + armature_i)),
        with m_i = (sole mass, roll and pitch inertia of the sole about the joint anchor)."""
        ms = (sole_mass, sole_inertia[0], sole_inertia[1])
        return tuple(math.sqrt(k / (m + a)) * dt for k, m, a in zip(self.stiffness, ms, self.armature))


#: The foot presets (``WalkConfig.foot``, ``--foot``): ``rigid`` = no bush (the committed model);
#: ``stiff`` = JSK's Choreonoid bushes (about 1e6 N/m, 2.5e3 N m/rad, 1e3 N s/m, 2.5 N m s/rad,
#: start-jsk/rtmros_choreonoid JAXONCustomizer.cpp) [PUB "Foot compliance"]; ``compliant`` = the HRP-2
#: flexibility of LAAS's state-observation estimator (40 kN/m, 600 N m/rad, 600 N s/m,
#: 60 N m s/rad, tools/hrp2.hpp) [PUB "Foot compliance"]. Armatures [OURS], see :class:`FootBush`.
FOOT_PRESETS: dict[str, FootBush | None] = {
    "rigid": None,
    "stiff": FootBush(stiffness=(1.0e6, 2.5e3, 2.5e3), damping=(1.0e3, 2.5, 2.5), armature=(11.0, 0.028, 0.028)),
    "compliant": FootBush(stiffness=(4.0e4, 600.0, 600.0), damping=(600.0, 60.0, 60.0),
                          armature=(1.0, 0.03, 0.03)),
}

#: The contact presets (``WalkConfig.contact``, ``--contact``): MuJoCo soft-contact parameters of the
#: soles and the ground (floor and tiles) [OURS]. ``rigid`` = the committed model's (about 0.02 mm
#: of sinking standing on both feet); ``rubber`` = a rubber sole pad on a hard floor (about 0.5 mm),
#: ``carpet`` = the paper's carpet tiles (about 2 mm); measured and checked in docs/model.md and
#: tests/test_foot_bush.py. MuJoCo's soft contact at rest is a linear spring per contact point:
#: f_i = K d^2 r_i / ((1 - d) A_ii) for solref (T, zeta) (K = 1 / (d^2 T^2 zeta^2)), impedance d
#: (solimp with d0 = dwidth) and A_ii the inverse inertia the contact sees, so the sinking r grows
#: with the load and with T^2 (1 - d).
CONTACT_PRESETS: dict[str, tuple[tuple[float, float], tuple[float, float, float]]] = {
    "rigid": ((0.005, 1.0), (0.95, 0.99, 0.001)),
    "rubber": ((0.011, 1.0), (0.7, 0.7, 0.001)),
    "carpet": ((0.0185, 1.0), (0.6, 0.6, 0.001)),
}


def foot_bush(foot: str) -> FootBush | None:
    """The :data:`FOOT_PRESETS` entry ``foot`` (``None`` = rigid); ValueError naming the field."""
    if foot not in FOOT_PRESETS:
        raise ValueError(f"foot={foot!r}: must be one of {', '.join(FOOT_PRESETS)}")
    return FOOT_PRESETS[foot]


def contact_params(contact: str, base: "Contact | None" = None) -> "Contact":
    """The :class:`Contact` of preset ``contact`` (``base``'s friction and thickness, the preset's
    solref and solimp); ValueError naming the field."""
    if contact not in CONTACT_PRESETS:
        raise ValueError(f"contact={contact!r}: must be one of {', '.join(CONTACT_PRESETS)}")
    solref, solimp = CONTACT_PRESETS[contact]
    return dataclasses.replace(base if base is not None else Contact(), solref=solref, solimp=solimp)


@dataclass(frozen=True)
class SimOptions:
    """MuJoCo options [OURS]: the paper's 1 ms control cycle for the stabiliser."""

    timestep: float = 0.001
    integrator: str = "implicitfast"


@dataclass(frozen=True)
class Hrp2Params:
    """All model parameters. Build with :func:`default_params`, override with
    :func:`load_params` or :func:`dataclasses.replace`; :meth:`validate` raises ``ValueError``
    naming the field and the allowed range."""

    name: str = "hrp2_class"
    leg: LegGeometry = field(default_factory=LegGeometry)
    upper: UpperBodyGeometry = field(default_factory=UpperBodyGeometry)
    half_sitting: HalfSitting = field(default_factory=HalfSitting)
    mass: MassSplit = field(default_factory=MassSplit)
    placement: MassPlacement = field(default_factory=MassPlacement)
    ranges: JointRanges = field(default_factory=JointRanges)
    servos: Servos = field(default_factory=Servos)
    contact: Contact = field(default_factory=Contact)
    sim: SimOptions = field(default_factory=SimOptions)

    def validate(self) -> "Hrp2Params":
        """Check every field; return ``self``. Raises ``ValueError`` naming the bad field."""
        _check_positive(self.leg, "leg", upper=2.0)
        for f in dataclasses.fields(self.upper):
            v = getattr(self.upper, f.name)
            vals = v if isinstance(v, tuple) else (v,)
            if not all(isinstance(x, (int, float)) and math.isfinite(x) and abs(x) < 2.0
                       for x in vals):
                raise ValueError(f"upper.{f.name}={v!r}: must be finite, |value| < 2.0 m")
        for name in ("upper_arm", "forearm"):
            if getattr(self.upper, name) <= 0:
                raise ValueError(f"upper.{name}={getattr(self.upper, name)!r}: must be in (0, 2) m")
        _check_positive(self.mass, "mass", upper=100.0)
        for f in dataclasses.fields(self.placement):
            v = getattr(self.placement, f.name)
            if len(v) != 3 or not all(math.isfinite(x) and abs(x) < 1.0 for x in v):
                raise ValueError(f"placement.{f.name}={v!r}: must be 3 finite numbers, |x| < 1 m")
        for f in dataclasses.fields(self.ranges):
            v = getattr(self.ranges, f.name)
            if isinstance(v, tuple):
                if len(v) != 2 or not (-360.0 <= v[0] < v[1] <= 360.0):
                    raise ValueError(
                        f"ranges.{f.name}={v!r}: must be (lower, upper) deg, -360 <= lower < upper <= 360")
            elif not (math.isfinite(v) and v > 0):
                raise ValueError(f"ranges.{f.name}={v!r}: must be > 0 rad/s")
        for f in dataclasses.fields(self.servos):
            g = getattr(self.servos, f.name)
            for k in ("kp", "kv", "armature", "effort"):
                v = getattr(g, k)
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                    raise ValueError(f"servos.{f.name}.{k}={v!r}: must be finite and >= 0")
            if g.kp <= 0:
                raise ValueError(f"servos.{f.name}.kp={g.kp!r}: must be > 0")
        c = self.contact
        if not (0.0 < c.friction <= 5.0):
            raise ValueError(f"contact.friction={c.friction!r}: must be in (0, 5]")
        if len(c.solref) != 2 or c.solref[0] < 2 * self.sim.timestep or c.solref[1] <= 0:
            raise ValueError(
                f"contact.solref={c.solref!r}: need time constant >= 2*timestep "
                f"({2 * self.sim.timestep}) s and damping ratio > 0")
        if len(c.solimp) != 3 or not (0 < c.solimp[0] <= c.solimp[1] < 1) or c.solimp[2] <= 0:
            raise ValueError(f"contact.solimp={c.solimp!r}: need 0 < d0 <= dwidth < 1, width > 0")
        if not (0.0 < c.sole_thickness < self.leg.ankle_height):
            raise ValueError(
                f"contact.sole_thickness={c.sole_thickness!r}: must be in (0, {self.leg.ankle_height}) m")
        if not (1e-5 <= self.sim.timestep <= 0.01):
            raise ValueError(f"sim.timestep={self.sim.timestep!r}: must be in [1e-5, 0.01] s")
        if self.sim.integrator not in ("Euler", "RK4", "implicit", "implicitfast"):
            raise ValueError(
                f"sim.integrator={self.sim.integrator!r}: must be one of Euler, RK4, implicit, implicitfast")
        hs = self.half_sitting.degrees()
        if len(hs) != len(JOINT_NAMES):
            raise ValueError(f"half_sitting: need {len(JOINT_NAMES)} angles, got {len(hs)}")
        return self


def _check_positive(obj: Any, prefix: str, upper: float) -> None:
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v < upper):
            raise ValueError(f"{prefix}.{f.name}={v!r}: must be in (0, {upper})")


def default_params() -> Hrp2Params:
    """The committed model's parameters."""
    return Hrp2Params().validate()


def load_params(path: str | Path) -> Hrp2Params:
    """Default parameters overridden by a JSON file of nested fields, e.g.
    ``{"mass": {"waist": 9.0}, "servos": {"leg": {"kp": 4000}}}``.

    Raises ``FileNotFoundError`` naming the path, ``ValueError`` for malformed JSON, unknown
    fields or out-of-range values (naming the field)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"HRP-2 parameter file not found: {p}")
    try:
        data = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{p}: top level must be a JSON object")
    return _override(Hrp2Params(), data, "").validate()


def _override(obj: Any, data: Mapping[str, Any], prefix: str) -> Any:
    names = {f.name: f for f in dataclasses.fields(obj)}
    changes: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            raise ValueError(f"unknown parameter {prefix}{key!r}; allowed: {sorted(names)}")
        cur = getattr(obj, key)
        if dataclasses.is_dataclass(cur):
            if not isinstance(value, dict):
                raise ValueError(f"parameter {prefix}{key} must be an object")
            changes[key] = _override(cur, value, f"{prefix}{key}.")
        elif isinstance(cur, tuple):
            if not isinstance(value, list) or len(value) != len(cur):
                raise ValueError(f"parameter {prefix}{key} must be a list of {len(cur)} numbers")
            changes[key] = tuple(float(v) for v in value)
        elif isinstance(cur, str):
            changes[key] = str(value)
        else:
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"parameter {prefix}{key}={value!r} must be a number")
            changes[key] = float(value)
    return dataclasses.replace(obj, **changes)


# ------------------------------------------------------------------ kinematic tree
@dataclass(frozen=True)
class Shape:
    """A primitive: ``box`` size = full extents; ``capsule``/``cylinder`` size = (radius,
    half-length) along ``axis``; ``sphere`` size = (radius,). ``role``: ``sole`` (contact),
    ``body`` (hits the ground only, for falls) or ``visual``."""

    kind: str
    size: tuple[float, ...]
    pos: Vec3 = (0.0, 0.0, 0.0)
    axis: str = "z"
    role: str = "body"
    rgba: tuple[float, float, float, float] = (0.75, 0.75, 0.78, 1.0)


@dataclass(frozen=True)
class Inertial:
    """Mass, CoM in the link frame and the diagonal inertia about the CoM from a primitive."""

    mass: float
    com: Vec3
    diag: Vec3


@dataclass(frozen=True)
class Link:
    """A link: its frame is at its joint, parallel to the parent's at q = 0."""

    name: str
    parent: str | None
    origin: Vec3  # in the parent frame
    joint: str | None  # None: rigidly attached (URDF fixed joint, MJCF body without joint)
    axis: Vec3 = (0.0, 0.0, 1.0)
    lower: float = 0.0  # rad
    upper: float = 0.0
    velocity: float = 0.0
    servo: ServoGroup | None = None
    inertial: Inertial | None = None
    shapes: tuple[Shape, ...] = ()
    sites: tuple[tuple[str, Vec3], ...] = ()


def box_inertia(m: float, lx: float, ly: float, lz: float) -> Vec3:
    """Solid box about its centre: I_xx = m (ly^2 + lz^2) / 12, etc."""
    return (m * (ly**2 + lz**2) / 12.0, m * (lx**2 + lz**2) / 12.0, m * (lx**2 + ly**2) / 12.0)


def cylinder_inertia(m: float, r: float, length: float) -> Vec3:
    """Solid cylinder along z: I_zz = m r^2 / 2, I_xx = I_yy = m (3 r^2 + L^2) / 12."""
    ixx = m * (3 * r**2 + length**2) / 12.0
    return (ixx, ixx, m * r**2 / 2.0)


def _round(v: Vec3) -> Vec3:
    return tuple(float(round(x, 12)) for x in v)  # type: ignore[return-value]


SKIN = (0.82, 0.83, 0.86, 1.0)
BLUE = (0.20, 0.35, 0.70, 1.0)
DARK = (0.25, 0.25, 0.28, 1.0)


def links(p: Hrp2Params | None = None) -> tuple[Link, ...]:
    """The kinematic tree, parents before children, joints in :data:`JOINT_NAMES` order: the waist
    (root link ``trunk``), the right and left legs down to the soles (:func:`_leg_links`), the chest
    and head (:func:`_torso_links`), the right and left arms (:func:`_arm_links`), then the pure frames
    (:func:`_frame_links`)."""
    p = p or default_params()
    m, pl = p.mass, p.placement
    out: list[Link] = [Link(
        TRUNK_LINK, None, (0.0, 0.0, 0.0), None,
        inertial=_inertial_box(m.waist, pl.waist_com, (0.20, 0.26, 0.22)),
        shapes=(Shape("box", (0.20, 0.26, 0.16), (-0.01, 0.0, 0.06), rgba=SKIN),
                Shape("box", (0.14, 0.18, 0.14), (0.01, 0.0, 0.22), rgba=DARK)),
    )]
    for side, sgn in (("R", -1.0), ("L", 1.0)):
        out += _leg_links(p, side, sgn)
    out += _torso_links(p)
    for side, sgn in (("R", -1.0), ("L", 1.0)):
        out += _arm_links(p, side, sgn)
    out += _frame_links(p)
    return tuple(out)


_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def _range_rad(r: tuple[float, float], mirror: bool) -> tuple[float, float]:
    """A joint range [deg] in rad; ``mirror``: the left side's of a roll/yaw joint, (-hi, -lo)."""
    d2r = math.pi / 180.0
    lo, hi = (-r[1], -r[0]) if mirror else r
    return lo * d2r, hi * d2r


def _inertial_box(mass: float, com: Vec3, size: Vec3) -> Inertial:
    """The inertial of a solid box of ``size`` (:func:`box_inertia`) at ``com``, rounded."""
    return Inertial(mass, _round(com), _round(box_inertia(mass, *size)))


def _inertial_cyl(mass: float, com: Vec3, r: float, length: float) -> Inertial:
    """The inertial of a solid cylinder along z (:func:`cylinder_inertia`) at ``com``, rounded."""
    return Inertial(mass, _round(com), _round(cylinder_inertia(mass, r, length)))


def _leg_links(p: Hrp2Params, side: str, sgn: float) -> list[Link]:
    """The ``side`` ('R' or 'L', y sign ``sgn``) leg: hip yaw, roll, pitch, knee, ankle pitch, roll,
    and the sole plate below the 6-axis F/T sensor (its frame the sole frame, the F/T site at it)."""
    lg, m, pl, rg, sv = p.leg, p.mass, p.placement, p.ranges, p.servos
    mir = side == "L"
    pre = f"{side}LEG"
    foot = RIGHT_FOOT if side == "R" else LEFT_FOOT
    return [
        Link(f"{pre}_LINK0", TRUNK_LINK, (0.0, sgn * lg.hip_y_from_waist, 0.0), f"{pre}_HIP_Y",
             _Z, *_range_rad(rg.hip_y, mir), rg.hip_yaw_speed, sv.hip_yaw,
             _inertial_cyl(m.hip_yaw, (0.0, 0.0, 0.0), 0.05, 0.08),
             (Shape("cylinder", (0.05, 0.04), (0.0, 0.0, 0.0), "z", rgba=DARK),)),
        Link(f"{pre}_LINK1", f"{pre}_LINK0", (0.0, sgn * lg.hip_y_offset, 0.0), f"{pre}_HIP_R",
             _X, *_range_rad(rg.hip_r, mir), rg.default_speed, sv.leg,
             _inertial_box(m.hip_roll, (0.0, 0.0, 0.0), (0.10, 0.08, 0.10)),
             (Shape("cylinder", (0.05, 0.05), (0.0, 0.0, 0.0), "x", rgba=DARK),)),
        Link(f"{pre}_LINK2", f"{pre}_LINK1", (0.0, 0.0, 0.0), f"{pre}_HIP_P",
             _Y, *_range_rad(rg.hip_p, False), rg.default_speed, sv.leg,
             _inertial_cyl(m.thigh, pl.thigh_com, 0.06, lg.thigh),
             (Shape("capsule", (0.06, lg.thigh / 2 - 0.03), (0.0, 0.0, -lg.thigh / 2), rgba=SKIN),)),
        Link(f"{pre}_LINK3", f"{pre}_LINK2", (0.0, 0.0, -lg.thigh), f"{pre}_KNEE",
             _Y, *_range_rad(rg.knee, False), rg.default_speed, sv.leg,
             _inertial_cyl(m.shank, pl.shank_com, 0.055, lg.shank),
             (Shape("capsule", (0.055, lg.shank / 2 - 0.03), (0.0, 0.0, -lg.shank / 2), rgba=BLUE),)),
        Link(f"{pre}_LINK4", f"{pre}_LINK3", (0.0, 0.0, -lg.shank), f"{pre}_ANKLE_P",
             _Y, *_range_rad(rg.ankle_p, False), rg.default_speed, sv.ankle,
             _inertial_box(m.ankle, (0.0, 0.0, 0.0), (0.08, 0.08, 0.08)),
             (Shape("cylinder", (0.04, 0.045), (0.0, 0.0, 0.0), "y", role="visual", rgba=DARK),)),
        Link(f"{pre}_LINK5", f"{pre}_LINK4", (0.0, 0.0, 0.0), f"{pre}_ANKLE_R",
             _X, *_range_rad(rg.ankle_r, mir), rg.default_speed, sv.ankle,
             _inertial_box(m.foot, pl.foot_com, (lg.sole_length, lg.sole_width, 0.06)),
             (Shape("box", (0.12, 0.09, 0.07), (0.0, 0.0, -0.045), role="visual", rgba=SKIN),
              Shape("box", (lg.sole_length, lg.sole_width, 0.02),
                    (0.0, 0.0, -lg.ankle_height + p.contact.sole_thickness + 0.01),
                    role="visual", rgba=BLUE))),
        # the sole plate below the 6-axis F/T sensor: its frame is the sole frame
        Link(foot, f"{pre}_LINK5", (0.0, 0.0, -lg.ankle_height), None,
             inertial=_inertial_box(m.sole_plate, (0.0, 0.0, 0.005), (lg.sole_length, lg.sole_width, 0.01)),
             shapes=(Shape("box", (lg.sole_length, lg.sole_width, p.contact.sole_thickness),
                           (0.0, 0.0, p.contact.sole_thickness / 2), role="sole", rgba=DARK),),
             sites=((f"{side.lower()}f_ft", (0.0, 0.0, 0.0)),)),
    ]


def _torso_links(p: Hrp2Params) -> list[Link]:
    """The chest (yaw, pitch) on the waist and the head (yaw, pitch) on the chest."""
    ub, m, pl, rg, sv = p.upper, p.mass, p.placement, p.ranges, p.servos
    return [
        Link("CHEST_LINK0", TRUNK_LINK, ub.chest_from_waist, "CHEST_Y", _Z, *_range_rad(rg.chest_y, False),
             rg.default_speed, sv.chest, _inertial_cyl(m.chest_yaw_link, (0.0, 0.0, 0.0), 0.06, 0.06),
             (Shape("cylinder", (0.07, 0.03), rgba=DARK),)),
        Link("CHEST_LINK1", "CHEST_LINK0", (0.0, 0.0, 0.0), "CHEST_P", _Y, *_range_rad(rg.chest_p, False),
             rg.default_speed, sv.chest, _inertial_box(m.chest, pl.chest_com, (0.26, 0.36, 0.30)),
             (Shape("box", (0.26, 0.36, 0.28), (-0.02, 0.0, 0.16), rgba=SKIN),
              Shape("box", (0.12, 0.30, 0.22), (-0.18, 0.0, 0.15), rgba=DARK))),
        Link("HEAD_LINK0", "CHEST_LINK1", ub.head_from_chest, "HEAD_Y", _Z, *_range_rad(rg.head_y, False),
             rg.default_speed, sv.head, _inertial_cyl(m.head_yaw_link, (0.0, 0.0, 0.0), 0.03, 0.05),
             (Shape("cylinder", (0.03, 0.03), rgba=DARK),)),
        Link("HEAD_LINK1", "HEAD_LINK0", (0.0, 0.0, 0.0), "HEAD_P", _Y, *_range_rad(rg.head_p, False),
             rg.default_speed, sv.head, _inertial_box(m.head, pl.head_com, (0.18, 0.16, 0.20)),
             (Shape("box", (0.18, 0.17, 0.19), (0.005, 0.0, 0.11), rgba=SKIN),
              Shape("box", (0.02, 0.14, 0.06), (0.10, 0.0, 0.12), role="visual", rgba=DARK))),
    ]


def _arm_links(p: Hrp2Params, side: str, sgn: float) -> list[Link]:
    """The ``side`` ('R' or 'L', y sign ``sgn``) arm on the chest: shoulder pitch, roll, yaw, elbow,
    wrist yaw, pitch and the gripper."""
    ub, m, pl, rg, sv = p.upper, p.mass, p.placement, p.ranges, p.servos
    mir = side == "L"
    pre = f"{side}ARM"
    sh = (ub.shoulder_from_chest[0], sgn * ub.shoulder_from_chest[1], ub.shoulder_from_chest[2])
    return [
        Link(f"{pre}_LINK0", "CHEST_LINK1", sh, f"{pre}_SHOULDER_P", _Y, *_range_rad(rg.shoulder_p, False),
             rg.default_speed, sv.shoulder, _inertial_cyl(m.shoulder_pitch_link, (0.0, 0.0, 0.0), 0.05, 0.08),
             (Shape("cylinder", (0.055, 0.045), (0.0, 0.0, 0.0), "y", rgba=DARK),)),
        Link(f"{pre}_LINK1", f"{pre}_LINK0", (0.0, 0.0, 0.0), f"{pre}_SHOULDER_R", _X,
             *_range_rad(rg.shoulder_r, mir), rg.default_speed, sv.shoulder,
             _inertial_box(m.shoulder_roll_link, (0.0, 0.0, 0.0), (0.08, 0.08, 0.08)), ()),
        Link(f"{pre}_LINK2", f"{pre}_LINK1", (0.0, 0.0, 0.0), f"{pre}_SHOULDER_Y", _Z,
             *_range_rad(rg.shoulder_y, mir), rg.default_speed, sv.shoulder,
             _inertial_cyl(m.upper_arm, pl.upper_arm_com, 0.045, ub.upper_arm),
             (Shape("capsule", (0.045, ub.upper_arm / 2 - 0.03), (0.0, 0.0, -ub.upper_arm / 2), rgba=SKIN),)),
        Link(f"{pre}_LINK3", f"{pre}_LINK2", (0.0, 0.0, -ub.upper_arm), f"{pre}_ELBOW", _Y,
             *_range_rad(rg.elbow, False), rg.default_speed, sv.elbow,
             _inertial_cyl(m.forearm, pl.forearm_com, 0.04, ub.forearm),
             (Shape("capsule", (0.04, ub.forearm / 2 - 0.03), (0.0, 0.0, -ub.forearm / 2), rgba=BLUE),)),
        Link(f"{pre}_LINK4", f"{pre}_LINK3", (0.0, 0.0, -ub.forearm), f"{pre}_WRIST_Y", _Z,
             *_range_rad(rg.wrist_y, mir), rg.default_speed, sv.wrist,
             _inertial_cyl(m.wrist_yaw_link, (0.0, 0.0, 0.0), 0.035, 0.05),
             (Shape("cylinder", (0.035, 0.025), rgba=DARK),)),
        Link(f"{pre}_LINK5", f"{pre}_LINK4", (0.0, 0.0, 0.0), f"{pre}_WRIST_P", _Y,
             *_range_rad(rg.wrist_p, False), rg.default_speed, sv.wrist,
             _inertial_box(m.wrist_pitch_link, pl.wrist_pitch_com, (0.05, 0.07, 0.10)),
             (Shape("box", (0.05, 0.07, 0.10), (0.0, 0.0, -0.05), rgba=SKIN),)),
        Link(f"{pre}_LINK6", f"{pre}_LINK5", ub.gripper_from_wrist, f"{side}HAND", _Y,
             *_range_rad(rg.hand, False), rg.default_speed, sv.hand,
             _inertial_box(m.gripper, pl.gripper_com, (0.03, 0.05, 0.08)),
             (Shape("box", (0.03, 0.05, 0.08), (0.0, 0.0, -0.04), rgba=DARK),)),
    ]


def _frame_links(p: Hrp2Params) -> list[Link]:
    """Pure frames (URDF fixed links, MJCF sites): the IMU [PUB position], and the frames PlaCo's
    HumanoidRobot measures (trunk -> left_hip_yaw; head_base, head_pitch, camera) [OURS]."""
    return [
        Link(IMU_FRAME, "CHEST_LINK1", p.upper.imu_in_chest, None),
        Link("right_hip_yaw", "RLEG_LINK0", (0.0, 0.0, 0.0), None),
        Link("left_hip_yaw", "LLEG_LINK0", (0.0, 0.0, 0.0), None),
        Link("head_base", "HEAD_LINK0", (0.0, 0.0, 0.0), None),
        Link("head_pitch", "HEAD_LINK1", (0.0, 0.0, 0.0), None),
        Link("camera", "HEAD_LINK1", (0.09, 0.0, 0.12), None),
    ]


def _rot(axis: Vec3, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def forward_kinematics(q: np.ndarray, p: Hrp2Params | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Link poses (position, rotation) in the waist frame for joint angles ``q`` (rad, in
    :data:`JOINT_NAMES` order). Pure numpy; used by the builder for the keyframe."""
    lk = links(p)
    qmap = dict(zip(JOINT_NAMES, np.asarray(q, dtype=float)))
    poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for link in lk:
        if link.parent is None:
            poses[link.name] = (np.zeros(3), np.eye(3))
            continue
        pp, pr = poses[link.parent]
        r = pr if link.joint is None else pr @ _rot(link.axis, qmap[link.joint])
        poses[link.name] = (pp + pr @ np.array(link.origin), r)
    return poses


def half_sitting_q(p: Hrp2Params | None = None) -> np.ndarray:
    """Half-sitting joint angles, rad, :data:`JOINT_NAMES` order [PUB]."""
    p = p or default_params()
    return np.deg2rad(np.array(p.half_sitting.degrees()))


def com(q: np.ndarray, p: Hrp2Params | None = None) -> tuple[float, np.ndarray]:
    """Total mass and CoM in the waist frame: c = sum m_i (p_i + R_i c_i) / sum m_i."""
    p = p or default_params()
    poses = forward_kinematics(q, p)
    mt, mc = 0.0, np.zeros(3)
    for link in links(p):
        if link.inertial is None:
            continue
        pos, rot = poses[link.name]
        mt += link.inertial.mass
        mc += link.inertial.mass * (pos + rot @ np.array(link.inertial.com))
    return mt, mc / mt
