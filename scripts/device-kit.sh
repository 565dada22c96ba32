#!/usr/bin/env bash
# Builds and gathers, here, what scripts/device-check.sh needs on a machine that has a GPU and
# no network: the release `gpucv` binary and the release test executables (stripped and
# xz-compressed), the Vulkan loader's Debian package for targets that lack libvulkan.so.1, and
# a manifest naming the folder they were built in (the tests find their data through it).
# Everything goes to .kit/ (ignored by git; under 64 MiB), which the device call carries:
#
#     scripts/device-kit.sh
#     # then, on the device machine, over a copy of this tree with .kit carried:
#     scripts/device-check.sh            # results under $OUT (or ./device-out)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
kit=.kit
rm -rf "$kit"
mkdir -p "$kit/bin" "$kit/tests" "$kit/debs"

echo "building the release binary and test executables ..."
cargo build --release --locked --bin gpucv
cargo test --release --locked -p gpucv --no-run --message-format=json 2>/dev/null |
    python3 -c '
import json, sys
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("profile", {}).get("test") and m.get("executable"):
        kind = m["target"]["kind"][0]
        print(("lib" if kind == "lib" else m["target"]["name"]) + " " + m["executable"])
' >"$kit/tests.txt"
if [ ! -s "$kit/tests.txt" ]; then
    echo "device-kit: no test executables were built" >&2
    exit 1
fi

pack() { # pack SRC DEST: a stripped, compressed copy
    cp "$1" "$2.tmp"
    strip "$2.tmp" 2>/dev/null || true
    xz -T0 -6 -c "$2.tmp" >"$2.xz"
    rm -f "$2.tmp"
}
pack target/release/gpucv "$kit/bin/gpucv"
while read -r name exe; do
    pack "$exe" "$kit/tests/$name"
done <"$kit/tests.txt"
cut -d' ' -f1 "$kit/tests.txt" >"$kit/test-names.txt"

# The Vulkan loader, unpacked on the target only where it has none.
if command -v apt-get >/dev/null 2>&1; then
    (cd "$kit/debs" && apt-get download libvulkan1 >/dev/null 2>&1) ||
        echo "note: could not download libvulkan1; the target must have its own Vulkan loader" >&2
fi

cat >"$kit/manifest" <<EOF
built_at=$root
built_on=$(date -u +%Y-%m-%dT%H:%M:%SZ)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
EOF
size=$(du -sm "$kit" | cut -f1)
if [ "$size" -ge 60 ]; then
    echo "device-kit: .kit is ${size} MiB, more than the 60 MiB a device call may carry beside the tree" >&2
    exit 1
fi
echo "device kit ready in .kit (${size} MiB, $(wc -l <"$kit/tests.txt") test executables)"
