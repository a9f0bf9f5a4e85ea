#!/usr/bin/env bash
# Times the word cloud of issue #16 through the CLI, as a user runs it: 200 distinct words
# (`word,weight` CSV) on a 72-frame GIF, written as project JSON, rigid and with
# --deform-glyphs. Each run is one `wakey wordcloud` process under /usr/bin/time: wall clock,
# CPU time (user + system) and peak memory (max RSS); the medians over the runs are printed
# with the date, the commit and the machine's load. Not a test: speed goals are benchmarks.
#
#   scripts/bench-cloud.sh            3 runs of each
#   RUNS=5 scripts/bench-cloud.sh
#   WAKEY=/tmp/old/wakey scripts/bench-cloud.sh     another build (for a before/after)
#
# The GIF is the bundled sample (`wakey sample`) looped to 72 frames by ffmpeg; the words are
# made here, so nothing outside the repository is needed but ffmpeg and /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/.."
WAKEY=${WAKEY:-target/release/wakey}
RUNS=${RUNS:-3}
[ -x "$WAKEY" ] || cargo build --release --locked -p wakey-cli
for tool in ffmpeg /usr/bin/time python3; do
  command -v "$tool" >/dev/null || { echo "bench-cloud: needs $tool (scripts/setup.sh installs it)" >&2; exit 2; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$WAKEY" -q sample -o "$work/sample.gif"
ffmpeg -v error -stream_loop -1 -i "$work/sample.gif" -frames:v 72 "$work/drive.gif"
python3 - "$work/words.csv" <<'PY'
import sys
base = ["wakey", "text", "moves", "gif", "sticker", "glyph", "motion", "bend", "jump", "squash",
        "legible", "outline", "robot", "puppy", "kinetic", "type", "cloud", "word", "frame", "loop"]
ends = ["", "s", "ing", "er", "ed", "ly", "y", "ful", "ish", "less"]
with open(sys.argv[1], "w") as f:
    f.write("word,weight\n")
    for i, (e, w) in enumerate((e, w) for e in ends for w in base):
        f.write(f"{w}{e},{1 + (i * 7919) % 101}\n")
PY
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$work/drive.gif")
words=$(($(wc -l < "$work/words.csv") - 1))

load() { cut -d' ' -f1 /proc/loadavg; }
echo "$(date -u '+%F %H:%M UTC'), commit $(git rev-parse --short HEAD), $(nproc) cores, load $(load) at the start"
echo "$words words, $frames frames, $RUNS runs each, $WAKEY"
for mode in rigid deform; do
  args=()
  [ $mode = deform ] && args=(--deform-glyphs)
  : > "$work/$mode.times"
  for _ in $(seq "$RUNS"); do
    /usr/bin/time -f '%e %U %S %M' -o "$work/t" \
      "$WAKEY" wordcloud --words "$work/words.csv" --gif "$work/drive.gif" "${args[@]}" -o "$work/cloud.json" > "$work/said" 2>&1
    cat "$work/t" >> "$work/$mode.times"
  done
  # What the command said about its cloud ("200 words placed, 72 frames, … KB").
  placed=$(grep -m1 'placed' "$work/said" || echo '?')
  python3 - "$mode" "$work/$mode.times" "$placed" "$(stat -c %s "$work/cloud.json")" <<'PY'
import statistics, sys
mode, path, placed, size = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
rows = [list(map(float, l.split())) for l in open(path) if l.strip()]
wall = statistics.median(r[0] for r in rows)
cpu = statistics.median(r[1] + r[2] for r in rows)
rss = statistics.median(r[3] for r in rows) / 1024
name = "rigid" if mode == "rigid" else "--deform-glyphs"
print(f"{name:16} wall {wall:6.2f} s  cpu {cpu:6.2f} s  max RSS {rss:7.1f} MB  project {size / 1e6:.0f} MB ({placed})")
PY
done
echo "load $(load) at the end"
