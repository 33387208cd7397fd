#!/usr/bin/env bash
# The real-time soak: quarter-car-active in real time for an hour (sim, recorder, live view,
# and a road and a controller that the soak kills and starts again at random about once a
# minute, from the launcher's join line), with Foxglove clients connecting and leaving and the
# recording rotating. It samples every node's memory and descriptors, then reads the recording
# back: each restart's pick-up, the inputs applied tick for tick against the status's counts,
# and anything missing outside the restarts' gaps. Exit 0 when it all held.
#
#   launch-scripts/soak.sh [--duration S] [--restart-every S] [--client-every S] [--rotate S]
#                          [--seed N] [--out-dir DIR] [--json FILE]     (fracsim-soak --help)
#
# Needs node and npm (the live-view client, tests/js: installed by launch-scripts/test.sh).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
case "${1:-}" in
    -h | --help) awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"; exit 0 ;;
esac
# shellcheck source=launch-scripts/preflight.sh
. "$repo/launch-scripts/preflight.sh"
fracsim_preflight soak.sh build node
echo "soak.sh: cargo build --release" >&2
cargo build --release -p fracsim-rtbench -p fracsim-run -p fracsim-sim -p fracsim-road -p fracsim-controller \
    -p fracsim-recorder -p fracsim-foxglove
if [ ! -d tests/js/node_modules ]; then
    echo "soak.sh: installing the live-view client's npm packages into tests/js/node_modules/" >&2
    npm ci --prefix tests/js --no-audit --no-fund --loglevel=error
fi
mkdir -p recordings/soak
exec "$repo/target/release/fracsim-soak" --bin-dir "$repo/target/release" "$@"
