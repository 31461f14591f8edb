#!/usr/bin/env bash
# Builds the page's package into player/web/pkg/: facekit.wasm (the core
# player), facekit-demo.wasm and facekit-vrml.wasm (face modules loaded only
# when needed), facekit-gpu.wasm (the GPU path's morph targets, loaded with
# gpu.js only when a page draws with it), each release then wasm-opt -Oz
# from binaryen; the JS modules, facekit.d.ts, package.json. Prints the
# payload (gzip -9) in bytes, and fails when the core payload is over
# FACEKIT_WEB_MAX_CORE bytes (default 100000: issue 14's 100 KB).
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
    CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 CARGO_PROFILE_RELEASE_DEBUG=0
# The standard library rebuilt for size (-Z build-std on stable through
# RUSTC_BOOTSTRAP, as scripts/fuzz does; it needs the rust-src component,
# which scripts/install-test-deps adds): `optimize_for_size` picks std's
# small float formatting, and panics abort at once without formatting a
# message. It cut the core wasm by a fifth (110.5 KB to 88 KB gzipped).
# Without rust-src the stable std is used, with panic = "abort".
build_std=()
if [ -d "$(rustc --print sysroot)/lib/rustlib/src/rust/library/std" ] && [ "${FACEKIT_WEB_BUILD_STD:-1}" != 0 ]; then
    export RUSTC_BOOTSTRAP=1 RUSTFLAGS="${RUSTFLAGS:-} -Zunstable-options -Cpanic=immediate-abort"
    build_std=(-Z build-std=std,panic_abort -Z build-std-features=optimize_for_size)
else
    echo "warning: no rust-src component; the wasm is built with the stable std (larger)" >&2
    export CARGO_PROFILE_RELEASE_PANIC=abort
fi
mkdir -p "$out"
# Four modules of one crate: the core player (no default features: no VRML
# parser, no demo face builder, no morph targets) and the modules the page
# loads only when it needs them. Each is optimised with wasm-opt -Oz from
# binaryen.
build() { # features output-name
    cargo build --quiet --release --target wasm32-unknown-unknown -p facekit-web \
        --no-default-features ${1:+--features "$1"} --target-dir "$target" "${build_std[@]}"
    local wasm="$target/wasm32-unknown-unknown/release/facekit_web.wasm" tmp="$out/.$2.tmp"
    if command -v wasm-opt >/dev/null 2>&1; then
        # The features rustc's wasm32 target enables by default. -Oz twice,
        # then its passes until nothing shrinks: 0.7 KB less gzipped core.
        wasm-opt -Oz -Oz --converge --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
            --enable-mutable-globals --enable-reference-types --enable-multivalue --strip-debug --strip-producers "$wasm" -o "$tmp"
    else
        echo "warning: wasm-opt (binaryen) is missing; the wasm is not optimised" >&2
        cp "$wasm" "$tmp"
    fi
    mv "$tmp" "$out/$2"
}
build "" facekit.wasm
build demo-module facekit-demo.wasm
build vrml-module facekit-vrml.wasm
build gpu-module facekit-gpu.wasm
build fap-module facekit-fap.wasm
# The JS modules without their whole-line comments and indentation (the
# sources in js/ keep them): a fifth less over the wire, no tool needed.
# Then, where Debian's esbuild is installed (scripts/install-test-deps
# installs it), minified (names, whitespace, syntax; the shaders' text is
# left as it is): 1.1 KB less of the gzipped core.
minify=(cat)
if command -v esbuild >/dev/null 2>&1; then
    minify=(esbuild --minify --format=esm --target=es2020 --log-level=warning)
else
    echo "warning: esbuild is missing; the JS modules are not minified" >&2
fi
for f in "$here"/js/*.js; do
    awk '{ t = $0; sub(/^[ \t]+/, "", t) }
         block { if (index(t, "*/")) block = 0; next }
         substr(t, 1, 2) == "/*" { if (!index(t, "*/")) block = 1; next }
         substr(t, 1, 2) == "//" || t == "" { next }
         { print t }' "$f" | "${minify[@]}" > "$out/.$(basename "$f").tmp"
    mv "$out/.$(basename "$f").tmp" "$out/$(basename "$f")"
done
cp "$here"/js/*.d.ts "$out/"
cat > "$out/package.json" <<JSON
{
  "name": "facekit",
  "version": "0.1.0",
  "description": "facekit's MPEG-4 facial animation player in a web page: WebAssembly engine, WebGL2 renderer, JavaScript API.",
  "license": "MIT OR Apache-2.0",
  "type": "module",
  "main": "facekit.js",
  "types": "facekit.d.ts",
  "files": ["*.js", "*.d.ts", "*.wasm"]
}
JSON
gz() { gzip -9 -c "$1" | wc -c; }
# The core payload: what every page loads, the core wasm and the JS modules
# but those facekit.js imports only when a face or a path needs them (glb.js,
# opus.js, gpu.js); the lazy ones are counted apart.
core=0; list=""; lazy=""
for f in facekit.wasm "$out"/*.js; do
    f="$(basename "$f")"; n=$(gz "$out/$f")
    case "$f" in
        glb.js) lazy="$lazy $f $n (a GLB face),";;
        opus.js) lazy="$lazy $f $n (an Opus stream),";;
        gpu.js) lazy="$lazy $f $n (the GPU path),";;
        *) core=$((core + n)); list="$list $f $n,";;
    esac
done
demo=$(gz "$out/facekit-demo.wasm"); vrml=$(gz "$out/facekit-vrml.wasm"); gpu=$(gz "$out/facekit-gpu.wasm"); fap=$(gz "$out/facekit-fap.wasm")
echo "payload (gzip -9 B): core$list total $core; lazy:$lazy facekit-demo.wasm $demo (the demo face), facekit-vrml.wasm $vrml (a .wrl face), facekit-gpu.wasm $gpu (the GPU path), facekit-fap.wasm $fap (a .fap text stream)"
max="${FACEKIT_WEB_MAX_CORE:-100000}"
if [ "$core" -gt "$max" ]; then
    echo "error: the core payload is $core B gzipped, over the $max B budget (issue 14: 100 KB)" >&2
    exit 1
fi
