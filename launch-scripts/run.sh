#!/usr/bin/env bash
# Runs one fracsim scenario: every node it needs, the recording, a summary.
#
#   launch-scripts/run.sh SCENARIO [--duration S] [--out FILE.mcap] [--set section.key=value ...]
#                         [--release | --debug]
#
# SCENARIO is a name from launch-scripts/scenarios/ (half-car, msd-pid, vdp, ...) or a path.
# The scenario is validated first (a bad one: the node, section and field are named, exit 2,
# nothing started). Nodes start in the order recorder, controller, road, sim, each once it has
# printed `fracsim-<node> ready`; logs go to a per-run temp directory. The run ends when the sim
# finishes; Ctrl-C / SIGTERM stops the nodes in the order sim, road, controller, recorder so the
# recording is finalised. Then the recording's summary is printed.
#
# Exit code: 0 if every node exited 0; 2 for a bad scenario (or, when it must build, a missing
# system package: see launch-scripts/preflight.sh); 1 if a node failed;
# 130 / 143 after Ctrl-C / SIGTERM with every node stopped cleanly.
#
# Environment: FRACSIM_NAMESPACE (→ --set transport.namespace=...), FRACSIM_IOX_PREFIX
# (→ --set transport.iceoryx2.file_prefix=...), ROS_DOMAIN_ID (read by the ROS 2 transport),
# FRACSIM_BIN_DIR (directory of the fracsim-* binaries; default target/release or target/debug),
# FRACSIM_READY_TIMEOUT_S (default 60), FRACSIM_STOP_TIMEOUT_S (default 10).
set -uo pipefail
set -m # children get their own process groups: a terminal Ctrl-C reaches only this script,
#        which then stops the nodes in order.

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
me="run.sh"

usage() {
    sed -n '2,21p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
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
while [ $# -gt 0 ]; do
    case "$1" in
        -h | --help) usage; exit 0 ;;
        --release) profile="release" ;;
        --debug) profile="debug" ;;
        --duration) [ $# -ge 2 ] || die 2 "--duration needs a value"; duration="$2"; shift ;;
        --duration=*) duration="${1#--duration=}" ;;
        --out) [ $# -ge 2 ] || die 2 "--out needs a value"; out="$2"; shift ;;
        --out=*) out="${1#--out=}" ;;
        --set) [ $# -ge 2 ] || die 2 "--set needs section.key=value"; sets+=(--set "$2"); shift ;;
        --set=*) sets+=(--set "${1#--set=}") ;;
        -*) die 2 "unknown option $1 (see --help)" ;;
        *)
            [ -z "$scenario_arg" ] || die 2 "one scenario only (got '$scenario_arg' and '$1')"
            scenario_arg="$1"
            ;;
    esac
    shift
done
[ -n "$scenario_arg" ] || { usage >&2; die 2 "no SCENARIO given"; }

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
if [ ! -x "$plot" ]; then
    flag=""
    [ "$profile" = release ] && flag="--release"
    # shellcheck source=launch-scripts/preflight.sh
    . "$repo/launch-scripts/preflight.sh"
    fracsim_preflight "$me" build
    echo "$me: building the node binaries ($profile)..." >&2
    (cd "$repo" && cargo build $flag -p fracsim-plot -p fracsim-sim -p fracsim-road -p fracsim-controller \
        -p fracsim-recorder) || die 1 "build failed"
fi

# Validate the whole scenario and learn its graph (exit 2 names node, section, field).
plan="$("$plot" plan --scenario "$scenario" "${sets[@]}" "${dur_args[@]}" ${out:+--out "$out"})"
rc=$?
[ $rc -eq 0 ] || { echo "$me: scenario $scenario rejected; nothing started" >&2; exit 2; }
plan_get() { printf '%s\n' "$plan" | sed -n "s/^$1=//p"; }
name="$(plan_get name)"
read -r -a nodes <<<"$(plan_get nodes)"
if [ -z "$out" ]; then
    out="$(plan_get out)"
    [ -n "$out" ] || out="$repo/recordings/$name-$(date -u +%Y%m%d-%H%M%S).mcap"
fi
mkdir -p "$(dirname "$out")" || die 1 "cannot create the directory of $out"
node_args=(--scenario "$scenario" "${sets[@]}" "${dur_args[@]}" --out "$out")

