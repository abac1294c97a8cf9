#!/usr/bin/env bash
# Installs the Debian 12 packages spam needs to build, test and post-process.
# Idempotent: apt-get runs only when a package is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev        # Eigen 3.4: small fixed-size vectors and tensors
  libvtk9-dev          # VTK 9.1: XML .vtp/.vti/.pvd writers and readers
  libcgal-dev          # CGAL 5.5: geometry analysis (alpha shapes, Delaunay)
  libtomlplusplus-dev  # toml++ 3.3: case files
  libboost-test-dev    # Boost.Test 1.74: test suites
  libcli11-dev         # CLI11: command line
  libfmt-dev           # fmt: formatting
  libbenchmark-dev     # Google Benchmark: benchmarks/
  libopenmpi-dev openmpi-bin   # Open MPI 4.1: spam-run under mpirun (a decomposed domain)
  python3-numpy python3-matplotlib python3-vtk9   # postproc/ scripts
  xvfb                 # xvfb-run: headless X for ParaView's pvpython (postproc/render_collapse.py)
  # python3-paraview (pvpython) is not listed: it conflicts with python3-vtk9, which libvtk9-dev
  # needs, so apt would refuse both or remove the VTK build files; scripts/install-paraview.sh
  # unpacks it beside the system instead, at the end of this script, so that the render tests run
  # wherever the suite does.
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

"$(dirname "${BASH_SOURCE[0]}")/install-paraview.sh"
