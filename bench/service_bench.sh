#!/usr/bin/env bash
# Service benchmark (issue 5): stream throughput of WatchJob on loopback, and the daemon's job
# latency overhead against the in-process run of the same study. Prints a Markdown section for
# docs/benchmarks.md. Usage: bench/service_bench.sh [RES] [FRAMES] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
RES=${1:-256}; FRAMES=${2:-4}; REPS=${3:-3}
BIN=build/bin
T=$(mktemp -d /tmp/smokevis_bench.XXXXXX)
trap 'kill -TERM $D 2>/dev/null; wait $D 2>/dev/null; rm -rf "$T"' EXIT
"$BIN/smokevisd" --listen 127.0.0.1:0 --data-dir "$T/data" --log-level warn 2> "$T/d.log" &
D=$!
for _ in $(seq 1 500); do [ -s "$T/data/listen_address" ] && break; sleep 0.02; done
A=$(cat "$T/data/listen_address")
SCENE=$(pwd)/scenes/cornell-box/scene.json
times=$(python3 -c "print(', '.join(str(i) for i in range($FRAMES)))")
cat > "$T/study.json" <<J
{"format": "smokevis-study/1", "scene": "$SCENE", "times": [$times], "resolution": [$RES, $RES], "spp": 1,
 "outputs": {"png": false, "luminance": false}}
J
now() { date +%s.%N; }
"$BIN/smokevis" --server "$A" scene load "$SCENE" > /dev/null  # upload once, not timed
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
inproc=(); remote=(); stream=()
for i in $(seq 1 "$REPS"); do
  t0=$(now); "$BIN/smokevis" study "$T/study.json" --out "$T/in$i" --quiet > /dev/null; t1=$(now)
  inproc+=("$(echo "$t1 - $t0" | bc)")
  t0=$(now); id=$("$BIN/smokevis" --server "$A" study submit "$T/study.json" --wait --out "$T/re$i" 2>/dev/null | tail -1)
  t1=$(now); remote+=("$(echo "$t1 - $t0" | bc)")
  jid=$("$BIN/smokevis" --server "$A" job list | head -1 | cut -f1)
  t0=$(now); "$BIN/smokevis" --server "$A" job watch "$jid" --out "$T/w$i" 2>/dev/null > /dev/null; t1=$(now)
  bytes=$(du -sb "$T/w$i" | cut -f1)
  stream+=("$(echo "$bytes / ($t1 - $t0) / 1000000" | bc -l)")
done
# Memory per cached record: the daemon's resident set before and after an ARIC study fills the
# scene's cache, against the records the cache reports (and the cache's own byte count).
rss() { awk '/VmRSS/ {print $2 * 1024}' /proc/$D/status; }
cat > "$T/aric.json" <<J
{"format": "smokevis-study/1", "scene": "$SCENE", "times": [0], "resolution": [$RES, $RES], "spp": 1,
 "method": "aric", "outputs": {"png": false, "luminance": false}}
J
rss0=$(rss)
"$BIN/smokevis" --server "$A" study submit "$T/aric.json" --wait --out "$T/aric" > /dev/null 2>&1
rss1=$(rss)
cs=$("$BIN/smokevis" --server "$A" cache stats | head -1)   # "ID: N records, B bytes, ..."
nrec=$(echo "$cs" | sed -E 's/^[^:]*: ([0-9]+) records, ([0-9]+) bytes.*/\1/')
nbytes=$(echo "$cs" | sed -E 's/^[^:]*: ([0-9]+) records, ([0-9]+) bytes.*/\2/')
mi=$(printf '%s\n' "${inproc[@]}" | median); mr=$(printf '%s\n' "${remote[@]}" | median)
ms=$(printf '%s\n' "${stream[@]}" | median)
echo "### Service: stream throughput and job overhead ($(date -u +%F), $(nproc) cores, $(uname -m))"
echo
echo "Command: \`bench/service_bench.sh $RES $FRAMES $REPS\` (Cornell box, ${RES}x${RES}, 1 spp, $FRAMES frames, spectral EXR only; medians of $REPS)."
echo
echo "| measure | median |"
echo "|---|---|"
printf '| in-process `smokevis study` wall time | %.3f s |\n' "$mi"
printf '| daemon `study submit --wait` wall time (scene already held) | %.3f s |\n' "$mr"
printf '| daemon overhead (submit + journal + stream + write) | %.3f s |\n' "$(echo "$mr - $mi" | bc)"
printf '| WatchJob replay throughput on loopback (frames from disk, 64 KiB chunks, SHA-256 both sides) | %.1f MB/s |\n' "$ms"
printf '| cached records after one ARIC frame (%sx%s) | %s |\n' "$RES" "$RES" "$nrec"
printf '| cache bytes per record (as the cache counts them) | %.0f B |\n' "$(echo "$nbytes / $nrec" | bc -l)"
printf '| daemon resident-set growth per record (includes the study'"'"'s transient buffers) | %.0f B |\n' "$(echo "($rss1 - $rss0) / $nrec" | bc -l)"
