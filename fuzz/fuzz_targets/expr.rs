//! Any string: the expression parser answers Ok or a positioned error, never panics, and a
//! parsed expression evaluates (to a finite jet or not) without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use prsviz::trajectory::expr::Expr;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Expr::parse(text) {
        Ok(e) => {
            for t in [0.0, 0.5, 1.0, -2.0, 1e300] {
                let _ = e.eval(t);
            }
        }
        Err(err) => {
            // The column lies within the string or just past its end.
            assert!(err.column >= 1 && err.column <= text.chars().count() + 1);
            let _ = err.pointer(text);
        }
    }
});
