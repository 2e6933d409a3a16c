#!/usr/bin/env bash
# Install the real validators used by the export tests (idempotent):
#   - tovrmlx3d (Castle Game Engine, Debian package view3dscene) for VRML97 files;
#   - the Khronos glTF validator (npm package gltf-validator) into .validators/ (git-ignored);
#   - Graphviz's dot, which checks the output of linkc graph --format dot;
#   - urdfdom's check_urdf (liburdfdom-tools) for URDF and Gazebo's SDFormat checker
#     (ign sdf -k: ignition-tools with libsdformat-dev, which provides its sdf command).
#   - Debian's chromium, the real browser the viewer-page tests drive through Playwright
#     (the Python package playwright comes with the dev extra: make install).
# Each step is skipped when the tool is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

# apt_install COMMAND PACKAGE: install PACKAGE with apt-get unless COMMAND is on the PATH
apt_install() {
    if command -v "$1" >/dev/null 2>&1; then
        echo "$1 already installed: $(command -v "$1")"
        return
    fi
    local sudo=""
    if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then
        sudo="sudo"
    fi
    export DEBIAN_FRONTEND=noninteractive
    # Refresh the package lists only when apt does not know the package yet.
    if ! apt-cache show "$2" >/dev/null 2>&1; then
        $sudo apt-get update
    fi
    $sudo apt-get install -y --no-install-recommends "$2"
}

apt_install tovrmlx3d view3dscene
apt_install dot graphviz
apt_install check_urdf liburdfdom-tools
if ! ign sdf --help >/dev/null 2>&1 && ! gz sdf --help >/dev/null 2>&1; then
    apt_install ign ignition-tools
    sudo_cmd=""
    if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then sudo_cmd="sudo"; fi
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y --no-install-recommends \
        libsdformat-dev
else
    echo "ign sdf already installed"
fi
apt_install chromium chromium

if [ ! -f .validators/node_modules/gltf-validator/package.json ]; then
    mkdir -p .validators
    npm install --prefix .validators --no-audit --no-fund gltf-validator
else
    echo "gltf-validator already installed in .validators/"
fi
