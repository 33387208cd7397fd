#!/usr/bin/env bash
# fracsim's main job: builds the node binaries (release), runs seed 000's half-car at 60 km/h
# in real time for 10 s (road, sim, recorder over iceoryx2 + ROS 2; the live view for Foxglove at
# ws://127.0.0.1:8765, layout launch-scripts/foxglove/half_car.json), and leaves
#   recordings/half-car-<time>.mcap   the MCAP recording (ROS 2 profile: Foxglove, ros2 bag, Python)
#   recordings/half-car-<time>.png    y_C and φ over time
# and prints the summary: amplitudes of y_C and φ beside the frequency response and the paper's
# (0.15 m, 0.024 rad at 60 km/h), overruns and lateness of the real-time loop, and the ages of
# the road samples the sim applied (0 = each tick's own sample).
#
#   launch-scripts/demo.sh [--duration S] [--set section.key=value ...]   (passed to run.sh)
#   e.g. launch-scripts/demo.sh --set road.speed_kmh=25
#   launch-scripts/demo.sh -h | --help   this text (nothing is built)
#
# Needs pkg-config, fontconfig's development files and a font (checked first: if one is missing
# it prints the apt-get line and exits 2).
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
fracsim_preflight demo.sh build fonts

echo "demo.sh: cargo build --release (first build: a few minutes)" >&2
cargo build --release -p fracsim-sim -p fracsim-road -p fracsim-controller -p fracsim-recorder -p fracsim-plot \
    -p fracsim-foxglove -p fracsim-run

stamp="$(date -u +%Y%m%d-%H%M%S)"
mkdir -p recordings
mcap="$repo/recordings/half-car-$stamp.mcap"
png="$repo/recordings/half-car-$stamp.png"

set +e
"$repo/launch-scripts/run.sh" half-car --release --set sim.mode=realtime --duration 10 --out "$mcap" "$@"
rc=$?
set -e
if [ -f "$mcap" ]; then
    "$repo/target/release/fracsim-plot" png "$mcap" "$png" >/dev/null
    echo
    echo "recording: $mcap"
    echo "plot:      $png"
    echo "open the recording in Foxglove Studio, or: ros2 bag info $mcap"
fi
exit "$rc"
