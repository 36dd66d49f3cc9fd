#!/usr/bin/env bash
# Installs the Debian 12 packages plasmaflow needs. Idempotent: prints nothing when all are there.
# `scripts/setup.sh bench` also installs what the benchmarks' reference columns use (scipy, numpy,
# scikit-image, VTK, ParaView, Xvfb); `scripts/setup.sh mpi` what the MPI flavour needs.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache
  libtbb-dev nlohmann-json3-dev libhdf5-dev libfftw3-dev
  ocl-icd-opencl-dev opencl-headers pocl-opencl-icd libvkfft-dev clinfo
  libcgal-dev libgmp-dev libmpfr-dev
  libgtest-dev libbenchmark-dev
  libpng-dev libssl-dev
  libosmesa6-dev libegl-dev python3-glad
  pybind11-dev python3-dev python3-numpy python3-pytest
  clang libclang-rt-14-dev
  libglfw3-dev libimgui-dev xvfb xauth xdotool
)
if [ "${1:-}" = "mpi" ]; then  # the MPI flavour (scripts/build.sh mpi)
  packages+=(libopenmpi-dev openmpi-bin libfftw3-mpi-dev libhdf5-openmpi-dev)
fi
if [ "${1:-}" = "bench" ]; then
  packages+=(python3-scipy python3-numpy python3-skimage python3-vtk9 paraview python3-paraview)
fi

missing=()
for p in "${packages[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "setup: installing ${missing[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
  -o DPkg::Lock::Timeout=600 "${missing[@]}" >/dev/null
