#!/usr/bin/env bash
# The lecture's figures, one command each: run from the repository's root after `cargo build --release`
# (`examples/lecture/figures.sh`); every picture is written into examples/lecture/.
set -euo pipefail
cd "$(dirname "$0")/../.."
r=target/release/revolve
out=examples/lecture
panel=(--panel 240 --no-times --png-compression high)

# 1. Faceted vs Gouraud vs Phong, and how many segments each needs to look smooth.
$r compare profiles/vase.txt --segments 6,12,48 "${panel[@]}" -o $out/modes.png -q
# 2. The highlight Gouraud misses at low resolution: a sharp highlight between vertices.
$r compare @sphere --segments 6,10,16 --scene $out/tight-highlight.toml "${panel[@]}" -o $out/missed-highlight.png -q
# 3. What each term of Blinn-Phong contributes (and the total, their sum).
$r compare profiles/vase.txt --terms --shading all "${panel[@]}" -o $out/terms.png -q
# 4. Varying the parameters: the specular exponent n_s.
$r compare @sphere --vary shininess=5,20,80,320 "${panel[@]}" -o $out/shininess.png -q
# 5. The tangent estimators on a coarse profile: the forward difference shifts the highlight.
$r compare @sphere --points 9 --segments 12 --vary estimator=forward,central,weighted,analytic "${panel[@]}" -o $out/estimators.png -q
# 6. The normals of a surface of revolution: the profile, each point's normal (two at a crease).
$r compare profiles/goblet.txt --segments 8 --normals $out/normals-goblet.svg "${panel[@]}" -o /tmp/revolve-lecture-unused.png -q
$r compare @sphere --points 7 --segments 8 --normals $out/normals-sphere.svg "${panel[@]}" -o /tmp/revolve-lecture-unused.png -q
# 7. Mach bands: the intensity along the highlight's row and its derivative (Gouraud's jumps at every edge).
$r compare @sphere --segments 16 --scanline auto "${panel[@]}" -o $out/mach.png -q
# 8. The mesh behind each mode.
$r compare profiles/vase.txt --segments 8,24 --wireframe "${panel[@]}" -o $out/wireframe.png -q
# 9. Anti-aliasing: the pawn at one and at four samples per pixel (the collar's thin edge-on cone).
$r render profiles/pawn.txt --width 400 --height 400 --png-compression high -o $out/pawn-1-sample.png -q
$r render profiles/pawn.txt --width 400 --height 400 --samples 4 --png-compression high -o $out/pawn-4-samples.png -q
rm -f /tmp/revolve-lecture-unused.png
echo "figures written to $out/"
