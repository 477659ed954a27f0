"""The compiled kernels' packaging (zmpmpc._ckernel): where a library is found, what is logged, the checks on the
addresses handed to C, and the wheel (built, installed into a clean venv, loaded with no compiler and an empty cache).

The kernels' answers are tested in test_qp_gi.py, test_qp_phase.py, test_qp_full_f4.py and test_lipm_kernel.py.
"""

from __future__ import annotations

import os
import pathlib
import platform
import shutil
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

import zmpmpc
import zmpmpc.qp
from zmpmpc import _ckernel

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNELS = {"gi", "phase_cycle", "active_set", "lipm_block"}
#: a library can be had here: built with the package, or a compiler for the run-time build
CAN_LOAD = not _ckernel.disabled() and (all(_ckernel.packaged_path(n) for n in _ckernel.LIBRARIES)
                                        or _ckernel.compiler() is not None)


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    e = {k: v for k, v in os.environ.items() if k not in ("ZMPMPC_NO_KERNEL", "ZMPMPC_KERNEL_DIR")}
    e.update(env)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=600)


def test_address_refuses_a_wrong_array_naming_it():
    a = np.zeros((3, 4))
    assert _ckernel.address("P", a, np.float64, (3, 4)) == a.ctypes.data
    assert _ckernel.address("P", a, np.float64, (None, 4)) == a.ctypes.data
    with pytest.raises(ValueError, match=r"'P' must have dtype float64, got float32"):
        _ckernel.address("P", a.astype(np.float32), np.float64)
    with pytest.raises(ValueError, match=r"'G' must be C-contiguous"):
        _ckernel.address("G", a.T, np.float64)        # Fortran order: the kernel would read the transpose
    with pytest.raises(ValueError, match=r"'G' must be C-contiguous"):
        _ckernel.address("G", a[:, ::2], np.float64)  # strided
    with pytest.raises(ValueError, match=r"'h' must have shape \(3, 5\), got \(3, 4\)"):
        _ckernel.address("h", a, np.float64, (3, 5))
    with pytest.raises(ValueError, match=r"'h' must have shape \(12,\)"):
        _ckernel.address("h", a, np.float64, (12,))  # the same bytes, another shape: refused
    with pytest.raises(ValueError, match=r"'io' must be a numpy array, got list"):
        _ckernel.address("io", [0, 0], np.int64)
    with pytest.raises(ValueError, match=r"'iwork' must have dtype int32"):
        _ckernel.address("iwork", np.zeros(4, np.int64), np.intc)


def test_the_lipm_adapter_checks_its_arrays_before_the_call():
    from zmpmpc.plants.lipm.adapter import _address

    ts = np.arange(5.0)
    assert _address("ts", ts, np.float64, (None,)) == ts.ctypes.data
    with pytest.raises(ValueError, match=r"'ts' must be C-contiguous"):
        _address("ts", np.arange(10.0)[::2], np.float64, (None,))
    with pytest.raises(ValueError, match=r"'forces' must have shape \(any, 4\), got \(2, 3\)"):
        _address("forces", np.zeros((2, 3)), np.float64, (None, 4))


def test_compiled_kernels_lists_every_kernel_and_where_it_was_loaded_from():
    st = zmpmpc.compiled_kernels()
    assert set(st) == KERNELS
    if not CAN_LOAD:
        pytest.skip("no packaged library and no C compiler (or ZMPMPC_NO_KERNEL): nothing loads")
    for k, s in st.items():
        assert s.loaded, (k, s.reason)
        assert s.origin in ("package", "cache", "ZMPMPC_KERNEL_DIR") and pathlib.Path(s.path).is_file()
    assert st["gi"].path == st["phase_cycle"].path  # the solver compiled once: the phase cycle links it
    assert "gi" in zmpmpc.qp.available_solvers()


