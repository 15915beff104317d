#!/usr/bin/env bash
# Builds the sandbox as a web page into web/dist/: the app for wasm32 (the sandbox alone),
# wasm-bindgen's JS glue, and index.html. Then `bash web/serve.sh` and open the address it prints.
set -euo pipefail
cd "$(dirname "$0")/.."
bash web/tools.sh
profile=${LOAM_WEB_PROFILE:-release}
cargo build -p loam --bin loam --target wasm32-unknown-unknown --profile "$profile"
mkdir -p web/dist
# Cargo writes the dev profile's output under debug/.
dir=$profile
[ "$profile" = dev ] && dir=debug
wasm-bindgen --target web --no-typescript --out-dir web/dist --out-name loam "target/wasm32-unknown-unknown/$dir/loam.wasm"
cp web/index.html web/dist/index.html
echo "web: built web/dist ($(du -h web/dist/loam_bg.wasm | cut -f1) of wasm)"
