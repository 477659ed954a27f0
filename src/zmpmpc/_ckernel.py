"""The optional compiled kernels: where their C lives, how it is built, and how it is loaded.

Four kernels, plain C with no Python API (``src/zmpmpc/_kernels/*.c``), in three shared libraries
(:data:`LIBRARIES`, each with its own compiler flags; the flags are part of the numerical contract: the LIPM
block is compiled without contraction into FMA so that it gives the Python form's answers bit for bit):

======================  =====================  =======================================================
kernel                  library                what (the Python module that documents and calls it)
======================  =====================  =======================================================
``gi``                  ``zmpmpc_gi``          the Goldfarb-Idnani QP solver (:mod:`zmpmpc.qp._gi_kernel`)
``phase_cycle``         ``zmpmpc_gi``          one f3/f4 cycle (:mod:`zmpmpc.formulations._phase_kernel`),
                                               linking the solver of ``gi.c`` through ``gi.h``
``active_set``          ``zmpmpc_active_set``  the full f4's dual loop (:mod:`zmpmpc.formulations._active_set_kernel`)
``lipm_block``          ``zmpmpc_lipm_block``  the LIPM 20 ms block (:mod:`zmpmpc.plants.lipm._block_kernel`)
======================  =====================  =======================================================

The package's build (``setup.py``) compiles each library as an optional setuptools extension into
``zmpmpc/_kernels/`` (a wheel carries them; without a compiler the install still succeeds). A library is
looked for, in this order, by :func:`library`:

1. ``ZMPMPC_NO_KERNEL`` set (any value but empty or ``0``): none; the Python forms run.
2. ``ZMPMPC_KERNEL_DIR`` set: ``$ZMPMPC_KERNEL_DIR/<library>.so`` only (CI's AddressSanitizer build,
   ``python -m zmpmpc._ckernel build DIR``), nothing else.
3. the packaged library ``zmpmpc/_kernels/<library><EXT_SUFFIX>`` (the wheel's, or an editable install's).
4. a run-time build (development trees run from source): the sources compiled with ``$CC`` (else ``cc`` or
   ``gcc``) into ``$ZMPMPC_CACHE`` (default ``~/.cache/zmpmpc``), the file named by a hash of the sources,
   the flags, the compiler (its path and ``--version``) and the machine (architecture and CPU model), built
   into a temporary file renamed into place (concurrent builders never load a partial library).

Every library carries the hash of its sources and flags (``zmpmpc_tag()``, :func:`source_tag`); one whose
tag is not that of the sources beside this module (a stale in-place build) is not loaded. A library that
is not found or fails to load is logged once on the ``"zmpmpc"`` logger (a warning; with
``ZMPMPC_NO_KERNEL`` an info) and its kernels' callers run their Python forms. Every function is loaded
with its ``restype`` and ``argtypes`` (:data:`KERNELS`); addresses handed to C in int64 arrays are taken
through :func:`address`, which checks the array's dtype, shape and contiguity first.

Standard library only (``setup.py`` imports this file by path to read :data:`LIBRARIES`).
"""

from __future__ import annotations

import logging
import os
import pathlib
import shlex
import sys
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import ctypes

# ctypes, hashlib, platform, shutil, subprocess, tempfile are imported where used: importing this module (the
# solvers' modules do) stays cheap, and nothing is loaded before a kernel is asked for

logger = logging.getLogger("zmpmpc")

#: the C sources, beside this module
SOURCE_DIR = pathlib.Path(__file__).resolve().parent / "_kernels"


@dataclass(frozen=True)
class Library:
    """One shared library: its C sources and headers (in :data:`SOURCE_DIR`) and compiler flags."""

    sources: tuple[str, ...]
    headers: tuple[str, ...]
    flags: tuple[str, ...]


#: the shared libraries (``tag.c`` adds ``zmpmpc_tag()`` to each)
LIBRARIES: dict[str, Library] = {
    "zmpmpc_gi": Library(("gi.c", "phase.c", "tag.c"), ("gi.h",), ("-O3", "-std=c99")),
    "zmpmpc_active_set": Library(("active_set.c", "tag.c"), (), ("-O3",)),
    # no contraction into FMA, no fast math: the Python operations, in their order (_block_kernel's docstring)
    "zmpmpc_lipm_block": Library(("lipm_block.c", "tag.c"), (),
                                 ("-O2", "-ffp-contract=off", "-fno-fast-math", "-fno-unsafe-math-optimizations")),
}

