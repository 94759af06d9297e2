#!/usr/bin/env bash
# Rebuild src/semgest/render/vendor/three-viewer.min.js: three.js from the npm registry
# (core, GLTFLoader, OrbitControls, BVHLoader) bundled by esbuild into one minified classic
# script that defines the global `SemgestThree`. viewer.html inlines it, so the page works
# offline from file://.
#
#   tools/build_viewer_bundle.sh [THREE_VERSION]     (default: the version pinned below)
#
# Needs node and npm; works in a scratch folder under /tmp and copies back the bundle and
# three.js's LICENSE.
set -euo pipefail

THREE_VERSION="${1:-0.188.0}"
ESBUILD_VERSION="0.28.2"
repo="$(cd "$(dirname "$0")/.." && pwd)"
vendor="$repo/src/semgest/render/vendor"
work="$(mktemp -d /tmp/semgest-three-XXXXXX)"
trap 'rm -rf "$work"' EXIT

cd "$work"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION"

# Only what the viewer and its tests use: esbuild drops the rest of three.js.
cat > entry.js <<'JS'
export {
  AnimationMixer, Box3, Color, DirectionalLight, Fog, GridHelper, HemisphereLight, Mesh,
  LoopOnce, MeshStandardMaterial, PCFShadowMap, PerspectiveCamera, PlaneGeometry,
  REVISION, Scene, Vector3, WebGLRenderer,
} from "three";
export { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
export { BVHLoader } from "three/examples/jsm/loaders/BVHLoader.js";
export { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
JS

out="three-viewer.min.js"
revision="${THREE_VERSION#0.}"
revision="${revision%%.*}"  # three@0.188.0 is r188
banner="/* three.js r$revision (npm three@$THREE_VERSION), MIT License, see LICENSE-three.txt; bundled by tools/build_viewer_bundle.sh (esbuild $ESBUILD_VERSION) */"
npx esbuild entry.js --bundle --minify --format=iife --global-name=SemgestThree \
  --target=es2020 --legal-comments=none --banner:js="$banner" --outfile="$out" --log-level=warning

mkdir -p "$vendor"
cp "$out" "$vendor/$out"
cp node_modules/three/LICENSE "$vendor/LICENSE-three.txt"
cat > "$vendor/README.md" <<MD
# Vendored three.js

\`three-viewer.min.js\` is three.js r$revision (npm \`three@$THREE_VERSION\`, MIT licence, see
\`LICENSE-three.txt\`): the core plus \`GLTFLoader\`, \`BVHLoader\` and \`OrbitControls\`, bundled
and minified by esbuild $ESBUILD_VERSION into one classic script that defines the global
\`SemgestThree\`. \`semgest.render.viewer\` inlines it into every \`viewer.html\`, so the page
works offline from \`file://\`. Rebuild (or move to another three.js version) with
\`tools/build_viewer_bundle.sh [VERSION]\`.
MD
echo "wrote $vendor/$out ($(wc -c < "$vendor/$out") bytes), three@$THREE_VERSION"
