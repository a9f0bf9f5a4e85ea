#!/usr/bin/env bash
# Reproduces the paper's studies (UIST 2023, §5.1 Figure 4 and §5.2 the typeface comparison):
# contact sheets and tables in out/studies/. Usage:
#   scripts/studies/run.sh [driving.gif]      # default: ../shared puppy-sticker, else the bundled sample
# Needs a release build of wakey (built if missing), python3, and for OCR tesseract
# (scripts/setup.sh installs it). Installs fonts-urw-base35 for the script typeface if it can.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=out/studies
mkdir -p "$OUT"
WAKEY=${WAKEY:-target/release/wakey}
[ -x "$WAKEY" ] || cargo build --release --locked -p wakey-cli
GIF=${1:-../shared/data/driving/puppy-sticker.gif}
if [ ! -f "$GIF" ]; then
  "$WAKEY" -q sample -o "$OUT/sample.gif"
  GIF="$OUT/sample.gif"
fi
echo "studies: driving GIF $GIF"

run() { # name, then animate options
  local name=$1; shift
  "$WAKEY" -q animate --gif "$GIF" "$@" -o "$OUT/$name.json"
  "$WAKEY" -q render "$OUT/$name.json" -o "$OUT/$name.png"
  "$WAKEY" -q eval "$OUT/$name.json" --json > "$OUT/$name.eval.json"
}

# Figure 4: alpha = 0, 2, 4 on "sleepy", "thanks" and "wakey".
for text in sleepy thanks wakey; do
  for alpha in 0 2 4; do
    run "fig4-$text-a$alpha" --text "$text" --alpha "$alpha"
  done
done

# Typefaces across classes. Each line: class|name|font argument.
if ! [ -f /usr/share/fonts/opentype/urw-base35/Z003-MediumItalic.otf ]; then
  ./scripts/setup.sh fonts-urw-base35 >/dev/null 2>&1 || echo "studies: no fonts-urw-base35, skipping the script face"
fi
FONTS=(
  "sans-serif (geometric)|Inter Bold|--font-family inter"
  "sans-serif (humanist)|Noto Sans|--font-family noto-sans"
  "sans-serif (humanist, CFF)|Cantarell|--font /usr/share/fonts/opentype/cantarell/Cantarell-Regular.otf"
  "sans-serif (condensed)|Liberation Sans Narrow|--font /usr/share/fonts/truetype/liberation/LiberationSansNarrow-Regular.ttf"
  "sans-serif (WOFF2)|Source Sans 3|--font crates/text/tests/fixtures/source-sans-3-latin-400-normal.woff2"
  "serif (transitional)|Liberation Serif|--font /usr/share/fonts/truetype/liberation/LiberationSerif-Regular.ttf"
  "serif (slab-like)|DejaVu Serif|--font /usr/share/fonts/truetype/dejavu/DejaVuSerif.ttf"
  "monospace|DejaVu Sans Mono|--font /usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"
  "monospace (serif)|Liberation Mono|--font /usr/share/fonts/truetype/liberation/LiberationMono-Regular.ttf"
  "display|Akronim|--font-family akronim"
  "script|Z003 Medium Italic|--font /usr/share/fonts/opentype/urw-base35/Z003-MediumItalic.otf"
)
: > "$OUT/typefaces.list"
for entry in "${FONTS[@]}"; do
  IFS='|' read -r class name arg <<<"$entry"
  path=${arg#--font }
  if [[ $arg == --font\ * ]] && [ ! -f "$path" ]; then
    echo "studies: skipping $name ($path not found)"
    continue
  fi
  slug=$(echo "$name" | tr 'A-Z ' 'a-z-')
  # shellcheck disable=SC2086
  run "type-$slug" --text wakey $arg
  # The 26 letters, for the control point count (no motion needed: one frame is enough).
  # shellcheck disable=SC2086
  "$WAKEY" -q animate --gif "$GIF" --text abcdefghijklmnopqrstuvwxyz $arg -o "$OUT/type-$slug-alphabet.json"
  echo "$class|$name|$slug" >> "$OUT/typefaces.list"
done

python3 scripts/studies/tabulate.py "$OUT"
