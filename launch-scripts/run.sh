#!/usr/bin/env bash
# Runs one fracsim scenario: every node it needs, the recording, a summary.
#
#   launch-scripts/run.sh SCENARIO [--duration S] [--out FILE.mcap] [--set section.key=value ...]
#                         [--external road|controller|foxglove ...] [--in-process]
#                         [--release | --debug]
#
# SCENARIO is a name from launch-scripts/scenarios/ (half-car, msd-pid, vdp, ...) or a path.
# The scenario is validated first (a bad one: the node, section and field are named, exit 2,
# nothing started). Nodes start in the order foxglove (the live view: in real time unless
# foxglove.enabled = false; its URL is printed), recorder, controller, road, sim, each once it has
# printed `fracsim-<node> ready`; logs go to a per-run temp directory. The run ends when the sim
# has sent its final status and the other nodes have stopped on it. Ctrl-C / SIGTERM / SIGHUP
# (a closed terminal) stops the nodes in the order sim, road, controller, foxglove, recorder so the
# recording is finalised; the nodes also die with this script if it is killed (SIGKILL).
# Then the recording's summary is printed ("run incomplete" instead of metrics when the sim did
# not reach its last tick).
#
# --in-process runs the same nodes as threads of one process (fracsim-run), over crossbeam
# channels instead of iceoryx2 and ROS 2: the same recording, without the process hops, for
# batch runs (docs/lockstep.md). Nothing outside the process can join it: no ROS 2 topics, no
# /clock, no live view (refused unless foxglove.enabled = false), no --external node.
#
# Supervision: a node that exits before the sim's final status, whatever its exit code, stops
# the whole graph (exit 1, the node named). --external NODE leaves that node (road, controller
# or foxglove; repeatable) to you: it is not started here, so you start (and may restart) it by
# hand, on this host or another, with the same scenario; the sim holds its input while it is
# away and counts it (the live view is no input: the sim never waits for it).
#
# Exit code: 0 if the sim finished and every node exited 0; 2 for a bad scenario or bad
# environment value (or, when it must build, a missing system package: see
# launch-scripts/preflight.sh); 1 if a node failed, exited early or the run is incomplete;
# 130 / 143 / 129 after Ctrl-C / SIGTERM / SIGHUP with every node stopped cleanly.
#
# Environment: FRACSIM_NAMESPACE (→ --set transport.namespace=...; default: the scenario's, else
# run_<pid>_<random>, printed, which an --external node or a tool joins), FRACSIM_IOX_PREFIX
# (→ --set transport.iceoryx2.file_prefix=...), ROS_DOMAIN_ID (read by the ROS 2 transport),
# FRACSIM_BIN_DIR (directory of the fracsim-* binaries; default target/release or target/debug),
# FRACSIM_READY_TIMEOUT_S (default 60), FRACSIM_STOP_TIMEOUT_S (default 10): whole seconds.
# FRACSIM_LOG_DIR (the nodes' stdout/stderr; default a new fracsim-run-NAME.XXXXXX in the temp
# directory, kept after the run and named in its last line).
set -uo pipefail
set -m # children get their own process groups: a terminal Ctrl-C reaches only this script,
#        which then stops the nodes in order.

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
me="run.sh"

usage() {
    awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"
}

die() { # die CODE MESSAGE
    echo "$me: $2" >&2
    exit "$1"
}

scenario_arg=""
profile="release"
sets=()
duration=""
out=""
in_process=""
declare -A external=()
while [ $# -gt 0 ]; do
    case "$1" in
        -h | --help) usage; exit 0 ;;
        --release) profile="release" ;;
        --debug) profile="debug" ;;
        --in-process) in_process=1 ;;
        --duration) [ $# -ge 2 ] || die 2 "--duration needs a value"; duration="$2"; shift ;;
        --duration=*) duration="${1#--duration=}" ;;
        --out) [ $# -ge 2 ] || die 2 "--out needs a value"; out="$2"; shift ;;
        --out=*) out="${1#--out=}" ;;
        --set) [ $# -ge 2 ] || die 2 "--set needs section.key=value"; sets+=(--set "$2"); shift ;;
        --set=*) sets+=(--set "${1#--set=}") ;;
        --external | --external=*)
            if [ "$1" = --external ]; then
                [ $# -ge 2 ] || die 2 "--external needs a node (road, controller or foxglove)"
                ext="$2"
                shift
            else
                ext="${1#--external=}"
            fi
            case "$ext" in
                road | controller | foxglove) external[$ext]=1 ;;
                *) die 2 "--external $ext: only road, controller or foxglove can be left to you" ;;
            esac
            ;;
        -*) die 2 "unknown option $1 (see --help)" ;;
        *)
            [ -z "$scenario_arg" ] || die 2 "one scenario only (got '$scenario_arg' and '$1')"
            scenario_arg="$1"
            ;;
    esac
    shift
