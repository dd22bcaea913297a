#!/bin/sh
# deformd stopped by SIGTERM while it builds a missing library (the pipe's takes minutes): it ends
# at once, says so, and keeps no library file, whole or partial.
# Usage: stop_while_loading.sh DEFORMD SOURCE_DIR WORK_DIR
set -eu
deformd=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cat > "$work/deformd.yaml" <<YAML
dds: {domain_id: 0, profile: $src/deploy/fastdds/udp_loopback.xml}
objects:
  - {id: pipe, scenario: $src/deploy/scenarios/pipe-base.yaml, library: $work/pipe.dlib,
     build_missing_library: true}
workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}
YAML
"$deformd" serve --config "$work/deformd.yaml" > "$work/log" 2>&1 &
pid=$!
# Until the build reports progress (the objects load before deformd joins any DDS domain).
while ! grep -q "building the library of 'pipe': " "$work/log"; do
  kill -0 "$pid" 2>/dev/null || { cat "$work/log"; exit 1; }
  sleep 0.1
done
kill -TERM "$pid"
status=0
wait "$pid" || status=$?
cat "$work/log"
[ "$status" -eq 0 ]
grep -q "stopping (Terminated) while loading the objects: nothing is kept" "$work/log"
if ls -A "$work" | grep -q "pipe.dlib"; then
  echo "a library file was left: $(ls -A "$work")"
  exit 1
fi
