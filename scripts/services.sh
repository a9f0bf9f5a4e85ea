#!/usr/bin/env bash
# Throw-away services for the scale-out tests (docs/scale.md): a PostgreSQL cluster
# (Debian's postgresql-15: initdb and pg_ctl) in a temporary folder, and an S3-compatible
# server (moto, from PyPI, in a venv under target/), both on loopback ports.
#
#   eval "$(scripts/services.sh start)"   # prints the exports the tests read
#   scripts/services.sh stop              # stops both and deletes their folder
#
# `start` prints, for the shell to eval:
#   WAKEY_TEST_DATABASE_URL  postgres://wakey:PASSWORD@127.0.0.1:PORT/wakey (a password
#                            made for this run; password authentication, scram-sha-256)
#   WAKEY_TEST_STORAGE_URL   s3://wakey-test
#   AWS_ENDPOINT_URL, AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_REGION (moto's test keys)
#   WAKEY_SERVICES_DIR       the temporary folder (`stop` reads it)
# Everything else goes to stderr. Both services listen on 127.0.0.1 only.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
target=${CARGO_TARGET_DIR:-$root/target}
venv=$target/services/venv
moto_version=5.2.7

log() { echo "services: $*" >&2; }

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# initdb and postgres refuse to run as root: run them as the postgres user then.
as_pg() {
  if [ "$(id -u)" = 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

find_pg_bin() {
  for d in /usr/lib/postgresql/*/bin; do
    [ -x "$d/initdb" ] && { echo "$d"; return; }
  done
  command -v initdb >/dev/null && { dirname "$(command -v initdb)"; return; }
  log "no initdb: install postgresql (scripts/setup.sh does)"
  exit 1
}

install_moto() {
  if [ ! -x "$venv/bin/moto_server" ] || ! "$venv/bin/pip" show moto 2>/dev/null | grep -q "^Version: $moto_version$"; then
    log "installing moto $moto_version (an S3-compatible server) into $venv"
    python3 -m venv "$venv" >&2
    "$venv/bin/pip" install -q --disable-pip-version-check "moto[server]==$moto_version" >&2
  fi
}

wait_http() { # URL, tries
  for _ in $(seq 1 "$2"); do
    python3 -c "import urllib.request,sys; urllib.request.urlopen(sys.argv[1], timeout=1)" "$1" 2>/dev/null && return 0
    sleep 0.5
  done
  return 1
}

start() {
  local pgbin pg_port s3_port password
  pgbin=$(find_pg_bin)
  install_moto
  dir=$(mktemp -d /tmp/wakey-services.XXXXXX)
  # A failure half way stops what did start.
  trap 'WAKEY_SERVICES_DIR=$dir stop' EXIT
  chmod 755 "$dir"
  mkdir "$dir/pg"
  [ "$(id -u)" = 0 ] && chown postgres "$dir/pg"
  password=$(python3 -c 'import secrets; print(secrets.token_hex(16))')
  printf '%s\n' "$password" > "$dir/pg/pwfile"
  [ "$(id -u)" = 0 ] && chown postgres "$dir/pg/pwfile"
  chmod 600 "$dir/pg/pwfile"
  pg_port=$(free_port)
  log "PostgreSQL: initdb in $dir/pg, port $pg_port"
  as_pg "$pgbin/initdb" -D "$dir/pg/data" -U wakey --pwfile="$dir/pg/pwfile" \
    --auth-host=scram-sha-256 --auth-local=trust -E UTF8 --locale=C.UTF-8 >"$dir/pg/initdb.log" 2>&1 \
    || { cat "$dir/pg/initdb.log" >&2; exit 1; }
  rm -f "$dir/pg/pwfile"
  as_pg "$pgbin/pg_ctl" -D "$dir/pg/data" -l "$dir/pg/server.log" -w -t 60 \
    -o "-p $pg_port -k $dir/pg -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200" start >&2 \
    || { cat "$dir/pg/server.log" >&2; exit 1; }
  as_pg "$pgbin/createdb" -h "$dir/pg" -p "$pg_port" -U wakey wakey >&2
  echo "$pgbin" > "$dir/pg/bin"

  s3_port=$(free_port)
  log "S3 (moto): 127.0.0.1:$s3_port"
  (cd "$dir" && exec "$venv/bin/moto_server" -H 127.0.0.1 -p "$s3_port" >"$dir/moto.log" 2>&1) &
  echo $! > "$dir/moto.pid"
  if ! wait_http "http://127.0.0.1:$s3_port/" 60; then
    cat "$dir/moto.log" >&2
    log "moto did not start"
    exit 1
  fi
  # The bucket the tests use; each test writes under a prefix of its own.
  AWS_ACCESS_KEY_ID=testing AWS_SECRET_ACCESS_KEY=testing "$venv/bin/python" - "$s3_port" <<'PY'
import sys, urllib.request
req = urllib.request.Request(f"http://127.0.0.1:{sys.argv[1]}/wakey-test", method="PUT")
urllib.request.urlopen(req, timeout=10)
PY
  trap - EXIT
  cat <<ENV
export WAKEY_SERVICES_DIR=$dir
export WAKEY_TEST_DATABASE_URL=postgres://wakey:$password@127.0.0.1:$pg_port/wakey
export WAKEY_TEST_STORAGE_URL=s3://wakey-test
export AWS_ENDPOINT_URL=http://127.0.0.1:$s3_port
export AWS_ACCESS_KEY_ID=testing
export AWS_SECRET_ACCESS_KEY=testing
export AWS_REGION=us-east-1
ENV
}

stop() {
  local dir=${WAKEY_SERVICES_DIR:-}
  if [ -z "$dir" ] || [ ! -d "$dir" ]; then
    log "nothing to stop (WAKEY_SERVICES_DIR is not set)"
    return 0
  fi
  if [ -f "$dir/moto.pid" ]; then
    kill "$(cat "$dir/moto.pid")" 2>/dev/null || true
  fi
  if [ -f "$dir/pg/bin" ]; then
    as_pg "$(cat "$dir/pg/bin")/pg_ctl" -D "$dir/pg/data" -m fast -w stop >&2 || true
  fi
  rm -rf "$dir"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  install) find_pg_bin >/dev/null; install_moto ;;
  *) echo "usage: $0 start|stop|install" >&2; exit 2 ;;
esac
