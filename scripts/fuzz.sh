#!/usr/bin/env bash
# Runs the cargo-fuzz targets for a set time each, one after another (one libFuzzer job).
#
#   scripts/fuzz.sh                 # every target, 60 s each
#   scripts/fuzz.sh svg 300         # one target for 5 minutes
#   nohup nice -n 10 scripts/fuzz.sh all 1800 &   # the long run: 30 minutes per target
#
# Seeds (fuzz/seeds/<t>) and kept crashes (fuzz/regressions/<t>) are copied into the working
# corpus (fuzz/corpus/<t>, not committed) first. Logs go to out/fuzz/<t>.log, one line per run
# is appended to out/fuzz/runs.tsv, and every new crash, timeout or out-of-memory input is
# copied into fuzz/regressions/<t>/, where `cargo test -p wakey-harness` replays it.
# libFuzzer stops at the first crash; the target is then restarted for the time that is left.
# FUZZ_SANITIZER=none builds without AddressSanitizer (faster, panics only).
set -euo pipefail
cd "$(dirname "$0")/.."

ALL=(gif_track font_shape json svg)
which="${1:-all}"
seconds="${2:-60}"
sanitizer="${FUZZ_SANITIZER:-address}"
case "$which" in
  all) targets=("${ALL[@]}") ;;
  gif_track|font_shape|json|svg) targets=("$which") ;;
  *) echo "usage: $0 [all|${ALL[*]// /|}] [seconds-per-target]" >&2; exit 2 ;;
esac
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -gt 0 ]] || { echo "seconds must be a positive integer" >&2; exit 2; }

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "a nightly toolchain is needed: rustup toolchain install nightly" >&2; exit 1
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz" >&2
  cargo install cargo-fuzz --locked
fi

mkdir -p out/fuzz
runs=out/fuzz/runs.tsv
[[ -s "$runs" ]] || printf 'date\ttarget\tseconds\texecs\tcorpus\tcrashes\tsanitizer\n' > "$runs"
summary=()
for t in "${targets[@]}"; do
  corpus="fuzz/corpus/$t"
  artifacts="fuzz/artifacts/$t"
  mkdir -p "$corpus" "$artifacts" "fuzz/regressions/$t"
  cp -n fuzz/seeds/"$t"/* "$corpus"/ 2>/dev/null || true
  find "fuzz/regressions/$t" -type f ! -name '.*' -exec cp -n {} "$corpus"/ \; 2>/dev/null || true
  dict=()
  [[ -f "fuzz/dicts/$t.dict" ]] && dict=("-dict=fuzz/dicts/$t.dict")
  log="out/fuzz/$t.log"
  : > "$log"
  # Build first, so build time is not fuzzing time. Others may be editing the crates: a
  # failed build is retried for a few minutes before the target is skipped.
  built=no
  for attempt in 1 2 3 4 5; do
    if cargo +nightly fuzz build -s "$sanitizer" "$t" >> "$log" 2>&1; then built=yes; break; fi
    echo "--- build failed (attempt $attempt), retrying in 60 s" >> "$log"
    sleep 60
  done
  if [[ $built == no ]]; then
    summary+=("$(printf '%-11s skipped: the build failed, see %s' "$t" "$log")")
    continue
  fi
  before=$(mktemp)
  ls "$artifacts" > "$before"
  start=$(date +%s)
  execs=0
  restarts=0
  # Restart after a crash until the time is used up (at most 20 restarts: a crash that comes
  # back at once would only fill the disk with copies).
  while :; do
    left=$(( seconds - ($(date +%s) - start) ))
    (( left > 5 && restarts <= 20 )) || break
    set +e
    cargo +nightly fuzz run -s "$sanitizer" "$t" "$corpus" -- \
      -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "${dict[@]}" \
      >> "$log" 2>&1
    status=$?
    set -e
    # The final stats when the run ended normally, else the last status line (#N ... exec/s).
    n=$(grep -a 'stat::number_of_executed_units' "$log" | tail -n 1 | awk '{print $2}')
    if [[ -z "$n" || $status -ne 0 ]]; then
      n=$(grep -aoE '^#[0-9]+' "$log" | tail -n 1 | tr -d '#')
    fi
    execs=$(( execs + ${n:-0} ))
    echo "--- exit $status after $(( $(date +%s) - start )) s" >> "$log"
    (( status == 0 )) && break
    restarts=$(( restarts + 1 ))
  done
  elapsed=$(( $(date +%s) - start ))
  # Findings only (crash-, timeout-, oom-, leak-), not `cargo fuzz tmin`'s minimized- files.
  new=$(ls "$artifacts" | grep -vxF -f "$before" | grep -E '^(crash|timeout|oom|leak)-' || true)
  rm -f "$before"
  crashes=0
  for a in $new; do
    cp "$artifacts/$a" "fuzz/regressions/$t/$a"
    crashes=$(( crashes + 1 ))
  done
  size=$(find "$corpus" -type f | wc -l)
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$t" "$elapsed" "$execs" "$size" "$crashes" "$sanitizer" >> "$runs"
  summary+=("$(printf '%-11s %6s s %10s execs %6s inputs %3s crashes' "$t" "$elapsed" "$execs" "$size" "$crashes")")
  [[ -n "$new" ]] && summary+=("            new in fuzz/regressions/$t: $(echo $new)")
done
echo "fuzzing summary (logs in out/fuzz/, history in $runs):"
printf '  %s\n' "${summary[@]}"
