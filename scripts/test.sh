#!/usr/bin/env bash
# Installs what is missing and runs every test; the GPU tests run on lavapipe where no GPU is.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --locked --all-targets "$@"
