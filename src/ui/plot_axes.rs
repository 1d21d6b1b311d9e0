//! The plots' axes, shared by every plot in the window (the trajectory's, the simulation's):
//! grid steps of 1, 2 or 5 × 10^k with labels far enough apart to read, and tick labels with
//! the decimals their step needs.

use egui_plot::{GridInput, GridMark};

/// The smallest step of 1, 2 or 5 × 10^k that is at least `x`.
pub fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= x * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// Grid marks in steps of 1, 2 or 5 × 10^k: a labelled step at least `labelled` of egui_plot's
/// smallest grid steps (8 points) apart, where the axis shows labels (x from 36 points here, y
/// from 20), and a finer unlabelled one. egui_plot's default steps by powers of ten, which on a
/// short axis (t over 0 to 8 s in 200 points) leaves only the label `0`.
pub fn nice_marks(input: GridInput, labelled: f64) -> Vec<GridMark> {
    let major = nice_step(labelled * input.base_step_size);
    let minor = nice_step(input.base_step_size).min(major / 2.0);
    let (lo, hi) = input.bounds;
    let mut marks = Vec::new();
    for step in [minor, major] {
        if step.is_nan() || step <= 0.0 || (hi - lo) / step > 10_000.0 {
            continue;
        }
        let mut k = (lo / step).ceil();
        while k * step <= hi {
            let value = k * step;
            // The major marks replace the minor ones at the same place.
            marks.retain(|m: &GridMark| (m.value - value).abs() > 0.1 * minor);
            marks.push(GridMark {
                value,
                step_size: step,
            });
            k += 1.0;
        }
    }
    marks
}

/// A tick's label with the decimals its step needs (egui_plot's own rounds 0.5 steps to no
/// decimals), and never `-0`.
pub fn tick_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let decimals = (-mark.step_size.log10()).ceil().max(0.0) as usize;
    crate::ui::format::field_number(mark.value, decimals)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The simulation's smallest scale, ±0.5 µm over a short plot (egui_plot's own steps
    /// labelled it `0` alone): labelled marks at 0.5 µm, each read with its decimal.
    #[test]
    fn a_half_micrometre_axis_gets_labelled_marks() {
        // ±0.5 over 120 points: egui_plot's smallest step, 8 points, is 1/120 of the span.
        let marks = nice_marks(
            GridInput {
                bounds: (-0.5, 0.5),
                base_step_size: 1.0 / 15.0,
            },
            3.75,
        );
        let labelled: Vec<String> = marks
            .iter()
            .filter(|m| m.step_size >= 0.5 - 1e-12)
            .map(|m| tick_label(*m, &(-0.5..=0.5)))
            .collect();
        assert_eq!(labelled, ["-0.5", "0", "0.5"]);
    }

    #[test]
    fn steps_are_one_two_five() {
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(nice_step(1.2), 2.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert_eq!(nice_step(0.0012), 0.002);
    }

    #[test]
    fn an_eight_second_axis_gets_labelled_marks() {
        // 8 s over 200 points: egui_plot's smallest step, 8 points, is 0.32 s.
        let marks = nice_marks(
            GridInput {
                bounds: (0.0, 8.0),
                base_step_size: 0.32,
            },
            5.5,
        );
        let labelled: Vec<f64> = marks
            .iter()
            .filter(|m| m.step_size == 2.0)
            .map(|m| m.value)
            .collect();
        assert_eq!(labelled, [0.0, 2.0, 4.0, 6.0, 8.0]);
        assert!(marks.iter().any(|m| m.step_size == 0.5));
    }
}
