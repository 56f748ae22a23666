#!/usr/bin/env bash
# What portability costs (docs/choices.md §4, "What portability costs"): the `paper` preset built
# twice from this commit, with the portable matrix-product kernel (as every build) and with
# matrixmultiply's run-time dispatch (MMTEST_FEATURE empty), run side by side on one thread
# each, then the equivalence gate between them.
#
#   studies/batting/portability.sh [TRIALS]        # default 100
#
# Writes results/studies/portability/ (the gate's report and each run's times).
set -euo pipefail
cd "$(dirname "$0")/../.."
TRIALS=${1:-100}
WORK=$(mktemp -d)
OUT=results/studies/portability
cargo build --release --locked --bin activepi
cp target/release/activepi "$WORK/activepi-portable"
MMTEST_FEATURE= cargo build --release --locked --bin activepi --target-dir target/dispatched
cp target/dispatched/release/activepi "$WORK/activepi-dispatched"
for B in portable dispatched; do
    ( /usr/bin/time -f "%e s wall, %U s user" "$WORK/activepi-$B" batting fig6 --preset paper --trials "$TRIALS" \
        --strategies k=1,k=2,k=3,AL --threads 1 --quiet --out "$WORK/$B" 2>"$WORK/$B-time.txt" ) &
done
wait
mkdir -p "$OUT"
cp "$WORK/portable-time.txt" "$WORK/dispatched-time.txt" "$OUT/"
"$WORK/activepi-portable" equivalence "$WORK/portable" "$WORK/dispatched" --out "$OUT" || true
echo "portability: $(cat "$OUT/portable-time.txt") portable; $(cat "$OUT/dispatched-time.txt") dispatched; report in $OUT" >&2
