#!/usr/bin/env bash
# The lockstep benchmark (run by `bench.sh lockstep`): how fast the whole graph runs at pace max.
#
#   launch-scripts/bench-lockstep.sh [--duration S] [--repeat N] [--bin-dir DIR]
#       For each scenario — half-car (sim, road, recorder), quarter-car-active (+ controller,
#       closed loop), msd-state-feedback (sim, controller, recorder), bagley-torvik (sim,
#       recorder) — runs the graph through run.sh, lockstep at pace max, 1 kHz, for S seconds
#       of simulation time (default 60) over iceoryx2, then over iceoryx2 + ROS 2, then
#       in-process (run.sh --in-process: every node a thread of fracsim-run, over crossbeam),
#       then in-process with uncompressed recording chunks (what zstd costs). All of that N
#       times (default 3), round by round, so that each run over iceoryx2 + ROS 2 has one over
#       iceoryx2 alone just before it: the rates on this VM move by ±25 % from run to run.
#       The controls, measured in the same run: the raw iceoryx2 and our in-process bus's
#       ping-pong round trips between two threads (cargo bench iox_pingpong). Prints a markdown
#       table (median real-time factor and ticks/s over the N runs, their range, wall µs per
#       tick, the sim's step cost, dropped samples) and a table of what ROS 2 costs (the median
#       and range of 1 − rate with ROS 2 / rate without, pair by pair), and writes every run to
#       recordings/bench/lockstep.json. Exit 1 if a run did not finish.
#   launch-scripts/bench-lockstep.sh -h | --help   this text
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

usage() { awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"; }

duration=60
repeat=3
bin_dir="$repo/target/release"
while [ $# -gt 0 ]; do
    case "$1" in
        -h | --help) usage; exit 0 ;;
        --duration) duration="${2:?--duration needs seconds}"; shift 2 ;;
        --repeat) repeat="${2:?--repeat needs a count}"; shift 2 ;;
        --bin-dir) bin_dir="${2:?--bin-dir needs a directory}"; shift 2 ;;
        *) usage >&2; echo "bench-lockstep.sh: unknown argument '$1'" >&2; exit 2 ;;
    esac
done
case "$duration" in
    '' | *[!0-9.]* | *.*.*) echo "bench-lockstep.sh: --duration '$duration' is not a number of seconds" >&2; exit 2 ;;
esac
case "$repeat" in
    '' | *[!0-9]* | 0) echo "bench-lockstep.sh: --repeat '$repeat' is not a count of at least 1" >&2; exit 2 ;;
esac

scenarios=(half-car quarter-car-active msd-state-feedback bagley-torvik)
transports=('["iceoryx2"]' '["iceoryx2","ros2"]' in-process in-process-uncompressed)
out_dir="$repo/recordings/bench"
mkdir -p "$out_dir"
work="$(mktemp -d /tmp/fracsim-bench-lockstep.XXXXXX)"
trap 'rm -rf "$work"' EXIT

echo "bench-lockstep.sh: control — raw iceoryx2 ping-pong (cargo bench iox_pingpong)" >&2
pingpong="$(cargo bench -q -p fracsim-transport --bench iox_pingpong 2>/dev/null | tee "$work/pingpong.txt")"
# The raw variant's median round trip (µs), from the bench's markdown table.
raw_rtt_us="$(awk -F'|' '/^\| raw iceoryx2, `ipc::Service`/ { gsub(/ /, "", $3); print $3; exit }' <<<"$pingpong")"
local_rtt_us="$(awk -F'|' '/^\| our in-process bus/ { gsub(/ /, "", $3); print $3; exit }' <<<"$pingpong")"
echo "$pingpong" >&2

json_rows=()
rc=0
# Per run, keyed "scenario|transports|round": the real-time factor, step cost, drops.
declare -A rtf_of step_of dropped_of per_topic_of
label_of() { # label_of T: the transports column
    case "$1" in
        in-process) echo "in-process (crossbeam)" ;;
        in-process-uncompressed) echo "in-process, chunks uncompressed" ;;
        *) sed 's/[]["]//g; s/,/ + /g' <<<"$1" ;;
    esac
}
for ((round = 1; round <= repeat; round++)); do
    for scenario in "${scenarios[@]}"; do
        for t in "${transports[@]}"; do
            label="$(label_of "$t")"
            if [ "$t" = in-process ]; then
                how=(--in-process)
                json_t='"in-process"'
            elif [ "$t" = in-process-uncompressed ]; then
                how=(--in-process --set 'recorder.compression="none"')
                json_t='"in-process, recorder.compression = none"'
            else
                how=(--set "transport.transports=$t")
                json_t="$t"
            fi
            rec="$work/$scenario.mcap"
            rm -f "$rec"
            echo "bench-lockstep.sh: round $round/$repeat: $scenario over $label, ${duration} s" >&2
            started="$(date +%s.%N)"
            if ! FRACSIM_BIN_DIR="$bin_dir" FRACSIM_LOG_DIR="$work/logs-$scenario" ./launch-scripts/run.sh "$scenario" \
                --duration "$duration" --out "$rec" "${how[@]}" --set foxglove.enabled=false \
                --set sim.mode=\"lockstep\" --set sim.pace=\"max\" --set sim.rate_hz=1000 >"$work/run.txt" 2>&1; then
                echo "bench-lockstep.sh: $scenario over $label did not finish (see below)" >&2
                tail -n 20 "$work/run.txt" >&2
                rc=1
                continue
            fi
            wall_s="$(awk -v a="$started" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')"
            status="$(grep 'sim status (last' "$work/run.txt" | tail -n 1)"
            rtf="$(sed -n 's/.*real-time factor \([0-9.]*\).*/\1/p' <<<"$status")"
            step_us="$(sed -n 's/.*step cost \([0-9.]*\) µs.*/\1/p' <<<"$status")"
            dropped="$(sed -n 's/.*dropped \([0-9]*\).*/\1/p' <<<"$status")"
            per_topic="$(sed -n 's/^dropped by the sim, per topic: //p' "$work/run.txt")"
            if [ -z "$rtf" ]; then
                echo "bench-lockstep.sh: $scenario over $label: no final status in the summary" >&2
                rc=1
                continue
            fi
            key="$scenario|$t|$round"
            rtf_of[$key]="$rtf"
            step_of[$key]="$step_us"
            dropped_of[$key]="$dropped"
            per_topic_of[$key]="$per_topic"
            ticks_per_s="$(awk -v r="$rtf" 'BEGIN { printf "%.0f", r * 1000 }')"
            us_per_tick="$(awk -v r="$rtf" 'BEGIN { printf "%.1f", 1000 / r }')"
            json_rows+=("{\"scenario\": \"$scenario\", \"transports\": $json_t, \"round\": $round, \"real_time_factor\": $rtf, \"ticks_per_s\": $ticks_per_s, \"wall_us_per_tick\": $us_per_tick, \"step_cost_us\": $step_us, \"dropped\": $dropped, \"dropped_per_topic\": \"$per_topic\", \"launcher_wall_s\": $wall_s}")
        done
    done
