#!/usr/bin/env bash
# Runs the criterion benchmarks that the README's tables quote, records when they ran, at
# which commit and under what load, and rewrites those tables from criterion's medians
# (scripts/bench-tables.py): no figure in them is typed by hand.
#
#   scripts/bench.sh                      every benchmark below, then the tables
#   scripts/bench.sh text pipeline        only these benchmark targets, then the tables
#   scripts/bench.sh --tables             only rewrite the tables from the last runs
#   scripts/bench.sh --save-baseline old text
#                                         run and keep the medians as baseline "old" (for
#                                         example on the code before a change)
#   scripts/bench.sh --baseline old text  a "before" column and the ratio against "old"
#
# Benchmark targets: pipeline (crates/wakey), deform and text (crates/core), render
# (crates/render), track (crates/motion), preview (crates/server). They read ../shared where it is present and say
# loudly when it is not. A full run takes about 15 minutes on the project's 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
target_dir=${CARGO_TARGET_DIR:-target}
runs=$target_dir/criterion/wakey-runs.jsonl
all=(pipeline deform text render track preview)

baseline_args=() tables_only=0 benches=()
while [ $# -gt 0 ]; do
  case $1 in
    --tables) tables_only=1 ;;
    --baseline|--save-baseline) baseline_args+=("$1" "$2"); shift ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) benches+=("$1") ;;
  esac
  shift
done
[ ${#benches[@]} -gt 0 ] || benches=("${all[@]}")

load() { cut -d' ' -f1 /proc/loadavg; }
if [ $tables_only = 0 ]; then
  mkdir -p "$target_dir/criterion"
  commit=$(git rev-parse --short HEAD)
  git diff --quiet HEAD -- crates || commit="$commit+changes"
  for b in "${benches[@]}"; do
    case " ${all[*]} " in *" $b "*) ;; *) echo "bench: no benchmark target '$b' (${all[*]})" >&2; exit 2 ;; esac
    started=$(date -u +%FT%TZ) load0=$(load)
    # --workspace: the workspace's one feature set, so nothing else is rebuilt for a bench.
    cargo bench --locked --workspace --exclude wakey-python --bench "$b" -- "${baseline_args[@]}"
    printf '{"bench":"%s","started":"%s","ended":"%s","load_start":%s,"load_end":%s,"commit":"%s","cores":%s,"args":"%s"}\n' \
      "$b" "$started" "$(date -u +%FT%TZ)" "$load0" "$(load)" "$commit" "$(nproc)" "${baseline_args[*]}" >> "$runs"
  done
fi
python3 scripts/bench-tables.py --criterion "$target_dir/criterion" README.md
