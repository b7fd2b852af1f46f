# shellcheck shell=bash
# Set-up shared by scripts/run and scripts/test.  Source it, do not execute it:
#
#     source scripts/setup.sh || exit 1
#
# Idempotent: on a machine that is already set up it only checks and returns
# (about a second).  What it does:
#
#   1. System libraries Qt and VTK need, headless or under Xvfb (Debian/Ubuntu).
#      Missing ones are installed with apt-get when we are root, with `sudo -n`
#      when passwordless sudo works, and otherwise the exact command is printed
#      and set-up goes on (tests that need a real OpenGL/X stack may then fail).
#      WOMBAT_SKIP_APT=1 skips this step.
#   2. A virtual environment `.venv` in the repository root (Python >= 3.11),
#      and `pip install -c constraints.txt -e '.[gui,test]'` into it (wombat
#      with the window's extra and the test tools): the exact versions of the
#      lock (constraints.txt, refreshed by scripts/lock).  It runs whenever
#      pyproject.toml or constraints.txt is newer than the stamp file
#      `.venv/.wombat-installed`, or the stamp was made in the other mode or
#      for other extras.  WOMBAT_NO_LOCK=1 installs the newest versions
#      pyproject.toml allows instead
#      (`pip install --upgrade --upgrade-strategy eager -e '.[gui,test]'`).
#   3. Exports WOMBAT_ROOT, NUMBA_CACHE_DIR (default <repo>/.numba_cache) and
#      WOMBAT_DATA (default <repo>/../shared/data) unless already set.
#
# It changes no shell options of the caller and never calls `exit`; on a fatal
# error it prints why and returns non-zero.

_wombat_log() { printf 'wombat setup: %s\n' "$*" >&2; }

# --- 1. system packages ---------------------------------------------------

WOMBAT_APT_PACKAGES=(
    # headless Qt (offscreen platform) and VTK (OSMesa / EGL)
    libosmesa6 libgl1 libegl1 libglib2.0-0 libfontconfig1 libxkbcommon0
    # a real window, or one under Xvfb
    xvfb xauth libxcb-icccm4 libxcb-keysyms1 libxcb-cursor0 libxkbcommon-x11-0
)

_wombat_pkg_installed() {
    # Ubuntu 24.04 renamed some libraries with a "t64" suffix (libglib2.0-0t64);
    # either name counts as installed.
    local name status
    for name in "$1" "$1t64"; do
        status=$(dpkg-query -W -f='${db:Status-Abbrev}' "$name" 2>/dev/null) || continue
        [[ $status == ii* ]] && return 0
    done
    return 1
}