done

# median_range V...: "median min max" of the numbers given.
median_range() {
    printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END {
        if (NR == 0) exit
        m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
        print m, v[1], v[NR] }'
}
rows=()
cost_rows=()
for scenario in "${scenarios[@]}"; do
    for t in "${transports[@]}"; do
        rtfs=() steps=() dropped=0 topics=""
        for ((round = 1; round <= repeat; round++)); do
            key="$scenario|$t|$round"
            [ -n "${rtf_of[$key]:-}" ] || continue
            rtfs+=("${rtf_of[$key]}")
            steps+=("${step_of[$key]}")
            dropped=$((dropped + ${dropped_of[$key]}))
            # Each run's own per-topic list, so the sum beside them adds up.
            [ -z "${per_topic_of[$key]}" ] || topics="${topics:+$topics; }${per_topic_of[$key]}"
        done
        [ "${#rtfs[@]}" -gt 0 ] || continue
        read -r rtf lo hi <<<"$(median_range "${rtfs[@]}")"
        read -r step_us _ _ <<<"$(median_range "${steps[@]}")"
        rows+=("$(awk -v s="$scenario" -v l="$(label_of "$t")" -v r="$rtf" -v lo="$lo" -v hi="$hi" \
            -v n="${#rtfs[@]}" -v st="$step_us" -v d="$dropped${topics:+ ($topics)}" 'BEGIN {
            printf "| %s | %s | %.1f | %.0f | %.0f–%.0f (%d) | %.1f | %.2f | %s |", s, l, r, r * 1000, lo * 1000, hi * 1000, n, 1000 / r, st, d }')")
    done
    # What ROS 2 costs, pair by pair: each run with ROS 2 against the run without just before it.
    costs=()
    for ((round = 1; round <= repeat; round++)); do
        key_without="$scenario|${transports[0]}|$round"
        key_with="$scenario|${transports[1]}|$round"
        without="${rtf_of[$key_without]:-}"
        with="${rtf_of[$key_with]:-}"
        [ -n "$without" ] && [ -n "$with" ] || continue
        costs+=("$(awk -v a="$without" -v b="$with" 'BEGIN { printf "%.1f", 100 * (1 - b / a) }')")
    done
    if [ "${#costs[@]}" -gt 0 ]; then
        read -r cost lo hi <<<"$(median_range "${costs[@]}")"
        cost_rows+=("$(awk -v s="$scenario" -v c="$cost" -v lo="$lo" -v hi="$hi" -v n="${#costs[@]}" 'BEGIN {
            printf "| %s | %.1f %% | %.1f %% to %.1f %% | %d |", s, c, lo, hi, n }')")
    fi
done

echo
echo "Lockstep at pace max, 1 kHz, ${duration} s of simulation time per run, ${repeat} rounds, $(nproc) CPUs ($(date -u +%F))."
echo "Controls (two threads, same run): raw iceoryx2 ping-pong round trip, median ${raw_rtt_us:-?} µs; our in-process bus, ${local_rtt_us:-?} µs."
echo
echo "| scenario | transports | real-time factor | ticks/s | range (runs) | wall µs per tick | sim step µs | dropped |"
echo "|---|---|---:|---:|---:|---:|---:|---|"
printf '%s\n' "${rows[@]}"
echo
echo "What ROS 2 costs: 1 − (ticks/s over iceoryx2 + ROS 2) / (ticks/s over iceoryx2 alone, the run just before)."
echo
echo "| scenario | median | range | pairs |"
echo "|---|---:|---:|---:|"
printf '%s\n' "${cost_rows[@]}"
{
    echo "{\"date\": \"$(date -u +%FT%TZ)\", \"cpus\": $(nproc), \"duration_s\": $duration, \"rounds\": $repeat, \"raw_iceoryx2_round_trip_us\": ${raw_rtt_us:-null}, \"in_process_bus_round_trip_us\": ${local_rtt_us:-null},"
    echo " \"runs\": ["
    for i in "${!json_rows[@]}"; do
        sep=","
        [ "$i" -lt $((${#json_rows[@]} - 1)) ] || sep=""
        echo "  ${json_rows[$i]}$sep"
    done
    echo " ]}"
} >"$out_dir/lockstep.json"
echo
echo "bench-lockstep.sh: wrote $out_dir/lockstep.json" >&2
exit "$rc"