for n in "${nodes[@]}"; do
    [ -x "$bindir/fracsim-$n" ] || die 1 "$bindir/fracsim-$n missing (cargo build --$profile --bins)"
done
# Nodes that can check a scenario without opening ports do so now (their own section in depth,
# e.g. the controller's gain design), before anything runs.
for n in "${nodes[@]}"; do
    if "$bindir/fracsim-$n" --help 2>/dev/null | grep -q -- '--check'; then
        if ! msg="$("$bindir/fracsim-$n" "${node_args[@]}" --check 2>&1 >/dev/null)"; then
            echo "$me: node $n rejected the scenario: $msg" >&2
            echo "$me: nothing started" >&2
            exit 2
        fi
    fi
done

logdir="$(mktemp -d "${TMPDIR:-/tmp}/fracsim-run-$name.XXXXXX")"
ready_timeout="${FRACSIM_READY_TIMEOUT_S:-60}"
stop_timeout="${FRACSIM_STOP_TIMEOUT_S:-10}"
declare -A pid=() status=()
interrupted=""
trap 'interrupted=INT' INT
trap 'interrupted=TERM' TERM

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

stop_all() { # in the order sim, road, controller, recorder: the recorder sees everything
    local n
    for n in sim road controller recorder; do stop "$n"; done
}

show_log() { # show_log NODE
    echo "---- $1 stderr (last lines; all in $logdir/$1.err) ----" >&2
    tail -n 15 "$logdir/$1.err" >&2
}

failed_start=""
for n in "${nodes[@]}"; do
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
done

if [ -n "$failed_start" ]; then
    stop_all
    n="$failed_start"
    if [ -n "$interrupted" ]; then
        echo "$me: interrupted while starting $n; everything stopped" >&2
        [ "$interrupted" = INT ] && exit 130
        exit 143
    fi
    show_log "$n"
    if [ "${status[$n]:-1}" -eq 2 ]; then
        echo "$me: node $n rejected the scenario (exit 2); nothing left running" >&2
        exit 2
    fi
    echo "$me: node $n failed to start (exit ${status[$n]:-?}); nothing left running" >&2
    exit 1
fi

echo "$me: running $name (logs in $logdir), recording to $out" >&2
# Wait for the sim to finish, a signal, or another node to die.
died=""
while alive sim && [ -z "$interrupted" ]; do
    for n in "${nodes[@]}"; do
        if [ "$n" != sim ] && ! alive "$n"; then
            reap "$n"
            if [ "${status[$n]}" -ne 0 ]; then
                died="$n"
                break 2
            fi
        fi
    done
    sleep 0.2
done
if [ -n "$interrupted" ]; then
    echo "$me: SIG$interrupted: stopping sim, road, controller, recorder" >&2
    stop_all
elif [ -n "$died" ]; then
    echo "$me: $died exited with ${status[$died]} mid-run: stopping the other nodes" >&2
    stop_all
else
    reap sim
    # The other nodes stop by themselves on the sim's final status; give them a moment.
    waited=0
    while [ "$waited" -lt $((stop_timeout * 10)) ]; do
        any=""
        for n in "${nodes[@]}"; do alive "$n" && any=1; done
        [ -n "$any" ] || break
        sleep 0.1
        waited=$((waited + 1))
    done
    stop_all
fi

code=0
for n in "${nodes[@]}"; do
    s="${status[$n]:-1}"
    if [ "$s" -ne 0 ]; then
        show_log "$n"
        echo "$me: fracsim-$n exited with $s" >&2
        code=1
    fi
done

rotated=()
for f in "${out%.mcap}"_[0-9]*.mcap; do [ -f "$f" ] && rotated+=("$f"); done
if [ -f "$out" ]; then
    echo
    "$plot" summary "$out" --scenario "$scenario" "${sets[@]}" 2>&1 || code=1
elif [ "${#rotated[@]}" -gt 0 ]; then
    # recorder.rotate_*: one summary per file, in order.
    mapfile -t rotated < <(printf '%s\n' "${rotated[@]}" | sort -V)
    for f in "${rotated[@]}"; do
        echo
        "$plot" summary "$f" --scenario "$scenario" "${sets[@]}" 2>&1 || code=1
    done
else
    echo "$me: no recording at $out" >&2
    code=1
fi
echo "logs: $logdir"
if [ "$code" -eq 0 ] && [ -n "$interrupted" ]; then
    [ "$interrupted" = INT ] && exit 130
    exit 143
fi
exit "$code"
