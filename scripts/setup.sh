#!/usr/bin/env bash
# Installs what gpucv needs on a fresh Debian/Ubuntu machine: the Vulkan loader and Mesa's
# Vulkan drivers, whose lavapipe (software Vulkan on the CPU) runs gpucv where no GPU is, and
# for the viewer's window test Xvfb with the X11 client libraries winit opens.
# As root it installs them with apt; otherwise it says exactly what to install.
set -euo pipefail

if ! command -v cargo >/dev/null 2>&1; then
    echo "gpucv needs Rust (1.87 or newer): install it with rustup (https://rustup.rs), then run this again." >&2
    exit 1
fi

if [ "$(uname -s)" != "Linux" ]; then
    exit 0 # macOS (Metal) and Windows (DX12/Vulkan) use the system's GPU driver.
fi

missing=()
if command -v dpkg-query >/dev/null 2>&1; then
    for pkg in libvulkan1 mesa-vulkan-drivers xvfb xauth libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxi6 libxrandr2; do
        if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
            missing+=("$pkg")
        fi
    done
else
    if ! ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1; then
        echo "No Vulkan driver found: install your distribution's Vulkan loader and Mesa Vulkan drivers (lavapipe)." >&2
        exit 1
    fi
fi

if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = "0" ]; then
        echo "Installing ${missing[*]} (Vulkan loader, Mesa lavapipe, Xvfb) ..."
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq "${missing[@]}" >/dev/null
    else
        echo "gpucv needs the Vulkan loader, Mesa's Vulkan drivers and (for the viewer's test) Xvfb. Install them with:" >&2
        echo "    sudo apt-get install -y ${missing[*]}" >&2
        exit 1
    fi
fi
