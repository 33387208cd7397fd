#!/usr/bin/env bash
# fracsim's test command: sets up everything the tests need on a fresh machine, then runs them.
#   ./launch-scripts/test.sh            # whole workspace
#   ./launch-scripts/test.sh -p fracsim-dynamics   # extra args go to `cargo test`
# Python tools used by the interop tests (Cyclone DDS, MCAP readers) are installed into the
# git-ignored .venv/ at the repository root; FRACSIM_PYTHON points the tests at it.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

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

# The end-to-end graph tests (tests/tests/graph_*.rs) run the fracsim-* node binaries; they look
# for them next to the test executables, i.e. in target/debug/ — where `cargo build --profile test`
# puts them, built with the same settings as the tests (so `cargo test` reuses them).
echo "test.sh: cargo build --workspace --bins --profile test" >&2
cargo build --workspace --bins --profile test
echo "test.sh: cargo test --workspace $*" >&2
cargo test --workspace "$@"
