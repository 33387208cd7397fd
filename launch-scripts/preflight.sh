# Sourced by test.sh, demo.sh and run.sh (not run on its own): checks up front for what a fresh
# machine needs, before any build starts.
#
#   fracsim_preflight NAME CHECK...     CHECK: build | fonts | python | node
#
#   build   cargo, pkg-config and the fontconfig development files (plotters' `ttf` feature
#           links fontconfig: `pkg-config --exists fontconfig`)
#   fonts   a font for the PNG plots at run time (fontconfig's sans-serif)
#   python  python3 with a working venv/ensurepip (the interop tests' .venv/)
#   node    node (18+) and npm (the live-view test's Foxglove protocol client, tests/js/)
#
# If anything is missing it prints what, the apt-get line that installs it (Debian/Ubuntu
# package names) and exits 2. FRACSIM_SKIP_PREFLIGHT=1 skips the checks (e.g. on a system where
# these are found some other way).

# fracsim_preflight NAME CHECK... (see above)
fracsim_preflight() {
    local me="$1"
    shift
    [ "${FRACSIM_SKIP_PREFLIGHT:-0}" = 1 ] && return 0
    local missing=() packages=() check
    for check in "$@"; do
        case "$check" in
            build)
                if ! command -v cargo >/dev/null 2>&1; then
                    missing+=("cargo (a Rust toolchain, 1.89+: https://rustup.rs)")
                fi
                if ! command -v pkg-config >/dev/null 2>&1; then
                    missing+=("pkg-config (the build finds fontconfig through it)")
                    packages+=(pkg-config)
                    # Without pkg-config, look for the header the -dev package installs.
                    if [ ! -f /usr/include/fontconfig/fontconfig.h ]; then
                        missing+=("the fontconfig development files (fontconfig.pc, headers)")
                        packages+=(libfontconfig1-dev)
                    fi
                elif ! pkg-config --exists fontconfig; then
                    missing+=("the fontconfig development files (pkg-config finds no fontconfig.pc)")
                    packages+=(libfontconfig1-dev)
                fi
                ;;
            fonts)
                local font=""
                if command -v fc-match >/dev/null 2>&1; then
                    font="$(fc-match -f '%{file}' sans-serif 2>/dev/null || true)"
                else
                    font="$(find /usr/share/fonts /usr/local/share/fonts "${HOME:-/nonexistent}/.local/share/fonts" \
                        \( -name '*.ttf' -o -name '*.otf' \) -print -quit 2>/dev/null || true)"
                fi
                if [ -z "$font" ]; then
                    missing+=("a TrueType/OpenType font for the PNG plots (fontconfig's sans-serif)")
                    packages+=(fonts-dejavu-core)
                fi
                ;;
            python)
                if ! command -v python3 >/dev/null 2>&1; then
                    missing+=("python3 (the interop tests' Cyclone DDS and MCAP readers)")
                    packages+=(python3 python3-venv)
                elif ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
                    missing+=("python3's venv/ensurepip (python3 -m venv .venv needs it)")
                    packages+=(python3-venv)
                fi
                ;;
            node)
                if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
                    missing+=("node and npm (the live-view test's Foxglove WebSocket client, tests/js/)")
                    packages+=(nodejs npm)
                elif ! node -e 'process.exit(Number(process.versions.node.split(".")[0]) >= 18 ? 0 : 1)'; then
                    missing+=("node 18 or newer (found $(node --version))")
                    packages+=(nodejs)
                fi
                ;;
            *)
                echo "$me: preflight: unknown check '$check'" >&2
                exit 2
                ;;
        esac
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "$me: this machine lacks what fracsim needs:" >&2
    local m
    for m in "${missing[@]}"; do
        echo "  - $m" >&2
    done
    if [ ${#packages[@]} -gt 0 ]; then
        echo "install with (Debian/Ubuntu):" >&2
        echo "  sudo apt-get install ${packages[*]}" >&2
        echo "(everything fracsim needs: sudo apt-get install pkg-config libfontconfig1-dev fonts-dejavu-core python3-venv nodejs npm)" >&2
    fi
    exit 2
}
