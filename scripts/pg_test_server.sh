#!/usr/bin/env bash
# A throwaway PostgreSQL server for the tests and benchmarks: Debian's postgresql binaries,
# a new cluster in a temporary directory, owned by and run as a non-root user, listening on
# a free loopback port only. Nothing is installed system-wide and nothing outlives `stop`.
#
#   scripts/pg_test_server.sh start DIR   # prints `export HORSEBACK_TEST_POSTGRES_URL=...`
#   eval "$(scripts/pg_test_server.sh start /tmp/hb-pg)"
#   scripts/pg_test_server.sh stop DIR
#
# The cluster is for tests: fsync and synchronous_commit are off (a crashed test server is
# thrown away, never recovered). HORSEBACK_PG_DURABLE=1 keeps PostgreSQL's durable defaults
# instead (fsync, synchronous_commit, full_page_writes on), for benchmarks that compare it with
# SQLite's `synchronous = FULL` (docs/PERFORMANCE.md). The multi-node kill -9 test kills horseback processes, not
# this server. Needs Debian's `postgresql` package (`.ci/run` installs it).
set -euo pipefail

cmd=${1:-}
dir=${2:-}
if [ -z "$cmd" ] || [ -z "$dir" ]; then
  echo "usage: $0 start|stop DIR" >&2
  exit 2
fi

bindir=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1 || true)
if [ -z "$bindir" ] || [ ! -x "$bindir/initdb" ]; then
  echo "no PostgreSQL server binaries under /usr/lib/postgresql/*/bin: install Debian's postgresql package" >&2
  exit 1
fi

# The server refuses to run as root: use Debian's postgres user, else make one.
user=postgres
if ! id "$user" >/dev/null 2>&1; then
  user=horseback-pg
  id "$user" >/dev/null 2>&1 || useradd --system --no-create-home --shell /usr/sbin/nologin "$user"
fi
as_user() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u "$user" -- "$@"; else "$@"; fi
}

case "$cmd" in
start)
  mkdir -p "$dir"
  if [ "$(id -u)" -eq 0 ]; then chown "$user" "$dir"; fi
  port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  as_user "$bindir/initdb" -D "$dir/data" -U postgres --auth=trust --locale=C.UTF-8 --encoding=UTF8 >"$dir/initdb.log" 2>&1 \
    || { cat "$dir/initdb.log" >&2; exit 1; }
  durability="-c fsync=off -c synchronous_commit=off -c full_page_writes=off"
  [ "${HORSEBACK_PG_DURABLE:-0}" = 1 ] && durability=""
  as_user "$bindir/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 start -o \
    "-c listen_addresses=127.0.0.1 -p $port -k $dir $durability -c max_connections=400 -c shared_buffers=128MB" \
    >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
  as_user "$bindir/psql" -h 127.0.0.1 -p "$port" -U postgres -d postgres -qAt -v ON_ERROR_STOP=1 \
    -c "CREATE ROLE horseback LOGIN PASSWORD 'horseback' CREATEDB" \
    -c "CREATE DATABASE horseback OWNER horseback" >/dev/null
  echo "$port" >"$dir/port"
  echo "export HORSEBACK_TEST_POSTGRES_URL=postgres://horseback:horseback@127.0.0.1:$port/horseback"
  ;;
stop)
  if [ -d "$dir/data" ]; then
    as_user "$bindir/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
  fi
  rm -rf "$dir"
  ;;
*)
  echo "usage: $0 start|stop DIR" >&2
  exit 2
  ;;
esac