#: kernel name -> (library, [(symbol, restype, argtypes)]); the first symbol is the kernel's entry. Types as
#: letters of the C declarations: i int, d double, p a pointer (an address), "" void
KERNELS: dict[str, tuple[str, list[tuple[str, str, str]]]] = {
    "gi": ("zmpmpc_gi", [("zmpmpc_gi", "i", "iiipdi"), ("zmpmpc_gi_work_sizes", "", "iiip")]),
    "phase_cycle": ("zmpmpc_gi", [("zmpmpc_phase_cycle", "i", "pppp")]),
    "active_set": ("zmpmpc_active_set", [("dual_loop", "i", "i" * 6 + "p" * 13 + "id" + "p" * 5)]),
    "lipm_block": ("zmpmpc_lipm_block", [("lipm_block_packed", "i", "p"), ("lipm_block", "i", "p" * 19)]),
}


def _ctype(letter: str) -> Any:
    import ctypes

    return {"i": ctypes.c_int, "d": ctypes.c_double, "p": ctypes.c_void_p, "": None}[letter]


def disabled() -> bool:
    """Whether ``ZMPMPC_NO_KERNEL`` asks for the Python forms (any value but empty or ``0``)."""
    return os.environ.get("ZMPMPC_NO_KERNEL", "") not in ("", "0")


def cache_dir() -> pathlib.Path:
    """Where run-time builds are kept: ``$ZMPMPC_CACHE``, default ``~/.cache/zmpmpc``."""
    return pathlib.Path(os.environ.get("ZMPMPC_CACHE", pathlib.Path.home() / ".cache" / "zmpmpc"))


def source_tag(name: str) -> str:
    """The hash (16 hex digits) of library ``name``'s sources, headers and flags, as read from :data:`SOURCE_DIR`;
    compiled into the library as ``zmpmpc_tag()`` (-DZMPMPC_TAG)."""
    import hashlib

    lib = LIBRARIES[name]
    h = hashlib.sha256(name.encode())
    for f in (*lib.sources, *lib.headers):
        h.update(b"\0" + f.encode() + b"\0" + (SOURCE_DIR / f).read_bytes())
    h.update("\0".join(lib.flags).encode())
    return h.hexdigest()[:16]


def tag_flag(name: str) -> str:
    """The compiler flag that gives library ``name`` its :func:`source_tag`."""
    return f'-DZMPMPC_TAG="{source_tag(name)}"'


def compiler() -> str | None:
    """The C compiler of run-time builds: ``$CC`` (split as a shell would: ``ccache gcc``), else ``cc`` or ``gcc`` on
    the PATH, else None."""
    import shutil

    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


_ID_CACHE: dict[str, str] = {}


def compiler_id(cc: str) -> str:
    """The compiler's identity for the cache key: its resolved path and the first line of ``cc --version``."""
    import shutil
    import subprocess

    hit = _ID_CACHE.get(cc)
    if hit is None:
        try:
            out = subprocess.run([*shlex.split(cc), "--version"], capture_output=True, text=True, timeout=30).stdout
        except (OSError, subprocess.SubprocessError):
            out = ""
        words = shlex.split(cc) or [cc]
        hit = _ID_CACHE[cc] = f"{shutil.which(words[0]) or cc}|{' '.join(words[1:])}|{(out.splitlines() or [''])[0]}"
    return hit


def machine_id() -> str:
    """The machine for the cache key: OS, architecture and CPU model (``/proc/cpuinfo``'s ``model name``
    where there is one, else :func:`platform.processor`)."""
    import platform

    cpu = platform.processor()
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("model name", "Model")):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{sys.platform}|{platform.machine()}|{cpu}"


def cache_key(name: str, cc: str) -> str:
    """The run-time build's file name of library ``name`` compiled by ``cc`` on this machine."""
    import hashlib

    key = "\0".join((source_tag(name), compiler_id(cc), machine_id()))
    return f"{name}_{hashlib.sha256(key.encode()).hexdigest()[:16]}.so"


