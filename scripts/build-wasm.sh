#!/usr/bin/env bash
# Builds the WebAssembly package (crates/wasm) and copies it into the extension.
# Idempotent: installs the wasm32 target only when missing; the glue generator is
# tools/bindgen, built with the workspace.
#   out:  $WAKEY_WASM_PKG (default <target dir>/wasm-pkg): web/ (ES module, --target web),
#         node/ (CommonJS, --target nodejs), each with wakey_wasm.js, .d.ts and _bg.wasm
#         and the npm package around them: package.json (from crates/wasm/npm, with the
#         workspace version), README.md, licenses/, THIRD-PARTY-NOTICES.md
#   also: extension/pkg/ (gitignored), what the extension loads
# Honours CARGO_TARGET_DIR. WAKEY_WASM_NO_OPT=1 skips wasm-opt (faster, bigger).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
target_dir=${CARGO_TARGET_DIR:-$root/target}
pkg=${WAKEY_WASM_PKG:-$target_dir/wasm-pkg}

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi

# The JS glue comes from tools/bindgen (wakey-bindgen), the wasm-bindgen-cli-support library
# at exactly the wasm-bindgen version in Cargo.lock, built with the workspace: no
# `cargo install wasm-bindgen-cli` (which compiled for 12 minutes on a fresh machine).
cargo build --locked --workspace --exclude wakey-python --bin wakey-bindgen
bindgen="$target_dir/debug/wakey-bindgen"

# No debug info in the shipped module, whatever the release profile says.
CARGO_PROFILE_RELEASE_DEBUG=0 cargo build --locked --release -p wakey-wasm --target wasm32-unknown-unknown
wasm="$target_dir/wasm32-unknown-unknown/release/wakey_wasm.wasm"

rm -rf "$pkg.tmp"
mkdir -p "$pkg.tmp"
"$bindgen" --target web --out-dir "$pkg.tmp/web" "$wasm"
"$bindgen" --target nodejs --out-dir "$pkg.tmp/node" "$wasm"

opt="$root/tests/browser/node_modules/.bin/wasm-opt"
if [ "${WAKEY_WASM_NO_OPT:-0}" != 1 ]; then
  if [ -x "$opt" ]; then
    # -O3 rather than -Oz: the goal is speed; the size cost is small. The features are
    # those rustc enables for wasm32 by default.
    optimise() {
      "$opt" -O3 --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
        --enable-mutable-globals --enable-reference-types --enable-multivalue "$1" -o "$1.opt"
      mv "$1.opt" "$1"
    }
    web="$pkg.tmp/web/wakey_wasm_bg.wasm"
    node="$pkg.tmp/node/wakey_wasm_bg.wasm"
    # wasm-bindgen writes the same module for both targets (only the JS glue differs), so it
    # is optimised once, which halves the slowest step here.
    if cmp -s "$web" "$node"; then
      optimise "$web"
      cp "$web" "$node"
    else
      optimise "$web"
      optimise "$node"
    fi
  else
    echo "build-wasm: $opt missing (run scripts/setup.sh); the module is not shrunk" >&2
  fi
fi

# The npm package (`npm install <dir>`, `npm pack <dir>`): one package with both builds.
# Each folder says its module system, so Node and bundlers read web/ as ES modules and
# node/ as CommonJS.
version=$(awk -F'"' '/^\[workspace.package\]/ { p = 1 } p && /^version *=/ { print $2; exit }' Cargo.toml)
node -e '
  const fs = require("fs");
  const p = JSON.parse(fs.readFileSync(process.argv[1], "utf8"));
  p.version = process.argv[2];
  fs.writeFileSync(process.argv[3], JSON.stringify(p, null, 2) + "\n");
' crates/wasm/npm/package.json "$version" "$pkg.tmp/package.json"
echo '{ "type": "module" }' > "$pkg.tmp/web/package.json"
echo '{ "type": "commonjs" }' > "$pkg.tmp/node/package.json"
cp crates/wasm/npm/README.md THIRD-PARTY-NOTICES.md "$pkg.tmp/"
mkdir -p "$pkg.tmp/licenses"
cp LICENSE-MIT LICENSE-APACHE crates/text/fonts/*-OFL.txt "$pkg.tmp/licenses/"

rm -rf "$pkg"
mv "$pkg.tmp" "$pkg"

# The extension loads the web build from extension/pkg (gitignored).
rm -rf extension/pkg
mkdir -p extension/pkg
cp "$pkg/web/wakey_wasm.js" "$pkg/web/wakey_wasm_bg.wasm" "$pkg/web/wakey_wasm.d.ts" extension/pkg/
echo "build-wasm: $pkg (npm package wakey $version, $(du -k "$pkg/web/wakey_wasm_bg.wasm" | cut -f1) KB module), extension/pkg" >&2
