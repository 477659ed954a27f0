"""The configuration tree of the walking controller, composed once and shared by every plant.

::

    ControllerConfig
    ├── pattern: PatternConfig   preview control (Eqs. 1-8) and the generation cycle (Sec. IV)
    └── limits:  StepLimits      what a step may be: sole, landing area (Fig. 10), swing limits, durations

Plant-specific settings (the LIPM plant's :class:`~zmpmpc.plants.lipm.plant.PlantConfig` and its 1 ms
feedback, the MuJoCo HRP-2's IK / stabiliser / estimator) live beside their plant adapters and
*contain* a :class:`ControllerConfig` instead of repeating its fields. Robot constants (sole size,
stance width, mass) come from the one parameter source :mod:`zmpmpc.plants.hrp2.model.hrp2_params`
(:func:`hrp2_limits`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from zmpmpc._validate import integer_in, positive
from zmpmpc.footsteps import Sole
from zmpmpc.landing import LandingArea
from zmpmpc.swing import SwingLimits

#: the CoM acceleration that enters the generation's initial state (Sec. IV)
ACCELERATION_ESTIMATES = ("zmp", "generated")


@dataclass(frozen=True)
class PatternConfig:
    """Preview control and the generation cycle.

    Attributes:
        T: preview sample time [s] (paper 0.01).
        h: CoM height of the cart-table model [m] (paper 0.8); the LIPM plant uses the same by
            default, the MuJoCo HRP-2 its half-sitting CoM height.
        g: gravity [m/s^2].
        R1, R2, N: weights and preview horizon of Eqs. (7)-(8) (paper 1e6, 1, 160).
        gen_period: generation cycle [s] (paper 0.02), a multiple of T.
        regenerate: True = generate every cycle from the *estimated actual* state (Sec. IV);
            False = ``offline``: one generation from the initial state, then tracked.
        acceleration_estimate: the CoM acceleration of the initial state: ``'zmp'`` = Eq. (1)
            solved for it with the measured ZMP, qdd = (g/h)(q - p); ``'generated'`` = what the
            previous generation planned for this instant.
    """

    T: float = 0.01
    h: float = 0.8
    g: float = 9.81
    R1: float = 1e6
    R2: float = 1.0
    N: int = 160
    gen_period: float = 0.02
    regenerate: bool = True
    acceleration_estimate: str = "zmp"

    def __post_init__(self) -> None:
        positive("T", self.T)
        if self.T > 0.1:
            raise ValueError(f"T must be in (0, 0.1] s, got {self.T!r}")
        positive("h", self.h)
        positive("g", self.g)
        positive("R1", self.R1)
        positive("R2", self.R2)
        integer_in("N", self.N, 1, 10000)
        positive("gen_period", self.gen_period)
        r = self.gen_period / self.T
        if abs(r - round(r)) > 1e-9 or round(r) < 1:
            raise ValueError(f"gen_period must be a positive multiple of T = {self.T}, got {self.gen_period}")
        if self.acceleration_estimate not in ACCELERATION_ESTIMATES:
            raise ValueError(f"acceleration_estimate must be one of {ACCELERATION_ESTIMATES}, "
                             f"got {self.acceleration_estimate!r}")

    @property
    def samples_per_cycle(self) -> int:
        """Preview samples generated per cycle (paper: 2)."""
        return int(round(self.gen_period / self.T))

    @property
    def omega(self) -> float:
        """LIPM natural frequency sqrt(g / h) [1/s]."""
        return math.sqrt(self.g / self.h)


@dataclass(frozen=True)
class StepLimits:
    """What a step may be; every plan, and every change an adjuster makes, respects these.

    Attributes:
        sole: the sole rectangle of both feet (the permissible region of Fig. 10 is it shrunk
            by the adjuster's margin).
        landing_area: where the next footstep may land relative to the stance foot (Fig. 10, right).
        swing_limits: swing-foot velocity / acceleration limits of the redesign (Sec. VI) and the
            swing height.
        min_single_support: the shortest single support of a swing step [s].
        max_step_duration: the longest step the extensions may produce [s].
        adjust_window: (start, end) fractions of the single support within which the next
            footstep and the step duration may be changed (Sec. VI: 0 and 0.8, "a 20 % margin is
            arranged for designing smooth free leg trajectories"); a property of the robot's swing.
    """

    sole: Sole = field(default_factory=Sole)
    landing_area: LandingArea = field(default_factory=LandingArea)
    swing_limits: SwingLimits = field(default_factory=SwingLimits)
    min_single_support: float = 0.3
    max_step_duration: float = 2.5
    adjust_window: tuple[float, float] = (0.0, 0.8)

    def __post_init__(self) -> None:
        w = tuple(self.adjust_window)
        if len(w) != 2 or not (0.0 <= w[0] <= w[1] <= 1.0):
            raise ValueError(f"StepLimits.adjust_window must be (start, end) with 0 <= start <= end <= 1, "
                             f"got {self.adjust_window!r}")
        for name, typ in (("sole", Sole), ("landing_area", LandingArea), ("swing_limits", SwingLimits)):
            if not isinstance(getattr(self, name), typ):
                raise ValueError(f"StepLimits.{name} must be a {typ.__name__}, got {getattr(self, name)!r}")
        positive("min_single_support", self.min_single_support)
        positive("max_step_duration", self.max_step_duration)


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of :class:`~zmpmpc.control.controller.PatternController`.

    Attributes:
        pattern: preview control and the generation cycle.
        limits: step limits.
        log_cycles: keep one :class:`~zmpmpc.control.controller.CycleRecord` per generation cycle.
    """

    pattern: PatternConfig = field(default_factory=PatternConfig)
    limits: StepLimits = field(default_factory=StepLimits)
    log_cycles: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.pattern, PatternConfig):
            raise ValueError(f"ControllerConfig.pattern must be a PatternConfig, got {self.pattern!r}")
        if not isinstance(self.limits, StepLimits):
            raise ValueError(f"ControllerConfig.limits must be a StepLimits, got {self.limits!r}")


#: moved to :mod:`zmpmpc.plants.hrp2.limits` in 0.2.0 (the controller holds no robot); old name kept
_MOVED_TO_HRP2 = ("hrp2_stance_width", "hrp2_mass", "HRP2_ADJUST_WINDOW", "hrp2_limits")


def __getattr__(name: str) -> Any:
    if name in _MOVED_TO_HRP2:
        import warnings

        from zmpmpc.plants.hrp2 import limits

        warnings.warn(f"zmpmpc.control.config.{name} is deprecated: use zmpmpc.plants.hrp2.limits.{name}",
                      DeprecationWarning, stacklevel=2)
        return getattr(limits, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def route_settings(config: Any, settings: dict[str, Any], exact: bool = False) -> Any:
    """``dataclasses.replace`` through a configuration tree.

    Each keyword names a field of the tree:

    * a flat name (``regenerate``) goes to the one (nested) dataclass that has a field of that name,
      so ``route_settings(LoopConfig(), {"regenerate": False})`` sets ``controller.pattern.regenerate``;
      a name that two branches share (``h`` of ``a.pattern`` and of ``b``) is refused (ValueError naming
      the branches): give it in the nested form;
    * the nested form: a dict for a dataclass field (``controller={"pattern": {"h": 0.8}}``), routed
      inside that field's value the same way; or a dotted path (``**{"controller.pattern.h": 0.8}``);
    * ``exact=True`` (a configuration file's tables): every name is a field of the level it is given
      at, no routing.

    A value that is not a dict replaces the field (``stabilizer=None``, ``limits=StepLimits(...)``).
    Unknown names: ValueError listing the allowed ones."""
    own = {f.name for f in fields(config)}
    paths = {} if exact else _field_paths(config)
    mine: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    unknown = []
    for key, value in settings.items():
        if "." in key:
            head, rest = key.split(".", 1)
            if head not in own:
                unknown.append(key)
                continue
            _put(nested.setdefault(head, {}), rest, value, config)
            continue
        if exact or (key in own and len(paths.get(key, ())) <= 1):
            if key not in own:
                unknown.append(key)
            elif isinstance(value, dict) and _is_config(getattr(config, key)):
                for k, v in value.items():
                    _put(nested.setdefault(key, {}), k, v, config)
            else:
                mine[key] = value
            continue
        where = paths.get(key, [])
        if not where:
            unknown.append(key)
        elif len(where) > 1:
            branches = ", ".join(".".join(p) for p in where)
            example = where[0]
            hint = "{".join(f"{p}=" if i == 0 else f"'{p}': " for i, p in enumerate(example[:-1]))
            raise ValueError(
                f"setting {key!r} of {type(config).__name__} is ambiguous: the fields {branches} share the "
                f"name; give it in the nested form, e.g. {hint}{{'{key}': ...}}" + "}" * (len(example) - 2)
                + f" or **{{'{'.'.join(example)}': ...}}")
        else:
            path = where[0]
            if len(path) == 1:
                mine[key] = value
            else:
                _put(nested.setdefault(path[0], {}), ".".join(path[1:]), value, config)
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)} for {type(config).__name__}; "
                         f"allowed: {sorted(_all_field_names(config))}")
    for name, sub_settings in nested.items():
        if name in mine:
            raise ValueError(f"setting {name!r} of {type(config).__name__} given both whole and by its fields")
        sub = getattr(config, name)
        if not _is_config(sub):
            raise ValueError(f"{type(config).__name__}.{name} is {sub!r}, not a configuration: its fields "
                             f"{sorted(sub_settings)} cannot be set (give {name}=<a whole value>)")
        mine[name] = route_settings(sub, sub_settings, exact=exact)
    return replace(config, **mine)


