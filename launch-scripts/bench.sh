#!/usr/bin/env bash
# fracsim's benchmarks that need the whole graph (cargo bench covers the rest).
#
#   launch-scripts/bench.sh realtime [--duration S] [--scenario NAME]... [--json FILE]
#       Builds in release, then for each scenario (default quarter-car-active, then half-car)
#       runs a bare absolute-deadline loop (the control) and right after it the whole graph in
#       real time — sim, road, controller, recorder over iceoryx2 + ROS 2 — each at 1 kHz for
#       60 s (about 4 min in all). Prints a markdown table (lateness p50/p99/max and overruns of
#       both loops, p99(sim)/p99(bare) against the 1.5 target, road and command ages against
#       the 1-tick target) and writes recordings/bench/realtime.json with the machine described.
#       Exit 1 if a target was missed or a run did not finish (then nothing is a measurement).
#   launch-scripts/bench.sh -h | --help   this text (nothing is built)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

usage() { awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"; }

case "${1:-}" in
    -h | --help | "")
        usage
        [ -n "${1:-}" ] || exit 2
        exit 0
        ;;
    realtime) shift ;;
    *)
        usage >&2
        echo "bench.sh: unknown benchmark '$1' (known: realtime)" >&2
        exit 2
        ;;
esac

# shellcheck source=launch-scripts/preflight.sh
. "$repo/launch-scripts/preflight.sh"
fracsim_preflight bench.sh build

echo "bench.sh: cargo build --release (first build: a few minutes)" >&2
cargo build --release -p fracsim-sim -p fracsim-road -p fracsim-controller -p fracsim-recorder -p fracsim-plot \
    -p fracsim-rtbench
mkdir -p recordings/bench
exec "$repo/target/release/fracsim-rtbench" --bin-dir "$repo/target/release" "$@"
