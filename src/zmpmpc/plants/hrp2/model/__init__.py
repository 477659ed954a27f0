"""The HRP-2-class robot model: parameters, generator, and where the model files are.

``model_path("mjcf")`` / ``model_path("urdf")`` give the committed files in the repository's
``models/hrp2/``; when the package is installed without the repository, the files are
generated once into ``$ZMPMPC_CACHE/models/hrp2`` (default ``~/.cache/zmpmpc/models/hrp2``).
Importing this package imports only the standard library and numpy.
"""

from __future__ import annotations

import os
from pathlib import Path

from zmpmpc.plants.hrp2.model.hrp2_params import (
    JOINT_NAMES,
    LEFT_FOOT,
    RIGHT_FOOT,
    TRUNK_LINK,
    Hrp2Params,
    default_params,
    load_params,
)

__all__ = [
    "JOINT_NAMES", "LEFT_FOOT", "RIGHT_FOOT", "TRUNK_LINK", "Hrp2Params", "default_params",
    "load_params", "model_dir", "model_path", "resolve_model",
]

_FILES = {"mjcf": "hrp2.xml", "urdf": "hrp2.urdf"}


def _repo_dir() -> Path:
    # src/zmpmpc/plants/hrp2/model/__init__.py -> the repository root is five levels up
    return Path(__file__).resolve().parents[5] / "models" / "hrp2"


def _cache_dir() -> Path:
    base = os.environ.get("ZMPMPC_CACHE")
    root = Path(base) if base else Path.home() / ".cache" / "zmpmpc"
    return root / "models" / "hrp2"


def model_dir() -> Path:
    """Directory holding ``hrp2.xml`` and ``hrp2.urdf`` (the repository's, else the cache,
    generated there from :func:`default_params` if absent or out of date)."""
    repo = _repo_dir()
    if all((repo / f).is_file() for f in _FILES.values()):
        return repo
    cache = _cache_dir()
    from zmpmpc.plants.hrp2.model import build

    fresh = {build.MJCF_NAME: build.mjcf_string(), build.URDF_NAME: build.urdf_string()}
    for name, text in fresh.items():
        f = cache / name
        if not f.is_file() or f.read_text(encoding="utf-8") != text:
            cache.mkdir(parents=True, exist_ok=True)
            f.write_text(text, encoding="utf-8")
    return cache


def model_path(kind: str = "mjcf") -> Path:
    """Path of the model file: ``kind`` is ``"mjcf"`` (MuJoCo) or ``"urdf"`` (PlaCo, Pinocchio)."""
    if kind not in _FILES:
        raise ValueError(f"kind={kind!r}: must be one of {sorted(_FILES)}")
    return model_dir() / _FILES[kind]


def resolve_model(path: str | os.PathLike[str] | None = None, kind: str = "mjcf") -> Path:
    """``path`` checked to exist (``FileNotFoundError`` naming it), or :func:`model_path`."""
    if path is None:
        return model_path(kind)
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"HRP-2 {kind} model file not found: {p}")
    return p