def build(name: str, target: pathlib.Path, cc: str, extra: tuple[str, ...] = ()) -> None:
    """Compile library ``name`` with ``cc`` (its flags, then ``extra``) into ``target`` (atomically: a temporary
    file renamed into place). Raises :class:`subprocess.CalledProcessError` (with the compiler's output) or
    OSError on failure."""
    import subprocess
    import tempfile

    lib = LIBRARIES[name]
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as d:
        out = pathlib.Path(d) / target.name
        cmd = [*shlex.split(cc), *lib.flags, tag_flag(name), *extra, "-fPIC", "-shared", "-o", str(out),
               *(str(SOURCE_DIR / s) for s in lib.sources), "-lm"]
        subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=300)
        os.replace(out, target)  # atomic


def packaged_path(name: str) -> pathlib.Path | None:
    """The library the package's build put beside the sources (``zmpmpc/_kernels/<name><EXT_SUFFIX>``), or None."""
    import importlib.machinery

    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        p = SOURCE_DIR / f"{name}{suffix}"
        if p.is_file():
            return p
    return None


@dataclass(frozen=True)
class KernelStatus:
    """Whether a kernel is loaded (:func:`zmpmpc.compiled_kernels`): its library, the file and how it was found
    (``origin``: ``"package"``, ``"cache"`` (a run-time build), ``"ZMPMPC_KERNEL_DIR"``), or why not."""

    name: str
    loaded: bool
    library: str
    path: str | None = None
    origin: str | None = None
    reason: str | None = None


_LOCK = threading.RLock()
#: library name -> (CDLL or None, path, origin, reason): each library is looked for once per process
_LOADED: dict[str, tuple[ctypes.CDLL | None, str | None, str | None, str | None]] = {}


def _check_tag(lib: ctypes.CDLL, name: str, path: pathlib.Path) -> None:
    import ctypes

    try:
        fn = lib.zmpmpc_tag
    except AttributeError:
        raise OSError(f"{path} has no zmpmpc_tag(): not a zmpmpc kernel library") from None
    fn.restype, fn.argtypes = ctypes.c_char_p, []
    got = (fn() or b"").decode()
    if (SOURCE_DIR / LIBRARIES[name].sources[0]).is_file() and got != source_tag(name):
        raise OSError(f"{path} was built from other sources (tag {got!r}, the sources' {source_tag(name)!r}): stale")


def _open(name: str, path: pathlib.Path) -> ctypes.CDLL:
    import ctypes

    lib = ctypes.CDLL(str(path))
    _check_tag(lib, name, path)
    for kname, (lname, symbols) in KERNELS.items():
        if lname != name:
            continue
        for sym, restype, argtypes in symbols:
            f = getattr(lib, sym)  # AttributeError: a symbol missing
            f.restype, f.argtypes = _ctype(restype), [_ctype(c) for c in argtypes]
    return lib


def _find(name: str) -> tuple[ctypes.CDLL | None, str | None, str | None, str | None]:
    import subprocess

    if disabled():
        return None, None, None, "ZMPMPC_NO_KERNEL is set"
    kdir = os.environ.get("ZMPMPC_KERNEL_DIR")
    if kdir:
        kp = pathlib.Path(kdir) / f"{name}.so"
        try:
            return _open(name, kp), str(kp), "ZMPMPC_KERNEL_DIR", None
        except (OSError, AttributeError) as e:
            return None, None, None, f"ZMPMPC_KERNEL_DIR={kdir}: {e}"
    reasons = []
    p = packaged_path(name)
    if p is not None:
        try:
            return _open(name, p), str(p), "package", None
        except (OSError, AttributeError) as e:
            reasons.append(f"the packaged {p.name} does not load ({e})")
    else:
        reasons.append("not built with the package")
    if not (SOURCE_DIR / LIBRARIES[name].sources[0]).is_file():
        return None, None, None, "; ".join([*reasons, f"no sources in {SOURCE_DIR} to build it"])
    cc = compiler()
    if cc is None:
        return None, None, None, "; ".join([*reasons, "no C compiler ($CC, cc, gcc) to build it"])
    target = cache_dir() / cache_key(name, cc)
    try:
        if not target.exists():
            build(name, target, cc)
        return _open(name, target), str(target), "cache", None
    except subprocess.CalledProcessError as e:
        tail = (e.stderr or "").strip().splitlines()[-3:]
        reasons.append(f"the run-time build with {cc} failed: {' / '.join(tail) or e}")
    except (OSError, AttributeError, subprocess.SubprocessError) as e:
        reasons.append(f"the run-time build with {cc} does not load ({e})")
    return None, None, None, "; ".join(reasons)


