//! Long and deep expressions from few bytes: the first two bytes give a repeat count (up to
//! 65535), each further byte picks a fragment, and the fragments are repeated that many times.
//! However long or deep, parsing answers Ok or a positioned error, and evaluation never
//! recurses (so never overflows the stack).
#![no_main]

use libfuzzer_sys::fuzz_target;
use prsviz::trajectory::expr::Expr;

const FRAGMENTS: &[&str] = &[
    "(", ")", "t", "+", "-", "*", "/", "^", "2", "0.5", "sin(", "exp(", "abs(", "pi", " ", "1e300",
];

fuzz_target!(|data: &[u8]| {
    let [a, b, rest @ ..] = data else {
        return;
    };
    let repeat = usize::from(u16::from_le_bytes([*a, *b]));
    let unit: String = rest
        .iter()
        .map(|&c| FRAGMENTS[usize::from(c) % FRAGMENTS.len()])
        .collect();
    let text = unit.repeat(repeat.min(4_000_000 / unit.len().max(1)));
    match Expr::parse(&text) {
        Ok(e) => {
            for t in [0.0, 0.5, -2.0] {
                let _ = e.eval(t);
            }
        }
        Err(err) => {
            assert!(err.column >= 1 && err.column <= text.chars().count() + 1);
            let _ = err.pointer(&text);
        }
    }
});
