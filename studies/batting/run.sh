#!/usr/bin/env bash
# The batting study of docs/batting-study.md: why the Figure 6 curves stop rising, and where in
# the unspecified geometry the paper's shape appears. Regenerates results/studies/batting/.
#
#   studies/batting/run.sh            # every study, in order
#   studies/batting/run.sh map gamma  # only these
#
# Each study is one activepi command; `make study` builds the binary and runs them all.
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-target/release/activepi}
OUT=${OUT:-results/studies/batting}
HERE=studies/batting
FACTOR_TRIALS=40   # factor studies on the canonical scene (SE shown)
MAP_TRIALS=20      # geometry map points (SE shown)

study() {
    local name=$1
    shift
    if [ ${#SELECTED[@]} -eq 0 ] || [[ " ${SELECTED[*]} " == *" $name "* ]]; then
        echo "== $name: activepi $*" >&2
        "$BIN" "$@" --out "$OUT/$name" --force --quiet
    fi
}
SELECTED=("$@")

# Where the paper's shape appears: the placement of ball and pin, then the launch height
# (pin and arm plane raised together so that the ball stays in the arm's plane).
study map        batting sweep --set ball.distance=0.7,0.85,0.95,1.05 --set ball.angle=0.05,0.25,0.45 --trials $MAP_TRIALS
study height     batting sweep --set "pin.height=0.3,0.6,0.9;arm.height=0.4,0.7,1.0" --set ball.angle=0.05,0.25 --trials $MAP_TRIALS

# Why the plateau: one factor at a time on the canonical scene.
study episodes   batting sweep --set episodes=20,50,200 --trials $FACTOR_TRIALS
study sigma      batting sweep --set basis.sigma=0.5,1,2,4.71238898038469 --trials $FACTOR_TRIALS
study basis-scaled-sigma batting fig6 --config $HERE/basis-scaled-sigma.toml --trials $FACTOR_TRIALS
study basis-visited-grid batting fig6 --config $HERE/basis-visited-grid.toml --trials $FACTOR_TRIALS
study iterations batting fig6 --iterations 8 --trials $FACTOR_TRIALS
study test-greedy batting fig6 --test-policy greedy --trials $FACTOR_TRIALS
study gamma      batting sweep --set gamma=0.8,0.95,0.99 --trials $FACTOR_TRIALS
study basis-visited-54 batting fig6 --config $HERE/basis-visited-54.toml --trials $FACTOR_TRIALS
study estimator  batting fig6 --estimator lstd-q --trials $FACTOR_TRIALS

# The same map and launch heights with the basis that resolves the swing (basis-visited-grid).
study map-visited-basis batting sweep --config $HERE/visited-grid-sweep.toml --set ball.distance=0.7,0.85,0.95,1.05 --set ball.angle=0.05,0.25,0.45 --trials $MAP_TRIALS
study height-visited-basis batting sweep --config $HERE/visited-grid-sweep.toml --set "pin.height=0.3,0.6,0.9;arm.height=0.4,0.7,1.0" --trials $FACTOR_TRIALS

# Headline runs at paper scale (100 trials), every strategy including the passive baselines.
study headline-paper-basis batting fig6 --strategies k=1,k=2,k=3,AL,on-policy,random
study headline-visited-basis batting fig6 --config $HERE/basis-visited-grid.toml --strategies k=1,k=2,k=3,AL,on-policy,random
