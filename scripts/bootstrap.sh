#!/usr/bin/env bash
# Set up everything the project needs on a fresh Debian machine: system packages (compilers,
# gdb, cross toolchains for the test fixtures) and a virtual environment in .venv with the
# project installed in editable mode. Safe to run again: it installs only what is missing.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

# System packages. "with_tests" adds what the test suite needs beyond running the app.
# The Qt libraries PySide6's wheels expect from the system (OpenGL, fonts, the xcb platform).
apt_packages=(cmake gcc g++ make python3-venv
              libgl1 libegl1 libfontconfig1 libxkbcommon0 libxkbcommon-x11-0 libdbus-1-3
              libxcb-cursor0 libxcb-icccm4 libxcb-keysyms1 libxcb-shape0 libxcb-xinerama0
              libxcb-randr0 libxcb-render-util0 libxcb-image0)
if [[ "${1:-}" == "--with-tests" ]]; then
    apt_packages+=(gdb gdbserver gdb-multiarch gcc-arm-none-eabi libnewlib-arm-none-eabi
                   gcc-sh4-linux-gnu binutils-sh-elf libcmocka-dev
                   qemu-system-arm clang lld g++-sh4-linux-gnu xvfb)
fi

missing=()
for pkg in "${apt_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
        || missing+=("$pkg")
done
if ((${#missing[@]})); then
    sudo_cmd=()
    [[ "$(id -u)" != 0 ]] && sudo_cmd=(sudo)
    echo "bootstrap: installing system packages: ${missing[*]}"
    "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi

python="${PYTHON:-python3}"
if [[ ! -x .venv/bin/python ]]; then
    echo "bootstrap: creating .venv"
    "$python" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
extras=""
# The tests also start a Dask cluster on loopback (the tuner's optional `cluster` extra).
[[ "${1:-}" == "--with-tests" ]] && extras="[test,cluster]"
echo "bootstrap: installing the workbench (builds the bundled firmware)"
.venv/bin/python -m pip install -q -e ".${extras}"
