#!/usr/bin/env bash
# fracsim's test command: sets up everything the tests need on a fresh machine, then runs them.
#   ./launch-scripts/test.sh            # whole workspace
#   ./launch-scripts/test.sh -p fracsim-dynamics   # extra args go to `cargo nextest run`
# Python tools used by the interop tests (Cyclone DDS, MCAP readers) are installed into the
# git-ignored .venv/ at the repository root; FRACSIM_PYTHON points the tests at it.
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
fracsim_preflight test.sh build fonts python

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

# One build of everything the tests run: the test executables and the fracsim-* node binaries
# the graph tests (tests/tests/it/graph_*.rs) start, which they look for next to the test
# executables in target/debug/. Built in one command so both use one feature resolution (with
# the dev-dependencies): a separate `cargo build --bins` resolves features without them and
# nextest's build would then compile rustdds, tracing-subscriber and every fracsim crate again.
echo "test.sh: cargo build --workspace --bins --tests --profile test" >&2
cargo build --workspace --bins --tests --profile test

# The runner: cargo-nextest (each test in a process of its own, a slow-test report, JUnit XML in
# target/nextest/ci/junit.xml), installed from crates.io where it is missing.
if ! cargo nextest --version >/dev/null 2>&1; then
    echo "test.sh: cargo-nextest missing: cargo install cargo-nextest --locked" >&2
    cargo install cargo-nextest --locked
fi
echo "test.sh: cargo nextest run --workspace --profile ci $*" >&2
cargo nextest run --workspace --profile ci "$@"
# nextest does not run doc tests: the workspace has them in fracsim-transport only (the other
# libraries set doctest = false). `--workspace`, not `-p`, for the same feature resolution as
# the build above (a `-p` build would compile ~60 dependencies again).
if [ $# -eq 0 ]; then
    echo "test.sh: cargo test --doc --workspace" >&2
    cargo test --doc --workspace
fi
