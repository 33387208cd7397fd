#!/usr/bin/env bash
# fracsim's test command: sets up everything the tests need on a fresh machine, then runs them.
#   ./launch-scripts/test.sh            # whole workspace
#   ./launch-scripts/test.sh -p fracsim-dynamics   # extra args go to `cargo nextest run`
# Python tools used by the interop tests (Cyclone DDS, MCAP readers) are installed into the
# git-ignored .venv/ at the repository root; FRACSIM_PYTHON points the tests at it. The npm
# packages of the live-view test's Foxglove client (tests/js/package-lock.json) go into the
# git-ignored tests/js/node_modules/.
# First it checks for the system packages a fresh machine may lack (pkg-config, fontconfig's
# development files, a font, python3's venv) and, if any is missing, prints the apt-get line
# that installs it and exits 2 (launch-scripts/preflight.sh).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

case "${1:-}" in
    -h | --help)
        awk 'NR == 1 { next } /^#/ { sub(/^# ?/, ""); print; next } { exit }' "${BASH_SOURCE[0]}"
        exit 0
        ;;
esac

# shellcheck source=launch-scripts/preflight.sh
. "$repo/launch-scripts/preflight.sh"
fracsim_preflight test.sh build fonts python node

requirements="tests/python/requirements.txt"
if [ -f "$requirements" ]; then
    stamp=".venv/.requirements.sha256"
    want="$(sha256sum "$requirements" | cut -d' ' -f1)"
    if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        echo "test.sh: installing Python test tools into .venv/ ($requirements)" >&2
        python3 -m venv .venv
        .venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
        .venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$requirements"
        echo "$want" > "$stamp"
    fi
    export FRACSIM_PYTHON="$repo/.venv/bin/python"
fi

lock="tests/js/package-lock.json"
if [ -f "$lock" ]; then
    stamp="tests/js/node_modules/.package-lock.sha256"
    want="$(sha256sum "$lock" | cut -d' ' -f1)"
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        echo "test.sh: installing the JavaScript test clients' npm packages into tests/js/node_modules/ ($lock)" >&2
        npm ci --prefix tests/js --no-audit --no-fund --loglevel=error
        echo "$want" > "$stamp"
    fi
fi

# One build of everything the tests run: the test executables, the fracsim-* node binaries the
# graph tests (tests/tests/it/graph_*.rs) start, which they look for next to the test
# executables in target/debug/, and the HIL examples (msgs/examples/, hil_examples.rs). Built in one command so both use one feature resolution (with
# the dev-dependencies): a separate `cargo build --bins` resolves features without them and
# nextest's build would then compile rustdds, tracing-subscriber and every fracsim crate again.
echo "test.sh: cargo build --workspace --bins --tests --examples --profile test" >&2
cargo build --workspace --bins --tests --examples --profile test

# The runner: cargo-nextest (each test in a process of its own, a slow-test report, JUnit XML in
# target/nextest/ci/junit.xml), installed from crates.io where it is missing.
if ! cargo nextest --version >/dev/null 2>&1; then
    echo "test.sh: cargo-nextest missing: cargo install cargo-nextest --locked" >&2
    cargo install cargo-nextest --locked
fi
echo "test.sh: cargo nextest run --workspace --profile ci $*" >&2
started="$(mktemp "${TMPDIR:-/tmp}/fracsim-test-start.XXXXXX")"
trap 'rm -f "$started"' EXIT
cargo nextest run --workspace --profile ci "$@"
# No test may leave anything behind: node processes of this checkout, iceoryx2 files in
# /dev/shm made during the run (tests use their own file prefixes; iox2_ is the default one a
# demo running beside the tests would use).
sleep 1
left_procs="$(pgrep -af -- "$repo/target/debug/fracsim-" || true)"
left_shm="$(find /dev/shm -maxdepth 1 -type f -newer "$started" ! -name 'iox2_*' 2>/dev/null || true)"
# ... or a half-written recovery (recover writes `.<name>.partial-<pid>` and renames it).
left_partial="$(find "${TMPDIR:-/tmp}" -maxdepth 3 -name '.*.partial-*' -newer "$started" 2>/dev/null || true)"
# ... or any file or directory of ours in the temp directory (the DDS domain locks stay: a
# domain is claimed by locking its file, and the lock, not the file, is what a process holds).
left_tmp="$(find "${TMPDIR:-/tmp}" -mindepth 1 -maxdepth 1 -name 'fracsim-*' -newer "$started" \
    ! -name 'fracsim-ros-domain-*.lock' ! -name 'fracsim-test-start.*' 2>/dev/null || true)"
# ... or a network namespace of the two-host tests (tests/src/two_hosts.rs: fx<pid><n>A|B|L).
left_netns="$(ip netns list 2>/dev/null | grep -E '^fx[0-9]+[ABL]( |$)' || true)"
rm -f "$started"
if [ -n "$left_procs" ] || [ -n "$left_shm" ] || [ -n "$left_partial" ] || [ -n "$left_tmp" ] ||
    [ -n "$left_netns" ]; then
    echo "test.sh: the tests left things behind:" >&2
    [ -z "$left_procs" ] || echo "  processes: $left_procs" >&2
    [ -z "$left_shm" ] || echo "  /dev/shm: $left_shm" >&2
    [ -z "$left_partial" ] || echo "  partial files: $left_partial" >&2
    [ -z "$left_tmp" ] || echo "  temp files: $left_tmp" >&2
    [ -z "$left_netns" ] || echo "  network namespaces: $left_netns" >&2
    exit 1
fi
# The ten slowest tests of this run, from nextest's JUnit report (the README's table of them
# comes from here).
junit="target/nextest/ci/junit.xml"
if [ -f "$junit" ]; then
    echo "test.sh: slowest tests of this run ($junit):" >&2
    python3 - "$junit" >&2 <<'PY'
import sys
import xml.etree.ElementTree as ET
cases = [(float(c.get("time", "0")), f"{c.get('classname')} {c.get('name')}") for c in ET.parse(sys.argv[1]).iter("testcase")]
for seconds, name in sorted(cases, reverse=True)[:10]:
    print(f"  {seconds:7.2f} s  {name}")
PY
fi
# nextest does not run doc tests. Only fracsim-transport has any; `--doc` still has rustdoc look
# through every library (~2 s). `--workspace`, not `-p`: the same feature resolution as the
# build above (a `-p fracsim-transport` build compiled 56 dependencies again).
if [ $# -eq 0 ]; then
    echo "test.sh: cargo test --doc --workspace" >&2
    cargo test --doc --workspace
fi
