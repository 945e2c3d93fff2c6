#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build, test and plot apfsim:
# Debian packages (compilers, CMake, Ninja, Open MPI, SUNDIALS, libconfig, parallel HDF5,
# Qhull, LAPACK; MPICH and its parallel HDF5 beside Open MPI for the mpich preset; clang for
# the fuzzer, LAMMPS for the side-by-side benchmark), and into
# the project-local venv .venv/ the Python packages of scripts/requirements.txt (runtime:
# plotting) and scripts/requirements-test.txt (tests, references), and the plotting
# package itself (scripts/apfsim_plot, editable: `.venv/bin/python -m apfsim_plot ...`) and the
# Python package apfsim (python/apfsim, editable; mpi4py's wheel loads the system's MPI
# library at import).
# scripts/requirements-dev.txt (developer tools) is not installed here.
# Idempotent and quiet when everything is already there.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

apt_packages=(build-essential cmake ninja-build pkg-config
              libopenmpi-dev openmpi-bin libsundials-dev libconfig-dev
              libhdf5-openmpi-dev hdf5-tools zlib1g-dev libqhull-dev liblapack-dev liblapacke-dev
              mpich libmpich-dev libhdf5-mpich-dev
              clang-14 libclang-rt-14-dev lammps
              python3 python3-venv)

missing=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing Debian packages: ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi

venv="$root/.venv"
reqs=("$root/scripts/requirements.txt" "$root/scripts/requirements-test.txt")
projects=("$root/scripts/pyproject.toml" "$root/python/pyproject.toml")
stamp="$venv/.requirements.stamp"
if [ ! -x "$venv/bin/python" ]; then
  echo "bootstrap: creating Python venv in $venv"
  python3 -m venv "$venv"
fi
# The stamp is the requirement files and the packages' pyproject.toml as installed: any
# change to one of them installs again.
if [ ! -f "$stamp" ] || ! cat "${reqs[@]}" "${projects[@]}" | cmp -s - "$stamp"; then
  echo "bootstrap: installing Python packages from scripts/requirements.txt and" \
       "scripts/requirements-test.txt, scripts/apfsim_plot and python/apfsim"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "${reqs[0]}" -r "${reqs[1]}"
  # Editable: the venv imports apfsim_plot from this tree. The venv's own setuptools
  # builds it when it has one recent enough (no download); else pip fetches one.
  "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps \
      --no-build-isolation -e "$root/scripts" 2>/dev/null ||
    "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps -e "$root/scripts"
  # the Python package apfsim (python/apfsim, over libapfsim and mpi4py), editable too
  "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps \
      --no-build-isolation -e "$root/python" 2>/dev/null ||
    "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps -e "$root/python"
  cat "${reqs[@]}" "${projects[@]}" > "$stamp"
fi
