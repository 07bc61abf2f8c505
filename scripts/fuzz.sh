#!/usr/bin/env bash
# Runs every fuzz target for a bounded time (default 600 s each) with cargo-fuzz (libFuzzer).
# Not run in CI. Needs `cargo install cargo-fuzz`; nightly features are enabled on the stable
# toolchain with RUSTC_BOOTSTRAP=1 (the machine has one toolchain).
#   bash scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-600}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(parse_trips parse_network parse_scenario planner)
export RUSTC_BOOTSTRAP=1
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  echo "== $t for ${secs}s"
  cargo fuzz run --release "$t" "corpus/$t" -- -max_total_time="$secs" -max_len=4096 -rss_limit_mb=4096 2>&1 | tail -n 5
done
