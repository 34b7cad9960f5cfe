#!/usr/bin/env bash
# The Python module's tests as a user meets the module: a virtual environment
# on Debian's Python with its packages (python3 -m venv --system-site-packages),
# `pip install --no-build-isolation` of the repository into it, then pytest.
#
#   tests/python/run_pytest.sh SOURCE_DIR BUILD_DIR MRID_BINARY [pytest arguments]
#
# The environment is BUILD_DIR/python-venv and the module's CMake build
# BUILD_DIR/python-ext, both kept, so a re-run rebuilds only what changed.
# MRID_PYTHON names the interpreter (default /usr/bin/python3, Debian's, whose
# site packages hold python3-numpy, python3-pybind11 and python3-pytest).
# CMAKE_ARGS is passed on to the module's CMake configure (setup.py).
set -euo pipefail
root=$1 build=$2 binary=$3
shift 3
python=${MRID_PYTHON:-/usr/bin/python3}
venv=$build/python-venv
[ -x "$venv/bin/python" ] || "$python" -m venv --system-site-packages "$venv"
# --no-deps: numpy comes from Debian; nothing is fetched from an index.
MRID_PYTHON_BUILD_DIR=$build/python-ext "$venv/bin/python" -m pip install --quiet --no-build-isolation --no-deps \
  --disable-pip-version-check "$root"
cd "$build"  # not the source tree: `import mrid` must find the installed package, not python/mrid
MRID_BINARY=$binary MRID_SOURCE_DIR=$root "$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/tests/python" "$@"
