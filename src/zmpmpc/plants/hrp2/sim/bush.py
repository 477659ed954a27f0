"""The foot bush's static deflection in MuJoCo beside F / k (``zmpmpc model --foot F --check``).

The bush (:class:`~zmpmpc.plants.hrp2.model.hrp2_params.FootBush`) is three passive joints between
the ankle's F/T body and the sole: a slide q_z along the sensor frame's z, then a roll q_r about x,
then a pitch q_p about y, anchored at the sole centre, each a spring-damper tau_i = -k_i q_i - b_i q_i'.
At rest under a load the damping does nothing and each joint's spring balances the load's
generalised force, so (Hooke, per joint)

    q_z = F_z / k_z,   q_r = tau_r / k_r,   q_p = tau_p / k_p,

with F_z the force along the slide axis through the anchor and tau_r, tau_p the moments about the
roll and pitch axes (the joint axes MuJoCo reports, ``data.xaxis``: a moment about one axis loads
only that joint, the axes being orthogonal).

:func:`static_deflection` measures this on the whole model: the robot's base welded in the air
(the free joint removed, gravity off, so the legs' weight and the sole's own weight do not enter),
the servos holding half-sitting, and a load applied to the right sole every step
(``mj_applyFT``) until the motion has died out: the standing load W = M g (the whole robot on one
foot, M = 58 kg: 569 N) along the slide axis through the anchor; then W with an ankle moment
tau = W x 0.07 m (39.8 N m: the centre of pressure 7 cm from the sole centre) about the pitch axis;
then W with tau = W x 0.05 m (28.5 N m) about the roll axis. ``standing`` adds the robot standing
on flat ground with gravity (3 s): the bush's vertical deflection of each foot beside F_z / k_z
with F_z its F/T sensor's vertical force (the sensor sits above the bush and reads the force
through it: the ground's reaction less the sole plate's weight).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

G = 9.81
#: the centre-of-pressure offsets [m] that make the check's ankle moments (pitch, roll): W x offset
MOMENT_ARMS = (0.07, 0.05)


def _welded_model(foot: str, contact: str) -> Any:
    import mujoco

    from zmpmpc.plants.hrp2.model import build

    spec = mujoco.MjSpec.from_string(build.mjcf_string(foot=foot, contact=contact))
    spec.delete(spec.joint("root"))
    spec.body("trunk").pos = [0.0, 0.0, 1.2]  # the soles well above the floor
    for k in list(spec.keys):
        spec.delete(k)
    m = spec.compile()
    m.opt.gravity[:] = 0.0
    return m


def _settle(m: Any, d: Any, load: Any, seconds: float) -> float:
    """Step ``seconds`` with ``load(d)`` applied before each step; the largest |qvel| at the end."""
    import mujoco

    for _ in range(int(round(seconds / m.opt.timestep))):
        d.qfrc_applied[:] = 0.0
        load(d)
        mujoco.mj_step(m, d)
    return float(np.max(np.abs(d.qvel)))


def static_deflection(foot: str = "compliant", contact: str = "rigid", seconds: float = 3.0,
                      standing: bool = True) -> dict[str, Any]:
    """Measured and expected static deflections (module docstring) as a dict:
    ``{"vertical": {"measured_m", "expected_m", "load_N"}, "pitch": {"measured_rad", "expected_rad",
    "moment_Nm"}, "roll": {...}, "standing": {"right": {...}, "left": {...}}, "ok": bool}``, each
    entry with ``rel_error`` = |measured - expected| / |expected| (0 when both are 0: the rigid foot,
    whose deflection is 0 by construction, measured as the sole's offset from the ankle's rigid
    sole frame). ``ok``: every rel_error <= 5 %."""
    import mujoco

    from zmpmpc.plants.hrp2.model import build, hrp2_params as hp

    bush = hp.foot_bush(foot)
    m = _welded_model(foot, contact)
    d = mujoco.MjData(m)
    qhs = hp.half_sitting_q()
    jq = [int(m.jnt_qposadr[m.joint(n).id]) for n in hp.JOINT_NAMES]
    acts = [m.actuator(n).id for n in hp.JOINT_NAMES]
    mass = hp.default_params().mass.total()
    W = mass * G
    sole = m.body(hp.RIGHT_FOOT).id
    names = build.bush_joint_names("R")
    jid = [m.joint(n).id for n in names] if bush is not None else []
    k = bush.stiffness if bush is not None else (math.inf, math.inf, math.inf)

    def reset() -> None:
        mujoco.mj_resetData(m, d)
        d.qpos[jq] = qhs
        d.ctrl[acts] = qhs
        mujoco.mj_forward(m, d)

    def deflection() -> tuple[float, float, float]:
        """(q_z, q_r, q_p): the bush joints, or for the rigid foot the sole's pose in the ankle
        link's rigid sole frame (0 by construction)."""
        if bush is not None:
            return tuple(float(d.qpos[m.jnt_qposadr[j]]) for j in jid)  # type: ignore[return-value]
        parent = m.body_parentid[sole]
        R_p = d.xmat[parent].reshape(3, 3)
        rel = R_p.T @ (d.xpos[sole] - d.xpos[parent]) - m.body_pos[sole]
        R = R_p.T @ d.xmat[sole].reshape(3, 3)
        return float(rel[2]), float(R[2, 1]), float(R[0, 2])

    def load(moment_axis: int | None, tau: float) -> Any:
        def apply(dd: Any) -> None:
            if bush is not None:
                z_axis = dd.xaxis[jid[0]]  # the slide axis (world) through the anchor
                anchor = dd.xanchor[jid[0]]
            else:
                z_axis = dd.xmat[sole].reshape(3, 3)[:, 2]
                anchor = dd.xpos[sole]
            torque = np.zeros(3)
            if moment_axis is not None:
                ax = dd.xaxis[jid[moment_axis]] if bush is not None else dd.xmat[sole].reshape(3, 3)[:, moment_axis - 1]
                torque = tau * np.asarray(ax)
            mujoco.mj_applyFT(m, dd, W * np.asarray(z_axis), torque, np.asarray(anchor), sole, dd.qfrc_applied)
        return apply

    def rel(meas: float, exp: float) -> float:
        if exp == 0.0:
            return 0.0 if abs(meas) < 1e-9 else math.inf
        return abs(meas - exp) / abs(exp)

    out: dict[str, Any] = {"foot": foot, "contact": contact}
    reset()
    v_end = _settle(m, d, load(None, 0.0), seconds)
    qz = deflection()[0]
    exp_z = 0.0 if bush is None else W / k[0]
    out["vertical"] = {"measured_m": qz, "expected_m": exp_z, "load_N": W, "rel_error": rel(qz, exp_z),
                       "max_qvel_end": v_end}
    for key, axis, arm in (("pitch", 2, MOMENT_ARMS[0]), ("roll", 1, MOMENT_ARMS[1])):
        tau = W * arm
        reset()
        v_end = _settle(m, d, load(axis, tau), seconds)
        q = deflection()[axis]
        exp = 0.0 if bush is None else tau / k[axis]
        out[key] = {"measured_rad": q, "expected_rad": exp, "moment_Nm": tau, "rel_error": rel(q, exp),
                    "max_qvel_end": v_end}
    if standing:
        out["standing"] = standing_deflection(foot, contact)
    errs = [out[k]["rel_error"] for k in ("vertical", "pitch", "roll")]
    if standing:
        errs += [out["standing"][f]["rel_error"] for f in ("right", "left")]
    out["ok"] = bool(all(e <= 0.05 for e in errs))
    return out


