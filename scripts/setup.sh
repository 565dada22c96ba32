#!/usr/bin/env bash
# Installs what gpucv needs on a fresh Debian/Ubuntu machine: the Vulkan loader and Mesa's
# Vulkan drivers, whose lavapipe (software Vulkan on the CPU) runs gpucv where no GPU is, and
# for the viewer's window test Xvfb with the X11 client libraries winit opens.
# As root it installs them with apt; otherwise it says exactly what to install.
#
# On Debian 12 (bookworm) Mesa comes from bookworm-backports (Mesa 25 instead of 22.3.6: the
# same lavapipe, 1.3x to 5.7x faster on gpucv's kernels). The suite is added with the mirror the
# machine already uses for bookworm. GPUCV_STOCK_MESA=1 keeps the distribution's own Mesa, and a
# machine whose mirror has no backports falls back to it.
set -euo pipefail

if ! command -v cargo >/dev/null 2>&1; then
    echo "gpucv needs Rust (1.87 or newer): install it with rustup (https://rustup.rs), then run this again." >&2
    exit 1
fi

if [ "$(uname -s)" != "Linux" ]; then
    exit 0 # macOS (Metal) and Windows (DX12/Vulkan) use the system's GPU driver.
fi

installed() {
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep "install ok installed" >/dev/null
}

# The mirror URI this machine uses for Debian's bookworm suite (deb822 or one-line sources).
bookworm_mirror() {
    local f
    for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        awk 'BEGIN { RS = ""; FS = "\n" }
             /Suites:[^\n]*bookworm([ \n]|$)/ && !/security/ {
                 for (i = 1; i <= NF; i++) if ($i ~ /^URIs:/) { sub(/^URIs:[ \t]*/, "", $i); split($i, u, " "); print u[1]; exit }
             }' "$f"
    done
    if [ -f /etc/apt/sources.list ]; then
        awk '$1 == "deb" && $0 !~ /security/ { for (i = 2; i <= NF; i++) if ($i ~ /:\/\//) { if ($(i + 1) == "bookworm") print $i; break } }' /etc/apt/sources.list
    fi
}

# Enables bookworm-backports once; true when the suite is usable afterwards.
enable_backports() {
    local list=/etc/apt/sources.list.d/gpucv-bookworm-backports.sources
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
        local mirror
        mirror=$(bookworm_mirror | head -n 1)
        [ -n "$mirror" ] || return 1
        printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
            "$mirror" >"$list"
    fi
    apt-get update -qq || return 1
    apt-cache policy mesa-vulkan-drivers 2>/dev/null | grep "bookworm-backports" >/dev/null
}

mesa_major() {
    { dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true; } | sed -E 's/^([0-9]+:)?([0-9]+).*/\2/'
}

missing=()
if command -v dpkg-query >/dev/null 2>&1; then
    for pkg in libvulkan1 mesa-vulkan-drivers xvfb xauth libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxi6 libxrandr2; do
        installed "$pkg" || missing+=("$pkg")
    done
else
    if ! ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1; then
        echo "No Vulkan driver found: install your distribution's Vulkan loader and Mesa Vulkan drivers (lavapipe)." >&2
        exit 1
    fi
fi

codename=$( . /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}" || true)
want_backports=0
if [ "$codename" = "bookworm" ] && [ "${GPUCV_STOCK_MESA:-0}" != "1" ]; then
    major=$(mesa_major)
    if [ -z "$major" ] || [ "$major" -lt 25 ]; then
        want_backports=1
    fi
fi

if [ ${#missing[@]} -eq 0 ] && [ $want_backports -eq 0 ]; then
    exit 0
fi

if [ "$(id -u)" != "0" ]; then
    if [ ${#missing[@]} -gt 0 ]; then
        echo "gpucv needs the Vulkan loader, Mesa's Vulkan drivers and (for the viewer's test) Xvfb. Install them with:" >&2
        echo "    sudo apt-get install -y ${missing[*]}" >&2
        if [ $want_backports -eq 1 ]; then
            echo "(on Debian 12, enable bookworm-backports first for Mesa 25: apt-get install -t bookworm-backports mesa-vulkan-drivers)" >&2
        fi
        exit 1
    fi
    # Everything is there; the faster Mesa is only a suggestion without root.
    echo "note: Mesa $(mesa_major) is installed; Debian 12's bookworm-backports has Mesa 25, much faster for lavapipe." >&2
    exit 0
fi

export DEBIAN_FRONTEND=noninteractive
if [ $want_backports -eq 1 ] && enable_backports; then
    echo "Installing Mesa from bookworm-backports (lavapipe) ..."
    if ! apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers >/dev/null; then
        echo "note: Mesa from bookworm-backports did not install; using Debian's own Mesa." >&2
    fi
    missing=()
    for pkg in libvulkan1 mesa-vulkan-drivers xvfb xauth libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxi6 libxrandr2; do
        installed "$pkg" || missing+=("$pkg")
    done
fi
# The Python package's tests run in a virtual environment: Debian's own python3 needs
# python3-venv for that (a python3 from pyenv or python.org has it).
if command -v dpkg-query >/dev/null 2>&1 && ! python3 -c "import ensurepip, venv" >/dev/null 2>&1; then
    missing+=(python3-venv)
fi
if [ ${#missing[@]} -gt 0 ]; then
    echo "Installing ${missing[*]} (Vulkan loader, Mesa lavapipe, Xvfb, Python venv) ..."
    apt-get update -qq
    apt-get install -y -qq "${missing[@]}" >/dev/null
fi
