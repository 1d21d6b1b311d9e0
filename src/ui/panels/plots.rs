//! Live plots of the trajectory: ICI, forces and slider heights over time, each with ticks on
//! both axes, a legend, a cursor at the current time, a hover readout of t and each leg's value,
//! and shading where the ICI is not meaningful (M_i ≤ 0, J near-singular or beyond its
//! singularity). A click jumps to that time.

use eframe::egui::{self, Color32};
use egui_plot::{AxisHints, GridInput, GridMark, Line, LineStyle, Plot, PlotPoints, Span, VLine};

use super::{WARNING, leg_colour};
use crate::ui::session::Session;
use prsviz_core::export::ExportRecord;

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

/// Index of the row nearest to `t` (rows are sorted by t).
fn nearest(rows: &[ExportRecord], t: f64) -> Option<usize> {
    let i = rows.partition_point(|r| r.t < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter(|&i| i < rows.len())
        .min_by(|&a, &b| (rows[a].t - t).abs().total_cmp(&(rows[b].t - t).abs()))
}

/// The plot shown when there is room for one only: a tab of the Plots pane.
///
/// Remembered by its variant's name as a string ("Heights"). It loads from that, and from the
/// index (0, 1, 2) that windows before the tabs were an enum saved; anything else is the
/// default (the window's remembered state keeps its other fields whatever this one holds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlotTab {
    #[default]
    Ici,
    Forces,
    Heights,
    /// A measured run's τ_measured − τ_model (shown only for a run with forces).
    Residual,
}

impl PlotTab {
    /// In the order the plots stand side by side.
    pub const ALL: [PlotTab; 4] = [
        PlotTab::Ici,
        PlotTab::Forces,
        PlotTab::Heights,
        PlotTab::Residual,
    ];

    /// The name it is remembered by.
    fn key(self) -> &'static str {
        match self {
            PlotTab::Ici => "Ici",
            PlotTab::Forces => "Forces",
            PlotTab::Heights => "Heights",
            PlotTab::Residual => "Residual",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            PlotTab::Ici => "ICI",
            PlotTab::Forces => "τ",
            PlotTab::Heights => "h",
            PlotTab::Residual => "τ − τ_model",
        }
    }
}

impl serde::Serialize for PlotTab {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

impl<'de> serde::Deserialize<'de> for PlotTab {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Tab;
        impl serde::de::Visitor<'_> for Tab {
            type Value = PlotTab;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a plot tab's name or index")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<PlotTab, E> {
                Ok(PlotTab::ALL
                    .into_iter()
                    .find(|t| t.key() == v)
                    .unwrap_or_default())
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PlotTab, E> {
                Ok(usize::try_from(v)
                    .ok()
                    .and_then(|i| PlotTab::ALL.get(i).copied())
                    .unwrap_or_default())
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PlotTab, E> {
                self.visit_u64(u64::try_from(v).unwrap_or(u64::MAX))
            }
            fn visit_unit<E: serde::de::Error>(self) -> Result<PlotTab, E> {
                Ok(PlotTab::default())
            }
        }
        d.deserialize_any(Tab)
    }
}

/// The plots pane; the settings' plot tab is the plot shown when there is room for one only.
pub struct PlotsPanel;

impl crate::ui::context::Panel for PlotsPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        let remembered = cx.settings.plot_tab;
        let tab = ui.vertical(|ui| plots(ui, cx.session, remembered)).inner;
        if tab != remembered {
            cx.act(crate::ui::context::Action::SetPlotTab(tab));
        }
    }
}

/// Each leg's value at row k.
type LegValues<'a> = Box<dyn Fn(usize) -> [f64; 3] + 'a>;

/// One plot: its axis label and unit, the model's value of each leg at row k, and a second
/// set of lines (a measured run's values, at the same rows) drawn thin beside it.
struct Series<'a> {
    tab: PlotTab,
    label: &'static str,
    unit: &'static str,
    digits: usize,
    value: LegValues<'a>,
    beside: Option<(&'static str, LineStyle, LegValues<'a>)>,
}

