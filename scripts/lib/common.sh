# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Shared by scripts/demo, scripts/test and scripts/bench: install what is
# missing, configure and build. Source it; it does nothing by itself.

MCW_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

# Debian 12 packages the build and the tests need.
MCW_PACKAGES=(
  build-essential cmake pkg-config
  libtbb-dev libeigen3-dev libhwy-dev libceres-dev
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers
  libgtest-dev libbenchmark-dev libcli11-dev libzstd-dev
  libtinygltf-dev nlohmann-json3-dev libstb-dev
  libtomlplusplus-dev prometheus-cpp-dev libsystemd-dev curl
  libdraco-dev libmeshoptimizer-dev libxxhash-dev
  slurm-wlm munge python3 python3-yaml
  pybind11-dev python3-dev python3-numpy
  systemd groff-base man-db mandoc strace file clang-format
)

mcw_log() { printf '== %s\n' "$*" >&2; }

# Installs the packages that are missing; no apt call when all are present.
mcw_install_deps() {
  local missing=() p
  for p in "${MCW_PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    mcw_log "all ${#MCW_PACKAGES[@]} packages present"
    return 0
  fi
  mcw_log "installing: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "need root (or sudo) to install: ${missing[*]}" >&2; return 1; }
    sudo=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -q || return 1
  "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" || return 1
}

mcw_jobs() { nproc 2>/dev/null || echo 2; }

# The one Release configuration of build/, shared by scripts/demo, scripts/test
# and scripts/bench: the same flags, so running one after another rebuilds
# nothing.
MCW_RELEASE_FLAGS=(-DCMAKE_BUILD_TYPE=Release -DMCW_WERROR=ON)

# mcw_build BUILD_DIR [cmake args...]: configure and build, showing CMake's
# progress lines. The configure output goes to BUILD_DIR.configure.log; the
# lines that say what is left out of this build are shown.
mcw_build() {
  local dir=$1
  shift
  mcw_log "configuring $dir/ (log: $dir.configure.log)"
  cmake -S "$MCW_ROOT" -B "$dir" "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log" >&2
    return 1
  }
  grep -E '^-- (bench|mcw):' "$dir.configure.log" >&2 || true
  mcw_log "building $dir/ with $(mcw_jobs) jobs"
  cmake --build "$dir" -j "$(mcw_jobs)" || return 1
}

# mcw_build_release: build/ as scripts/demo and scripts/test use it.
mcw_build_release() { mcw_build build "${MCW_RELEASE_FLAGS[@]}"; }
