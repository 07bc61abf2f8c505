#!/usr/bin/env bash
# Installs the system packages ridepool needs on a fresh Debian machine:
# cmake and libclang-dev for the HiGHS solver (built from source by the `highs` crate),
# fonts-dejavu-core for the text of the figures, and for the replay's browser test Debian's
# chromium plus playwright-core from the npm registry (pinned by the committed
# package-lock.json; it drives /usr/bin/chromium and never downloads a browser).
# `cargo build` needs none of the browser parts.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
for p in cmake libclang-dev fonts-dejavu-core chromium; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if ((${#need[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi
if command -v npm >/dev/null; then
  (cd crates/replay/tests/browser && npm ci --no-audit --no-fund --loglevel=error)
else
  echo "install-deps: no npm; the replay's browser test will be skipped" >&2
fi
