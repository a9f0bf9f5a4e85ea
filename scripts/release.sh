#!/usr/bin/env bash
# Builds what a release ships into dist/ (or $WAKEY_DIST), for this machine's platform:
#   wakey-<version>-<target>.tar.gz    the CLI (dist profile: LTO, stripped) with the licences
#   wakey-extension-<version>.zip      the browser extension, its WebAssembly module inside
#   wakey-<version>.tgz                the npm package of the WebAssembly build (npm pack)
#   wakey-<version>-cp39-abi3-*.whl    the Python wheel (maturin, dist profile), tested first
#   SHA256SUMS
# First it checks that every version agrees (the workspace's, the crates' path
# dependencies, the extension's manifest) and that THIRD-PARTY-NOTICES.md is current.
# Needs what scripts/setup.sh installs (Node, npm's binaryen) and zip; the Python steps make
# their own virtual environments under the target dir (scripts/test-python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
target_dir=${CARGO_TARGET_DIR:-$root/target}
dist=${WAKEY_DIST:-$root/dist}
fail() { echo "release: $*" >&2; exit 1; }

# --- versions ------------------------------------------------------------------------------
version=$(awk -F'"' '/^\[workspace.package\]/ { p = 1 } p && /^version *=/ { print $2; exit }' Cargo.toml)
[ -n "$version" ] || fail "no [workspace.package] version in Cargo.toml"
# Every versioned path dependency on a workspace crate names the same version.
while IFS= read -r line; do
  v=$(sed -E 's/.*version = "([^"]+)".*/\1/' <<<"$line")
  [ "$v" = "$version" ] || fail "a path dependency says version $v, the workspace $version: $line"
done < <(grep -h -E 'path = "[^"]*(crates|\.\.)/[^"]*".*version = ' Cargo.toml crates/*/Cargo.toml)
unversioned=$(grep -h -E '\{[^}]*path = "' Cargo.toml crates/*/Cargo.toml | grep -v 'version = ' || true)
[ -z "$unversioned" ] || fail "path dependencies without a version (crates.io refuses them): $unversioned"
manifest=$(node -p 'require("./extension/manifest.json").version')
[ "$manifest" = "$version" ] || fail "extension/manifest.json says $manifest, the workspace $version"

# --- third-party notices ---------------------------------------------------------------------
if command -v cargo-about >/dev/null; then
  ./scripts/notices.sh --check || fail "THIRD-PARTY-NOTICES.md is out of date: run scripts/notices.sh"
else
  echo "release: cargo-about is not installed, so THIRD-PARTY-NOTICES.md is NOT checked against the build" >&2
fi

rm -rf "$dist"
mkdir -p "$dist"

# --- the CLI -------------------------------------------------------------------------------
host=$(rustc -vV | sed -n 's/^host: //p')
cargo build --locked --profile dist -p wakey-cli
name=wakey-$version-$host
stage=$dist/$name
mkdir -p "$stage/licenses"
cp "$target_dir/dist/wakey" README.md THIRD-PARTY-NOTICES.md "$stage/"
cp LICENSE-MIT LICENSE-APACHE crates/text/fonts/*-OFL.txt "$stage/licenses/"
"$stage/wakey" --version >/dev/null
tar -C "$dist" -czf "$dist/$name.tar.gz" "$name"
rm -rf "$stage"

# --- the WebAssembly build: npm package and extension ----------------------------------------
./scripts/build-wasm.sh
npm pack --silent --pack-destination "$dist" "$target_dir/wasm-pkg" >/dev/null
ext=$dist/wakey-extension-$version.zip
(cd extension && zip -q -r -X "$ext" . -x '.*')
zip -q -j -X "$ext" THIRD-PARTY-NOTICES.md
unzip -l "$ext" | grep -q 'pkg/wakey_wasm_bg.wasm' || fail "the extension zip has no WebAssembly module"

# --- the Python wheel ------------------------------------------------------------------------
WAKEY_PY_PROFILE=dist ./scripts/test-python.sh -q
cp "$target_dir"/wheels-test/wakey-*.whl "$dist/"

(cd "$dist" && sha256sum -- * > SHA256SUMS)
echo "release: $dist" >&2
ls -l "$dist" >&2