def test_version_prints_the_version_and_the_kernels(capsys):
    from zmpmpc import cli

    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"zmpmpc {zmpmpc.__version__}\n")
    for k in KERNELS:
        assert f"  {k}: " in out


def test_import_loads_no_library():
    r = _python("import sys, zmpmpc, zmpmpc.qp, zmpmpc.formulations, zmpmpc.plants.lipm; "
                "print('zmpmpc._ckernel' in sys.modules and bool(sys.modules['zmpmpc._ckernel']._LOADED))")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_a_missing_kernel_is_logged_once_and_the_python_forms_run(tmp_path):
    code = ("import zmpmpc, zmpmpc.qp\n"
            "from zmpmpc.plants.lipm.adapter import run\n"
            "from zmpmpc.studies.scenarios import push_plan\n"
            "for _ in range(2): assert 'gi' not in zmpmpc.qp.available_solvers()\n"
            "st = zmpmpc.compiled_kernels()\n"
            "assert not any(s.loaded for s in st.values()), st\n"
            "print(st['gi'].reason)\n"
            "r = run(push_plan(), 'all')\n"
            "print(r.status)\n")
    r = _python(code, ZMPMPC_KERNEL_DIR=str(tmp_path))
    assert r.returncode == 0, r.stderr
    warnings = [line for line in r.stderr.splitlines() if "compiled kernels" in line]
    assert len(warnings) == len(_ckernel.LIBRARIES), r.stderr  # once per library, though asked for many times
    assert all("the Python forms run" in w and str(tmp_path) in w for w in warnings)
    reason, status = r.stdout.split("\n")[:2]
    assert "ZMPMPC_KERNEL_DIR" in reason and "zmpmpc_gi.so" in reason
    assert status.endswith("ok")


