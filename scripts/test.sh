#!/usr/bin/env bash
# Installs what is missing and runs every test; the GPU tests run on lavapipe where no GPU is.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# The Python crate has no Rust tests: pip builds it below (pytest tests it), so it is left out
# here rather than compiled twice.
cargo test --locked --workspace --exclude gpucv-py --all-targets "$@"
# The viewer's real window, under Xvfb, for a few frames on built-in samples: fails if it
# cannot start, shows an error or no output.
# The viewer binary `cargo test` just built for the viewer's integration tests: building it
# again (`cargo run -p gpucv-viewer`, or `cargo build`) would compile it a second time.
viewer="${CARGO_TARGET_DIR:-target}/debug/gpucv-viewer"
for args in "--pipeline canny" "tests/data/rubberwhale1.png tests/data/rubberwhale2.png --pipeline dense"; do
    xvfb-run -a -s '-screen 0 1280x800x24' "$viewer" $args --frames 10
done
# The Python package, as a user installs it (`pip install ./python`), into a virtual
# environment under the target folder, and its tests against cv2. Built with the dev profile
# to share the compiled crates whose features agree with this build's (a user's `pip install`
# builds release; wgpu, which the viewer builds with more backends, is compiled again).
venv="${CARGO_TARGET_DIR:-target}/pyenv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check numpy opencv-python-headless pytest "ray[data]" scikit-image
MATURIN_PEP517_ARGS="--profile dev" "$venv/bin/python" -m pip install -q --disable-pip-version-check ./python
"$venv/bin/python" -m pytest -q python/tests