_wombat_system_packages() {
    if [[ ${WOMBAT_SKIP_APT:-0} == 1 ]]; then
        return 0
    fi
    if ! command -v dpkg-query >/dev/null 2>&1; then
        _wombat_log "not a Debian/Ubuntu system (no dpkg-query); install the" \
            "equivalents of these yourself: ${WOMBAT_APT_PACKAGES[*]}"
        return 0
    fi
    local missing=() pkg
    for pkg in "${WOMBAT_APT_PACKAGES[@]}"; do
        _wombat_pkg_installed "$pkg" || missing+=("$pkg")
    done
    ((${#missing[@]} == 0)) && return 0

    local install="apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends ${missing[*]}"
    _wombat_log "missing system packages: ${missing[*]}"
    if [[ $(id -u) -eq 0 ]]; then
        _wombat_log "installing them with apt-get"
        if apt-get update -q >&2 &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
                --no-install-recommends "${missing[@]}" >&2; then
            return 0
        fi
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        _wombat_log "installing them with sudo apt-get"
        if sudo -n apt-get update -q >&2 &&
            sudo -n env DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
                --no-install-recommends "${missing[@]}" >&2; then
            return 0
        fi
    else
        _wombat_log "not root and no passwordless sudo; please run:"
        printf '\n    sudo sh -c "%s"\n\n' "$install" >&2
        _wombat_log "continuing without them (GUI/VTK tests may fail)"
        return 0
    fi
    _wombat_log "installing system packages failed; run by hand:"
    printf '\n    sudo sh -c "%s"\n\n' "$install" >&2
    _wombat_log "continuing without them (GUI/VTK tests may fail)"
    return 0
}

# --- 2. virtual environment -----------------------------------------------

# What is installed: wombat, editable, with the window (gui) and the test tools (test).
WOMBAT_INSTALL_TARGET=".[gui,test]"

_wombat_find_python() {
    local py
    for py in python3.11 python3; do
        if command -v "$py" >/dev/null 2>&1 &&
            "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
            command -v "$py"
            return 0
        fi
    done
    return 1
}

_wombat_venv() {
    local venv="$WOMBAT_ROOT/.venv"
    local stamp="$venv/.wombat-installed"
    local py

    if ! "$venv/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
        >/dev/null 2>&1; then
        if ! py=$(_wombat_find_python); then
            _wombat_log "ERROR: wombat needs Python >= 3.11, found neither" \
                "python3.11 nor a python3 >= 3.11 on PATH" \
                "(python3 is: $(python3 -V 2>&1 || echo 'not installed'))."
            _wombat_log "On Debian/Ubuntu: apt-get install python3.11 python3.11-venv"
            return 1
        fi
        if [[ -e $venv ]]; then
            # Never delete a venv here: others may share it, and it may only
            # look broken from this user's PATH or permissions.
            _wombat_log "ERROR: $venv exists but its Python does not run or is" \
                "older than 3.11 (moved, or made with another interpreter?)."
            _wombat_log "Remove it and run again: rm -rf '$venv'"
            return 1
        fi
        _wombat_log "creating $venv with $py ($("$py" -V 2>&1))"
        if ! "$py" -m venv "$venv"; then
            rm -rf "$venv" # ours, half made: do not leave it to block the next run
            _wombat_log "ERROR: '$py -m venv' failed (on Debian/Ubuntu the" \
                "python3.11-venv package provides it)"
            return 1
        fi
        rm -f "$stamp"
    fi

    _wombat_needs_install "$venv" || return 0

    # Several shells may share one checkout: let one install at a time, and
    # look again once we hold the lock (the other may have done it for us).
    local lock_fd=
    if command -v flock >/dev/null 2>&1 && exec {lock_fd}>"$venv/.wombat-lock"; then
        flock "$lock_fd"
    fi
    local rc=0
    if _wombat_needs_install "$venv"; then
        local mode args
        mode=$(_wombat_install_mode)
        if [[ $mode == lock ]]; then
            args=(-c constraints.txt -e "$WOMBAT_INSTALL_TARGET")
        else
            args=(--upgrade --upgrade-strategy eager -e "$WOMBAT_INSTALL_TARGET")
            [[ -f $WOMBAT_ROOT/constraints.txt ]] ||
                _wombat_log "no constraints.txt: installing the newest versions"
        fi
        _wombat_log "installing wombat, its window and its test tools into $venv (pip install ${args[*]})"
        # The stamp gets the time the install started, so an edit of
        # pyproject.toml or constraints.txt made while pip runs still triggers
        # the next install; it holds the mode (lock or newest) it was made in
        # and what it installed.
        local started="$venv/.wombat-installing"
        _wombat_stamp_text >"$started"
        if (cd "$WOMBAT_ROOT" && "$venv/bin/python" -m pip install -q "${args[@]}"); then
            mv -f "$started" "$stamp"
        else
            rm -f "$started"
            _wombat_log "ERROR: pip install ${args[*]} failed (see above)"
            rc=1
        fi
    fi
    if [[ -n $lock_fd ]]; then
        exec {lock_fd}>&-
    fi
    return "$rc"
}

# What the stamp holds: the mode and the install target, e.g. "lock .[gui,test]".
_wombat_stamp_text() {
    printf '%s %s\n' "$(_wombat_install_mode)" "$WOMBAT_INSTALL_TARGET"
}

# "lock": the versions of constraints.txt; "newest": WOMBAT_NO_LOCK=1 (or no constraints.txt).
_wombat_install_mode() {
    if [[ ${WOMBAT_NO_LOCK:-0} == 1 || ! -f $WOMBAT_ROOT/constraints.txt ]]; then
        echo newest
    else
        echo lock
    fi
}

_wombat_needs_install() {
    local venv=$1
    local stamp="$venv/.wombat-installed"
    local lock="$WOMBAT_ROOT/constraints.txt"
    local mode made
    [[ ! -e $stamp || $WOMBAT_ROOT/pyproject.toml -nt $stamp || ! -x $venv/bin/wombat ]] && return 0
    mode=$(_wombat_install_mode)
    [[ $mode == lock && $lock -nt $stamp ]] && return 0
    made=$(<"$stamp") || return 0
    [[ $made != "$(_wombat_stamp_text)" ]]
}

# --- 3. environment ---------------------------------------------------------

_wombat_setup() {
    WOMBAT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd -P)" || return 1
    export WOMBAT_ROOT

    _wombat_system_packages || return 1
    _wombat_venv || return 1

    export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$WOMBAT_ROOT/.numba_cache}"
    mkdir -p "$NUMBA_CACHE_DIR" 2>/dev/null || true
    if [[ -z ${WOMBAT_DATA:-} ]]; then
        WOMBAT_DATA="$(cd "$WOMBAT_ROOT/.." && pwd -P)/shared/data"
    fi
    export WOMBAT_DATA
    return 0
}

_wombat_setup