def test_no_kernel_env_turns_every_kernel_off_without_a_warning():
    r = _python("import zmpmpc; st = zmpmpc.compiled_kernels(); "
                "print(sorted((k, s.loaded, s.reason) for k, s in st.items()))", ZMPMPC_NO_KERNEL="1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(sorted((k, False, "ZMPMPC_NO_KERNEL is set") for k in KERNELS))
    assert "compiled kernels" not in r.stderr  # asked for: an info, not a warning


def test_the_cache_key_holds_the_compiler_and_the_machine(monkeypatch):
    assert platform.machine() in _ckernel.machine_id()
    cc = _ckernel.compiler() or "cc"
    key = _ckernel.cache_key("zmpmpc_gi", cc)
    monkeypatch.setattr(_ckernel, "machine_id", lambda: "linux|aarch64|Neoverse-N1")
    other_machine = _ckernel.cache_key("zmpmpc_gi", cc)
    monkeypatch.setattr(_ckernel, "compiler_id", lambda c: "/opt/clang/bin/clang|clang version 18")
    other_compiler = _ckernel.cache_key("zmpmpc_gi", cc)
    assert len({key, other_machine, other_compiler}) == 3
    assert all(k.startswith("zmpmpc_gi_") and k.endswith(".so") for k in (key, other_machine, other_compiler))


@pytest.mark.skipif(_ckernel.compiler() is None, reason="no C compiler")
def test_a_library_built_from_other_sources_is_refused(tmp_path):
    good, stale = tmp_path / "good.so", tmp_path / "stale.so"
    cc = _ckernel.compiler()
    _ckernel.build("zmpmpc_lipm_block", good, cc)
    _ckernel.build("zmpmpc_lipm_block", stale, cc, ("-UZMPMPC_TAG", '-DZMPMPC_TAG="0123456789abcdef"'))
    lib = _ckernel._open("zmpmpc_lipm_block", good)
    assert lib.lipm_block_packed.argtypes is not None and lib.lipm_block_packed.restype is not None
    with pytest.raises(OSError, match="built from other sources"):
        _ckernel._open("zmpmpc_lipm_block", stale)


def _wheel_in_clean_venv(tmp_path: pathlib.Path, build_env: dict[str, str]) -> tuple[pathlib.Path, str, dict]:
    """``pip wheel`` of a copy of this tree (the build writes build/ and *.egg-info where it runs) with
    ``build_env``, installed alone (--no-deps) into a clean venv; numpy and scipy come from this interpreter's
    site-packages through a .pth line (whose own .pth files, e.g. an editable zmpmpc, are not run).
    Returns (the venv's python, its site-packages, an environment without this tree's zmpmpc)."""
    tree = tmp_path / "tree"
    tree.mkdir()
    for f in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / f, tree / f)
    shutil.copytree(ROOT / "src", tree / "src", ignore=shutil.ignore_patterns("*.so", "*.egg-info", "__pycache__"))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ZMPMPC_", "PYTHON"))}
    wheels = tmp_path / "W"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", str(tree), "-w", str(wheels), "--no-deps", "-q"],
                       capture_output=True, text=True, env={**env, **build_env}, timeout=900)
    if r.returncode != 0 and "Could not find a version that satisfies the requirement setuptools" in r.stderr:
        pytest.skip("no index to fetch the build backend from (offline)")
    assert r.returncode == 0, r.stderr
    (whl,) = wheels.glob("zmpmpc-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q", str(whl)],
                       capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (pathlib.Path(site) / "zz_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return py, site, env


_REPORT = ("import zmpmpc, zmpmpc.qp; print(zmpmpc.__file__); print('gi' in zmpmpc.qp.available_solvers()); "
           "print(sorted((k, s.loaded, s.origin) for k, s in zmpmpc.compiled_kernels().items()))")


@pytest.mark.slow
def test_the_wheel_carries_the_kernels(tmp_path):
    """The issue's check: ``pip wheel .`` -> the wheel in a clean venv -> with ``CC=false`` and an empty
    ``ZMPMPC_CACHE``, ``available_solvers()`` lists gi and every kernel is loaded from the package."""
    py, site, env = _wheel_in_clean_venv(tmp_path, {})
    cache = tmp_path / "cache"
    r = subprocess.run([str(py), "-c", _REPORT], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                       env={**env, "CC": "false", "ZMPMPC_CACHE": str(cache)})
    assert r.returncode == 0, r.stderr
    where, gi, st = r.stdout.strip().splitlines()
    assert where.startswith(site)  # the wheel's zmpmpc, not this tree's
    assert gi == "True"
    assert st == str(sorted((k, True, "package") for k in KERNELS))
    assert not cache.exists() or not any(cache.iterdir())  # nothing was built at run time
    assert "compiled kernels" not in r.stderr


@pytest.mark.slow
def test_without_a_compiler_the_wheel_installs_and_the_python_forms_run(tmp_path):
    """``CC=false pip wheel .``: the extensions fail to compile, the build goes on (optional extensions), the
    wheel has no library; installed, nothing loads, a warning says so once per library, the QP registry has no
    ``gi`` and a pushed LIPM walk runs (the Python forms)."""
    py, site, env = _wheel_in_clean_venv(tmp_path, {"CC": "false"})
    assert not list(pathlib.Path(site, "zmpmpc", "_kernels").glob("*.so"))
    code = _REPORT + ("; from zmpmpc.plants.lipm.adapter import run; from zmpmpc.studies.scenarios import push_plan; "
                      "print(run(push_plan(), 'all').status)")
    r = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                       env={**env, "CC": "false", "ZMPMPC_CACHE": str(tmp_path / "cache")})
    assert r.returncode == 0, r.stderr
    where, gi, st, status = r.stdout.strip().splitlines()
    assert where.startswith(site) and gi == "False"
    assert st == str(sorted((k, False, None) for k in KERNELS))
    assert status.endswith("ok")
    warnings = [line for line in r.stderr.splitlines() if "compiled kernels" in line]
    assert len(warnings) == len(_ckernel.LIBRARIES) and all("not built with the package" in w for w in warnings)
