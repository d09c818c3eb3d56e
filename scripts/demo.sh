#!/usr/bin/env bash
# The main job: start smokevisd on a free loopback port with a data dir under out/, submit the
# bundled Cornell-box study (scenes/cornell-box/study.json) — or the study given as the argument,
# e.g. scenes/fds-corridor/study.json (frames + exit-sign visibility rows + report.html) — through
# the client, wait for it while the results stream back, stop the daemon, say where they are.
set -euo pipefail
cd "$(dirname "$0")/.."
STUDY=${1:-scenes/cornell-box/study.json}
[ -f "$STUDY" ] || { echo "demo: no study file $STUDY" >&2; exit 2; }
OUT=${OUT:-out/$(basename "$(dirname "$STUDY")")}
DATA=${DATA:-out/smokevisd-data}
mkdir -p "$OUT" "$DATA"
BIN=build/bin

rm -f "$DATA/listen_address"  # a daemon killed earlier may have left its address behind
"$BIN/smokevisd" --listen 127.0.0.1:0 --data-dir "$DATA" > "$DATA/smokevisd.log" 2>&1 &
DAEMON=$!
stop() { kill -TERM "$DAEMON" 2>/dev/null && wait "$DAEMON" 2>/dev/null || true; }
trap stop EXIT
for _ in $(seq 1 500); do  # the daemon writes its address once it serves
  [ -s "$DATA/listen_address" ] && break
  kill -0 "$DAEMON" 2>/dev/null || { cat "$DATA/smokevisd.log" >&2; exit 1; }
  sleep 0.02
done
ADDR=$(cat "$DATA/listen_address")
echo "smokevisd running on $ADDR (log: $DATA/smokevisd.log)"

"$BIN/smokevis" --server "$ADDR" study submit "$STUDY" --wait --out "$OUT"

stop
trap - EXIT
echo "results in $(pwd)/$OUT:"
ls -1 "$OUT"
