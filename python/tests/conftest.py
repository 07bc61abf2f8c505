import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """The `ridepool` binary of this checkout (built by `cargo build --release`, or
    $RIDEPOOL_BIN)."""
    path = os.environ.get("RIDEPOOL_BIN") or ROOT / "target" / "release" / "ridepool"
    path = pathlib.Path(path)
    if not path.exists():
        found = shutil.which("ridepool")
        assert found, f"no ridepool binary at {path}: run `cargo build --release` first"
        path = pathlib.Path(found)
    return path


@pytest.fixture(scope="session")
def small_toml(tmp_path_factory):
    """The embedded default scenario with 60 vehicles, Speed-up, Ω/Δ 120/240: some requests
    are rejected and some vehicles rebalance, in a few seconds."""
    d = tmp_path_factory.mktemp("scenario")
    p = d / "small.toml"
    p.write_text(
        'method = "speedup"\nvehicles = 60\nmax_wait_s = 120\nmax_delay_s = 240\n'
        '[dispatch.solver]\nnode_limit = 0\n'
    )
    return p
