#!/bin/sh
# zmpd offline benchmark: frames per second through the full pipeline
# (parse, decode, supervise, observer, tables, guard, encode, write) from a
# large generated candump -L log to /dev/null, and the peak RSS.
# Goals (issue 4): >= 1,000,000 input frames/s on one core, RSS < 4 MiB.
# Usage: bench.sh ZMPD LOG [zmpd options...]
set -eu
zmpd=$1
log=$2
shift 2
frames=$(wc -l < "$log")
# Warm the page cache so the first run does not time the disk.
cat "$log" > /dev/null
best=
for run in 1 2 3; do
    t0=$(date +%s%N)
    "$zmpd" "$@" --log-level warning --replay "$log" -o /dev/null
    t1=$(date +%s%N)
    ns=$((t1 - t0))
    if [ -z "$best" ] || [ "$ns" -lt "$best" ]; then best=$ns; fi
done
rate=$(awk -v f="$frames" -v ns="$best" 'BEGIN { printf "%.0f", f / (ns / 1e9) }')
per=$(awk -v f="$frames" -v ns="$best" 'BEGIN { printf "%.0f", ns / f }')
rss=$("$zmpd" "$@" --log-level notice --stats --replay "$log" -o /dev/null 2>&1 |
      sed -n 's/.*peak RSS \([0-9]*\) KiB.*/\1/p')
echo "zmpd replay: $frames frames in $(awk -v ns="$best" 'BEGIN { printf "%.3f", ns / 1e9 }') s (best of 3):" \
     "$rate frames/s, $per ns/frame (goal >= 1000000 frames/s)"
echo "zmpd replay: peak RSS $rss KiB (goal < 4096 KiB)"