done
[ -n "$scenario_arg" ] || { usage >&2; die 2 "no SCENARIO given"; }

# Environment values are whole seconds; anything else is refused before it reaches arithmetic.
seconds_env() { # seconds_env NAME DEFAULT
    local v="${!1:-$2}"
    [[ "$v" =~ ^[0-9]{1,6}$ ]] || die 2 "environment $1='$v': must be a whole number of seconds (0..999999)"
    printf '%s' "$((10#$v))"
}
ready_timeout="$(seconds_env FRACSIM_READY_TIMEOUT_S 60)" || exit 2
stop_timeout="$(seconds_env FRACSIM_STOP_TIMEOUT_S 10)" || exit 2

# Resolve the scenario: a path, or a name in launch-scripts/scenarios/.
if [ -f "$scenario_arg" ]; then
    scenario="$(cd "$(dirname "$scenario_arg")" && pwd)/$(basename "$scenario_arg")"
elif [ -f "$repo/launch-scripts/scenarios/$scenario_arg.toml" ]; then
    scenario="$repo/launch-scripts/scenarios/$scenario_arg.toml"
else
    known="$(cd "$repo/launch-scripts/scenarios" && ls -- *.toml 2>/dev/null | sed 's/\.toml$//' | tr '\n' ' ')"
    die 2 "no scenario '$scenario_arg': not a file, not one of: $known"
fi

[ -n "${FRACSIM_NAMESPACE:-}" ] && sets+=(--set "transport.namespace=\"$FRACSIM_NAMESPACE\"")
[ -n "${FRACSIM_IOX_PREFIX:-}" ] && sets+=(--set "transport.iceoryx2.file_prefix=\"$FRACSIM_IOX_PREFIX\"")
dur_args=()
[ -n "$duration" ] && dur_args=(--duration "$duration")

bindir="${FRACSIM_BIN_DIR:-$repo/target/$profile}"
plot="$bindir/fracsim-plot"
if [ ! -x "$plot" ] || { [ -n "$in_process" ] && [ ! -x "$bindir/fracsim-run" ]; }; then
    flag=""
    [ "$profile" = release ] && flag="--release"
    # shellcheck source=launch-scripts/preflight.sh
    . "$repo/launch-scripts/preflight.sh"
    fracsim_preflight "$me" build
    echo "$me: building the node binaries ($profile)..." >&2
    (cd "$repo" && cargo build $flag -p fracsim-plot -p fracsim-sim -p fracsim-road -p fracsim-controller \
        -p fracsim-recorder -p fracsim-foxglove -p fracsim-run) || die 1 "build failed"
fi

# Validate the whole scenario and learn its graph (exit 2 names node, section, field).
plan="$("$plot" plan --scenario "$scenario" "${sets[@]}" "${dur_args[@]}" ${out:+--out "$out"})"
rc=$?
[ $rc -eq 0 ] || { echo "$me: scenario $scenario rejected; nothing started" >&2; exit 2; }
plan_get() { printf '%s\n' "$plan" | sed -n "s/^$1=//p"; }
name="$(plan_get name)"
read -r -a nodes <<<"$(plan_get nodes)"
# Every run is isolated unless told to join one: without a namespace from the scenario or
# FRACSIM_NAMESPACE, this run gets its own (iceoryx2 services "<ns>/fracsim/...", ROS 2 topics
# "/<ns>/fracsim/...", "/<ns>/clock"), so two rigs on one host or ROS 2 domain never cross.
namespace="$(plan_get namespace)"
if [ -z "$namespace" ]; then
    namespace="run_$$_${RANDOM}"
    sets+=(--set "transport.namespace=\"$namespace\"")
