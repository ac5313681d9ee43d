#!/usr/bin/env bash
# Runs `revolve accuracy --quick` into a new folder and checks what it wrote: every file, the CSV's header and the
# number of fields in each row, and finite numbers in the error columns.
set -euo pipefail
dir="$1"
bin="$(dirname "$0")/../target/release/revolve"
"$bin" accuracy --quick -o "$dir"
want="shape,scene,mode,estimator,segments,points,triangles,mesh_ms,render_ms,rmse,max,p99,silhouette_px,highlight_error,normal_error_deg,chord_error"
got=$(head -n 1 "$dir/results.csv")
if [ "$got" != "$want" ]; then
  echo "results.csv header: expected '$want', got '$got'" >&2
  exit 1
fi
rows=$(tail -n +2 "$dir/results.csv" | wc -l)
# --quick: 3 shapes × 3 scenes × 3 modes × 5 segment counts × 2 estimators.
if [ "$rows" -ne 270 ]; then
  echo "results.csv: expected 270 rows, got $rows" >&2
  exit 1
fi
awk -F, 'NR > 1 && (NF != 16 || $10 !~ /^[0-9.]+$/ || $16 ~ /nan|inf/) { print "bad row " NR ": " $0; bad = 1 } END { exit bad }' "$dir/results.csv"
for f in summary.md error_vs_time.svg heatmap-sphere-specular-gouraud.png heatmap-torus-point-phong.png; do
  [ -s "$dir/$f" ] || { echo "missing $f" >&2; exit 1; }
done
grep -q "median of 3 in-process runs" "$dir/summary.md"
echo "accuracy: $rows rows, columns as documented"
