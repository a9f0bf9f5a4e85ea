#!/usr/bin/env bash
# The project's test command: installs what the tests need, then runs every test: the
# formatting check, clippy (in the same build), the Rust workspace (and its FOMM tests), the
# Python module (a wheel in a fresh venv), the Node, Chromium and Firefox tests in
# tests/browser (web app, wasm, npm package, extension zips, playback), and the Lottie players
# in tests/players.
# On this project's 2-core machine: a fresh clone with the target dir of an older build copied
# in (so most dependencies were built, but the `scale` feature's 117 crates and every
# workspace crate were compiled) took 18 min 59 s through .ci/run (2026-12-23, load 2-4); on
# main the same evening, recompiling every workspace crate through clippy-driver at load 7-8,
# 22 min 40 s. A fresh machine took 48 min on 2026-12-22 at load 5-7
# with three other builds running, 12.5 of them compiling wasm-bindgen-cli, which
# tools/bindgen has replaced since; not timed again on a quiet fresh machine since.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh --toolchain
# Formatting first (rustfmt.toml): a second, and no build.
cargo fmt --all --check
# The Debian, PyPI and npm packages install in the background while cargo compiles the tests
# (neither needs the other); their log is printed when they are waited for, below.
mkdir -p "${CARGO_TARGET_DIR:-target}"
setup_log="${CARGO_TARGET_DIR:-target}/setup.log"
./scripts/setup.sh --packages >"$setup_log" 2>&1 &
setup_pid=$!
trap 'kill "$setup_pid" 2>/dev/null || true' EXIT
# One full run gains nothing from incremental caches, and they cost gigabytes of disk.
export CARGO_INCREMENTAL=${CARGO_INCREMENTAL:-0}
# Clippy without a second build: the workspace's own crates are compiled by clippy-driver,
# as `cargo clippy` runs them but with code generation, so every build below (the tests,
# the FOMM run, the Python wheel, the wasm module) also lints them with [workspace.lints] of
# Cargo.toml, and any warning fails the run. Dependencies are compiled by plain rustc as
# always. CLIPPY_ARGS is clippy-driver's own argument list (`-D warnings`, split on its
# separator). WAKEY_NO_CLIPPY=1 builds with rustc alone.
if [ -z "${WAKEY_NO_CLIPPY:-}" ]; then
  export RUSTC_WORKSPACE_WRAPPER=${RUSTC_WORKSPACE_WRAPPER:-$(rustup which clippy-driver 2>/dev/null || command -v clippy-driver)}
  export CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
fi
# crates/python is built by maturin below: PyO3 cannot link a test binary without libpython.
# Compiled first, while the packages install; then run, once the services are up.
cargo test --workspace --exclude wakey-python --locked --no-run "$@"
if ! wait "$setup_pid"; then
  cat "$setup_log"
  echo "test: scripts/setup.sh --packages failed (its log is above)" >&2
  exit 1
fi
cat "$setup_log"
# A throw-away PostgreSQL and an S3-compatible server on loopback for the server's scale-out
# tests (crates/server/tests/scale.rs, docs/scale.md): they read WAKEY_TEST_DATABASE_URL and
# WAKEY_TEST_STORAGE_URL, so here they never skip. Stopped and deleted when this script ends.
# Starting both took 28 s on 2026-12-22 (load 3-10); setup.sh's first moto install, 1-3 min.
services_env=$(./scripts/services.sh start)   # an assignment, so that a failure stops this script
eval "$services_env"
trap './scripts/services.sh stop' EXIT
cargo test --workspace --exclude wakey-python --locked "$@"
# The API tests once more, on PostgreSQL and S3: a fresh database and key prefix per test
# (crates/server/tests/common). The binary is the one built above.
WAKEY_TEST_SHARED=1 cargo test --workspace --exclude wakey-python --locked "$@" --test api
# The optional FOMM detector in the CLI and the server. The same workspace-wide feature set
# plus fomm, so little is rebuilt; it also leaves target/debug/wakey (used by the browser
# tests) built with every feature.
cargo test --workspace --exclude wakey-python --locked --features wakey-cli/fomm,wakey-server/fomm --test detector --test fomm
# The Python module: a wheel built with maturin, installed into a fresh venv, its pytest tests
# (which compare it with the CLI built above, byte for byte).
./scripts/test-python.sh -q
./scripts/build-wasm.sh              # target/wasm-pkg and extension/pkg, for the wasm and extension tests
./scripts/build-extension.sh         # dist/wakey-extension-{chromium,firefox}.zip
(cd tests/browser && npm test)
# Lottie/.tgs in rlottie, ThorVG, lottie-web, Skottie; and the sticker presets' outputs, which
# the workspace run above left in target/stickers/ (see docs/formats.md), read back again. The
# player fixtures example and the CLI were built by the cargo test runs above (cargo test builds
# examples); building them again with `-p` would resolve other features and rebuild every dependency.
tests/players/.venv/bin/python -m pytest tests/players -q -rs
# Disk is a CI limit too: report what the run left in the target dir.
du -sh "${CARGO_TARGET_DIR:-target}" 2>/dev/null || true
