#!/usr/bin/env bash
# ctest batch_export: fiv_batch --export on the first N pairs of a bag (no ROS master), then
# fiv_export_check reads every exported file back: N frames in scene.json, a camera JSON and an
# image on each, at least MIN_OBJECTS closed object meshes with velocities, at least MIN_LIQUID
# liquid level sets with liquid inside (and the PLY surface of each).
# usage: test_batch_export.sh FIV_BATCH FIV_EXPORT_CHECK BAG N MIN_OBJECTS MIN_LIQUID
set -euo pipefail
batch=$1 check=$2 bag=$3 n=$4 min_objects=$5 min_liquid=$6
out=$(mktemp -d /tmp/fiv_batch_export.XXXXXX)
trap 'rm -rf "$out"' EXIT
export PATH=/usr/bin:$PATH
"$batch" --bag "$bag" --out "$out" --frames "$n" --export "$out/export" 2> "$out/stderr.txt" ||
  { tail -20 "$out/stderr.txt"; echo "FAIL: fiv_batch exit code"; exit 1; }
grep -q "export:" "$out/stderr.txt" && { grep "export:" "$out/stderr.txt"; echo "FAIL: export errors"; exit 1; }
"$check" --dir "$out/export" --frames "$n" --require camera,image --min_objects "$min_objects" --min_liquid "$min_liquid"
liquid_vdb=$(ls "$out/export" | grep -c '^liquid_.*\.vdb$' || true)
liquid_ply=$(ls "$out/export" | grep -c '^liquid_.*\.ply$' || true)
[ "$liquid_vdb" = "$liquid_ply" ] || { echo "FAIL: $liquid_vdb liquid .vdb but $liquid_ply liquid .ply"; exit 1; }
echo "PASS: fiv_batch --export: $n frames read back, $liquid_vdb liquid frames (.vdb + .ply)"
