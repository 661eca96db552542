#!/usr/bin/env bash
# Installs every Debian package lyapac needs to build, test and report. Idempotent: packages
# already present are skipped, so a second run touches nothing. Needs root (or sudo).
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config git ca-certificates
  libeigen3-dev                 # linear algebra, fixed-size kinematics
  coinor-libipopt-dev           # ground-truth NLP solver (with MUMPS)
  libnlopt-cxx-dev libnlopt-dev # cross-check optimiser, falsification search
  libsundials-dev               # CVODE, continuous-time plant
  libceres-dev                  # nonlinear least-squares cross-check
  liborocos-kdl-dev             # independent kinematics reference
  libyaml-cpp-dev               # scenario files
  libcli11-dev                  # command line
  nlohmann-json3-dev            # JSON reports
  libgtest-dev libgmock-dev googletest  # unit tests
  libbenchmark-dev              # microbenchmarks
  gnuplot-nox fonts-dejavu-core # plots
  chromium                      # headless check of the HTML report
  clang libclang-rt-14-dev      # libFuzzer targets (RTDE, URScript parsers)
  universal-ctags jq            # function-length check (conventions), reference-output comparison
  libmpfi-dev                   # interval arithmetic: the certificate's independent re-check
  python3-dev python3-numpy pybind11-dev python3-pybind11  # the Python module (/usr/bin/python3)
  python3-pytest python3-matplotlib python3-nbconvert jupyter-nbconvert python3-ipykernel  # its tests, the notebook
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
