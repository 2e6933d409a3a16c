#!/usr/bin/env bash
# Rebuild linkc/export/vendor/three-viewer.min.js: three.js with its GLTFLoader and
# OrbitControls, bundled and minified into one IIFE (global `LinkcThree`) by esbuild.
# Both come from the npm registry into .vendor-build/ (git-ignored); only the built file and
# the licence text are committed. Run from anywhere: bash tools/vendor-three.sh
set -euo pipefail
cd "$(dirname "$0")/.."

THREE_VERSION=0.170.0
ESBUILD_VERSION=0.24.2
BUILD=.vendor-build
OUT=linkc/export/vendor

mkdir -p "$BUILD" "$OUT"
# esbuild first: npm install prunes packages it did not install itself (three)
if [ ! -x "$BUILD/node_modules/.bin/esbuild" ]; then
    npm install --prefix "$BUILD" --no-audit --no-fund --no-save "esbuild@$ESBUILD_VERSION"
fi

if [ ! -f "$BUILD/node_modules/three/package.json" ] \
        || ! grep -q "\"version\": \"$THREE_VERSION\"" "$BUILD/node_modules/three/package.json"; then
    rm -rf "$BUILD/node_modules/three" "$BUILD"/three-*.tgz
    (cd "$BUILD" && npm pack --silent "three@$THREE_VERSION" >/dev/null)
    mkdir -p "$BUILD/node_modules/three"
    tar -xzf "$BUILD/three-$THREE_VERSION.tgz" -C "$BUILD/node_modules/three" --strip-components=1
fi
# only what linkc's page uses (esbuild drops the rest of three.js)
cat > "$BUILD/entry.js" <<'JS'
export {
  AmbientLight, Box3, BufferGeometry, Color, DirectionalLight, DoubleSide, Float32BufferAttribute,
  GridHelper, Group, HemisphereLight, Line, LineBasicMaterial, LineSegments, Matrix4, Mesh,
  MeshStandardMaterial, PerspectiveCamera, Raycaster, Scene, Sphere, SRGBColorSpace, Vector2,
  Vector3, WebGLRenderer, ACESFilmicToneMapping, NoToneMapping,
} from 'three';
export { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
JS

"$BUILD/node_modules/.bin/esbuild" "$BUILD/entry.js" --bundle --minify --format=iife \
    --global-name=LinkcThree --legal-comments=none --target=es2020 \
    --outfile="$BUILD/three-viewer.min.js" --log-level=warning

LICENSE_FILE="$BUILD/node_modules/three/LICENSE"
{
    echo "/* three.js ${THREE_VERSION} with GLTFLoader and OrbitControls (https://threejs.org),"
    echo "   bundled by tools/vendor-three.sh (esbuild $ESBUILD_VERSION). Licence:"
    echo
    sed 's/\*\//* \//g' "$LICENSE_FILE"
    echo "*/"
    cat "$BUILD/three-viewer.min.js"
} > "$OUT/three-viewer.min.js"
cp "$LICENSE_FILE" "$OUT/three.LICENSE"
echo "wrote $OUT/three-viewer.min.js ($(wc -c < "$OUT/three-viewer.min.js") bytes)"
