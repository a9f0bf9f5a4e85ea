#!/usr/bin/env bash
# The project's test command: installs what the tests need, then runs every test:
# the Rust workspace, then the Node and headless-Chromium tests in tests/browser.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo test --workspace --locked "$@"
cargo build --locked -p wakey-cli   # target/debug/wakey, used by the browser tests
./scripts/build-wasm.sh              # target/wasm-pkg and extension/pkg, for the wasm and extension tests
(cd tests/browser && npm test)
