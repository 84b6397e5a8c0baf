#!/usr/bin/env bash
# Builds pin_bench.cpp against Pinocchio's C++ headers (header-only: nothing
# of the wheel's compiled libraries is linked), installing what it needs.
#
#   build.sh                       both variants: build/O3-native/pin_bench, build/O2/pin_bench
#   build.sh OUT FLAG...           one binary at OUT, compiled with FLAG... (e.g. -O3 -march=native)
#
# Environment: PYTHON (default python3), CXX (default g++).
# Each compile takes minutes and about 4.5 GB of memory: run one at a time.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PYTHON="${PYTHON:-python3}"
CXX="${CXX:-g++}"

# --- dependencies -----------------------------------------------------------
# Eigen: Pinocchio's headers need it, the pin wheel does not ship it.
if [ ! -f /usr/include/eigen3/Eigen/Core ]; then
  echo "build.sh: installing libeigen3-dev" >&2
  apt-get update >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y libeigen3-dev >&2
fi
# Pinocchio's headers (and boost's) come with the pin wheel; example-robot-data
# brings the URDFs that export_model.py reads.
if ! "$PYTHON" -c "import pinocchio" 2>/dev/null; then
  echo "build.sh: installing pin and example-robot-data" >&2
  "$PYTHON" -m pip install "pin==4.1.0" "example-robot-data==6.0.0" >&2
fi
# No urdfdom headers are needed: pin_bench.cpp does not include Pinocchio's
# URDF parser (the models come from export_model.py as plain text).

PREFIX="$("$PYTHON" - <<'EOF'
import os, pinocchio
p = os.path.dirname(pinocchio.__file__)
while os.path.basename(p) != "cmeel.prefix":
    parent = os.path.dirname(p)
    if parent == p:
        raise SystemExit("build.sh: cmeel.prefix not found above " + pinocchio.__file__)
    p = parent
print(p)
EOF
)"
[ -f "$PREFIX/include/pinocchio/config.hpp" ] || { echo "build.sh: no Pinocchio headers in $PREFIX/include" >&2; exit 1; }

# --- flags ------------------------------------------------------------------
# BASE_FLAGS are always used; the flags under test (-O3 -march=native, -O2, ...)
# come from the command line. The -D values are the compile definitions of
# the pinocchio::pinocchio_headers CMake target; PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
# is deliberately not defined, so every algorithm is instantiated from the headers.
BASE_FLAGS=(-std=c++17 -DNDEBUG
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -isystem /usr/include/eigen3 -isystem "$PREFIX/include"
  # gcc 12 + AVX-512: false positives by the hundred in Eigen stores inside
  # Pinocchio's (unused here) composite joint; a warning switch, no codegen change
  -Wno-stringop-overread)

build_one() {
  local out="$1"; shift
  mkdir -p "$(dirname "$out")"
  echo "build.sh: $CXX $* -> $out" >&2
  local t0=$SECONDS
  "$CXX" "${BASE_FLAGS[@]}" "$@" "$HERE/pin_bench.cpp" -o "$out.tmp"
  mv "$out.tmp" "$out"
  echo "build.sh: built $out in $((SECONDS - t0)) s" >&2
}

if [ "$#" -eq 0 ]; then
  build_one "$HERE/build/O3-native/pin_bench" -O3 -march=native
  build_one "$HERE/build/O2/pin_bench" -O2
else
  build_one "$@"
fi
