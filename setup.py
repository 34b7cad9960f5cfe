"""Builds the compiled part of the Python module, mrid/_mrid, with CMake on
the project's CMakeLists.txt (target _mrid, -DMRID_BUILD_PYTHON=ON); the
package's metadata is in pyproject.toml.

Environment: MRID_PYTHON_BUILD_DIR, the CMake build folder (default
build/python, kept between installs so a re-install rebuilds only what
changed); CMAKE_ARGS, more arguments for CMake's configure step (e.g.
-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); MRID_BUILD_JOBS, parallel jobs
(default: the processor count).
"""
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def project_version():
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(r"project\(mrid VERSION ([0-9.]+)", text).group(1)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        destination = Path(self.get_ext_fullpath(ext.name)).resolve().parent
        build = Path(os.environ.get("MRID_PYTHON_BUILD_DIR", ROOT / "build" / "python")).resolve()
        jobs = os.environ.get("MRID_BUILD_JOBS", str(os.cpu_count() or 1))
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DMRID_BUILD_PYTHON=ON", "-DMRID_BUILD_TESTS=OFF", "-DMRID_BUILD_BENCH=OFF",
            # Shared dependencies: Debian's static archives are not all
            # position-independent (libgfortran.a, under LAPACK), and a
            # Python extension is a shared object.
            "-DMRID_STATIC_DEPS=OFF",
            f"-DPython3_EXECUTABLE={sys.executable}",
            f"-DMRID_PYTHON_OUTPUT_DIR={destination}",
            *shlex.split(os.environ.get("CMAKE_ARGS", "")),
        ]
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", str(build), "--target", "_mrid", "-j", jobs], check=True)


setup(
    version=project_version(),
    ext_modules=[CMakeExtension("mrid._mrid")],
    cmdclass={"build_ext": CMakeBuild},
)
