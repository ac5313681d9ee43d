#!/usr/bin/env bash
# Writes every profile of profiles/ with the option sets CI checks into the folder $1, using the release
# binary: default (.glb), --no-uvs (.gltf + .bin, and .obj), --sweep 90 --caps (.glb and .obj).
set -euo pipefail
out=${1:?usage: gallery-files.sh OUTDIR}
bin=${REVOLVE_BIN:-target/release/revolve}
mkdir -p "$out"
for f in profiles/*.txt; do
  b=$(basename "$f" .txt)
  "$bin" mesh -q "$f" -o "$out/$b.glb"
  "$bin" mesh -q "$f" --no-uvs -o "$out/${b}_nouv.gltf"
  "$bin" mesh -q "$f" --no-uvs -o "$out/${b}_nouv.obj"
  "$bin" mesh -q "$f" --sweep 90 --caps -o "$out/${b}_sweep90caps.glb"
  "$bin" mesh -q "$f" --sweep 90 --caps -o "$out/${b}_sweep90caps.obj"
done