def standing_deflection(foot: str, contact: str = "rigid", seconds: float = 3.0) -> dict[str, Any]:
    """The robot standing on flat ground with gravity for ``seconds`` after the default settle: per
    foot the bush's vertical deflection (mean of the last 0.5 s) beside F_z / k_z, F_z the F/T
    sensor's vertical force over the same samples (module docstring); for the rigid foot 0 beside 0."""
    from zmpmpc.plants.hrp2.model import hrp2_params as hp
    from zmpmpc.plants.hrp2.sim.env import Hrp2Sim

    bush = hp.foot_bush(foot)
    sim = Hrp2Sim(foot=foot, contact=contact)
    n = int(round(seconds / sim.dt))
    n_avg = int(round(0.5 / sim.dt))
    acc = {f: [0.0, 0.0] for f in ("right", "left")}
    for i in range(n):
        sim.step()
        if i >= n - n_avg:
            for f in acc:
                acc[f][0] += float(sim.bush_deflection(f)[0]) / n_avg
                acc[f][1] += float(sim.ft(f)[0][2]) / n_avg
    out: dict[str, Any] = {}
    for f, (q, fz) in acc.items():
        exp = 0.0 if bush is None else fz / bush.stiffness[0]
        err = (0.0 if abs(q) < 1e-9 else math.inf) if exp == 0.0 else abs(q - exp) / abs(exp)
        out[f] = {"measured_m": q, "expected_m": exp, "force_N": fz, "rel_error": err}
    out["fallen"] = sim.fallen()
    return out
