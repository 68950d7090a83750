#!/usr/bin/env bash
# Installs every Debian package pamctl needs to build, test, run the demo and the Python
# bindings. Idempotent: packages already present are not reinstalled and apt-get update runs
# only when something is missing. Run as root on Debian 12. Nothing is fetched from elsewhere.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  clang clang-format libclang-rt-14-dev
  libeigen3-dev nlohmann-json3-dev libcli11-dev
  coinor-libipopt-dev
  libfastrtps-dev libfastcdr-dev fastddsgen cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-dev python3-numpy python3-matplotlib python3-pytest python3-pybind11 pybind11-dev
  gcc-avr avr-libc simavr libsimavr-dev libelf-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
