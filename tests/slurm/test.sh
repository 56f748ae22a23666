#!/usr/bin/env bash
# `make slurm-test` and CI run this one script: build the binary the recipe runs, then the
# README's Slurm recipe on a one-node cluster (tests/slurm/run.sh; exit 77 when Slurm cannot run
# on this machine).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --locked
exec tests/slurm/run.sh