/// Draws the plots; returns the tab to remember (the one clicked, else `remembered`).
fn plots(ui: &mut egui::Ui, session: &mut Session, remembered: PlotTab) -> PlotTab {
    let Some(traj) = session.trajectory() else {
        ui.label("Pick a trajectory (or a measured run's CSV) to see ICI, forces and slider heights over time.");
        return remembered;
    };
    let all = &traj.rows;
    // A measured run's values, one per row.
    let measured = traj
        .measured
        .as_deref()
        .filter(|m| m.times_s.len() == all.len());
    let forces = measured.and_then(|m| m.forces_n.as_deref());
    let commanded = measured.and_then(|m| m.commanded_m.as_deref());
    let model_tau = |k: usize| [all[k].tau1, all[k].tau2, all[k].tau3];
    let mut series: Vec<Series<'_>> = vec![
        Series {
            tab: PlotTab::Ici,
            label: "ICI",
            unit: "",
            digits: 4,
            value: Box::new(|k| [all[k].ici1, all[k].ici2, all[k].ici3]),
            beside: None,
        },
        Series {
            tab: PlotTab::Forces,
            label: "τ (N)",
            unit: " N",
            digits: 4,
            value: Box::new(model_tau),
            beside: forces.map(|f| {
                (
                    "measured",
                    LineStyle::Solid,
                    Box::new(move |k: usize| f[k]) as LegValues<'_>,
                )
            }),
        },
        Series {
            tab: PlotTab::Heights,
            label: "h (mm)",
            unit: " mm",
            digits: 3,
            value: Box::new(|k| [all[k].h1 * 1e3, all[k].h2 * 1e3, all[k].h3 * 1e3]),
            beside: commanded.map(|c| {
                (
                    "commanded",
                    LineStyle::dashed_dense(),
                    Box::new(move |k: usize| c[k].map(|h| h * 1e3)) as LegValues<'_>,
                )
            }),
        },
    ];
    if let Some(f) = forces {
        series.push(Series {
            tab: PlotTab::Residual,
            label: "τ − τ_model (N)",
            unit: " N",
            digits: 4,
            value: Box::new(move |k| {
                let m = model_tau(k);
                std::array::from_fn(|i| f[k][i] - m[i])
            }),
            beside: None,
        });
    }
    // At most ~240 points a line: the curves are smooth, and every segment is triangles that
    // a software rasteriser (lavapipe) pays for each frame.
    let stride = all.len().div_ceil(240).max(1);
    let shown: Vec<usize> = (0..all.len())
        .step_by(stride)
        .chain(all.len().checked_sub(1))
        .collect();
    let now = session.time_secs();
    // The plots side by side where each gets 190 points; else one at a time, by tab.
    let tabbed = ui.available_width() < series.len() as f32 * 190.0;
    // The remembered tab, or the first where this trajectory has no such plot (the remembered
    // one stays for the next that has it).
    let mut tab = remembered;
    if !series.iter().any(|s| s.tab == tab) {
        tab = PlotTab::default();
    }
    let shown_tab = tab;
    let width = if tabbed {
        ui.available_width() - 8.0
    } else {
        ui.available_width() / series.len() as f32 - 8.0
    }
    .max(100.0);
    let mut jump = None;
    let shade = Color32::from_rgba_unmultiplied(WARNING.r(), WARNING.g(), WARNING.b(), 40);
    // One legend for the plots, above them.
    ui.horizontal(|ui| {
        if tabbed {
            for s in &series {
                ui.selectable_value(&mut tab, s.tab, s.tab.name());
            }
            ui.separator();
        }
        for i in 0..3 {
            ui.colored_label(leg_colour(i), format!("━ leg {}", i + 1));
        }
        if !traj.invalid_intervals.is_empty() {
            ui.colored_label(WARNING, "▮ ICI not meaningful (M_i ≤ 0 or J near-singular)");
        }
        // The rest of the legend in one line, cut to the width (whole on hover).
        let (hint, whole) = if measured.is_some() {
            (
                "thin: measured · dashed: commanded · hover: values · click: jump",
                "Thick lines: the model along the measured motion; thin: what the run measured; \
                 dashed: its commanded travels.\nHover: the values at a time; click: jump there",
            )
        } else {
            (
                "· hover: values · click: jump",
                "Hover: the values at a time; click: jump there",
            )
        };
        ui.add(egui::Label::new(egui::RichText::new(hint).weak()).truncate())
            .on_hover_text(whole);
    });
    // What is left below the legend, exactly: a panel sized by its content would otherwise
    // grow by the difference every frame.
    let height = (ui.available_height() - ui.spacing().item_spacing.y).max(60.0);
    ui.horizontal(|ui| {
        for s in &series {
            if tabbed && s.tab != tab {
                continue;
            }
            let Series {
                label,
                unit,
                digits,
                ..
            } = *s;
            let readout = |hover: &egui_plot::HoverPosition<'_>| {
                let x = match hover {
                    egui_plot::HoverPosition::NearDataPoint { position, .. }
                    | egui_plot::HoverPosition::Elsewhere { position } => position.x,
                };
                let k = nearest(all, x)?;
                let v = (s.value)(k);
                let mut text = format!("t = {:.3} s", all[k].t);
                let beside = s.beside.as_ref().map(|(name, _, f)| (name, f(k)));
                for i in 0..3 {
                    text += &format!("\nleg {}: {:.digits$}{unit}", i + 1, v[i]);
                    if let Some((name, w)) = &beside {
                        text += &format!(" ({name} {:.digits$})", w[i]);
                    }
                }
                Some(text)
            };
            let response = Plot::new(label)
                .width(width)
                .height(height)
                // Tick labels from 36 points apart on x (egui_plot's own 60 leaves a narrow
                // plot with `0` alone), 20 on y.
                .custom_x_axes(vec![
                    AxisHints::new_x()
                        .label("t (s)")
                        .formatter(tick_label)
                        .label_spacing(36.0..=44.0),
                ])
                .custom_y_axes(vec![AxisHints::new_y().label(label).formatter(tick_label)])
                .x_grid_spacer(|i| nice_marks(i, 5.5))
                .y_grid_spacer(|i| nice_marks(i, 3.75))
                .label_formatter(readout)
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .allow_double_click_reset(false)
                .show_background(false)
                .show(ui, |p| {
                    for &(a, b) in &traj.invalid_intervals {
                        p.add(Span::new("", a..=b).fill(shade).border_width(0.0));
                    }
                    for i in 0..3 {
                        let pts: PlotPoints<'_> =
                            shown.iter().map(|&k| [all[k].t, (s.value)(k)[i]]).collect();
                        p.line(
                            Line::new(format!("leg {}", i + 1), pts)
                                .color(leg_colour(i))
                                .width(2.0),
                        );
                        if let Some((name, style, f)) = &s.beside {
                            let pts: PlotPoints<'_> =
                                shown.iter().map(|&k| [all[k].t, f(k)[i]]).collect();
                            p.line(
                                Line::new(format!("leg {} {name}", i + 1), pts)
                                    .color(leg_colour(i).gamma_multiply(0.8))
                                    .style(*style)
                                    .width(1.0),
                            );
                        }
                    }
                    p.vline(VLine::new("", now).color(Color32::from_gray(150)));
                    p.pointer_coordinate()
                });
            if response.response.clicked()
                && let Some(pt) = response.inner
            {
                jump = Some(pt.x);
            }
        }
    });
    drop(series);
    let asked = if tab != shown_tab { tab } else { remembered };
    if let Some(t) = jump {
        session.seek(t);
    }
    asked
}

#[cfg(test)]
mod tests {
    use super::*;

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
