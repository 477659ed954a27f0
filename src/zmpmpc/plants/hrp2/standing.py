"""A standing harness for the 1 ms layer: estimator -> stabiliser -> whole-body IK -> MuJoCo servos.

Used by ``bench/bench_stabilizer.py`` and the tests of :mod:`zmpmpc.plants.hrp2.stabilizer` and
:mod:`zmpmpc.plants.hrp2.estimator`. Feet where the settled robot stands (fixed, or given over time
with the contact phase, e.g. the right foot lifted: :func:`lift_right_foot`); a CoM reference
c_ref(t) (default: stand still), its velocity v_ref(t) and reference ZMP p_ref(t) are given by
a function of time; optional white sensor noise on the joint angles and F/T wrenches. Every 1 ms:

1. sensors (measured joint angles, IMU, the two F/T wrenches) -> :class:`StateEstimator`;
2. :class:`Stabilizer` (c_ref, v_ref, p_ref, the estimated c, v and measured ZMP) -> demanded
   ZMP, corrected sole targets;
3. :class:`WholeBodyIK`: CoM target c_ik(t) = c_ik(0) + (c_ref(t) - c_ref(0)) (the reference's
   displacement applied to the commanded CoM, which sits about 3 mm in front of the actual one
   because the servos sag), the corrected sole targets -> 30 joint angles -> servo targets.

MuJoCo's truth (``Hrp2Sim.com``, ``com_velocity``, ``measured_zmp``) is only logged.
The free response after a push is analysed by :func:`damping_ratio` (Prony's method).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator
from zmpmpc.plants.hrp2.reactive import ReactiveLayer, Sensors
from zmpmpc.plants.hrp2.stabilizer import Stabilizer, StabilizerConfig, StabilizerInput

#: Total mass of the model [kg] (docs/model.md).
MODEL_MASS = 58.0
#: CoM height of the LIPM [m] (the model's half-sitting CoM height).
MODEL_COM_HEIGHT = 0.81

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
ReferenceFactory = Callable[[np.ndarray], Reference]
FeetFactory = Callable[[np.ndarray, np.ndarray], Callable[[float], tuple[np.ndarray, np.ndarray, str]]]


@dataclass
class StandingLog:
    """Time series of :func:`run_standing`, one row per ms (t = 0 after the warm-up).

    Attributes:
        t: (K,) [s]. com_true, vel_true: (K, 3) MuJoCo's CoM / CoM velocity. com_est, vel_est:
        (K, 3) the estimate. dcm_true, dcm_est: (K, 2). zmp_true: (K, 2) F/T ZMP at MuJoCo's sole
        poses (``measured_zmp``). zmp_est: (K, 2) the estimator's. p_ref, p_demanded: (K, 2).
        c_ref: (K, 2). rotation_left, rotation_right: (K, 2) ankle damping states [rad].
        dz: (K,) force-difference offset [m]. contact: (K,) the estimator's contact string.
        fallen: the robot fell. com_commanded: (K, 3) the IK model's CoM at the *commanded* joint
        angles (what the adapter's 'commanded' estimate starts from). zmp_feet_true:
        (K, 2, 2) each foot's own F/T ZMP (left, right), world. fz_true: (K, 2) f_z (left, right)
        [N]. est_time, stab_time, ik_time: wall time per call [s] (lists).
    """

    t: np.ndarray
    com_true: np.ndarray
    vel_true: np.ndarray
    com_est: np.ndarray
    vel_est: np.ndarray
    dcm_true: np.ndarray
    dcm_est: np.ndarray
    zmp_true: np.ndarray
    zmp_est: np.ndarray
    p_ref: np.ndarray
    p_demanded: np.ndarray
    c_ref: np.ndarray
    rotation_left: np.ndarray
    rotation_right: np.ndarray
    dz: np.ndarray
    contact: list
    fallen: bool
    com_commanded: np.ndarray
    zmp_feet_true: np.ndarray
    fz_true: np.ndarray
    est_time: list = field(default_factory=list)
    stab_time: list = field(default_factory=list)
    ik_time: list = field(default_factory=list)

    def estimation_error(self, mask: np.ndarray | None = None) -> dict[str, float]:
        """RMS errors of the estimate against MuJoCo over ``mask`` (default all samples): CoM
        position (horizontal norm) [m], velocity [m/s], DCM [m], the sway it is compared to
        (horizontal std of the true CoM) [m], and the error of the commanded CoM with its mean
        offset removed (the calibrated commanded-joint estimate) [m]."""
        m = np.ones(len(self.t), dtype=bool) if mask is None else mask

        def rms(a: np.ndarray) -> float:
            return float(np.sqrt(np.mean(np.sum(a[m] ** 2, axis=1))))

        return {"com": rms(self.com_est[:, :2] - self.com_true[:, :2]),
                "vel": rms(self.vel_est[:, :2] - self.vel_true[:, :2]),
                "dcm": rms(self.dcm_est - self.dcm_true),
                "sway_std": float(np.sqrt(np.sum(np.var(self.com_true[m, :2], axis=0)))),
                "commanded": float(np.sqrt(np.sum(np.var(self.com_commanded[m, :2] - self.com_true[m, :2], axis=0))))}


def still(c0: np.ndarray) -> Reference:
    """Stand still at c0 (2,): c_ref = p_ref = c0, v_ref = 0."""
    c0 = np.asarray(c0, dtype=float)[:2].copy()
    return lambda t: (c0, np.zeros(2), c0)


def sway(c0: np.ndarray, amplitude: float, frequency: float, axis: int = 1, omega: float | None = None,
         ramp: float = 1.0) -> Reference:
    """In-place CoM sway c_ref = c0 + A s(t) sin(2 pi f t) along ``axis`` (0 = x, 1 = y), with a
    smooth amplitude ramp s(t) over ``ramp`` s; p_ref = c_ref - c_ref'' / omega^2 (the LIPM's
    ZMP, the paper's Eq. (1)); v_ref its derivative (the ramp's derivative included)."""
    c0 = np.asarray(c0, dtype=float)[:2].copy()
    w2 = (omega if omega is not None else math.sqrt(9.81 / MODEL_COM_HEIGHT)) ** 2
    W = 2 * math.pi * frequency

    def ref(t: float):
        if t <= 0.0:
            s, ds, dds = 0.0, 0.0, 0.0
        elif t >= ramp:
            s, ds, dds = 1.0, 0.0, 0.0
        else:  # s = (1 - cos(pi t / ramp)) / 2
            k = math.pi / ramp
            s, ds, dds = 0.5 * (1 - math.cos(k * t)), 0.5 * k * math.sin(k * t), 0.5 * k * k * math.cos(k * t)
        sn, cs = math.sin(W * t), math.cos(W * t)
        x = amplitude * s * sn
        v = amplitude * (ds * sn + s * W * cs)
        a = amplitude * (dds * sn + 2 * ds * W * cs - s * W * W * sn)
        c = c0.copy()
        vv = np.zeros(2)
        p = c0.copy()
        c[axis] += x
        vv[axis] = v
        p[axis] += x - a / w2
        return c, vv, p

    return ref


def shift_to_left_foot(duration: float = 1.5, omega: float | None = None) -> ReferenceFactory:
    """CoM reference moving from c0 onto the left sole centre (y = +0.095 m, x of c0) along
    c0 + (p_L - c0) s(t), s = the minimum-jerk profile 10 u^3 - 15 u^4 + 6 u^5, u = t / duration;
    p_ref = c_ref - c_ref'' / omega^2 (Eq. (1))."""
    w2 = (omega if omega is not None else math.sqrt(9.81 / MODEL_COM_HEIGHT)) ** 2

    def factory(c0: np.ndarray) -> Reference:
        c0 = np.asarray(c0, dtype=float)[:2].copy()
        d = np.array([0.0, 0.095 - c0[1]])

        def ref(t: float):
            u = min(max(t / duration, 0.0), 1.0)
            s = 10 * u**3 - 15 * u**4 + 6 * u**5
            ds = (30 * u**2 - 60 * u**3 + 30 * u**4) / duration if 0.0 < u < 1.0 else 0.0
            dds = (60 * u - 180 * u**2 + 120 * u**3) / duration**2 if 0.0 < u < 1.0 else 0.0
            return c0 + s * d, ds * d, c0 + (s - dds / w2) * d

        return ref

    return factory


def lift_right_foot(t_lift: float, height: float = 0.03, rise: float = 0.3) -> FeetFactory:
    """Both feet fixed until ``t_lift``, then the right sole rises by ``height`` over ``rise`` s
    ((1 - cos) profile) and stays up; support 'both' before ``t_lift``, 'left' from then on."""

    def factory(Tl0: np.ndarray, Tr0: np.ndarray):
        def at(t: float):
            if t < t_lift:
                return Tl0, Tr0, "both"
            u = min((t - t_lift) / rise, 1.0)
            Tr = Tr0.copy()
            Tr[2, 3] += height * 0.5 * (1.0 - math.cos(math.pi * u))
            return Tl0, Tr, "left"

        return at

    return factory


def sole_pose(sim, foot: str) -> np.ndarray:
    """4x4 pose of a sole in MuJoCo, flattened (roll = pitch = 0) and put on z = 0."""
    from zmpmpc.plants.hrp2.ik import foot_transform

    p, R = sim.foot_pose(foot)
    return foot_transform(np.array([p[0], p[1], 0.0]), math.atan2(R[1, 0], R[0, 0]))


@dataclass(frozen=True)
class StandingSetup:
    """What a :func:`run_standing` run stands with, besides its length and its stabiliser.

    Attributes:
        reference: c0 -> (t -> (c_ref, v_ref, p_ref)), called once with the estimated CoM of the
            settled robot (2-vectors, t = 0 after the warm-up, the reference at t = 0 during it);
            default :func:`still`. E.g. ``lambda c0: sway(c0, 0.03, 0.5)``.
        pushes: :class:`zmpmpc.plants.hrp2.sim.Push` with ``start`` relative to t = 0.
        warmup: seconds in [0, 5] run with the same controller (and the reference frozen at t = 0)
            before t = 0, so the IK's first solution and the stabiliser's offsets settle.
        feedback_from: 'estimate' (the robot's own estimate) or 'truth' (MuJoCo's CoM; to separate
            estimator and stabiliser effects).
        estimator_config: the :class:`EstimatorConfig` (default: its defaults).
        timing: record the wall time of every estimator / stabiliser / IK call.
        support: the reference contact state given to the stabiliser (the robot stands on both
            feet; 'left' / 'right' make the stabiliser control that foot alone, for sign tests).
        sensor_noise: (joint angle [rad], force [N], torque [N m]) standard deviations of white
            noise added to what the estimator and the stabiliser read (``seed`` seeds it); None =
            the simulator's exact readings.
        seed: the noise's seed.
        feet: (T_left0, T_right0) -> (t -> (T_left, T_right, support)): reference sole poses and
            contact phase over time (e.g. :func:`lift_right_foot`); default: both fixed, ``support``.
    """

    reference: ReferenceFactory | None = None
    pushes: tuple = ()
    warmup: float = 0.5
    feedback_from: str = "estimate"
    estimator_config: EstimatorConfig | None = None
    timing: bool = False
    support: str = "both"
    sensor_noise: tuple[float, float, float] | None = None
    seed: int = 0
    feet: FeetFactory | None = None

    def __post_init__(self) -> None:
        if self.feedback_from not in ("estimate", "truth"):
            raise ValueError(f"feedback_from must be 'estimate' or 'truth', got {self.feedback_from!r}")
        if not (0.0 <= self.warmup <= 5.0):
            raise ValueError(f"warmup must be in [0, 5] s, got {self.warmup!r}")


class _StandingRows:
    """The per-ms rows of a :class:`StandingLog` (NaN where nothing was logged)."""

    def __init__(self, K: int) -> None:
        self.L = {k: np.full((K, 3), np.nan) for k in ("com_true", "vel_true", "com_est", "vel_est", "com_cmd")}
        self.L2 = {k: np.full((K, 2), np.nan) for k in ("dcm_true", "dcm_est", "zmp_true", "zmp_est", "p_ref",
                                                          "p_demanded", "c_ref", "rot_l", "rot_r")}
        self.dz = np.full(K, np.nan)
        self.zfeet = np.full((K, 2, 2), np.nan)
        self.fzs = np.full((K, 2), np.nan)
        self.contact: list = []
        self.tlog: dict[str, list] = {"est": [], "stab": [], "ik": []}

    def row(self, k: int, sim: Any, layer: ReactiveLayer, refs: tuple, out: Any) -> None:
        """Tick k: MuJoCo's truth, the layer's estimate and commanded CoM, the reference (c_ref, p_ref),
        the stabiliser's output ``out`` (None without one)."""
        from zmpmpc.plants.hrp2.sim import measured_zmp

        L, L2, e = self.L, self.L2, layer.estimate
        c_ref, p_ref = refs
        ct, vt = sim.com(), sim.com_velocity()
        L["com_true"][k], L["vel_true"][k] = ct, vt
        L["com_est"][k], L["vel_est"][k] = e.com, e.com_velocity
        L["com_cmd"][k] = layer.ik.p_world_com()
        L2["dcm_true"][k] = ct[:2] + vt[:2] / layer.estimator.omega
        L2["dcm_est"][k] = e.dcm
        zr = measured_zmp(sim)
        z = zr.combined
        if z is not None:
            L2["zmp_true"][k] = z
        for i, zf in enumerate((zr.left, zr.right)):
            if zf is not None:
                self.zfeet[k, i] = zf
        self.fzs[k] = (zr.fz_left, zr.fz_right)
        if e.zmp is not None:
            L2["zmp_est"][k] = e.zmp
        L2["p_ref"][k] = p_ref
        L2["c_ref"][k] = c_ref
        if out is not None:
            L2["p_demanded"][k] = out.p_demanded
            L2["rot_l"][k] = out.rotation_left
            L2["rot_r"][k] = out.rotation_right
            self.dz[k] = out.z_offset_right - out.z_offset_left
        self.contact.append(e.contact)

    def log(self, dt: float, fallen: bool) -> StandingLog:
        L, L2, tlog = self.L, self.L2, self.tlog
        return StandingLog(
            t=np.arange(len(self.dz)) * dt, com_true=L["com_true"], vel_true=L["vel_true"], com_est=L["com_est"],
            vel_est=L["vel_est"], dcm_true=L2["dcm_true"], dcm_est=L2["dcm_est"], zmp_true=L2["zmp_true"],
            zmp_est=L2["zmp_est"], p_ref=L2["p_ref"], p_demanded=L2["p_demanded"], c_ref=L2["c_ref"],
            rotation_left=L2["rot_l"], rotation_right=L2["rot_r"], dz=self.dz, contact=self.contact,
            fallen=fallen, com_commanded=L["com_cmd"], zmp_feet_true=self.zfeet, fz_true=self.fzs,
            est_time=tlog["est"], stab_time=tlog["stab"], ik_time=tlog["ik"])


def _noisy(sensors: Sensors, noise: tuple[float, float, float] | None, rng: np.random.Generator) -> Sensors:
    """``sensors`` with white noise of std (joint angle, force, torque) on the joints and the wrenches."""
    if noise is None:
        return sensors
    sq, sf, st_ = noise
    q_m, w_l, w_r = sensors.q, sensors.wrench_left, sensors.wrench_right
    q_m = q_m + rng.normal(0.0, sq, q_m.shape)
    w_l = (w_l[0] + rng.normal(0.0, sf, 3), w_l[1] + rng.normal(0.0, st_, 3))
    w_r = (w_r[0] + rng.normal(0.0, sf, 3), w_r[1] + rng.normal(0.0, st_, 3))
    return Sensors(q_m, sensors.imu_quat, sensors.gyro, w_l, w_r)


def standing_layer(sim: Any, ik: Any, stabilizer: StabilizerConfig | None,
                   estimator_config: EstimatorConfig | None = None) -> tuple[ReactiveLayer, np.ndarray, tuple]:
    """The settled start of :func:`run_standing`: the IK placed at MuJoCo's waist and solved (5 iterations)
    for its own CoM at the model's height over the MuJoCo soles (flattened), those joint targets sent, and
    the :class:`~zmpmpc.plants.hrp2.reactive.ReactiveLayer` (estimator reset on the soles, the stabiliser,
    no CoM admittance). Returns (layer, the commanded CoM c_ik0 (3,), (T_left0, T_right0))."""
    Tl0, Tr0 = sole_pose(sim, "left"), sole_pose(sim, "right")
    T_waist = np.eye(4)
    pos, _ = sim.base_pose()
    T_waist[:3, :3] = sim.data.xmat[sim.trunk_id].reshape(3, 3)
    T_waist[:3, 3] = pos
    ik.set_state(sim.targets, T_waist)
    c_ik0 = ik.p_world_com().copy()
    c_ik0[2] = MODEL_COM_HEIGHT
    q_cmd = ik.solve(c_ik0, Tl0, Tr0, iterations=5)
    sim.set_targets(q_cmd)
    est = StateEstimator(estimator_config)
    est.reset(sim.q, Tl0, Tr0, sim.imu().quat)
    stab = Stabilizer(stabilizer, est.omega, MODEL_MASS, sim.dt) if stabilizer is not None else None
    layer = ReactiveLayer(sim, ik, est, stab)
    layer.q_cmd = q_cmd
    return layer, c_ik0, (Tl0, Tr0)


def run_standing(seconds: float, stabilizer: StabilizerConfig | None, setup: StandingSetup | None = None, *,
                 sim: Any = None, ik: Any = None, **keywords: Any) -> StandingLog:
    """Stand (or sway) for ``seconds`` with the stabiliser ``stabilizer`` (None = IK holds the CoM
    reference alone, the servos do the rest), as :class:`StandingSetup` ``setup`` says (default: still,
    both feet, 0.5 s warm-up), on the :class:`~zmpmpc.plants.hrp2.reactive.ReactiveLayer` the walking
    adapter uses (module docstring; no CoM admittance here). ``sim``, ``ik``: an ``Hrp2Sim`` /
    ``WholeBodyIK`` to reuse (the sim is reset).

    The 0.2 keywords (``reference=``, ``pushes=``, ... the fields of :class:`StandingSetup`) still work
    with a DeprecationWarning; they go in 0.3.
    """
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push
    from zmpmpc.plants.hrp2.ik import WholeBodyIK

    if keywords:
        if setup is not None:
            raise ValueError(f"run_standing takes a StandingSetup or its fields as keywords, not both, "
                             f"got {sorted(keywords)}")
        import warnings

        warnings.warn("run_standing(..., reference=..., ...) is now run_standing(..., StandingSetup(...)); "
                      "the keywords go in 0.3", DeprecationWarning, stacklevel=2)
        setup = StandingSetup(**keywords)
    su = setup if setup is not None else StandingSetup()
    if sim is None:
        sim = Hrp2Sim()
    else:
        sim.reset()
    ik = ik if ik is not None else WholeBodyIK()
    dt = sim.dt
    layer, c_ik0, (Tl0, Tr0) = standing_layer(sim, ik, stabilizer, su.estimator_config)
    n_warm, n = int(round(su.warmup / dt)), int(round(seconds / dt))
    ref: Reference | None = None
    c_ref0 = None
    rec = _StandingRows(n)
    fallen = False
    rng = np.random.default_rng(su.seed)
    feet_at = su.feet(Tl0, Tr0) if su.feet is not None else None
    for k in range(-n_warm, n):
        t = k * dt
        if k == 0:
            t_push0 = sim.time
            for p in su.pushes:
                sim.add_push(Push(p.magnitude, p.direction, p.duration, p.start + t_push0, p.body))
        imu = sim.imu()
        sensors = _noisy(Sensors(sim.q, imu.quat, imu.gyro, sim.ft("left"), sim.ft("right")), su.sensor_noise, rng)
        t0 = time.perf_counter()
        e = layer.sense(sensors, Tl0, Tr0)
        t1 = time.perf_counter()
        if ref is None:  # the reference starts at the estimated CoM of the settled robot
            ref = (su.reference if su.reference is not None else still)(e.com[:2].copy())
        c_ref, v_ref, p_ref = ref(max(t, 0.0))
        if c_ref0 is None:
            c_ref0 = np.asarray(c_ref, dtype=float).copy()
        c_fb, v_fb = (sim.com(), sim.com_velocity()) if su.feedback_from == "truth" else (e.com, e.com_velocity)
        Tl_ref, Tr_ref, sup = feet_at(max(t, 0.0)) if feet_at is not None else (Tl0, Tr0, su.support)
        w_l, w_r = layer.wrenches
        t2 = time.perf_counter()
        bal = layer.balance(StabilizerInput(c_ref, v_ref, p_ref, c_fb, v_fb, e.zmp, sup, Tl_ref, Tr_ref, w_l, w_r))
        t3 = time.perf_counter()
        c_t = c_ik0.copy()
        c_t[:2] += np.asarray(c_ref, dtype=float)[:2] - c_ref0[:2]
        layer.track(c_t, bal.T_world_left, bal.T_world_right)
        t4 = time.perf_counter()
        if k >= 0:
            if su.timing:
                rec.tlog["est"].append(t1 - t0)
                rec.tlog["stab"].append(t3 - t2)
                rec.tlog["ik"].append(t4 - t3)
            rec.row(k, sim, layer, (c_ref, p_ref), bal.stabilizer)
        sim.step()
        if k % 20 == 0 and sim.fallen():
            fallen = True
            break
    return rec.log(dt, fallen)


def damping_ratio(signal: np.ndarray, dt: float, order: int = 6, decimate: int = 10) -> dict[str, float]:
    """Damping ratio of the dominant oscillatory mode of a free response, by Prony's method.

    The signal (mean removed) is decimated to dt * ``decimate``, fitted by the linear prediction
    y_k = sum_{i=1..n} a_i y_{k-i} (least squares, n = ``order``); the roots z_j of
    z^n - a_1 z^(n-1) - ... - a_n are the discrete poles, s_j = ln(z_j) / T their continuous ones,
    and the amplitudes r_j of y_k = sum_j r_j z_j^k a second least-squares fit. The dominant mode is
    the pole pair with the largest energy |r_j|^2 sum_k |z_j|^(2k); it is reported as
    zeta = -Re(s) / |s| and f = |Im(s)| / 2 pi. A dominant *real* pole gives zeta = 1 (overdamped,
    ``oscillatory`` 0). ``zeta_least`` / ``frequency_least``: the least damped oscillatory pole
    pair with at least 10 % of the dominant mode's energy (1 / 0 if there is none).
    """
    y = np.asarray(signal, dtype=float)[::decimate]
    y = y[np.isfinite(y)]
    y = y - y.mean()
    T = dt * decimate
    n = int(order)
    if len(y) < 4 * n:
        raise ValueError(f"signal too short for order {n}: {len(y)} samples after decimation")
    A = np.column_stack([y[n - i - 1:len(y) - i - 1] for i in range(n)])
    a, *_ = np.linalg.lstsq(A, y[n:], rcond=None)
    z = np.roots(np.r_[1.0, -a])
    V = np.vander(z, len(y), increasing=True).T  # (K, n): z_j^k
    r, *_ = np.linalg.lstsq(V, y.astype(complex), rcond=None)
    energy = np.abs(r) ** 2 * np.sum(np.abs(V) ** 2, axis=0)
    s = np.log(z.astype(complex)) / T
    j = int(np.argmax(energy))
    sj = s[j]
    osc = abs(sj.imag) > 1e-6 and abs(sj.imag) < math.pi / T * 0.95
    zeta = float(-sj.real / abs(sj)) if osc else 1.0
    # the least damped oscillatory mode that carries >= 10 % of the dominant mode's energy
    zl, fl = 1.0, 0.0
    for i in range(len(z)):
        si = s[i]
        if energy[i] >= 0.1 * energy[j] and 1e-6 < abs(si.imag) < math.pi / T * 0.95:
            zi = float(-si.real / abs(si))
            if zi < zl:
                zl, fl = zi, float(abs(si.imag) / (2 * math.pi))
    return {"zeta": zeta, "frequency": float(abs(sj.imag) / (2 * math.pi)) if osc else 0.0,
            "oscillatory": float(osc), "decay_rate": float(-sj.real), "zeta_least": zl, "frequency_least": fl}


def log_decrement(signal: np.ndarray, dt: float, n_peaks: int = 4) -> dict[str, float]:
    """Damping ratio from the logarithmic decrement of successive positive peaks (mean removed):
    delta = ln(x_k / x_{k+1}) averaged, zeta = delta / sqrt(4 pi^2 + delta^2). NaN if fewer than
    two peaks above 5 % of the first."""
    y = np.asarray(signal, dtype=float)
    y = y - y[len(y) // 2:].mean()
    pk = [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1] and y[i] > 0]
    if not pk:
        return {"zeta": math.nan, "frequency": math.nan}
    first = y[pk[0]]
    pk = [i for i in pk if y[i] > 0.05 * first][: n_peaks + 1]
    if len(pk) < 2:
        return {"zeta": math.nan, "frequency": math.nan}
    d = np.mean(np.log(y[pk[:-1]] / y[pk[1:]]))
    period = np.mean(np.diff(pk)) * dt
    return {"zeta": float(d / math.sqrt(4 * math.pi**2 + d * d)), "frequency": float(1.0 / period)}


def zmp_step(axis: int, size: float = 0.02, t_step: float = 0.1) -> ReferenceFactory:
    """A step of ``size`` [m] of the reference ZMP along ``axis`` at ``t_step`` with the CoM
    reference held: with the stabiliser's gains (k1, k2, k3) = 0 it is a step of the demanded ZMP
    p_d, the input of the lag T_p p' = p_d - p of the pole placement."""

    def factory(c0: np.ndarray) -> Reference:
        c0 = np.asarray(c0, dtype=float)[:2].copy()
        p1 = c0.copy()
        p1[axis] += size

        def ref(t: float):
            return c0, np.zeros(2), (p1 if t >= t_step else c0)

        return ref

    return factory


def fit_first_order_lag(t: np.ndarray, p: np.ndarray, t_step: float, size: float) -> dict[str, float]:
    """First-order lag p(t) = p0 + size (1 - exp(-(t - t_step) / T_p)) fitted (least squares in
    T_p) to the measured ZMP from the step to its first peak (after the peak the LIPM's fall,
    which the pole placement models separately through c'' = omega^2 (c - p), takes over).
    Also the 63 % rise time and the peak (fraction of the step). p0 is the mean before the step."""
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    p0 = float(np.nanmean(p[t < t_step]))
    y = (p - p0) / size
    after = t >= t_step
    ya = y[after]
    ipk = int(np.nanargmax(ya))
    w = slice(0, max(ipk + 1, 5))
    ta, yw = t[after][w] - t_step, ya[w]

    def res(th: np.ndarray) -> np.ndarray:
        return yw - (1.0 - np.exp(-ta / th[0]))

    r = least_squares(res, [0.03], bounds=([1e-4], [2.0]))
    i63 = np.nonzero(ya >= 0.632)[0]
    return {"T_p": float(r.x[0]), "t63": float(t[after][i63[0]] - t_step) if i63.size else math.nan,
            "peak": float(ya[ipk]), "t_peak": float(t[after][ipk] - t_step),
            "fit_rms": float(np.sqrt(np.mean(r.fun ** 2)))}