def _put(into: dict[str, Any], key: str, value: Any, config: Any) -> None:
    if key in into:
        raise ValueError(f"setting {key!r} of {type(config).__name__} given twice (flat and nested)")
    into[key] = value


def _is_config(value: Any) -> bool:
    return hasattr(value, "__dataclass_fields__") and not isinstance(value, type)


def _field_paths(config: Any, prefix: tuple[str, ...] = ()) -> dict[str, list[tuple[str, ...]]]:
    """Each field name of the tree -> the paths of the fields of that name (depth first)."""
    out: dict[str, list[tuple[str, ...]]] = {}
    for f in fields(config):
        out.setdefault(f.name, []).append(prefix + (f.name,))
        sub = getattr(config, f.name)
        if _is_config(sub):
            for k, v in _field_paths(sub, prefix + (f.name,)).items():
                out.setdefault(k, []).extend(v)
    return out


def _all_field_names(config: Any) -> set[str]:
    return set(_field_paths(config))


class RunConfig:
    """What a plant's run configuration (``LoopConfig``, ``WalkConfig``) shares: a ``controller``
    field (:class:`ControllerConfig`) and construction by field name through the whole tree."""

    controller: ControllerConfig

    @classmethod
    def of(cls, **settings: Any) -> Any:
        """The default configuration with the named fields of the tree changed (:func:`route_settings`:
        a flat name goes to the one field of that name, a shared name needs the nested form)."""
        return route_settings(cls(), settings)

    @property
    def pattern(self) -> PatternConfig:
        return self.controller.pattern

    @property
    def limits(self) -> StepLimits:
        return self.controller.limits
