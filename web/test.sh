#!/usr/bin/env bash
# The browser test (called by .ci/run after the cargo tests): builds the page (web/build.sh),
# computes the native reference hash of 1000 steps of stretch-release
# (crates/cosserat-web/examples/native_hash.rs), serves web/dist on a local port and runs
# web/test.js in headless Chromium through playwright-core.
# Installs what is missing: the Debian packages chromium, nodejs, npm (apt-get; run as root) and
# the npm packages of web/package-lock.json (npm ci).
# Optional: SHOT=path.png writes a screenshot of the page there.
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=1000

need=()
[ -x /usr/bin/chromium ] || need+=(chromium)
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
if [ ${#need[@]} -gt 0 ]; then
  echo "== apt-get install ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need[@]}" >/dev/null
fi
if [ ! -d web/node_modules/playwright-core ]; then
  echo "== npm ci (web/)"
  (cd web && npm ci --no-audit --no-fund)
fi

bash web/build.sh

echo "== native reference: $STEPS steps of stretch-release"
# The test profile: after `cargo test --workspace` the example is already built.
cargo build --profile test --workspace --examples
read -r steps native_hash native_dt < <(target/debug/examples/native_hash stretch-release "$STEPS") || true
if [ -z "${native_hash:-}" ] || [ "${steps:-}" != "$STEPS" ]; then
  echo "web/test.sh: the native reference run failed (see above)" >&2
  exit 1
fi
echo "native: $steps steps, dt = $native_dt s, hash $native_hash"

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
python3 -m http.server --bind 127.0.0.1 --directory web/dist "$port" >/dev/null 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true' EXIT
for _ in $(seq 50); do
  if python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$port/')" 2>/dev/null; then
    break
  fi
  sleep 0.1
done

echo "== browser checks"
node web/test.js "http://127.0.0.1:$port/" "$native_hash" "$STEPS" ${SHOT:+"$SHOT"}
