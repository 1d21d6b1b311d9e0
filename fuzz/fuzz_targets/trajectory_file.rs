//! Any TOML text: loading a trajectory file answers Ok or an error, never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use prsviz::trajectory::{Trajectory, TrajectoryFile};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(f) = TrajectoryFile::from_toml_str(text, "fuzz.toml") {
        let _ = f.sample(0.0);
        let _ = f.sample(f.duration_secs());
    }
});
