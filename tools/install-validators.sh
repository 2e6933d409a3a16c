#!/usr/bin/env bash
# Install the real validators used by the export tests (idempotent):
#   - tovrmlx3d (Castle Game Engine, Debian package view3dscene) for VRML97 files;
#   - the Khronos glTF validator (npm package gltf-validator) into .validators/ (git-ignored);
#   - Graphviz's dot, which checks the output of linkc graph --format dot.
# Each step is skipped when the tool is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v tovrmlx3d >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    fi
    export DEBIAN_FRONTEND=noninteractive
    # Refresh the package lists only when apt does not know the package yet.
    if ! apt-cache show view3dscene >/dev/null 2>&1; then
        $SUDO apt-get update
    fi
    $SUDO apt-get install -y --no-install-recommends view3dscene
else
    echo "tovrmlx3d already installed: $(command -v tovrmlx3d)"
fi

if ! command -v dot >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    fi
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-cache show graphviz >/dev/null 2>&1; then
        $SUDO apt-get update
    fi
    $SUDO apt-get install -y --no-install-recommends graphviz
else
    echo "graphviz already installed: $(command -v dot)"
fi

if [ ! -f .validators/node_modules/gltf-validator/package.json ]; then
    mkdir -p .validators
    npm install --prefix .validators --no-audit --no-fund gltf-validator
else
    echo "gltf-validator already installed in .validators/"
fi
