#!/usr/bin/env bash
# Installs every Debian 12 package wardfleet builds, tests and runs with, skipping those present.
# Non-interactive (CI runs it as root with no standard input). Re-running it is cheap.
#   scripts/install-deps.sh          install what is missing
#   scripts/install-deps.sh --list   print the list (scripts/check-deps.sh reads it)
# Adding a dependency: DEVELOPERS.md, "Adding a dependency".
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libeigen3-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  liboctomap-dev
  cyclonedds-dev cyclonedds-tools
  libyaml-cpp-dev libspdlog-dev libcli11-dev nlohmann-json3-dev
  libcairo2-dev
  libsqlite3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # Ipopt's pkg-config file asks the linker for -llapack and -lblas; the -dev packages that hold
  # those names are neither its dependencies nor installed with --no-install-recommends.
  coinor-libipopt-dev liblapack-dev libblas-dev
  # make package (CPack's DEB generator computes the runtime dependencies with dpkg-shlibdeps)
  dpkg-dev file
)

if [ "${1:-}" = --list ]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
