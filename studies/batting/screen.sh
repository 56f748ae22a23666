#!/usr/bin/env bash
# The screen of docs/batting-study-archive.md §8: every open choice that is a configuration value, varied
# one at a time at today's defaults (λ = 0, J `candidate`, arm plane 0.35 m), 200 trials each on
# the shared seeds of seed 1, the paper's strategies. Each run's claims.csv gives every claim's
# verdict with its interval; a choice that moves a verdict is taken to 1,000 trials.
#
#   studies/batting/screen.sh [NAME...]   (default: every run below)
#   OUT=results/studies/batting/followup TRIALS=1000 studies/batting/screen.sh default nu-iwcv ...
#       (the follow-up at 1,000 trials of the choices that move a verdict, §8)
#
# Writes ${OUT:-results/studies/batting/screen}/NAME/ with the binary of this checkout, copied
# first.
set -euo pipefail
cd "$(dirname "$0")/../.."
TRIALS=${TRIALS:-200}
OUT=${OUT:-results/studies/batting/screen}
BIN=$(mktemp -d /tmp/activepi-screen.XXXXXX)/activepi
cp target/release/activepi "$BIN"
SELECTED=("$@")
screen() {
    local name=$1
    shift
    if [ ${#SELECTED[@]} -eq 0 ] || [[ " ${SELECTED[*]} " == *" $name "* ]]; then
        echo "== screen $name: activepi batting fig6 $*" >&2
        "$BIN" batting fig6 --trials "$TRIALS" "$@" --out "$OUT/$name" --force --quiet
        gzip -9nf "$OUT/$name/trials.csv"
    fi
}
screen default
screen episodes-10        --set episodes=10
screen gamma-0.9          --set gamma=0.9
screen gamma-0.99         --set gamma=0.99
screen iterations-6       --set iterations=6
screen sigma-half         --set basis.sigma=2.356194490192345
screen estimator-lstd-q   --estimator lstd-q
screen test-greedy        --test-policy greedy
screen nu-iwcv            --nu iwcv
screen ball-pin-mu-1      --set contact.ball_pin.mu=1
screen ground-bounce-0.5  --set contact.ground.bounce=0.5
screen arm-pin-mu-1       --set contact.arm_pin.mu=1
screen soft-cfm-1e-3      --set contact.soft_cfm=1e-3
screen bounce-vel-0.1     --set contact.bounce_vel=0.1
screen max-points-4       --set contact.max_points=4
# The choices that are code, made configurable for this screen (tests/it/open_choices.rs).
screen ties-split         --config studies/batting/ties-split.toml
screen psi-unpooled       --estimator bellman-unpooled
screen noise-per-substep  --set noise.per_substep=1
screen quick-step-20      --set step.quick_iterations=20
