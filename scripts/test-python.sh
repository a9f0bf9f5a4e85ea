#!/usr/bin/env bash
# Builds the Python wheel (crates/python, with maturin), installs it into a fresh virtual
# environment as a user would, and runs its pytest tests there.
# Idempotent: the build environment (maturin, numpy, pytest) is made once under the target
# dir and reused; the test environment is made anew on every run.
#   WAKEY_PY_PROFILE  cargo profile of the wheel (default dev, which shares the test build;
#                     scripts/release.sh builds with dist)
#   PYTHON            the interpreter for the environments (default python3, 3.9 or newer)
# Honours CARGO_TARGET_DIR. Extra arguments go to pytest.
# crates/python is a member of the workspace (one lock file and target dir), so the pipeline's
# crates it needs are mostly those scripts/test.sh's cargo test run compiled.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
target_dir=${CARGO_TARGET_DIR:-$root/target}
python=${PYTHON:-python3}
build_venv=$target_dir/python-venv
test_venv=$target_dir/python-test-venv
wheels=$target_dir/wheels-test

if ! [ -x "$build_venv/bin/maturin" ] || ! "$build_venv/bin/python" -c 'import numpy, pytest' 2>/dev/null; then
  echo "test-python: making the build environment $build_venv" >&2
  rm -rf "$build_venv"
  "$python" -m venv "$build_venv"
  "$build_venv/bin/pip" install --quiet --disable-pip-version-check "maturin>=1.9,<2" numpy pytest
fi

rm -rf "$wheels"
export CARGO_TARGET_DIR=$target_dir
nice "$build_venv/bin/maturin" build --quiet --locked --manifest-path crates/python/Cargo.toml \
  --profile "${WAKEY_PY_PROFILE:-dev}" --interpreter "$build_venv/bin/python" --out "$wheels"
wheel=$(ls "$wheels"/wakey-*.whl)

rm -rf "$test_venv"
"$python" -m venv "$test_venv"
"$test_venv/bin/pip" install --quiet --disable-pip-version-check "$wheel" pytest
echo "test-python: installed $(basename "$wheel") into $test_venv" >&2
# The schema test compares Python with the CLI: the debug build (scripts/test.sh's cargo test
# runs leave it), unless WAKEY_BIN names another.
export WAKEY_BIN=${WAKEY_BIN:-$target_dir/debug/wakey}
# From the repository root, where no `wakey` package shadows the installed one.
"$test_venv/bin/python" -m pytest -p no:cacheprovider crates/python/tests "$@"
