#!/usr/bin/env bash
# Installs what is missing, builds gpucv and runs `gpucv demo` (results in ./gpucv-demo).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release --locked --bin gpucv -- demo "$@"