def library(name: str) -> ctypes.CDLL | None:
    """Library ``name`` of :data:`LIBRARIES` with its functions' signatures set, looked for once per process (the
    order in the module docstring), or None (logged once: why, and that the Python forms run)."""
    hit = _LOADED.get(name)
    if hit is None:
        with _LOCK:
            hit = _LOADED.get(name)
            if hit is None:
                hit = _LOADED[name] = _find(name)
                kernels = ", ".join(k for k, (lname, _) in KERNELS.items() if lname == name)
                if hit[0] is not None:
                    logger.debug("compiled kernels %s: %s (%s)", kernels, hit[1], hit[2])
                elif disabled():
                    logger.info("compiled kernels %s off (ZMPMPC_NO_KERNEL): the Python forms run", kernels)
                else:
                    logger.warning("compiled kernels %s not available, the Python forms run: %s", kernels, hit[3])
    return hit[0]


def function(kernel: str) -> Any:
    """The entry function of ``kernel`` (:data:`KERNELS`; its signature set), or None without its library."""
    lname, symbols = KERNELS[kernel]
    lib = library(lname)
    return None if lib is None else getattr(lib, symbols[0][0])


def status() -> dict[str, KernelStatus]:
    """Every kernel of :data:`KERNELS` and whether it is loaded (loading each library on first call)."""
    out = {}
    for k, (lname, _) in KERNELS.items():
        library(lname)
        lib, path, origin, reason = _LOADED[lname]
        out[k] = KernelStatus(k, lib is not None, lname, path, origin, reason)
    return out


def address(name: str, a: Any, dtype: Any, shape: tuple[int | None, ...] | None = None, writable: bool = False
            ) -> int:
    """The address of array ``a``'s data for a kernel, after checking that it is a C-contiguous numpy array of
    ``dtype`` (and of ``shape``, None entries free; ``writable`` if the kernel writes it): a ValueError naming
    ``name`` otherwise (a wrong address would be read as other data, or past the end, without any error)."""
    import numpy as np

    if not isinstance(a, np.ndarray):
        raise ValueError(f"kernel array {name!r} must be a numpy array, got {type(a).__name__}")
    if a.dtype != np.dtype(dtype):
        raise ValueError(f"kernel array {name!r} must have dtype {np.dtype(dtype)}, got {a.dtype}")
    if not a.flags.c_contiguous:
        raise ValueError(f"kernel array {name!r} must be C-contiguous (strides {a.strides}, shape {a.shape})")
    if shape is not None and (a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape))):
        want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"kernel array {name!r} must have shape {want}, got {a.shape}")
    if writable and not a.flags.writeable:
        raise ValueError(f"kernel array {name!r} must be writable")
    return int(a.ctypes.data)


def main(argv: list[str] | None = None) -> int:
    """``python -m zmpmpc._ckernel build DIR [FLAG ...]``: compile every library into ``DIR/<library>.so`` with
    its flags and then FLAGs (CI: ``-Wall -Werror``; ``-fsanitize=address`` for the AddressSanitizer run, loaded
    through ``ZMPMPC_KERNEL_DIR=DIR``); ``python -m zmpmpc._ckernel status``: :func:`status`."""
    import subprocess

    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["status"]:
        for s in status().values():
            print(f"{s.name}: {'loaded from ' + str(s.path) + ' (' + str(s.origin) + ')' if s.loaded else s.reason}")
        return 0 if all(s.loaded for s in status().values()) else 1
    if len(args) < 2 or args[0] != "build":
        print(main.__doc__, file=sys.stderr)
        return 2
    cc = compiler()
    if cc is None:
        print("no C compiler ($CC, cc, gcc)", file=sys.stderr)
        return 1
    out = pathlib.Path(args[1])
    for name in LIBRARIES:
        try:
            build(name, out / f"{name}.so", cc, tuple(args[2:]))
        except subprocess.CalledProcessError as e:
            print(f"{name}: {' '.join(e.cmd)}\n{e.stdout}{e.stderr}", file=sys.stderr)
            return 1
        print(f"built {out / (name + '.so')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
