//! Running the `ridepool` binary from a test.

use std::path::Path;
use std::process::Command;

/// Runs `ridepool <args…>` in `dir`; returns (exit code, stdout, stderr).
pub fn run(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ridepool"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run ridepool");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
