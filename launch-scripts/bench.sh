#!/usr/bin/env bash
# fracsim's benchmarks that need the whole graph (cargo bench covers the rest).
#
#   launch-scripts/bench.sh realtime [--duration S] [--scenario NAME]...
#       Builds in release, then for each scenario (default quarter-car-active, then half-car)
#       runs a bare absolute-deadline loop (the control), the whole graph in real time — sim,
#       road, controller, recorder over iceoryx2 + ROS 2 — and the control again, each at 1 kHz
#       for 60 s; all of it twice: with the defaults, then with the real-time knobs on
#       (sim.priority = 80, sim.lock_memory = true). About 12 min in all. Prints a markdown
#       table per configuration (lateness p50/p99/max and overruns of every loop,
#       p99(sim)/p99(control) against the 1.5 target, road and command ages against the 1-tick
#       target) and writes recordings/bench/realtime-defaults.json and realtime-knobs.json with
#       the machine described. Exit 1 if a target was missed or a run did not finish.
#   launch-scripts/bench.sh lockstep [--duration S] [--repeat N]
#       Builds in release, then runs launch-scripts/bench-lockstep.sh: every table scenario
#       lockstep at pace max over iceoryx2, iceoryx2 + ROS 2 and in-process (fracsim-run), N
#       rounds (default 3), with the raw iceoryx2 and in-process ping-pongs as the controls;
#       markdown tables (median rates and their range, what ROS 2 costs pair by pair) and
#       recordings/bench/lockstep.json.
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
    lockstep)
        shift
        echo "bench.sh: cargo build --release (first build: a few minutes)" >&2
        # The packages run.sh builds, so both builds resolve the same features.
        cargo build --release -p fracsim-plot -p fracsim-sim -p fracsim-road -p fracsim-controller \
            -p fracsim-recorder -p fracsim-foxglove -p fracsim-run
        exec "$repo/launch-scripts/bench-lockstep.sh" --bin-dir "$repo/target/release" "$@"
        ;;
    *)
        usage >&2
        echo "bench.sh: unknown benchmark '$1' (known: realtime, lockstep)" >&2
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
bench="$repo/target/release/fracsim-rtbench"
rc=0
echo "bench.sh: real time with the defaults" >&2
"$bench" --bin-dir "$repo/target/release" --json recordings/bench/realtime-defaults.json "$@" || rc=1
echo
echo "bench.sh: real time with the knobs: sim.priority = 80 (SCHED_FIFO), sim.lock_memory = true" >&2
"$bench" --bin-dir "$repo/target/release" --json recordings/bench/realtime-knobs.json \
    --set sim.priority=80 --set sim.lock_memory=true "$@" || rc=1
exit "$rc"