fi
if [ -z "$out" ]; then
    out="$(plan_get out)"
    [ -n "$out" ] || out="$repo/recordings/$name-$(date -u +%Y%m%d-%H%M%S).mcap"
fi
node_args=(--scenario "$scenario" "${sets[@]}" "${dur_args[@]}" --out "$out")

for n in "${nodes[@]}"; do
    [ -x "$bindir/fracsim-$n" ] || die 1 "$bindir/fracsim-$n missing (cargo build --$profile --bins)"
done
# Every node checks the scenario as it would run it (`--check`: its own section in depth, e.g.
# the controller's gain design or the road's synthesis limits, the transports' settings and
# ROS_DOMAIN_ID, the output path), opening no port and creating no file, before any node runs.
for n in "${nodes[@]}"; do
    if ! msg="$("$bindir/fracsim-$n" "${node_args[@]}" --check 2>&1 >/dev/null)"; then
        echo "$me: node $n rejected the scenario: $msg" >&2
        echo "$me: nothing started" >&2
        exit 2
    fi
done
mkdir -p "$(dirname "$out")" || die 1 "cannot create the directory of $out"

for n in "${!external[@]}"; do
    printf '%s\n' "${nodes[@]}" | grep -qx "$n" || die 2 "--external $n: scenario $name has no $n node"
done
if [ -n "$in_process" ]; then
    [ "${#external[@]}" -eq 0 ] ||
        die 2 "--in-process runs every node in one process: --external ${!external[*]} cannot join it"
    if printf '%s\n' "${nodes[@]}" | grep -qx foxglove; then
        die 2 "--in-process: scenario $name has the live view (foxglove), which does not run in-process: add --set foxglove.enabled=false"
    fi
    [ -x "$bindir/fracsim-run" ] || die 1 "$bindir/fracsim-run missing (cargo build --$profile --bins)"
fi
supervised=()
for n in "${nodes[@]}"; do
    [ -n "${external[$n]:-}" ] || supervised+=("$n")
done

if [ -n "${FRACSIM_LOG_DIR:-}" ]; then
    logdir="$FRACSIM_LOG_DIR"
    mkdir -p -- "$logdir" 2>/dev/null && [ -w "$logdir" ] ||
        die 2 "FRACSIM_LOG_DIR='$logdir': cannot create or write that directory"
else
    logdir="$(mktemp -d "${TMPDIR:-/tmp}/fracsim-run-$name.XXXXXX")"
fi
declare -A pid=() status=()
interrupted=""
trap 'interrupted=INT' INT
trap 'interrupted=TERM' TERM
trap 'interrupted=HUP' HUP
# Every node asks the kernel for SIGTERM when this script's process ends (even by SIGKILL).
export FRACSIM_SUPERVISOR_PID=$$

alive() { [ -n "${pid[$1]:-}" ] && [ -z "${status[$1]:-}" ] && kill -0 "${pid[$1]}" 2>/dev/null; }

reap() { # reap NODE: collect the exit status of an exited node
    if [ -n "${pid[$1]:-}" ] && [ -z "${status[$1]:-}" ]; then
        wait "${pid[$1]}"
        status[$1]=$?
    fi
}

stop() { # stop NODE: SIGTERM, wait, SIGKILL after the timeout; records its status
    local n="$1" waited=0
    [ -n "${pid[$n]:-}" ] || return 0
    if alive "$n"; then
        kill -TERM "${pid[$n]}" 2>/dev/null
        while alive "$n" && [ "$waited" -lt $((stop_timeout * 10)) ]; do
            sleep 0.1
            waited=$((waited + 1))
        done
        if alive "$n"; then
            echo "$me: $n did not stop within ${stop_timeout}s of SIGTERM; killing it" >&2
            kill -KILL "${pid[$n]}" 2>/dev/null
        fi
    fi
    reap "$n"
}

