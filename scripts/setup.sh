#!/usr/bin/env bash
# Installs what the tests need, idempotently: each step checks before it installs.
# Debian packages, the npm packages of the browser tests, the Python Lottie players and
# rustfmt (scripts/build-wasm.sh adds the wasm target itself). Safe to run again and again.
#
#   scripts/setup.sh [PKG…]              everything (extra Debian packages may be named)
#   scripts/setup.sh --toolchain         rustfmt and clippy only (what a cargo build needs)
#   scripts/setup.sh --packages [PKG…]   the rest: Debian, PyPI and npm packages
#
# scripts/test.sh runs --toolchain first and --packages in the background while cargo
# compiles, since neither needs the other.
set -euo pipefail
cd "$(dirname "$0")/.."
part=all
case "${1:-}" in
  --toolchain) part=toolchain; shift ;;
  --packages) part=packages; shift ;;
esac
start=$SECONDS
step() { echo "setup: $* (at ${SECONDS}s)"; }

# --- rustfmt and clippy, for the format check and the lints of scripts/test.sh ---------------
if [ "$part" != packages ]; then
  if ! cargo fmt --version >/dev/null 2>&1; then
    step "rustup component add rustfmt"
    rustup component add rustfmt
  fi
  if ! cargo clippy --version >/dev/null 2>&1; then
    step "rustup component add clippy"
    rustup component add clippy
  fi
  if [ "$part" = toolchain ]; then
    echo "setup: toolchain ok"
    exit 0
  fi
fi

# --- Debian packages -------------------------------------------------------
# chromium: headless browser tests (web app, extension, SVG/Lottie playback).
# firefox-esr: the SVG playback test in Firefox.
# tesseract-ocr: `wakey eval` legibility by OCR and its tests.
# ffmpeg: MP4/WebM output (`-o x.mp4`) and its ffprobe tests.
# postgresql-15: the throw-away cluster of the scale-out tests (scripts/services.sh, docs/scale.md).
apt_packages=(chromium firefox-esr tesseract-ocr tesseract-ocr-eng ffmpeg postgresql-15 "$@")
need_apt=()
for pkg in "${apt_packages[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  step "installing ${need_apt[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}"
fi

# --- The S3-compatible server of the scale-out tests (moto, in a venv under target/) ---
step "the scale-out tests' services"
scripts/services.sh install

# --- npm packages for the browser tests -----------------------------------
if [ ! -d tests/browser/node_modules ] || [ tests/browser/package-lock.json -nt tests/browser/node_modules/.package-lock.json ]; then
  step "npm ci in tests/browser"
  (cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
fi

# --- Lottie players for tests/players (rlottie, ThorVG, lottie-web, Skottie) ----------
# rlottie and ThorVG are PyPI wheels with the libraries inside; with Pillow, numpy, jsonschema,
# the lottie-spec schema (lottie-specs) and pytest they go into a git-ignored venv in
# tests/players/.venv, pinned by tests/players/requirements.txt. lottie-web, CanvasKit
# (Skottie) and playwright-core come from npm into tests/players/node_modules.
players=tests/players
if [ ! -x "$players/.venv/bin/python" ] || [ "$players/requirements.txt" -nt "$players/.venv/.installed" ]; then
  step "Python Lottie players in $players/.venv"
  python3 -m venv "$players/.venv"
  "$players/.venv/bin/pip" install -q --disable-pip-version-check -r "$players/requirements.txt"
  touch "$players/.venv/.installed"
fi
if [ ! -d "$players/node_modules" ] || [ "$players/package-lock.json" -nt "$players/node_modules/.package-lock.json" ]; then
  step "npm ci in $players"
  (cd "$players" && npm ci --no-audit --no-fund --loglevel=error)
fi

echo "setup: ok ($((SECONDS - start)) s)"
