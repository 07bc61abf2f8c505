//! The bad-input corpus (`tests/corpus/<kind>/<case>/`): every case must make `ridepool` exit
//! non-zero with a single `error:` line naming the file, line and field, and never panic.
//!
//! A case holds `args.txt` (the command line after `ridepool`, run in the case directory),
//! `expect.txt` (text the error line must contain) and the input files. No file named `out*`
//! may be left behind (no partial output that looks complete).

mod common;
use common::run;
use std::path::{Path, PathBuf};

fn corpus(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus")
        .join(kind)
}

fn check_case(dir: &Path) -> Result<(), String> {
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f))
            .map(|s| s.trim().to_string())
            .map_err(|e| format!("{}: {e}", dir.join(f).display()))
    };
    let arg = read("args.txt")?;
    let expect = read("expect.txt")?;
    let args: Vec<&str> = arg.split_whitespace().collect();
    let (code, stdout, stderr) = run(dir, &args);
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if code == 0 {
        return Err(format!("{name}: exit 0, expected failure"));
    }
    if stderr.contains("panicked") {
        return Err(format!("{name}: panicked: {stderr}"));
    }
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    if errors.len() != 1 || stderr.lines().count() != 1 {
        return Err(format!(
            "{name}: want exactly one error line, got:\n{stderr}"
        ));
    }
    if !errors[0].contains(&expect) {
        return Err(format!(
            "{name}: error `{}` does not contain `{expect}`",
            errors[0]
        ));
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("out"))
        .map(|e| e.path())
        .collect();
    for p in &leftovers {
        let _ = std::fs::remove_file(p);
    }
    if !leftovers.is_empty() {
        return Err(format!("{name}: left output behind: {leftovers:?}"));
    }
    if !stdout.is_empty() {
        return Err(format!("{name}: printed to stdout on failure: {stdout}"));
    }
    Ok(())
}

fn check_corpus(kind: &str) {
    let mut cases: Vec<PathBuf> = std::fs::read_dir(corpus(kind))
        .expect("corpus dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    assert!(
        cases.len() >= 10,
        "corpus {kind} has only {} cases",
        cases.len()
    );
    let failures: Vec<String> = cases.iter().filter_map(|c| check_case(c).err()).collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn network_corpus() {
    check_corpus("network");
}

#[test]
fn trips_corpus() {
    check_corpus("trips");
}

#[test]
fn grid_corpus() {
    check_corpus("grid");
}

#[test]
fn scenario_corpus() {
    check_corpus("scenario");
}

#[test]
fn zones_and_od_corpus() {
    check_corpus("zones");
}

#[test]
fn truncated_osm_extract_is_an_error_not_a_panic() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/helsinki/Helsinki.osm.pbf");
    let Ok(bytes) = std::fs::read(&src) else {
        eprintln!("skipped: {} not present", src.display());
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    for cut in [100, 20_000, bytes.len() / 2] {
        let path = dir.path().join(format!("cut{cut}.osm.pbf"));
        std::fs::write(&path, &bytes[..cut]).expect("write");
        let (code, _, stderr) = run(
            dir.path(),
            &["network", "info", path.to_str().expect("utf8")],
        );
        assert_ne!(code, 0, "cut at {cut}");
        assert!(!stderr.contains("panicked"), "cut at {cut}: {stderr}");
        assert!(stderr.contains("OSM PBF"), "cut at {cut}: {stderr}");
    }
}

#[test]
fn plausible_mistakes_corpus() {
    // Units, directedness, coordinates, ids, windows: legal input that is almost certainly
    // wrong. Each case fails (with --strict for the warnings) and names the likely cause.
    check_corpus("mistakes");
}
