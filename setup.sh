#!/usr/bin/env bash
# Set-up of a fresh machine, idempotent: system packages, the venv with pinned Python packages,
# the CMake build (controller_c, FMUs, lcm-gen bindings). A second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
log() { printf '[setup] %s\n' "$*" >&2; }

# 1. System packages (Debian): only what is missing, so a prepared machine never calls apt-get.
apt_packages=(python3-venv gcc cmake ninja-build libglib2.0-0 openjdk-17-jdk iproute2 xvfb x11-utils imagemagick
              clang libclang-rt-14-dev valgrind xdotool libtbb12)
missing=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "apt-get install ${missing[*]}"
  sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# 2. The venv with the pinned packages; re-installed only when requirements.lock or pyproject.toml change.
[ -x .venv/bin/python ] || { log "creating .venv"; python3 -m venv .venv; }
stamp=.venv/.gapfinder-installed
want=$(cat requirements.lock pyproject.toml | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  log "pip install -r requirements.lock"
  .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.lock
  .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
  echo "$want" > "$stamp"
fi
# The lcm-gen Python bindings live in the build tree; make them importable from the venv.
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$root/build/lcm/python" > "$site/gapfinder_lcm_bindings.pth"

# 3. The C build (incremental).
if [ ! -f build/CMakeCache.txt ]; then
  log "cmake configure"
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DGF_PYTHON="$root/.venv/bin/python" >/dev/null
fi
log "cmake build"
cmake --build build --parallel 2 | { grep -vE '^\[[0-9]+/[0-9]+\] ' || true; }
log "ready: .venv/bin/cosim"
