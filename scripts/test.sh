#!/usr/bin/env bash
# Installs what is missing and runs every test; the GPU tests run on lavapipe where no GPU is.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --locked --workspace --all-targets "$@"
# The viewer's real window, under Xvfb, for a few frames on built-in samples: fails if it
# cannot start, shows an error or no output.
# The viewer binary `cargo test` just built (with the workspace's features): building it again
# with `cargo run -p gpucv-viewer` would resolve other features and compile it a second time.
cargo build --locked --workspace --all-targets -q
viewer="${CARGO_TARGET_DIR:-target}/debug/gpucv-viewer"
for args in "--pipeline canny" "tests/data/rubberwhale1.png tests/data/rubberwhale2.png --pipeline dense"; do
    xvfb-run -a -s '-screen 0 1280x800x24' "$viewer" $args --frames 10
done
# The Python package, as a user installs it (`pip install ./python`), into a virtual
# environment under the target folder, and its tests against cv2. Built with the dev profile
# to share this build's compiled crates (a user's `pip install` builds release).
venv="${CARGO_TARGET_DIR:-target}/pyenv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check numpy opencv-python-headless pytest "ray[data]"
MATURIN_PEP517_ARGS="--profile dev" "$venv/bin/python" -m pip install -q --disable-pip-version-check ./python
"$venv/bin/python" -m pytest -q python/tests
