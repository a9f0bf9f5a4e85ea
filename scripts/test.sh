#!/usr/bin/env bash
# The project's test command: installs what the tests need, then runs every test:
# the Rust workspace, then the Node and headless-Chromium tests in tests/browser.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo test --workspace --locked "$@"
# The FOMM detector through the CLI (an optional feature, so not in the workspace run).
cargo test --locked -p wakey-cli --features fomm --test detector
cargo test --locked -p wakey-server --features fomm --test fomm
cargo build --locked -p wakey-cli   # target/debug/wakey, used by the browser tests
./scripts/build-wasm.sh              # target/wasm-pkg and extension/pkg, for the wasm and extension tests
(cd tests/browser && npm test)
