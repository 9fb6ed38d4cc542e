#!/usr/bin/env bash
# Camera -> subscriber latency of track's DDS output beside its UDP output, in one live run (issue 20):
# Aravis's fake cameras serve REC in a network namespace (scripts/netns; their timestamps are this
# host's CLOCK_REALTIME), `track --dds --udp --camera-clock realtime` tracks them, and dds_udp_latency
# receives both outputs in the same namespace (Cyclone DDS on its loopback: tests/dds/cyclonedds-loopback.xml).
# Needs root. Usage: bench/dds_latency.sh BUILD REC PROFILES USER FRAMES RUNS
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1 rec=$2 profiles=$3 user=$4 frames=$5 runs=$6
H=$build/apps/headtrack/headtrack
ns=htdds$$
scripts/netns create "$ns"
trap 'scripts/netns delete "$ns"' EXIT
export CYCLONEDDS_URI=file://$PWD/tests/dds/cyclonedds-loopback.xml
seconds=$(( frames / 200 + 8 ))
for k in $(seq 1 "$runs"); do
  uptime
  scripts/netns exec "$ns" "$build/bench/dds_udp_latency" --topic bench/pose --port 5555 --seconds "$seconds" \
    --warmup 100 > "/tmp/$ns-recv-$k.txt" 2>&1 &
  recv=$!
  scripts/netns exec "$ns" "$H" fake-cameras --recording "$rec" --fps 200 > "/tmp/$ns-cams-$k.txt" 2>&1 &
  cams=$!
  for _ in $(seq 100); do grep -q "serving until" "/tmp/$ns-cams-$k.txt" && break; sleep 0.05; done
  scripts/netns exec "$ns" "$H" track --input aravis:127.0.0.1,127.0.0.2 --fps 200 --calib "$rec/calib.yml" \
    --user "$user" --profiles "$profiles" --frames "$frames" --udp 127.0.0.1:5555 --camera-clock realtime \
    --dds bench/pose --dds-wait 1 > "/tmp/$ns-track-$k.txt" 2>&1
  kill "$cams"; wait "$cams" || true
  wait "$recv" || true
  echo "run $k:"; grep "dds:" "/tmp/$ns-track-$k.txt"; cat "/tmp/$ns-recv-$k.txt"
done
