#!/usr/bin/env bash
# The Python package's tests: a virtual environment in target/python-venv, maturin, pytest,
# numpy and pandas from PyPI, `pip install ./python` (which builds the extension module with
# the workspace's own target folder, so a prior `cargo test --release --workspace` leaves
# little to compile), then pytest. The tests compare with the CLI at target/release/ridepool.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[[ -x $venv/bin/python ]] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check maturin pytest
"$venv/bin/pip" install --quiet --disable-pip-version-check ./python
# The CLI the tests compare with (already there after `cargo test --release --workspace`,
# which builds it with the workspace's features; building it alone would recompile crates).
[[ -x target/release/ridepool ]] || cargo build --release --workspace --bins
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
