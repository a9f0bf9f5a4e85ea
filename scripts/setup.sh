#!/usr/bin/env bash
# Installs what the tests need, idempotently: each step checks before it installs.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
# (Later stages add Debian packages here: tesseract-ocr, chromium, ffmpeg.)
for pkg in "$@"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi
echo "setup: ok"
