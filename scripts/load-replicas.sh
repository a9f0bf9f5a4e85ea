#!/usr/bin/env bash
# The throughput bar of issue #21 (docs/scale.md): the same 50-client preview load (scripts/
# load/preview.lua, as scripts/load.sh) on 1 replica with 1 worker, then on 2 replicas with 1
# worker each, both on one PostgreSQL and one S3 store (scripts/services.sh). With two, the
# clients are split 25 + 25, as a round-robin balancer would; the figure is the ratio of
# generations (HTTP 200) per second. Any answer but 200 or the deliberate 503 is an error.
#
#   scripts/load-replicas.sh                  # 30 s per phase
#   scripts/load-replicas.sh --duration 60 --backoff 0
#
# A client waits --backoff ms (default 200, ±50 %) after a 503 "busy", as a person does; with
# 0 the 503s come back at once and answering them takes a good share of the 2 cores.
#
# Uses WAKEY_TEST_DATABASE_URL, WAKEY_TEST_STORAGE_URL and AWS_* when set (eval "$(scripts/
# services.sh start)"), else starts the services and stops them at the end. Needs wrk
# (installed with apt-get when missing) and target/debug/wakey (built when missing; set
# WAKEY_BIN for another binary). Prints one JSON line; exit 1 on an error answer.
set -euo pipefail
cd "$(dirname "$0")/.."
duration=30
clients=50
backoff=200
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --clients) clients="$2"; shift 2 ;;
    --backoff) backoff="$2"; shift 2 ;;   # ms a client waits after a 503 (0: retries at once)
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "load-replicas.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
if ! command -v wrk >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends wrk
fi
bin=${WAKEY_BIN:-target/debug/wakey}
[ -x "$bin" ] || cargo build --workspace --bin wakey
tmp=$(mktemp -d /tmp/wakey-replicas.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
  [ -n "${own_services:-}" ] && ./scripts/services.sh stop
}
trap cleanup EXIT
if [ -z "${WAKEY_TEST_STORAGE_URL:-}" ]; then
  services_env=$(./scripts/services.sh start)
  eval "$services_env"
  own_services=1
fi
storage="${WAKEY_TEST_STORAGE_URL%/}/replicas-$(date +%s)-$$"
"$bin" sample -o "$tmp/sample.gif" >/dev/null 2>&1

start() { # name -> prints the URL
  WAKEY_DATABASE_URL=$WAKEY_TEST_DATABASE_URL "$bin" serve --port 0 --data-dir "$tmp/$1" --workers 1 \
    --job-workers 0 --queue 16 --storage "$storage" >"$tmp/$1.out" 2>"$tmp/$1.err" &
  pids+=($!)
  for _ in $(seq 200); do grep -q '^http://' "$tmp/$1.out" 2>/dev/null && break; sleep 0.1; done
  head -n1 "$tmp/$1.out" | grep '^http://' || { cat "$tmp/$1.err" >&2; exit 1; }
}
stop_all() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; pids=(); }
warm() { # url: tracks the GIF once (cached per process), as the web app does after an upload
  curl -sf -o /dev/null -H 'Content-Type: application/json' \
    -d "{\"gif\":\"$gif\",\"text\":{\"text\":\"warm up\"}}" "${1}api/preview"
}
load() { # url clients threads out
  WAKEY_GIF="$gif" WAKEY_BACKOFF_MS="$backoff" WAKEY_WRK_OUT="$4" \
    wrk -t"$3" -c"$2" -d"${duration}s" --timeout 30s -s scripts/load/preview.lua "$1" >"$4.txt" 2>&1
}

echo "load-replicas: $clients clients, ${duration}s per phase, back-off ${backoff} ms; $(uptime)" >&2
a=$(start a)
gif=$(curl -sf --data-binary @"$tmp/sample.gif" "${a}api/uploads?name=sample.gif" |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
warm "$a"
load "$a" "$clients" 2 "$tmp/one.json"
stop_all
a=$(start a)
b=$(start b)
warm "$a"; warm "$b"
load "$a" $((clients / 2)) 1 "$tmp/two-a.json" &
la=$!
load "$b" $((clients - clients / 2)) 1 "$tmp/two-b.json"
wait "$la"
stop_all
echo "load-replicas: done; $(uptime)" >&2
python3 - "$tmp/one.json" "$tmp/two-a.json" "$tmp/two-b.json" <<'PY'
import json, sys
one, a, b = (json.load(open(p)) for p in sys.argv[1:])
def rate(r): return r["statuses"].get("200", 0) / r["duration_s"]
def errors(r):
    e = sum(r["errors"][k] for k in ("connect", "read", "write", "timeout"))
    return e + sum(v for k, v in r["statuses"].items() if k not in ("200", "503"))
r1, r2 = rate(one), rate(a) + rate(b)
out = {"one_replica_per_s": round(r1, 3), "two_replicas_per_s": round(r2, 3),
       "ratio": round(r2 / r1, 3) if r1 else None,
       "busy_503": [one["statuses"].get("503", 0), a["statuses"].get("503", 0) + b["statuses"].get("503", 0)],
       "errors": [errors(one), errors(a) + errors(b)],
       "server_p50_ms": [one["server_ms_200"]["p50_ms"], a["server_ms_200"]["p50_ms"], b["server_ms_200"]["p50_ms"]]}
print(json.dumps(out))
sys.exit(1 if out["errors"][0] or out["errors"][1] else 0)
PY
