//! Live plots of the trajectory: ICI, forces and slider heights over time, each with ticks on
//! both axes, a legend, a cursor at the current time, a hover readout of t and each leg's value,
//! and shading where the ICI is not meaningful (M_i ≤ 0, J near-singular or beyond its
//! singularity). A click jumps to that time.

use eframe::egui::{self, Color32};
use egui_plot::{AxisHints, Line, LineStyle, Plot, PlotPoints, Span, VLine};

use super::{WARNING, leg_colour};
use crate::ui::plot_axes::{nice_marks, tick_label};
use crate::ui::session::Session;
use prsviz_core::export::ExportRecord;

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
    let Some((traj, paused)) = session.shown_trajectory() else {
        ui.label("Pick a trajectory (or a measured run's CSV) to see ICI, forces and slider heights over time.");
        return remembered;
    };
    // A trajectory the design paused keeps its plots (of the last design that fitted it),
    // greyed, with the reason above them.
    let grey = |c: Color32| {
        if paused.is_some() {
            c.gamma_multiply(0.35)
        } else {
            c
        }
    };
    if let Some(why) = paused {
        ui.add(
            egui::Label::new(
                egui::RichText::new(format!(
                    "⚠ paused: `{}` does not fit this design; the plots are of the last \
                     design that fitted it (hover: why)",
                    traj.file.name
                ))
                .color(WARNING),
            )
            .truncate()
            .show_tooltip_when_elided(false),
        )
        .on_hover_text(why);
    }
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
    // One legend for the plots, above them, wrapped to the pane's width (never cut).
    ui.horizontal_wrapped(|ui| {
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
            ui.colored_label(WARNING, "▮ ICI not meaningful")
                .on_hover_text(
                    "Shaded: where M_i ≤ 0 (M_g not diagonally dominant) or J is near-singular or \
                 beyond its singularity, as `prsviz check` warns",
                );
        }
        // The rest of the legend (whole on hover).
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
        ui.add(egui::Label::new(egui::RichText::new(hint).weak()))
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
                                .color(grey(leg_colour(i)))
                                .width(2.0),
                        );
                        if let Some((name, style, f)) = &s.beside {
                            let pts: PlotPoints<'_> =
                                shown.iter().map(|&k| [all[k].t, f(k)[i]]).collect();
                            p.line(
                                Line::new(format!("leg {} {name}", i + 1), pts)
                                    .color(grey(leg_colour(i).gamma_multiply(0.8)))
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
    if let Some(t) = jump
        && paused.is_none()
    {
        session.seek(t);
    }
    asked
}
