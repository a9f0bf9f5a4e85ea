#!/usr/bin/env bash
# The batch bar of issue #21 (docs/scale.md): `wakey batch --shard i/4` for i = 0..3 over a
# 200-row CSV, run as 4 processes at once with their outputs and resume state in the S3
# server of scripts/services.sh; one shard is killed (SIGKILL) part way and run again; then
# the bucket is listed: every output must be there exactly once, and a run over the whole
# CSV must find every job done.
#
#   scripts/load-batch.sh                      # 200 rows, 4 shards, shard 2 killed after 5 s
#   scripts/load-batch.sh --rows 40 --kill-after 2
#
# Uses WAKEY_TEST_STORAGE_URL and the AWS_* variables when they are set (eval "$(scripts/
# services.sh start)"); otherwise starts the services itself and stops them at the end.
# Needs target/debug/wakey (built here when missing). Exit 1 when a check fails.
set -euo pipefail
cd "$(dirname "$0")/.."
rows=200
shards=4
kill_after=5
victim=2
while [ $# -gt 0 ]; do
  case "$1" in
    --rows) rows="$2"; shift 2 ;;
    --shards) shards="$2"; shift 2 ;;
    --kill-after) kill_after="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "load-batch.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
bin=${WAKEY_BIN:-target/debug/wakey}
[ -x "$bin" ] || cargo build --workspace --bin wakey
if [ -z "${WAKEY_TEST_STORAGE_URL:-}" ]; then
  services_env=$(./scripts/services.sh start)
  eval "$services_env"
  trap './scripts/services.sh stop' EXIT
fi
work=$(mktemp -d /tmp/wakey-batch-bar.XXXXXX)
"$bin" sample -q -o "$work/s.gif"
{
  echo "gif,text,output,size,trim"
  for k in $(seq 0 $((rows - 1))); do echo "s.gif,W$k,out/$k.gif,32,0..4"; done
} > "$work/jobs.csv"
prefix="batch-bar-$(date +%s)-$$"
url="${WAKEY_TEST_STORAGE_URL%/}/$prefix"
echo "load-batch: $rows rows, $shards shards at once, into $url; $(uptime)" >&2
t0=$(date +%s.%N)
pids=()
for i in $(seq 0 $((shards - 1))); do
  "$bin" batch "$work/jobs.csv" --jobs 1 --shard "$i/$shards" --storage "$url" >/dev/null 2>"$work/shard$i.log" &
  pids+=($!)
done
sleep "$kill_after"
kill -9 "${pids[$victim]}" 2>/dev/null || echo "load-batch: shard $victim had already ended" >&2
for i in "${!pids[@]}"; do wait "${pids[$i]}" || [ "$i" = "$victim" ] || { cat "$work/shard$i.log" >&2; exit 1; }; done
"$bin" batch "$work/jobs.csv" --jobs 1 --shard "$victim/$shards" --storage "$url" >/dev/null 2>"$work/rerun.log"
t1=$(date +%s.%N)
"$bin" batch "$work/jobs.csv" --storage "$url" >/dev/null 2>"$work/check.log"
summary() { grep '^batch:' "$1" || echo "batch: (none: killed)"; }
for i in $(seq 0 $((shards - 1))); do echo "shard $i: $(summary "$work/shard$i.log")"; done
echo "shard $victim re-run: $(summary "$work/rerun.log")"
echo "whole CSV after: $(summary "$work/check.log")"
# Count the objects: one output and one marker per row, nothing else.
"${CARGO_TARGET_DIR:-target}/services/venv/bin/python" - "$url" "$rows" <<'PY'
import os, sys, boto3
url, rows = sys.argv[1], int(sys.argv[2])
bucket, prefix = url[len("s3://"):].split("/", 1)
s3 = boto3.client("s3", endpoint_url=os.environ["AWS_ENDPOINT_URL"])
keys = []
for page in s3.get_paginator("list_objects_v2").paginate(Bucket=bucket, Prefix=prefix + "/"):
    keys += [o["Key"][len(prefix) + 1:] for o in page.get("Contents", [])]
outs = sorted(k for k in keys if k.startswith("out/"))
marks = sorted(k for k in keys if k.startswith(".wakey-done/out/"))
want = sorted(f"out/{k}.gif" for k in range(rows))
print(f"objects: {len(outs)} outputs, {len(marks)} markers, {len(keys) - len(outs) - len(marks)} other")
ok = outs == want and marks == sorted(".wakey-done/" + k for k in want) and len(keys) == 2 * rows
print("every output exactly once" if ok else "MISSING OR EXTRA OBJECTS")
sys.exit(0 if ok else 1)
PY
grep -q "^batch: 0 done, $rows skipped" "$work/check.log" || { echo "load-batch: the whole CSV was not all done" >&2; exit 1; }
printf 'load-batch: %.1f s for the 4 shards and the re-run\n' "$(echo "$t1 - $t0" | bc)"
rm -rf "$work"
