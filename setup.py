"""The package's build of its optional compiled kernels (the rest of the metadata is in pyproject.toml).

Each shared library of ``zmpmpc._ckernel.LIBRARIES`` (plain C, no Python API, loaded with ctypes) is an optional
setuptools extension built into ``zmpmpc/_kernels/``, with the library's own flags (read from ``_ckernel``, the
one place they are written) and the hash of its sources (``-DZMPMPC_TAG``). ``optional=True``: a failed compile
(no compiler) is a warning, the install goes on, and the package runs the kernels' Python forms.
"""

import importlib.util
import pathlib
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = pathlib.Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("_zmpmpc_ckernel", HERE / "src" / "zmpmpc" / "_ckernel.py")
assert _spec is not None and _spec.loader is not None
ck = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = ck  # dataclasses look their module up
_spec.loader.exec_module(ck)


class BuildPlainC(build_ext):
    """build_ext for shared libraries with no Python module in them: no ``PyInit_*`` export is asked for."""

    def get_export_symbols(self, ext):
        return list(ext.export_symbols or [])


def _extension(name, lib):
    src = pathlib.Path("src") / "zmpmpc" / "_kernels"
    return Extension(f"zmpmpc._kernels.{name}", sources=[str(src / s) for s in lib.sources],
                     depends=[str(src / h) for h in lib.headers], extra_compile_args=[*lib.flags, ck.tag_flag(name)],
                     libraries=["m"] if sys.platform != "win32" else [], optional=True)


setup(ext_modules=[_extension(n, lib) for n, lib in ck.LIBRARIES.items()], cmdclass={"build_ext": BuildPlainC})
