#!/usr/bin/env bash
# What the web build and its tests need, installed when missing: the wasm32 target, and
# wasm-bindgen-cli at the version of wasm-bindgen in Cargo.lock (its output must match the crate).
set -euo pipefail
cd "$(dirname "$0")/.."
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/"/, "", $3); print $3; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$want" ]; then
    echo "web: installing wasm-bindgen-cli $want (found: ${have:-none})"
    # Not --locked: one of its locked dependencies is missing from the registry.
    cargo install -q wasm-bindgen-cli --version "$want"
fi