stop_all() { # in the order sim, road, controller, live view, recorder: the recorder sees everything
    local n
    for n in sim road controller foxglove recorder; do stop "$n"; done
}

show_log() { # show_log NODE: the node's own error line first (`fracsim-NODE: ...`, what it
    # prints as it fails), then the last lines of its log, which may be DDS noise
    local said
    said="$(grep -a "^fracsim-$1: " "$logdir/$1.err" | tail -n 3)"
    if [ -n "$said" ]; then
        while IFS= read -r line; do echo "$me: $1 error: $line" >&2; done <<<"$said"
    fi
    echo "---- $1 stderr (last lines; all in $logdir/$1.err) ----" >&2
    tail -n 15 "$logdir/$1.err" >&2
}

summarize() { # summarize FILE: exit 3 of fracsim-plot (run incomplete) is expected after a signal
    "$plot" summary "$1" --scenario "$scenario" "${sets[@]}" 2>&1
    local rc=$?
    if [ "$rc" -ne 0 ] && ! { [ "$rc" -eq 3 ] && [ -n "$interrupted" ]; }; then
        code=1
    fi
}

signal_exit() { # the exit code after SIG$interrupted
    case "$interrupted" in INT) exit 130 ;; HUP) exit 129 ;; *) exit 143 ;; esac
}

report() { # report SIM_LOG: the recording's summary (one per file of a rotated one), the sim's
    # drops per topic (the status carries the total only; SIM_LOG names the publishers that
    # dropped), the logs; then exit with $code (or the signal's code)
    local rotated=() bag_dir="${out%.mcap}" f per_topic # recorder.rotate_*: a rosbag2 bag directory of <stem>_N.mcap files
    for f in "$bag_dir/$(basename "$bag_dir")"_[0-9]*.mcap; do [ -f "$f" ] && rotated+=("$f"); done
    if [ -f "$out" ]; then
        echo
        summarize "$out"
    elif [ "${#rotated[@]}" -gt 0 ]; then
        # One summary per file, in order.
        echo
        echo "bag directory: $bag_dir (metadata.yaml and ${#rotated[@]} files)"
        mapfile -t rotated < <(printf '%s\n' "${rotated[@]}" | sort -V)
        for f in "${rotated[@]}"; do
            echo
            summarize "$f"
        done
    else
        echo "$me: no recording at $out" >&2
        code=1
    fi
    if [ -f "$1" ]; then
        per_topic="$(sed 's/\x1b\[[0-9;]*m//g' "$1" | sed -n 's/.*per topic dropped=//p' | tail -n 1)"
        [ -z "$per_topic" ] || echo "dropped by the sim, per topic: $per_topic"
    fi
    echo "logs: $logdir"
    if [ -n "$interrupted" ] && [ "$code" -eq 0 ]; then
        signal_exit
    fi
    exit "$code"
}

if [ -n "$in_process" ]; then
    echo "$me: running $name in-process (fracsim-run: ${nodes[*]} as threads; logs in $logdir), recording to $out" >&2
    "$bindir/fracsim-run" "${node_args[@]}" >"$logdir/run.out" 2>"$logdir/run.err" </dev/null &
    pid[run]=$!
    while alive run; do
        if [ -n "$interrupted" ]; then
            echo "$me: SIG$interrupted: stopping the in-process graph" >&2
            stop run
            break
        fi
        sleep 0.1
    done
    reap run
    code=0
    s="${status[run]:-1}"
    if [ "$s" -ne 0 ] && ! { [ -n "$interrupted" ] && [ "$s" -ge 129 ] && [ "$s" -le 143 ]; }; then
        show_log run
        echo "$me: fracsim-run exited with $s" >&2
        [ "$s" -eq 2 ] && exit 2
        code=1
    fi
    report "$logdir/run.err"
fi

