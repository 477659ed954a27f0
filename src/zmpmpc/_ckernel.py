"""Build-and-load of the optional compiled kernels (``online/_lipm_kernel``, ``formulations/_active_set_kernel``).

A kernel is one C source string compiled at first use with the machine's C compiler (``$CC``, else ``cc`` or
``gcc``) into a shared library under ``$ZMPMPC_CACHE`` (default ``~/.cache/zmpmpc``), named by a hash of the
source, the compiler flags and the Python build, and loaded with :mod:`ctypes`. The build goes through a
temporary file renamed into place (atomic: concurrent builders, e.g. pool workers, never load a partial
library). ``ZMPMPC_NO_KERNEL=1``, no compiler or a failed build give None, and the caller runs its Python form.
Standard library only.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence


def disabled() -> bool:
    """Whether ``ZMPMPC_NO_KERNEL`` asks for the Python forms (any value but empty or ``0``)."""
    return os.environ.get("ZMPMPC_NO_KERNEL", "") not in ("", "0")


def cache_dir() -> pathlib.Path:
    """Where the shared libraries are kept: ``$ZMPMPC_CACHE``, default ``~/.cache/zmpmpc``."""
    return pathlib.Path(os.environ.get("ZMPMPC_CACHE", pathlib.Path.home() / ".cache" / "zmpmpc"))


def _build(source: str, target: pathlib.Path, flags: Sequence[str]) -> bool:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as d:
        src = pathlib.Path(d) / (target.stem + ".c")
        src.write_text(source)
        out = pathlib.Path(d) / target.name
        cmd = [cc, *flags, "-fPIC", "-shared", "-o", str(out), str(src), "-lm"]
        try:
            subprocess.run(cmd, check=True, capture_output=True, timeout=120)
        except (OSError, subprocess.SubprocessError):
            return False
        os.replace(out, target)  # atomic
    return True


def compiled_library(name: str, source: str, flags: Sequence[str]) -> ctypes.CDLL | None:
    """The shared library of ``source`` compiled with ``flags`` (built into :func:`cache_dir` on first use),
    or None when kernels are :func:`disabled`, no C compiler exists or the build or the load fails."""
    if disabled():
        return None
    tag = hashlib.sha256("\0".join((source, *flags, sys.platform, sys.version)).encode()).hexdigest()[:16]
    target = cache_dir() / f"{name}_{tag}.so"
    try:
        if not target.exists() and not _build(source, target, flags):
            return None
        return ctypes.CDLL(str(target))
    except OSError:
        return None
