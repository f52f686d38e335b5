#!/usr/bin/env bash
# Installs every Debian package basalt needs (with --peers also LIGGGHTS and LAMMPS, for the
# peer benchmark and the export test). Idempotent: packages already present are skipped, and
# apt-get is not called at all when nothing is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libsundials-dev      # KINSOL / IDA for the column BVP
  libeigen3-dev        # linear algebra
  libgsl-dev           # nonlinear least squares, root finding
  libtomlplusplus-dev  # case files
  libcli11-dev         # command line
  libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcgal-dev libgmp-dev libmpfr-dev   # periodic Delaunay triangulation of base particles
  libxsimd-dev         # the vector kernels of the DEM contact laws
  python3 python3-matplotlib python3-numpy python3-scipy   # plots, independent BVP check
  python3-dev pybind11-dev python3-pytest   # the Python module and its tests
)

# --peers: also the peer DEM engines of the benchmarks and cross-validation tests.
if [[ ${1:-} == --peers ]]; then
  packages+=(liggghts lammps)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
