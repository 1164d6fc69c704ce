#!/usr/bin/env bash
# Start a local PostgreSQL server (loopback only) for the tests and print the URL to use.
# Installs Debian's postgresql package when it is missing.
set -euo pipefail
if ! ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq postgresql >/dev/null
fi
BIN=$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -1)
DATA=/tmp/robosym-pg
PORT=${ROBOSYM_PG_PORT:-54329}
if [ ! -f "$DATA/PG_VERSION" ]; then
    rm -rf "$DATA"; mkdir -p "$DATA"; chown postgres "$DATA"
    su postgres -c "$BIN/initdb -D $DATA -A trust -U postgres" >/dev/null
fi
if ! su postgres -c "$BIN/pg_ctl -D $DATA status" >/dev/null 2>&1; then
    su postgres -c "$BIN/pg_ctl -D $DATA -l $DATA/log -w -o '-c listen_addresses=127.0.0.1 -p $PORT -k /tmp' start" >/dev/null
fi
echo "postgresql+psycopg://postgres@127.0.0.1:$PORT/postgres"
