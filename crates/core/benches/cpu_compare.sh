#!/bin/bash
# CPU time of one default deform() in `deform_case`, for comparing builds on a loaded machine:
# per binary, the least process task-clock (perf stat) over REPS runs of RUNS deformations,
# less the least of a run with none (set-up: fonts, layout, motion), divided by RUNS.
#
#   cargo build --workspace --release --example deform_case
#   crates/core/benches/cpu_compare.sh CASE RUNS REPS BIN...
#
# e.g. crates/core/benches/cpu_compare.sh paragraph200 2 4 /tmp/deform_case.before target/release/examples/deform_case
set -eu
case=$1; runs=$2; reps=$3; shift 3
tc() { perf stat -x, -e task-clock "$@" 2>&1 >/dev/null | grep task-clock | cut -d, -f1; }
min() { echo "if ($1 < $2) $1 else $2" | bc -l; }
declare -A best setup
for b in "$@"; do best[$b]=999999999; setup[$b]=999999999; done
for _ in $(seq "$reps"); do
  for b in "$@"; do
    setup[$b]=$(min "$(tc "$b" "$case" 0)" "${setup[$b]}")
    best[$b]=$(min "$(tc "$b" "$case" "$runs")" "${best[$b]}")
  done
done
for b in "$@"; do
  printf '%s %s: %.1f ms of CPU per deform()\n' "$b" "$case" "$(echo "(${best[$b]} - ${setup[$b]}) / $runs" | bc -l)"
done
