#!/usr/bin/env bash
# Builds the page's package into player/web/pkg/: facekit.wasm (release,
# then wasm-opt -Oz from binaryen), facekit.js, facekit.d.ts, package.json.
# Prints the payload (wasm + JS, gzip -9) in bytes.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# Its own target folder: the tests run this from inside `cargo test`, whose
# own build folder must not be waited on.
target="${FACEKIT_WEB_TARGET_DIR:-${CARGO_TARGET_DIR:-$root/target}/facekit-web-wasm}"
out="$here/pkg"
cd "$root"
# Small over fast: the page's payload is the goal (issue 14: at most 100 KB
# gzipped). The workspace's own release profile stays as it is.
export CARGO_PROFILE_RELEASE_OPT_LEVEL=z CARGO_PROFILE_RELEASE_LTO=true \
    CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 CARGO_PROFILE_RELEASE_PANIC=abort \
    CARGO_PROFILE_RELEASE_DEBUG=0
cargo build --quiet --release --target wasm32-unknown-unknown -p facekit-web --target-dir "$target"
mkdir -p "$out"
wasm="$target/wasm32-unknown-unknown/release/facekit_web.wasm"
tmp="$out/.facekit.wasm.tmp"
if command -v wasm-opt >/dev/null 2>&1; then
    # The features rustc's wasm32 target enables by default.
    wasm-opt -Oz --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
        --enable-mutable-globals --enable-reference-types --enable-multivalue --strip-debug --strip-producers "$wasm" -o "$tmp"
else
    echo "warning: wasm-opt (binaryen) is missing; the wasm is not optimised" >&2
    cp "$wasm" "$tmp"
fi
mv "$tmp" "$out/facekit.wasm"
cp "$here/js/facekit.js" "$here/js/facekit.d.ts" "$out/"
cat > "$out/package.json" <<JSON
{
  "name": "facekit",
  "version": "0.1.0",
  "description": "facekit's MPEG-4 facial animation player in a web page: WebAssembly engine, WebGL2 renderer, JavaScript API.",
  "license": "MIT OR Apache-2.0",
  "type": "module",
  "main": "facekit.js",
  "types": "facekit.d.ts",
  "files": ["facekit.js", "facekit.d.ts", "facekit.wasm"]
}
JSON
gz() { gzip -9 -c "$1" | wc -c; }
w=$(gz "$out/facekit.wasm"); j=$(gz "$out/facekit.js")
echo "payload: facekit.wasm $(wc -c < "$out/facekit.wasm") B ($w B gzip -9), facekit.js $(wc -c < "$out/facekit.js") B ($j B gzip -9), total $((w + j)) B gzip -9"
