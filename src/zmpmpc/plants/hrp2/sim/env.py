"""The MuJoCo simulation of the HRP-2-class model: load, half-sitting, 1 ms steps, readouts.

``Hrp2Sim`` wraps ``mujoco.MjModel``/``MjData`` of ``models/hrp2/hrp2.xml`` (optionally with a
:class:`~zmpmpc.plants.hrp2.sim.terrain.Terrain` added through ``MjSpec``). Joint vectors are always in
:data:`zmpmpc.plants.hrp2.model.JOINT_NAMES` order. The servos are MuJoCo position actuators, so a
controller sets joint angle targets (:meth:`Hrp2Sim.set_targets`), like HRP-2's servo loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from typing import Callable, Iterator, Sequence

import mujoco
import numpy as np

from zmpmpc.plants.hrp2.model import JOINT_NAMES, LEFT_FOOT, RIGHT_FOOT, TRUNK_LINK, resolve_model
from zmpmpc.plants.hrp2.model import hrp2_params as hp
from zmpmpc.plants.hrp2.sim.disturbances import Push
from zmpmpc.plants.hrp2.sim.terrain import Terrain

FEET = {"right": RIGHT_FOOT, "left": LEFT_FOOT}


@dataclass(frozen=True)
class ImuReading:
    """Chest IMU: orientation quaternion (w, x, y, z, world), gyro (rad/s) and accelerometer
    (m/s^2, specific force: +9.81 z when still), both in the IMU frame."""

    quat: np.ndarray
    gyro: np.ndarray
    acc: np.ndarray


def leg_ik(dx: float, dz: float, thigh: float = 0.3, shank: float = 0.3) -> tuple[float, float, float]:
    """Sagittal leg IK, waist upright, foot flat: ankle at (dx forward, dz below) the hip
    pitch joint -> (hip pitch, knee, ankle pitch) in rad. With l1 = l2 = l, d = |(dx, dz)|:
    knee = acos((d^2 - l1^2 - l2^2) / (2 l1 l2)), hip = atan2(-dx, dz) - knee/2 (equal links),
    ankle = -(hip + knee)."""
    d = math.hypot(dx, dz)
    c = (d * d - thigh**2 - shank**2) / (2 * thigh * shank)
    if not (-1.0 <= c <= 1.0):
        raise ValueError(f"leg_ik: ankle at distance {d:.4f} m is out of reach")
    knee = math.acos(c)
    alpha = math.atan2(-dx, dz)
    hip = alpha - math.atan2(shank * math.sin(knee), thigh + shank * math.cos(knee))
    return hip, knee, -(hip + knee)


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``slice(a, b)`` when the index array ``idx`` is the run a, a + 1, ..., b - 1, else ``idx``."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + int(idx.size))
    return idx


class Hrp2Sim:
    """The HRP-2-class robot in MuJoCo.

    Parameters: ``model`` path of an MJCF file (default: the committed model; a missing file
    raises ``FileNotFoundError`` naming it), ``terrain`` tiles to add, ``timestep`` in s
    (default the model's 0.001)."""

    def __init__(self, model: str | PathLike[str] | None = None, terrain: Terrain | None = None,
                 timestep: float | None = None) -> None:
        path = resolve_model(model, "mjcf")
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except Exception as exc:  # mujoco raises ValueError with the parser message
            raise ValueError(f"cannot load MJCF {path}: {exc}") from exc
        self.terrain = terrain or Terrain()
        self.terrain.add_to(spec)
        self.spec = spec
        self.model = spec.compile()
        if timestep is not None:
            if not (1e-5 <= timestep <= 0.01):
                raise ValueError(f"timestep={timestep!r}: must be in [1e-5, 0.01] s")
            self.model.opt.timestep = timestep
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] != mujoco.mjtJoint.mjJNT_FREE]
        if tuple(names) != JOINT_NAMES:
            raise ValueError(f"{path}: joints {names} are not the HRP-2 layout {JOINT_NAMES}")
        jids = [m.joint(n).id for n in JOINT_NAMES]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jids])
        self._vadr = np.array([m.jnt_dofadr[j] for j in jids])
        self._act = np.array([m.actuator(n).id for n in JOINT_NAMES])
        # the 1 ms loop reads q and writes the targets every step: a slice where the layout is contiguous
        # (the committed model's) is the same elements as the index array, without the fancy indexing
        self._qsel = _as_slice(self._qadr)
        self._actsel = _as_slice(self._act)
        self._trunk = m.body(TRUNK_LINK).id
        self._foot = {k: m.body(v).id for k, v in FEET.items()}
        self._sole_geoms = {
            k: {g for g in range(m.ngeom) if m.geom_bodyid[g] == b and m.geom(g).name.endswith(
                tuple(f"sole{i}" for i in range(4)))}
            for k, b in self._foot.items()}
        self._geom_foot = {g: k for k, gs in self._sole_geoms.items() for g in gs}
        self._f6 = np.zeros(6)  # mj_contactForce's output buffer (sole_contact_points)
        # sensor addresses, resolved once (the 1 ms loop reads them every step)
        def adr(name: str) -> tuple[int, int]:
            sid = m.sensor(name).id
            return int(m.sensor_adr[sid]), int(m.sensor_dim[sid])

        self._ft_adr = {self._foot[f]: (adr(f"{s}_force")[0], adr(f"{s}_torque")[0])
                        for f, s in (("right", "rf"), ("left", "lf"))}
        self._imu_adr = (adr("imu_quat"), adr("imu_gyro"), adr("imu_acc"))
        self.pushes: list[Push] = []
        self._pushed_bodies: set[int] = set()
        self._ctrl_lo = m.actuator_ctrlrange[self._act, 0].copy()
        self._ctrl_hi = m.actuator_ctrlrange[self._act, 1].copy()
        self.reset()

    # ------------------------------------------------------------------ set-up
    def reset(self, q: Sequence[float] | None = None, base_xy: Sequence[float] = (0.0, 0.0),
              foot_heights: Sequence[float] | None = None, settle: float = 2.0) -> None:
        """Half-sitting (or joint angles ``q``) with the soles' midpoint at ``base_xy`` on the
        terrain. ``foot_heights`` (right, left) default to the terrain height under each sole;
        the higher leg is shortened by sagittal IK so both soles rest flat. Servo targets are set
        to the pose, velocities to zero, pushes cleared. ``settle`` s are then simulated with
        those targets (servos sag under the load, contacts take the weight) and the clock is
        set back to 0, so a run starts from the standing equilibrium instead of a drop onto the
        floor; ``settle=0`` starts from the exact kinematic pose."""
        if not (0.0 <= settle <= 10.0):
            raise ValueError(f"settle={settle!r}: must be in [0, 10] s")
        mujoco.mj_resetData(self.model, self.data)
        p = hp.default_params()
        qj = hp.half_sitting_q(p) if q is None else np.asarray(q, dtype=float)
        if qj.shape != (len(JOINT_NAMES),):
            raise ValueError(f"q: need {len(JOINT_NAMES)} joint angles, got shape {qj.shape}")
        poses = hp.forward_kinematics(qj, p)
        mid = 0.5 * (poses[RIGHT_FOOT][0] + poses[LEFT_FOOT][0])
        bx, by = float(base_xy[0]), float(base_xy[1])
        if foot_heights is None:
            hl, hw = p.leg.sole_length / 2, p.leg.sole_width / 2
            foot_heights = tuple(
                self.terrain.height_under(bx + poses[f][0][0] - mid[0], by + poses[f][0][1] - mid[1], hl, hw)
                for f in (RIGHT_FOOT, LEFT_FOOT))
        hr, hl_ = float(foot_heights[0]), float(foot_heights[1])
        low = min(hr, hl_)
        for off, h in ((0, hr), (6, hl_)):  # shorten the higher leg by (h - low)
            if h - low > 1e-9:
                hip = poses[f"{'R' if off == 0 else 'L'}LEG_LINK2"][0]
                ank = poses[f"{'R' if off == 0 else 'L'}LEG_LINK4"][0]
                d = ank - hip
                hp_, kn, ap = leg_ik(d[0], -d[2] - (h - low), p.leg.thigh, p.leg.shank)
                qj = qj.copy()
                qj[off + 2:off + 5] = (hp_, kn, ap)
        self.data.qpos[0:3] = (bx - mid[0], by - mid[1], low - mid[2])
        self.data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        self.data.qpos[self._qadr] = qj
        self.data.ctrl[self._act] = qj
        self.pushes = []
        mujoco.mj_forward(self.model, self.data)
        if settle > 0:
            for _ in range(int(round(settle / self.dt))):
                mujoco.mj_step(self.model, self.data)
            self.data.time = 0.0
            mujoco.mj_forward(self.model, self.data)

    def set_targets(self, q: Sequence[float]) -> None:
        """Servo angle targets, rad (clipped to the joint ranges)."""
        qa = np.asarray(q, dtype=float)
        # the sum is finite when every angle is (one cheap test on the 1 ms path, on python floats;
        # the full test decides)
        if qa.shape != (len(JOINT_NAMES),) or (not math.isfinite(sum(qa.tolist())) and not np.all(np.isfinite(qa))):
            raise ValueError(f"targets: need {len(JOINT_NAMES)} finite angles, got shape {qa.shape}")
        # np.clip of finite values is min(max(q, lo), hi) elementwise (the same floats, cheaper)
        sel = self._actsel
        if type(sel) is slice:  # written in place into the ctrl view
            np.minimum(np.maximum(qa, self._ctrl_lo), self._ctrl_hi, out=self.data.ctrl[sel])
        else:
            self.data.ctrl[sel] = np.minimum(np.maximum(qa, self._ctrl_lo), self._ctrl_hi)

    def add_push(self, push: Push) -> None:
        """Schedule a push (times relative to the simulation clock)."""
        self.pushes.append(push)

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (1 ms each by default), applying scheduled pushes."""
        if n < 0:
            raise ValueError(f"n={n!r}: must be >= 0")
        for _ in range(n):
            if self.pushes or self._pushed_bodies:
                for b in self._pushed_bodies:
                    self.data.xfrc_applied[b] = 0.0
                self._pushed_bodies = set()
                for push in self.pushes:
                    if push.active(self.time):
                        push.apply(self)
                        self._pushed_bodies.add(self.body_id(push.body))
            mujoco.mj_step(self.model, self.data)

    def run(self, seconds: float, callback: Callable[["Hrp2Sim"], None] | None = None,
            every: int = 1) -> None:
        """Step for ``seconds``; call ``callback(sim)`` after every ``every`` steps."""
        if seconds < 0:
            raise ValueError(f"seconds={seconds!r}: must be >= 0")
        n = int(round(seconds / self.dt))
        for i in range(n):
            self.step()
            if callback is not None and (i + 1) % every == 0:
                callback(self)

    # ------------------------------------------------------------------ readout
    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def q(self) -> np.ndarray:
        """Joint angles, rad."""
        return self.data.qpos[self._qsel].copy()

    @property
    def dq(self) -> np.ndarray:
        """Joint velocities, rad/s."""
        return self.data.qvel[self._vadr].copy()

    @property
    def targets(self) -> np.ndarray:
        return self.data.ctrl[self._act].copy()

    def body_id(self, name: str) -> int:
        try:
            return int(self.model.body(name).id)
        except KeyError as exc:
            raise ValueError(f"body={name!r}: no such body in the model") from exc

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Waist position and quaternion (w, x, y, z)."""
        return self.data.qpos[0:3].copy(), self.data.qpos[3:7].copy()

    def com(self) -> np.ndarray:
        """Whole-body CoM, world frame."""
        return self.data.subtree_com[self._trunk].copy()

    def com_velocity(self) -> np.ndarray:
        """Whole-body CoM velocity from the subtree linear momentum (mj_subtreeVel)."""
        mujoco.mj_subtreeVel(self.model, self.data)
        return self.data.subtree_linvel[self._trunk].copy()

    def foot_pose(self, foot: str) -> tuple[np.ndarray, np.ndarray]:
        """Sole frame (position, rotation matrix) of ``"right"`` or ``"left"``."""
        b = self._foot_id(foot)
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def _foot_id(self, foot: str) -> int:
        if foot not in self._foot:
            raise ValueError(f"foot={foot!r}: must be 'right' or 'left'")
        return self._foot[foot]

    def sole_plate(self, foot: str) -> tuple[float, np.ndarray]:
        """Mass (kg) and CoM (sole frame) of the sole plate below the foot's F/T sensor."""
        b = self._foot_id(foot)
        return float(self.model.body_mass[b]), self.model.body_ipos[b].copy()

    def sensor(self, name: str) -> np.ndarray:
        """Raw sensor reading by name (see the MJCF ``<sensor>`` block)."""
        try:
            return self.data.sensor(name).data.copy()
        except KeyError as exc:
            raise ValueError(f"sensor={name!r}: no such sensor") from exc

    def ft(self, foot: str) -> tuple[np.ndarray, np.ndarray]:
        """6-axis F/T at the ankle: (force, torque) the sole plate (and the ground through it)
        exerts on the robot above the sensor, in the sole frame, torque about the sole centre;
        f_z > 0 when standing. MuJoCo's force/torque sensors give the wrench on the sensor's
        body from its parent, so the sign is flipped."""
        fa, ta = self._ft_adr[self._foot_id(foot)]
        d = self.data.sensordata
        return -d[fa:fa + 3], -d[ta:ta + 3]

    def imu(self) -> ImuReading:
        d = self.data.sensordata
        (qa, qn), (ga, gn), (aa, an) = self._imu_adr
        return ImuReading(d[qa:qa + qn].copy(), d[ga:ga + gn].copy(), d[aa:aa + an].copy())

    def _sole_forces(self) -> Iterator[tuple[int, str, np.ndarray]]:
        """(contact index, foot, force on the sole, world frame) of each active sole contact: the contact arrays
        read at once, then MuJoCo's contact force per contact (geom1 -> geom2 in the contact frame, so the sign
        is flipped when the sole is geom1)."""
        d = self.data
        n = d.ncon
        if n == 0:
            return
        con = d.contact
        gf = self._geom_foot
        g1s, g2s, exs, efcs = con.geom1.tolist(), con.geom2.tolist(), con.exclude.tolist(), con.efc_address.tolist()
        frames = con.frame
        f6 = np.zeros(6)
        for i in range(n):
            g1, g2 = g1s[i], g2s[i]
            foot = gf.get(g2) or gf.get(g1)
            if foot is None or exs[i] != 0 or efcs[i] < 0:
                continue
            mujoco.mj_contactForce(self.model, d, i, f6)
            fw = frames[i].reshape(3, 3).T @ f6[:3]  # force geom1 -> geom2, world frame
            if g1 in gf and g2 not in gf:
                fw = -fw
            yield i, foot, fw

    def sole_contacts(self) -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
        """(foot, contact point, force on the sole) for each active sole contact, world frame."""
        pos = self.data.contact.pos
        for i, foot, fw in self._sole_forces():
            yield foot, pos[i].copy(), fw

    def sole_contact_points(self, min_force: float = 1.0) -> list:
        """The positions [x, y] (lists) of the active sole contacts whose force on the sole has a world z
        component >= ``min_force`` [N]: the points of :meth:`sole_contacts` with ``force[2] >= min_force``,
        in the same order and from the same arithmetic."""
        d = self.data
        n = d.ncon
        if n == 0:
            return []
        # _sole_forces' selection, and only the world z of its force: (frame^T f)_z = sum_k frame[k, 2] f_k,
        # the same three products summed in the same order as the 3x3 matrix-vector product, on python floats
        con = d.contact
        gf = self._geom_foot
        g1s, g2s, exs, efcs = con.geom1.tolist(), con.geom2.tolist(), con.exclude.tolist(), con.efc_address.tolist()
        frames = con.frame
        f6 = self._f6
        contact_force = mujoco.mj_contactForce
        out = []
        pos = None
        for i in range(n):
            g1, g2 = g1s[i], g2s[i]
            if (g2 not in gf and g1 not in gf) or exs[i] != 0 or efcs[i] < 0:
                continue
            contact_force(self.model, d, i, f6)
            f0, f1, f2 = f6[:3].tolist()
            fr = frames[i].tolist()
            fz = f0 * fr[2] + f1 * fr[5] + f2 * fr[8]
            if g1 in gf and g2 not in gf:
                fz = -fz
            if fz >= min_force:
                if pos is None:
                    pos = con.pos[:, :2].tolist()
                out.append(pos[i])
        return out

    def fallen(self, min_height: float = 0.45, max_tilt_deg: float = 45.0) -> bool:
        """Waist below ``min_height`` above the lower sole's start height, or tilted more
        than ``max_tilt_deg``."""
        pos, quat = self.base_pose()
        w, x, y, z = quat
        up_z = 1 - 2 * (x * x + y * y)  # world z of the waist z axis
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, up_z))))
        return bool(pos[2] < min_height or tilt > max_tilt_deg)
