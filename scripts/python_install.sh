#!/usr/bin/env bash
# Makes `import simip` work from any folder for a Python interpreter: writes simip.pth, naming
# the built module's folder, into that interpreter's user site-packages. The module is built
# for one CPython minor version (Debian's python3 unless CMake was given another
# Python3_EXECUTABLE); another version is refused with what to do.
#   bash scripts/python_install.sh BUILD_DIR [PYTHON]
set -euo pipefail
build="$(cd "$1" && pwd)"
python="${2:-python3}"
module=$(ls "$build"/python/simip.cpython-*.so 2>/dev/null | head -n 1 || true)
if [ -z "$module" ]; then
  echo "error: no Python module in $build/python (build with SIMIP_WITH_PYTHON=ON: make build)" >&2
  exit 2
fi
want=$(basename "$module" | sed -E 's/^simip\.(cpython-[0-9]+)-.*/\1/')
have=$("$python" -c 'import sys; print("cpython-%d%d" % sys.version_info[:2])')
if [ "$want" != "$have" ]; then
  echo "error: $module is built for $want, $python is $have; configure with" \
       "cmake -B $build -DPython3_EXECUTABLE=\$(command -v $python) and make build" >&2
  exit 2
fi
site=$("$python" -c 'import site; print(site.getusersitepackages())')
mkdir -p "$site"
echo "$build/python" > "$site/simip.pth.tmp" && mv "$site/simip.pth.tmp" "$site/simip.pth"
cd /
"$python" -c 'import simip; print("simip", simip.__version__, "from", simip.__file__)'
if ! "$python" -c 'import numpy' 2>/dev/null; then
  echo "note: $python has no numpy; observations need it (Debian: apt install python3-numpy;" \
       "elsewhere: $python -m pip install numpy)" >&2
fi