failed_start=""
for n in "${supervised[@]}"; do
    "$bindir/fracsim-$n" "${node_args[@]}" >"$logdir/$n.out" 2>"$logdir/$n.err" </dev/null &
    pid[$n]=$!
    waited=0
    until grep -qx "fracsim-$n ready" "$logdir/$n.out" 2>/dev/null; do
        if ! alive "$n"; then
            reap "$n"
            failed_start="$n"
            break
        fi
        if [ -n "$interrupted" ] || [ "$waited" -ge $((ready_timeout * 10)) ]; then
            [ -n "$interrupted" ] || echo "$me: $n not ready after ${ready_timeout}s" >&2
            failed_start="$n"
            break
        fi
        sleep 0.1
        waited=$((waited + 1))
    done
    [ -z "$failed_start" ] || break
    echo "$me: fracsim-$n ready (pid ${pid[$n]})" >&2
    if [ "$n" = foxglove ]; then
        live="$(sed -n 's/^fracsim-foxglove: live view at //p' "$logdir/foxglove.out" | head -n 1)"
        echo "$me: live view at $live (Foxglove: Open connection → Foxglove WebSocket; layouts in launch-scripts/foxglove/)" >&2
    fi
done

if [ -n "$failed_start" ]; then
    stop_all
    n="$failed_start"
    if [ -n "$interrupted" ]; then
        echo "$me: interrupted while starting $n; everything stopped" >&2
        signal_exit
    fi
    show_log "$n"
    if [ "${status[$n]:-1}" -eq 2 ]; then
        echo "$me: node $n rejected the scenario (exit 2); nothing left running" >&2
        exit 2
    fi
    echo "$me: node $n failed to start (exit ${status[$n]:-?}); nothing left running" >&2
    exit 1
fi

[ "${#external[@]}" -eq 0 ] ||
    echo "$me: not started here (--external): ${!external[*]}; start with --set transport.namespace=\"$namespace\" (or FRACSIM_NAMESPACE=$namespace) to join this run" >&2
echo "$me: running $name in namespace $namespace (logs in $logdir), recording to $out" >&2
# The sim prints `fracsim-sim final: ...` just before its final status goes out.
sim_final() { grep -m1 '^fracsim-sim final: ' "$logdir/sim.out" 2>/dev/null | sed 's/^fracsim-sim final: //'; }
# Wait for the sim to end, a signal, or another node to exit before the final status.
died=""
while [ -z "$interrupted" ]; do
    if ! alive sim; then
        reap sim
        break
    fi
    for n in "${supervised[@]}"; do
        if [ "$n" != sim ] && ! alive "$n"; then
            reap "$n"
            if [ -z "$(sim_final)" ]; then
                died="$n"
                break 2
            fi
        fi
    done
    sleep 0.1
done
incomplete=""
if [ -n "$interrupted" ]; then
    echo "$me: SIG$interrupted: stopping sim, road, controller, live view, recorder" >&2
    stop_all
elif [ -n "$died" ]; then
    echo "$me: $died exited (status ${status[$died]}) before the sim's final status: stopping the graph; run incomplete" >&2
    incomplete=1
    stop_all
else
    final="$(sim_final)"
    if [ -z "$final" ]; then
        echo "$me: sim exited (status ${status[sim]}) without a final status: stopping the graph; run incomplete" >&2
        incomplete=1
    elif [ "${final#finished}" = "$final" ]; then
        echo "$me: sim: $final" >&2
        incomplete=1
    fi
    # The other nodes stop by themselves on the sim's final status; give them a moment.
    waited=0
    while [ "$waited" -lt $((stop_timeout * 10)) ]; do
        any=""
        for n in "${supervised[@]}"; do alive "$n" && any=1; done
        [ -n "$any" ] || break
        sleep 0.1
        waited=$((waited + 1))
    done
    stop_all
fi

code=0
[ -n "$incomplete" ] && code=1
for n in "${supervised[@]}"; do
    s="${status[$n]:-1}"
    # After a signal to the launcher the sim reports the stop with 128 + the signal: expected.
    if [ -n "$interrupted" ] && [ "$n" = sim ] && [ "$s" -ge 129 ] && [ "$s" -le 143 ]; then
        continue
    fi
    if [ "$s" -ne 0 ]; then
        show_log "$n"
        echo "$me: fracsim-$n exited with $s" >&2
        code=1
    elif [ "$n" = "$died" ]; then
        show_log "$n"
    fi
done

report "$logdir/sim.err"
