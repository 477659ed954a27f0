"""A linear-inverted-pendulum (LIPM) plant at 1 ms whose ZMP saturates on the support polygon.

Per horizontal axis the CoM c obeys the LIPM, i.e. the cart-table model of Eq. (1) solved for
the acceleration, plus an external force F:

    c'' = omega^2 (c - p) + F / M,        omega = sqrt(g / h),

where p is the *actual* ZMP. The actual ZMP follows the demanded ZMP p_d of the reactive
1 ms layer (Fig. 3), optionally through a first-order lag of time constant ``zmp_lag``
(tau p' = p_d - p, the ZMP response of a position-controlled robot, Kajita et al. 2010), and
it can never leave the support polygon S (stance sole, or the convex hull of both soles in
dual support): p = proj_S(...). That saturation is what makes the robot fall.

Over one 1 ms step p and F are held constant and the LIPM is integrated exactly.

Fall detection uses the instantaneous capture point (divergent component of motion)
xi = c + c'/omega. While the ZMP stays in a region R, xi - p grows as exp(omega t); the robot
cannot be stopped if xi is far outside every region the ZMP can still reach. The plant checks
``dist(xi, R) > fall_margin`` with R the convex hull of the current support polygon and the
next planned landing sole (set by the controller). The default margin, 0.25 m, is justified in
:class:`PlantConfig`; because xi diverges at rate omega (3.5 1/s, x2 every 0.2 s) any margin
between ~0.1 and 0.3 m only shifts the detection by ~0.2 s. The decisive survival test of a run
is that it ends standing (see :mod:`zmpmpc.plants.lipm.adapter`).

Disturbances (all deterministic; noise uses a seeded numpy Generator):
:class:`CoMShift` (sudden torso/CoM position change, Fig. 8), :class:`VelocityChange`,
:class:`Force` (magnitude and duration; :func:`push` builds one as a fraction of body weight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence, Union


import numpy as np

from zmpmpc._validate import finite_array, nonnegative, positive
from zmpmpc.control.support import ConvexPolygon


@dataclass(frozen=True)
class CoMShift:
    """Sudden change of the CoM (torso) position by ``delta`` (2,) [m] at time ``t`` [s] (Fig. 8)."""

    t: float
    delta: tuple[float, float]

    def __post_init__(self) -> None:
        nonnegative("CoMShift.t", self.t)
        object.__setattr__(self, "delta", tuple(finite_array("CoMShift.delta", self.delta, (2,)).tolist()))


@dataclass(frozen=True)
class VelocityChange:
    """Sudden change of the CoM velocity by ``delta`` (2,) [m/s] at time ``t`` [s] (an impulse)."""

    t: float
    delta: tuple[float, float]

    def __post_init__(self) -> None:
        nonnegative("VelocityChange.t", self.t)
        object.__setattr__(
            self, "delta", tuple(finite_array("VelocityChange.delta", self.delta, (2,)).tolist())
        )


@dataclass(frozen=True)
class Force:
    """Horizontal force ``force`` (2,) [N] applied on the CoM during [t, t + duration)."""

    t: float
    duration: float
    force: tuple[float, float]

    def __post_init__(self) -> None:
        nonnegative("Force.t", self.t)
        positive("Force.duration", self.duration)
        object.__setattr__(self, "force", tuple(finite_array("Force.force", self.force, (2,)).tolist()))


Disturbance = Union[CoMShift, VelocityChange, Force]


def push(t: float, duration: float, fraction_bw: float, direction, mass: float = 58.0, g: float = 9.81) -> Force:
    """A push of ``fraction_bw`` times the body weight M g along the unit vector ``direction``."""
    nonnegative("fraction_bw", fraction_bw)
    d = finite_array("direction", direction, (2,))
    n = float(np.linalg.norm(d))
    if n == 0.0:
        raise ValueError("direction must be a non-zero 2-D vector")
    f = fraction_bw * mass * g * d / n
    return Force(t=t, duration=duration, force=(float(f[0]), float(f[1])))


@dataclass(frozen=True)
class PlantConfig:
    """Settings of the LIPM plant.

    Attributes:
        h: CoM height [m] (paper: 0.8).
        g: gravity [m/s^2].
        mass: body mass M [kg] (HRP-2: 58, PARAMETERS.md); only scales forces.
        dt: plant step [s] (1 ms, the reactive layer's cycle of Fig. 3).
        zmp_lag: time constant tau of the first-order ZMP response [s], 0 = ideal (Kajita
            et al. 2010 use 0.04 s for HRP-2).
        noise_com, noise_vel, noise_zmp: standard deviations of the CoM position [m], CoM
            velocity [m/s] and measured ZMP [m] sensor noise (force sensors), 0 = none.
        fall_margin: a fall is declared when the capture point is farther than this [m] from the
            hull of the current support polygon and the next planned landing sole. Default
            0.25 m: the infinite-step capture margin of a LIPM with steps of at most
            l_max = 0.45 m (the landing area reach) taken every T_min = 0.4 s is
            l_max / (exp(omega T_min) - 1) = 0.45 / (exp(1.4) - 1) = 0.15 m; we add 0.1 m so
            that a robot a fast stepper could still save is never called fallen here.
        max_com_error: a fall is also declared when |c| leaves any plausible range (the CoM
            is more than this far [m] from the current stance foot), a numerical safety net.
    """

    h: float = 0.8
    g: float = 9.81
    mass: float = 58.0
    dt: float = 0.001
    zmp_lag: float = 0.0
    noise_com: float = 0.0
    noise_vel: float = 0.0
    noise_zmp: float = 0.0
    fall_margin: float = 0.25
    max_com_error: float = 1.0

    def __post_init__(self) -> None:
        positive("h", self.h)
        positive("g", self.g)
        positive("mass", self.mass)
        positive("dt", self.dt)
        if self.dt > 0.01:
            raise ValueError(f"dt must be in (0, 0.01] s, got {self.dt!r}")
        nonnegative("zmp_lag", self.zmp_lag)
        nonnegative("noise_com", self.noise_com)
        nonnegative("noise_vel", self.noise_vel)
        nonnegative("noise_zmp", self.noise_zmp)
        positive("fall_margin", self.fall_margin)
        positive("max_com_error", self.max_com_error)

    @property
    def omega(self) -> float:
        return math.sqrt(self.g / self.h)


@dataclass
class Measurement:
    """One 1 ms sensor reading: CoM position, velocity and ZMP (each (2,)), with noise."""

    com: np.ndarray
    vel: np.ndarray
    zmp: np.ndarray


@dataclass
class LIPMPlant:
    """The cart-table / LIPM plant (module docstring).

    Args:
        config: plant settings.
        com, vel: initial CoM position and velocity (2,) [m, m/s].
        zmp: initial actual ZMP (2,) [m] (default: under the CoM).
        disturbances: disturbances applied at their times.
        seed: seed of the sensor-noise generator (runs are deterministic for a seed).
    """

    config: PlantConfig
    com: np.ndarray
    vel: np.ndarray
    zmp: np.ndarray | None = None
    disturbances: Sequence[Disturbance] = ()
    seed: int = 0
    t: float = 0.0
    saturated: bool = field(default=False, init=False)
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.com = finite_array("com", self.com, (2,)).copy()
        self.vel = finite_array("vel", self.vel, (2,)).copy()
        self.zmp = self.com.copy() if self.zmp is None else finite_array("zmp", self.zmp, (2,)).copy()
        for d in self.disturbances:
            if not isinstance(d, (CoMShift, VelocityChange, Force)):
                raise ValueError(f"disturbances must be CoMShift, VelocityChange or Force, got {d!r}")
        self._impulses = sorted(
            [d for d in self.disturbances if not isinstance(d, Force)], key=lambda d: d.t
        )
        self._forces = [d for d in self.disturbances if isinstance(d, Force)]
        self._rng = np.random.default_rng(self.seed)
        c = self.config
        self._w = c.omega
        self._ch = math.cosh(self._w * c.dt)
        self._sh = math.sinh(self._w * c.dt)
        self._lag_k = 1.0 if c.zmp_lag == 0.0 else 1.0 - math.exp(-c.dt / c.zmp_lag)
        self._xs = [float(self.com[0]), float(self.com[1])]
        self._vs = [float(self.vel[0]), float(self.vel[1])]
        self._ps = [float(self.zmp[0]), float(self.zmp[1])]
        self.demanded = self.zmp.copy()

    # -- state -------------------------------------------------------------------------------
    @property
    def capture_point(self) -> np.ndarray:
        """xi = c + c'/omega, the instantaneous capture point (2,)."""
        return np.array([self._xs[0] + self._vs[0] / self._w, self._xs[1] + self._vs[1] / self._w])

    def external_force(self, t: float) -> tuple[float, float]:
        fx = fy = 0.0
        for f in self._forces:
            if f.t <= t + 1e-12 < f.t + f.duration:
                fx += f.force[0]
                fy += f.force[1]
        return fx, fy

    def measure(self) -> Measurement:
        """Sensor reading with Gaussian noise (deterministic for the seed)."""
        c = self.config
        com = np.array(self._xs)
        vel = np.array(self._vs)
        zmp = np.array(self._ps)
        if c.noise_com > 0.0:
            com = com + self._rng.normal(0.0, c.noise_com, 2)
        if c.noise_vel > 0.0:
            vel = vel + self._rng.normal(0.0, c.noise_vel, 2)
        if c.noise_zmp > 0.0:
            zmp = zmp + self._rng.normal(0.0, c.noise_zmp, 2)
        return Measurement(com, vel, zmp)

    @property
    def com_xy(self) -> list[float]:
        """The CoM position [x, y] [m] now (the plant's own list, current after every step: read, don't change)."""
        return self._xs

    @property
    def vel_xy(self) -> list[float]:
        """The CoM velocity [v_x, v_y] [m/s] now (the plant's own list: read, don't change)."""
        return self._vs

    @property
    def rng(self) -> np.random.Generator:
        """The sensor-noise generator (drawn from only with sensor noise)."""
        return self._rng

    @property
    def step_constants(self) -> tuple[float, float, float]:
        """(k_lag, cosh(w dt), sinh(w dt)) of :meth:`step`: the lag's 1 - exp(-dt / tau) (1 without lag) and
        the exact LIPM transition over dt."""
        return self._lag_k, self._ch, self._sh

    def capture_xy(self) -> tuple[float, float]:
        """xi = c + c'/omega as two floats (the arithmetic of :attr:`capture_point`)."""
        w = self._w
        return self._xs[0] + self._vs[0] / w, self._xs[1] + self._vs[1] / w

    def state(self) -> list[float]:
        """[x, y, v_x, v_y, p_x, p_y]: CoM position, velocity and actual ZMP now (a new list)."""
        return [*self._xs, *self._vs, *self._ps]

    def set_state(self, state: Sequence[float], t: float, saturated: bool, demanded: tuple[float, float]) -> None:
        """Put the plant where a block of steps advanced it (:meth:`state`'s order: position, velocity,
        actual ZMP), at time ``t``, with the last step's saturation flag and demand."""
        self._xs[0], self._xs[1], self._vs[0], self._vs[1], self._ps[0], self._ps[1] = state
        self.t = t
        self.saturated = saturated
        self.demanded = demanded

    def add_disturbances(self, disturbances: Sequence[Disturbance]) -> None:
        """Add disturbances to a running plant: forces act from their time on, impulses are merged into the
        pending ones by time. (Whether they come late is the caller's check.)"""
        for d in disturbances:
            if not isinstance(d, (CoMShift, VelocityChange, Force)):
                raise ValueError(f"disturbances must be CoMShift, VelocityChange or Force, got {d!r}")
        for d in disturbances:
            if isinstance(d, Force):
                self._forces.append(d)
            else:
                self._impulses = sorted(self._impulses + [d], key=lambda e: e.t)
        self.disturbances = tuple(self.disturbances) + tuple(disturbances)

    def impulse_due(self, n: int) -> bool:
        """Whether an impulse (CoM shift, velocity change) is due within the next ``n`` steps (its time <= the
        plant time after them + 1e-9)."""
        return bool(self._impulses) and self._impulses[0].t <= self.t + n * self.config.dt + 1e-9

    def tick_times(self, n: int) -> list[float]:
        """The plant times of the next ``n`` steps and the one after, accumulated as :meth:`step` does
        (t <- t + dt, sequential sums)."""
        dt, t = self.config.dt, self.t
        out = [t]
        for _ in range(n):
            t = t + dt
            out.append(t)
        return out

    def force_offsets(self, tl: Sequence[float]) -> tuple[list[float], list[float]]:
        """Per tick of plant times ``tl`` (all but the last), the shift F / (M w^2) of the LIPM's equilibrium
        e = p - F / (M w^2) by the forces acting then (:meth:`external_force`: f.t <= t + 1e-12 < f.t + duration);
        0.0 without force."""
        n = len(tl) - 1
        fxl = fyl = None
        for f in self._forces:
            f_end = f.t + f.duration
            if f.t > tl[n - 1] + 1e-12 or f_end <= tl[0] + 1e-12:
                continue  # the tick times increase: not on at any tick
            if fxl is None or fyl is None:
                fxl, fyl = [0.0] * n, [0.0] * n
            for j in range(n):
                tj = tl[j] + 1e-12
                if f.t <= tj < f_end:
                    fxl[j] += f.force[0]
                    fyl[j] += f.force[1]
        if fxl is None or fyl is None:
            zero = [0.0] * n  # 0 / (M w^2) = 0.0 exactly
            return zero, zero
        w = self._w
        mw2 = self.config.mass * w * w
        return [v / mw2 for v in fxl], [v / mw2 for v in fyl]

    def force_key(self) -> tuple[int, int]:
        """Changes whenever a force is added (the force list's identity and length)."""
        return id(self._forces), len(self._forces)

    def force_table(self) -> np.ndarray:
        """(n_forces, 4) rows (t_start, t_end, F_x, F_y) [s, N] of the forces."""
        return np.array([[f.t, f.t + f.duration, f.force[0], f.force[1]] for f in self._forces],
                        dtype=float).reshape(-1, 4)

    def block_noise(self, n: int) -> tuple[Any, list[float] | None, list[float] | None, list[float] | None]:
        """The sensor noise of the next ``n`` measurements drawn at once, as :meth:`measure` draws it per
        tick (the same generator, the same order: CoM, velocity, ZMP, two values each, only those with a
        positive scale; ``Generator.normal(0, s) = 0 + s z``): (the generator's state before, then the
        CoM, velocity and ZMP noise as flat lists x0, y0, x1, ... or None when off). Undo with
        :meth:`restore_noise`."""
        c = self.config
        scales = [s for s in (c.noise_com, c.noise_vel, c.noise_zmp) if s > 0.0]
        state = self._rng.bit_generator.state
        z = self._rng.standard_normal((n, 2 * len(scales)))
        noise = 0.0 + np.repeat(np.array(scales), 2) * z
        cols = iter(range(0, 2 * len(scales), 2))
        out: list[list[float] | None] = []
        for s in (c.noise_com, c.noise_vel, c.noise_zmp):
            out.append(noise[:, next(cols):][:, :2].ravel().tolist() if s > 0.0 else None)
        return state, out[0], out[1], out[2]

    def restore_noise(self, state: Any) -> None:
        """Put the noise generator back into ``state`` (:meth:`block_noise`)."""
        self._rng.bit_generator.state = state

    def sync_arrays(self) -> None:
        self.com = np.array(self._xs)
        self.vel = np.array(self._vs)
        self.zmp = np.array(self._ps)

    # -- dynamics ----------------------------------------------------------------------------
    def step(self, p_demand: tuple[float, float], support: ConvexPolygon) -> None:
        """Advance one ``dt``: apply due impulses, lag + saturate the ZMP, integrate exactly."""
        cfg = self.config
        t = self.t
        while self._impulses and self._impulses[0].t <= t + 1e-9:
            d = self._impulses.pop(0)
            if isinstance(d, CoMShift):
                self._xs[0] += d.delta[0]
                self._xs[1] += d.delta[1]
            else:
                self._vs[0] += d.delta[0]
                self._vs[1] += d.delta[1]
        px, py = float(p_demand[0]), float(p_demand[1])
        if not (math.isfinite(px) and math.isfinite(py)):
            raise ValueError(f"p_demand must be finite, got {p_demand!r}")
        self.demanded = (px, py)
        # the demand itself is saturated (a torque controller cannot ask for more), then the lag
        sx, sy = support.project(px, py)
        k = self._lag_k
        ax = self._ps[0] + k * (sx - self._ps[0])
        ay = self._ps[1] + k * (sy - self._ps[1])
        ax, ay = support.project(ax, ay)  # after a support change the lagged ZMP is clipped too
        self.saturated = (sx - px) ** 2 + (sy - py) ** 2 > 1e-14
        self._ps[0], self._ps[1] = ax, ay
        fx, fy = self.external_force(t)
        w, ch, sh = self._w, self._ch, self._sh
        for i, (p, f) in enumerate(((ax, fx), (ay, fy))):
            eq = p - f / (cfg.mass * w * w)  # c'' = w^2 (c - eq)
            y0 = self._xs[i] - eq
            v0 = self._vs[i]
            self._xs[i] = eq + y0 * ch + v0 / w * sh
            self._vs[i] = y0 * w * sh + v0 * ch
        self.t = t + cfg.dt

    def fallen(self, region: ConvexPolygon, stance_xy: tuple[float, float]) -> str | None:
        """Reason string if the robot has fallen (see module docstring), else None."""
        xi_x = self._xs[0] + self._vs[0] / self._w
        xi_y = self._xs[1] + self._vs[1] / self._w
        d = region.distance(xi_x, xi_y)
        if d > self.config.fall_margin:
            return f"capture point {d:.3f} m outside the reachable support (> {self.config.fall_margin} m)"
        e = math.hypot(self._xs[0] - stance_xy[0], self._xs[1] - stance_xy[1])
        if e > self.config.max_com_error or not math.isfinite(e):
            return f"CoM {e:.3f} m from the stance foot (> {self.config.max_com_error} m)"
        return None
