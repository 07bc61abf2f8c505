//! Arbitrary text as a scenario TOML: parse and validate must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ridepool_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(s) = Scenario::from_toml(text) {
            let _ = s.validate();
            let _ = s.dispatch_config();
        }
    }
});
