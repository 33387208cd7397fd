#!/usr/bin/env bash
# Reproduces every figure and table of the four papers through the running system: builds the
# node binaries (release), runs every paper case through the node graph (launch-scripts/run.sh,
# lockstep, pace max; seed 003's sweeps in process), one progress line per case, and writes
#   recordings/report/README.md   the report: each of our numbers beside the paper's, with the
#                                 relative difference and a one-line reason where they differ
#   recordings/report/*.png       the figures (seed 000 Figs. 5–8 and a sensitivity figure over α
#                                 and c₂; seed 001 Figs. 5–10; seed 002 phase portraits and the
#                                 DAC; seed 003 Figs. 1–7)
#   recordings/report/runs/       every run's recording (MCAP) and log
# and prints its total time (2–3 minutes on 2 cores after the release build).
#
#   launch-scripts/reproduce.sh [--short] [--out DIR]   (passed to fracsim-report)
#   --short: short runs and coarse grids (what CI checks; not the published numbers)
#   launch-scripts/reproduce.sh -h | --help   this text (nothing is built)
#
# Needs pkg-config, fontconfig's development files and a font (checked first: if one is missing
# it prints the apt-get line and exits 2). Exit status: 0 with the report written, 1 if a run
# failed (the case and its log are named), 2 on bad arguments or a missing system package.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

for arg in "$@"; do
    case "$arg" in
        -h | --help)
            awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"
            exit 0
            ;;
    esac
done

# shellcheck source=launch-scripts/preflight.sh
. "$repo/launch-scripts/preflight.sh"
fracsim_preflight reproduce.sh build fonts

echo "reproduce.sh: cargo build --release (first build: a few minutes)" >&2
cargo build --release -p fracsim-sim -p fracsim-road -p fracsim-controller -p fracsim-recorder -p fracsim-plot \
    -p fracsim-report

start=$(date +%s)
FRACSIM_BIN_DIR="$repo/target/release" "$repo/target/release/fracsim-report" "$@"
echo "reproduce.sh: done in $(( $(date +%s) - start )) s"
