#!/usr/bin/env bash
# Loam's kernels in headless Chromium: tests/browser.rs through wasm-bindgen-test, WebGPU on
# SwiftShader. Needs chromium and chromium-driver (Debian's), the wasm32 target and
# wasm-bindgen-cli at the version of wasm-bindgen in Cargo.lock (web/tools.sh installs them).
set -euo pipefail
cd "$(dirname "$0")/.."
bash web/tools.sh
export CHROMEDRIVER="${CHROMEDRIVER:-$(command -v chromedriver)}"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner
export WASM_BINDGEN_TEST_TIMEOUT="${WASM_BINDGEN_TEST_TIMEOUT:-300}"
# The runner reads webdriver.json (Chromium's flags: WebGPU needs --enable-unsafe-webgpu and
# the new headless mode) from the directory it runs in: the package's.
cp web/webdriver.json crates/loam-core/webdriver.json
trap 'rm -f crates/loam-core/webdriver.json' EXIT
cargo test -p loam-core --target wasm32-unknown-unknown --test browser "$@"
