#!/usr/bin/env bash
# Installs what trj needs on Debian 12, skipping what is already there.
# Idempotent; needs root (or sudo) only when something is missing.
# Usage: scripts/setup.sh [more Debian packages]  (scripts/bench.sh adds the peers' python3-torch)
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev libopenblas0-openmp
  libeigen3-dev libcli11-dev nlohmann-json3-dev libtinyobjloader-dev libspdlog-dev
  libspectra-dev libzip-dev libstb-dev libassimp-dev
  libgtest-dev libbenchmark-dev libtinygltf-dev libgloo-dev
  "$@"
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Debian's libtorch links the reference BLAS; OpenBLAS takes over libblas.so.3
# through the alternatives system (about 14x faster matmuls, docs/method.md section 8).
blas=$(update-alternatives --query libblas.so.3-x86_64-linux-gnu 2>/dev/null | awk '/^Value:/ {print $2}')
case "$blas" in
  *openblas*) ;;
  *) echo "setup: warning: libblas.so.3 is '$blas', not OpenBLAS; trj will be slow" >&2 ;;
esac
