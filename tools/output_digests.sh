#!/usr/bin/env bash
# The outputs of a refactor, byte for byte: ten morphs of the bundled samples under different
# option sets (filters, EXR kinds, UV methods, shape paths, encodings, a surface fit, UDIM, one
# thread, a working space), each file written hashed into OUTDIR/hashes.txt.
#
#   bash tools/output_digests.sh /tmp/before        # on the old commit (or PYTHONPATH=OLD_TREE)
#   bash tools/output_digests.sh /tmp/after         # on the new one
#   diff /tmp/before/hashes.txt /tmp/after/hashes.txt && echo identical
#
# The version is in every file (the stage's record, each EXR's header, the texture folder's
# name): compare two trees of one version, or read the pixels where the versions differ.
set -u
out=$1; rm -rf "$out"; mkdir -p "$out"
# SAMPLES=DIR reads the samples from DIR (two trees compared on the same files: the stages record their paths)
S="${SAMPLES:-$(cd "$(dirname "$0")/.." && pwd)/sample_stages}"
run() { name=$1; shift; python -m usdmorph "$@" -o "$out/$name/out.usdc" --no-progress -q > "$out/$name.log" 2>&1; echo "$name rc=$?" >> "$out/rc.txt"; }
run box      $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda
run blob     $S/blob_to_peanut/blob.usda $S/blob_to_peanut/peanut.usda
run box_arap $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda --interpolation arap
run blob_bs  $S/blob_to_peanut/blob.usda $S/blob_to_peanut/peanut.usda --interpolation arap --encoding blendshape
run box_lz   $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda --filter lanczos3 --float --tiled
run box_bl   $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda --filter bilinear --uv-method rotate
run blob_nn  $S/blob_to_peanut/blob.usda $S/blob_to_peanut/peanut.usda --filter nearest --texture-size 300
run blob_sf  $S/blob_to_peanut/blob.usda $S/blob_to_peanut/peanut.usda --correspondence surface
run box_udim $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda --udim-out --udim-tiles 2
run box_t1   $S/box_to_sphere/box.usda $S/box_to_sphere/sphere.usda --threads 1 --working-space acescg
(cd "$out" && find . -type f \( -name '*.usdc' -o -name '*.exr' -o -name '*.usda' \) | sort | xargs sha256sum) > "$out/hashes.txt"
