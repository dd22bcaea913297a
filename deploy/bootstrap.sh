#!/usr/bin/env bash
# Installs the Debian 12 packages deformd needs to build, test and run. Idempotent: it asks apt
# only for what is missing, and runs 'apt-get update' only then. Quick when everything is there.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libfastrtps-dev fastddsgen fastdds-tools libfcl-dev liboctomap-dev octomap-tools
  libgtest-dev libbenchmark-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  libnanoflann-dev libassimp-dev libcairo2-dev
  libompl-dev libboost-filesystem-dev libboost-system-dev libboost-serialization-dev
  cyclonedds-dev clang libclang-rt-14-dev clang-format-14 openssl
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "bootstrap: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "bootstrap: installing ${#missing[@]} missing packages: ${missing[*]}"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "bootstrap: done"
