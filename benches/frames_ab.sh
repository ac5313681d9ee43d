#!/usr/bin/env bash
# Interleaved frame timings of several builds of `examples/frames`, so that a shared machine's load falls on
# every build alike. Each argument is NAME=PATH to a `frames` binary (build one per commit, e.g. in a worktree:
# `CARGO_TARGET_DIR=/tmp/t-old cargo build --release --example frames`). Prints one line per run:
# `ROUND MESH MODE NAME MEDIAN_MS`, for ROUNDS rounds (default 5) of FRAMES frames (default 100).
#
#   benches/frames_ab.sh old=/tmp/t-old/release/examples/frames new=target/release/examples/frames
set -euo pipefail
rounds=${ROUNDS:-5}
frames=${FRAMES:-100}
for r in $(seq "$rounds"); do
    for mesh in vase sphere; do
        for mode in faceted gouraud phong; do
            for build in "$@"; do
                name=${build%%=*}
                bin=${build#*=}
                median=$("$bin" "$mesh" "$mode" "$frames" fresh 2>&1 | tail -1 | sed -E 's/.*median ([0-9.]+) ms.*/\1/')
                echo "$r $mesh $mode $name $median"
            done
        done
    done
done
