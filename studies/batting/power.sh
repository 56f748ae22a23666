#!/usr/bin/env bash
# The runs at power of docs/batting-study-archive.md §6 (the cut-off and the arm-plane height), written
# before they ran, with the binary of this checkout copied first (a rebuild meanwhile cannot mix
# two binaries):
#   - the arm-plane heights 0.30, 0.33 and 0.37 m through the decisive protocol (decisive.sh:
#     Slurm shards, held-out best, Holm), 1,000 trials each, seed 1 as at 0.35 m;
#   - the cut-off ×1, ×100 and ×10⁴ as one sweep of 1,000 trials on shared seeds (the paper's
#     strategies k=1, k=2, k=3, AL), paired per strategy against ×1.
#
#   studies/batting/power.sh [heights|cutoff]...   (default: both, one after the other)
#
# Writes results/studies/batting/decisive/height-0.30, -0.33, -0.37 and decisive/cutoff.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
TRIALS=${TRIALS:-1000}
BIN=$(mktemp -d /tmp/activepi-power.XXXXXX)
cp target/release/activepi "$BIN/activepi"
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(heights cutoff)
for part in "${parts[@]}"; do
    case $part in
        heights)
            for h in 0.30 0.33 0.37; do
                NAME=height-$h BIN_DIR=$BIN studies/batting/decisive.sh paper "$TRIALS" --set arm.height=$h
            done ;;
        cutoff)
            "$BIN/activepi" batting sweep --set cutoff=1,1e2,1e4 --trials "$TRIALS" \
                --out "$ROOT/results/studies/batting/decisive/cutoff" --force --quiet ;;
        *) echo "power.sh: unknown part $part (allowed: heights, cutoff)" >&2; exit 2 ;;
    esac
done
