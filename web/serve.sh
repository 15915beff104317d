#!/usr/bin/env bash
# Serves web/dist/ (web/build.sh) on localhost: open http://127.0.0.1:${PORT:-8080}/ in a browser
# with WebGPU (Chrome, Edge; Chromium on Linux with --enable-unsafe-webgpu).
set -euo pipefail
cd "$(dirname "$0")/dist"
port=${PORT:-8080}
echo "web: serving $(pwd) at http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1
