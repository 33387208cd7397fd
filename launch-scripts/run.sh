#!/usr/bin/env bash
# Runs one fracsim scenario: every node it needs, supervised, the recording, a summary.
#
#   launch-scripts/run.sh SCENARIO [--duration S] [--out FILE.mcap] [--set section.key=value ...]
#                         [--external road|controller|foxglove ...] [--in-process] [--check]
#                         [--release | --debug]
#
# SCENARIO is a name from launch-scripts/scenarios/ (half-car, msd-pid, ...) or a file. This
# script builds the binaries when they are missing (release unless --debug) and hands the rest
# to fracsim-run, the supervisor (nodes/run; `fracsim-run --help` lists every option): it checks
# the scenario with every node first (a bad one: node, section, field and value named, exit 2,
# nothing started), starts the nodes in order (live view, recorder, controller, road, sim), each
# once the one before says it is ready, stops the whole graph when any node exits before the
# sim's final status, stops the nodes in order on Ctrl-C / SIGTERM / SIGHUP so the recording is
# finalised, and prints the recording's summary. --external NODE leaves that node to you (the
# line to join with is printed); --in-process runs the nodes as threads of one process.
#
# Exit code: 0 when the sim finished and every node exited cleanly; 2 for bad input (or a
# missing system package when it must build: launch-scripts/preflight.sh); 1 when a node failed,
# exited early, or the run is incomplete or overloaded; 130 / 143 / 129 after Ctrl-C / SIGTERM /
# SIGHUP with every node stopped cleanly.
#
# Environment: FRACSIM_NAMESPACE, FRACSIM_IOX_PREFIX, ROS_DOMAIN_ID, FRACSIM_BIN_DIR (default
# target/release or target/debug), FRACSIM_READY_TIMEOUT_S (60), FRACSIM_STOP_TIMEOUT_S (10),
# FRACSIM_LOG_DIR (default a new fracsim-run-NAME.* in the temp directory, named at the end).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
profile=release
args=()
for arg in "$@"; do
    case "$arg" in
        -h | --help) awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"; exit 0 ;;
        --release) profile=release ;;
        --debug) profile=debug ;;
        *) args+=("$arg") ;;
    esac
done
bindir="${FRACSIM_BIN_DIR:-$repo/target/$profile}"
for node in run sim road controller recorder foxglove; do
    if [ ! -x "$bindir/fracsim-$node" ]; then
        if [ -n "${FRACSIM_BIN_DIR:-}" ]; then
            echo "run.sh: $bindir/fracsim-$node missing (FRACSIM_BIN_DIR)" >&2
            exit 1
        fi
        # shellcheck source=launch-scripts/preflight.sh
        . "$repo/launch-scripts/preflight.sh"
        fracsim_preflight run.sh build
        echo "run.sh: building the node binaries ($profile)..." >&2
        flag=()
        [ "$profile" = release ] && flag=(--release)
        (cd "$repo" && cargo build "${flag[@]}" -p fracsim-run -p fracsim-sim -p fracsim-road \
            -p fracsim-controller -p fracsim-recorder -p fracsim-foxglove) || { echo "run.sh: build failed" >&2; exit 1; }
        break
    fi
done
export FRACSIM_BIN_DIR="$bindir" FRACSIM_REPO="$repo" FRACSIM_LAUNCHER=run.sh
exec "$bindir/fracsim-run" "${args[@]}"
