#!/usr/bin/env bash
# The batting study of docs/batting-study-archive.md: what λ = 0 changes, the geometry map, and the
# earlier study's runs. Regenerates results/studies/batting/ (the decisive runs: decisive.sh).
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
FACTOR_TRIALS=40   # factor studies of the earlier study, on its scene (arm-0.40; SE shown)
MAP_TRIALS=20      # geometry map and contact points (SE shown)

study() {
    local name=$1
    shift
    if [ ${#SELECTED[@]} -eq 0 ] || [[ " ${SELECTED[*]} " == *" $name "* ]]; then
        echo "== $name: activepi $*" >&2
        "$BIN" "$@" --out "$OUT/$name" --force --quiet
    fi
}
SELECTED=("$@")

# The λ = 0 study (docs/batting-study-archive.md §1-§4): the paper's estimator, J in candidate mode, the
# canonical scene (arm plane at 0.35 m), 100 trials unless noted.
LAMBDAS=ridge=0,1e-10,1e-8,1e-6,1e-3
study lambda               batting sweep --set $LAMBDAS --trials 100
study lambda-visited-basis batting sweep --preset visited-basis --set $LAMBDAS --trials 100
study cutoff               batting sweep --set cutoff=1,1e2,1e4,1e6 --trials 100
study repeats              batting sweep --set criterion_repeats=1,5,20 --trials 50
study nu                   batting sweep --set nu=0,0.5,1 --trials 50
# The geometry map with the paper's method and basis: the arm plane's height (the paper leaves it
# open) × the ball's placement, MAP_TRIALS per point; its 0.40 m row is the earlier canonical scene.
study map-arm batting sweep --set arm.height=0.30,0.33,0.35,0.37,0.40 --set ball.distance=0.85,0.95,1.05 --set ball.angle=0.05,0.25 --trials $MAP_TRIALS

# The contact parameters the paper does not give, on the canonical scene.
study contact batting sweep --set contact.arm_ball.bounce=0.5,0.8,1 --set contact.arm_ball.mu=0.3,1 --trials $MAP_TRIALS

# The earlier study (λ = 1e-3, J cumulative, arm plane 0.40 m): kept as the record of what it
# concluded (§6). EARLIER gives its settings; its stored results came from the fit before the
# minimum-norm QR path, so rerunning moves the fits that took the SVD fallback.
EARLIER=(--preset arm-0.40 --ridge 1e-3 --j-mode cumulative)
study map        batting sweep "${EARLIER[@]}" --set ball.distance=0.7,0.85,0.95,1.05 --set ball.angle=0.05,0.25,0.45 --trials $MAP_TRIALS
study height     batting sweep "${EARLIER[@]}" --set "pin.height=0.3,0.6,0.9;arm.height=0.4,0.7,1.0" --set ball.angle=0.05,0.25 --trials $MAP_TRIALS
study episodes   batting sweep "${EARLIER[@]}" --set episodes=20,50,200 --trials $FACTOR_TRIALS
study sigma      batting sweep "${EARLIER[@]}" --set basis.sigma=0.5,1,2,4.71238898038469 --trials $FACTOR_TRIALS
study basis-scaled-sigma batting fig6 "${EARLIER[@]}" --config $HERE/basis-scaled-sigma.toml --trials $FACTOR_TRIALS
study basis-visited-grid batting fig6 "${EARLIER[@]}" --config $HERE/basis-visited-grid.toml --trials $FACTOR_TRIALS
study iterations batting fig6 "${EARLIER[@]}" --iterations 8 --trials $FACTOR_TRIALS
study test-greedy batting fig6 "${EARLIER[@]}" --test-policy greedy --trials $FACTOR_TRIALS
study gamma      batting sweep "${EARLIER[@]}" --set gamma=0.8,0.95,0.99 --trials $FACTOR_TRIALS
study basis-visited-54 batting fig6 "${EARLIER[@]}" --config $HERE/basis-visited-54.toml --trials $FACTOR_TRIALS
study estimator  batting fig6 "${EARLIER[@]}" --estimator lstd-q --trials $FACTOR_TRIALS
study map-visited-basis batting sweep "${EARLIER[@]}" --config $HERE/visited-grid-sweep.toml --set ball.distance=0.7,0.85,0.95,1.05 --set ball.angle=0.05,0.25,0.45 --trials $MAP_TRIALS
study height-visited-basis batting sweep "${EARLIER[@]}" --config $HERE/visited-grid-sweep.toml --set "pin.height=0.3,0.6,0.9;arm.height=0.4,0.7,1.0" --trials $FACTOR_TRIALS
study headline-paper-basis batting fig6 "${EARLIER[@]}" --strategies k=1,k=2,k=3,AL,on-policy,random
study headline-visited-basis batting fig6 "${EARLIER[@]}" --config $HERE/basis-visited-grid.toml --strategies k=1,k=2,k=3,AL,on-policy,random

# The decisive runs (§5) go through Slurm: studies/batting/decisive.sh PRESET TRIALS, e.g.
#   studies/batting/decisive.sh paper 2400
#   NAME=paper-cumulative studies/batting/decisive.sh paper 400 --j-mode cumulative
# (the stored paper-cumulative run holds 400 trials: its config.toml and summary.json)
