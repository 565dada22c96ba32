#!/usr/bin/env bash
# One prepared run on a machine with a GPU and no network, over a copy of this tree with the
# .kit/ that scripts/device-kit.sh built here: prints `gpucv info`, runs the correctness tests
# on the GPU adapter, then `gpucv bench --suite all --json` (suite by suite) and the stereo
# and FFT benches in every kernel shape. Everything lands under $OUT (./device-out where OUT is unset), in at most six
# files: summary.txt, info.txt, tests.txt, bench.txt, bench.json, shapes.txt. It finishes in
# under 6 minutes (each step has its own time limit) and exits 1 if a test failed.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=${OUT:-$root/device-out}
mkdir -p "$out"
kit=$root/.kit
if [ ! -f "$kit/manifest" ]; then
    echo "device-check: no .kit here: run scripts/device-kit.sh first and carry .kit" >&2
    exit 2
fi
start=$(date +%s)
summary=$out/summary.txt
: >"$summary"
say() { echo "$*" | tee -a "$summary"; }

# The binaries, where cargo would have put them.
mkdir -p target/release "$kit/run"
xz -d -c "$kit/bin/gpucv.xz" >target/release/gpucv && chmod +x target/release/gpucv
while read -r name; do
    xz -d -c "$kit/tests/$name.xz" >"$kit/run/$name" && chmod +x "$kit/run/$name"
done <"$kit/test-names.txt"

# The Vulkan loader where the target has none; NVIDIA's driver where no ICD is registered.
if ! ldconfig -p 2>/dev/null | grep libvulkan.so.1 >/dev/null; then
    for f in "$kit"/debs/*.deb; do
        [ -f "$f" ] && dpkg -x "$f" /
    done
    ldconfig 2>/dev/null || true
    say "loader: unpacked $(ls "$kit"/debs 2>/dev/null | tr '\n' ' ')"
fi
if ! ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1; then
    nv=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
    if [ -f "$nv" ]; then
        export VK_DRIVER_FILES=$nv
        say "icd: $nv"
    fi
fi

# The tests find their data and the CLI binary through the folder they were built in.
built_at=$(sed -n 's/^built_at=//p' "$kit/manifest")
if [ -n "$built_at" ] && [ "$built_at" != "$root" ] && [ ! -e "$built_at" ]; then
    mkdir -p "$(dirname "$built_at")" && ln -s "$root" "$built_at"
fi
say "kit: $(grep -E '^(commit|built_on)=' "$kit/manifest" | tr '\n' ' ')"

target/release/gpucv info >"$out/info.txt" 2>&1
say "adapter: $(grep -E '^adapter:' "$out/info.txt" | cut -c11-) ($(grep -E '^type:' "$out/info.txt" | cut -c11-))"
grep -E '^(driver|subgroups|kernel shape|long loops):' "$out/info.txt" | tee -a "$summary"

# Correctness on the GPU adapter: every test executable, each within 150 s.
failed=0
: >"$out/tests.txt"
while read -r name; do
    echo "=== $name" >>"$out/tests.txt"
    if ! timeout 150 "$kit/run/$name" --test-threads 4 >>"$out/tests.txt" 2>&1; then
        failed=1
        say "tests: $name FAILED"
    fi
done <"$kit/test-names.txt"
passed=$(grep -Eo '[0-9]+ passed' "$out/tests.txt" | awk '{s += $1} END {print s + 0}')
fails=$(grep -Eo '[0-9]+ failed' "$out/tests.txt" | awk '{s += $1} END {print s + 0}')
say "tests: $passed passed, $fails failed"

# The whole bench (`--suite all`), one suite at a time so that a slow one cannot take the
# others' results with it; bench.json holds each suite's JSON in a list. Then stereo and the
# FFT in each kernel shape (the same adapter, the same run).
: >"$out/bench.txt"
tmp=$(mktemp -d)
parts=()
for suite in filters fft stereo flow geometry; do
    echo "=== --suite $suite" >>"$out/bench.txt"
    if timeout 60 target/release/gpucv bench --suite "$suite" --iters 20 --json "$tmp/$suite.json" \
        >>"$out/bench.txt" 2>&1; then
        parts+=("$tmp/$suite.json")
    else
        say "bench --suite $suite: exit $? (see bench.txt)"
    fi
done
{
    echo "["
    first=1
    for f in "${parts[@]}"; do
        [ $first -eq 1 ] || echo ","
        cat "$f"
        first=0
    done
    echo "]"
} >"$out/bench.json"
rm -rf "$tmp"
: >"$out/shapes.txt"
for shape in subgroup workgroup cpu; do
    echo "=== GPUCV_SHAPE=$shape" >>"$out/shapes.txt"
    GPUCV_SHAPE=$shape timeout 30 target/release/gpucv bench --suite stereo --iters 5 \
        --stereo 1024x440:128:4,1024x440:128:8 >>"$out/shapes.txt" 2>&1 ||
        echo "(exit $?)" >>"$out/shapes.txt"
    GPUCV_SHAPE=$shape timeout 20 target/release/gpucv bench --suite fft --iters 10 \
        --fft-sizes 1024x1024,1920x1080 >>"$out/shapes.txt" 2>&1 ||
        echo "(exit $?)" >>"$out/shapes.txt"
done
say "elapsed: $(($(date +%s) - start)) s"
exit $failed
