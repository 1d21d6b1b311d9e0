//! Figures as data, drawn by plotters onto a bitmap (PNG) or SVG backend.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use prsviz_render::palette;

use super::{PlotKind, PlotSpec};
use prsviz_core::export::ExportRecord;
use prsviz_core::sweep::SweepRecord;
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

/// One colour per leg in every plot ([`palette::LEGS`]).
pub const LEG_COLOURS: [RGBColor; 3] = [
    rgb(palette::LEGS[0]),
    rgb(palette::LEGS[1]),
    rgb(palette::LEGS[2]),
];
pub(super) const INK: RGBColor = rgb(palette::INK);
const GRID: RGBColor = RGBColor(0xe4, 0xe6, 0xea);
/// Cells no leg reaches.
const MASK: RGBColor = rgb(palette::UNREACHABLE);
/// The near-singular outline.
const OUTLINE: RGBColor = rgb(palette::NEAR_SINGULAR);

/// A palette colour for plotters.
const fn rgb(c: palette::Srgb8) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}
pub(super) const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans as plotters' sans-serif (no system fonts needed).
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            prsviz_render::overlay::FONT_TTF,
        );
    });
}

pub struct Series {
    pub colour: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// Dashed (leg 3, so that where legs 2 and 3 coincide by symmetry both show).
    pub dashed: bool,
}

pub struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Draw y = 0 (where M_i must stay above).
    pub zero_line: bool,
}

pub struct MapPanel {
    pub title: String,
    pub colorbar_label: String,
    /// α values (degrees), the outer index of `values`.
    pub x: Vec<f64>,
    /// β values (degrees).
    pub y: Vec<f64>,
    /// Row-major (α outer); `None` is masked (unreachable).
    pub values: Vec<Option<f64>>,
    /// Cells where det J > 0; the boundary with det J < 0 (J singular) is drawn in red.
    pub det_positive: Vec<Option<bool>>,
    /// Cells outlined in red (near-singular J).
    pub outline: Vec<bool>,
    /// Draw the boundary between values > 0 and ≤ 0, and centre the colours on zero.
    pub zero_contour: bool,
    /// The colour scale's range; `None` fits it to the values. ICI maps use the 3D view's and
    /// the window map's scale (`IciColormap::default()`), so one colour means one ICI everywhere.
    pub fixed_range: Option<(f64, f64)>,
    /// Cells where some M_i ≤ 0, drawn in their own colour (ICI maps only: the index means
    /// nothing there, and its value would otherwise read as strong coupling).
    pub not_dominant: Vec<bool>,
    /// Points marked on the map, (α°, β°, label): the crosstalk map's simulated cells.
    pub marks: Vec<(f64, f64, String)>,
    /// A categorical map (the limit map): each cell's colour, row-major as `values`; with a
    /// `legend` of its categories drawn instead of the colour bar. Empty: a map of `values`.
    pub classes: Vec<RGBColor>,
    pub legend: Vec<(RGBColor, String)>,
    /// A built machine's limited cells (row-major as `values`): drawn in their class's colour
    /// (a joint beyond its range, parts that meet, a drive beyond its force) over any value, as
    /// the window's map draws them. Empty: none.
    pub limited: Vec<Option<RGBColor>>,
}

/// The colour of a sweep row's binding limit on a map (the palette's, as the window's map
/// and the HTML page have them), `None` where the pose is free or the mechanism sets none.
fn limited_colour(r: &SweepRecord) -> Option<RGBColor> {
    limit_colour(r.limits.map_or("", |l| l.limited_by))
}

/// The colour of a binding limit by its name (`limited_by`): `None` for "" (free).
fn limit_colour(name: &str) -> Option<RGBColor> {
    if name.starts_with("interference:") {
        Some(rgb(palette::INTERFERENCE))
    } else if name.starts_with("spherical") || name.starts_with("revolute") {
        Some(rgb(palette::JOINT_LIMIT))
    } else if name.starts_with("force") {
        Some(rgb(palette::DRIVE_FORCE))
    } else {
        None
    }
}

/// The colour of the limit that binds at each pose ([`limit_colour`]), for the maps whose rows
/// carry no limits of their own (`frequency-map`, `crosstalk-map`): empty where the mechanism
/// sets none; `None` at a pose that is free or that the legs cannot reach. In parallel.
pub fn limited_at_poses(
    mech: &prsviz_core::model::Mechanism,
    poses: &[prsviz_core::model::Pose],
) -> Vec<Option<RGBColor>> {
    use rayon::prelude::*;
    let Some(real) = prsviz_core::model::RealLimits::of(mech) else {
        return Vec::new();
    };
    poses
        .par_iter()
        .map(|&pose| {
            let k = prsviz_core::model::Kinematics::at(mech, pose).ok()?;
            limit_colour(real.at_pose(mech, &k).limited_by())
        })
        .collect()
}

/// The note's words for the limits' colours some cell has (" · tan: a joint beyond its range"
/// …), empty where none has.
fn limited_note(limited: &[Option<RGBColor>]) -> String {
    [
        (palette::JOINT_LIMIT, " · tan: a joint beyond its range"),
        (palette::INTERFERENCE, " · raspberry: parts meet"),
        (palette::DRIVE_FORCE, " · salmon: a drive beyond its force"),
    ]
    .iter()
    .filter(|(c, _)| limited.contains(&Some(rgb(*c))))
    .map(|(_, text)| *text)
    .collect()
}

/// The limit map's categories: where the pose is free, and each leg's spherical joint,
/// revolute joint and drive force (the leg's colour: full, light, dark); two parts that meet,
/// whichever the pair, in the palette's interference colour (listed only where some cell has
/// it; `pose` at a cell names the pair); beyond the
/// singularity of J (what the machine cannot reach under control) as the window's map draws it;
/// where a leg cannot reach (or a slider is off its rail) grey.
fn limit_map(panel: MapPanel, rows: &[&SweepRecord]) -> MapPanel {
    let leg = |i: usize| rgb(palette::LEGS[i]);
    let light = |c: RGBColor| {
        RGBColor(
            ((c.0 as u16 + 2 * 255) / 3) as u8,
            ((c.1 as u16 + 2 * 255) / 3) as u8,
            ((c.2 as u16 + 2 * 255) / 3) as u8,
        )
    };
    let dark = |c: RGBColor| RGBColor(c.0 / 2, c.1 / 2, c.2 / 2);
    let free = RGBColor(0xee, 0xee, 0xe4);
    let colour_of = |name: &str| -> Option<RGBColor> {
        if name.starts_with("interference:") {
            return Some(rgb(palette::INTERFERENCE));
        }
        let (kind, n) = name.split_at(name.len().checked_sub(1)?);
        let i = n.parse::<usize>().ok()?.checked_sub(1).filter(|i| *i < 3)?;
        match kind {
            "spherical" => Some(leg(i)),
            "revolute" => Some(light(leg(i))),
            "force" => Some(dark(leg(i))),
            _ => None,
        }
    };
    let classes = rows
        .iter()
        .map(|r| {
            let limit = r.limits.map_or("", |l| l.limited_by);
            match colour_of(limit) {
                Some(c) => c,
                None if r.beyond_singularity == Some(true) => rgb(palette::BEYOND),
                None if r.reachable => free,
                None => MASK,
            }
        })
        .collect();
    // The categories some cell has (a file without drive limits lists no drive).
    let present = |name: &str| {
        rows.iter().any(|r| {
            r.limits.is_some_and(|l| {
                l.limited_by == name || (name == "interference:" && l.limited_by.starts_with(name))
            })
        })
    };
    let mut legend = vec![(free, "free".to_owned())];
    for (kind, name) in [
        ("spherical", "spherical"),
        ("revolute", "revolute"),
        ("force", "drive force"),
    ] {
        for i in 0..3 {
            let limit = format!("{kind}{}", i + 1);
            if let Some(c) = colour_of(&limit).filter(|_| present(&limit)) {
                legend.push((c, format!("{name} {}", i + 1)));
            }
        }
    }
    if present("interference:") {
        legend.push((rgb(palette::INTERFERENCE), "parts meet".to_owned()));
    }
    legend.push((rgb(palette::BEYOND), "beyond det J = 0".to_owned()));
    legend.push((MASK, "unreachable".to_owned()));
    MapPanel {
        classes,
        legend,
        ..panel
    }
}

/// The colour of cells where M_i ≤ 0 on ICI maps: the window's map uses the same.
pub const NOT_DOMINANT: RGBColor = rgb(palette::NOT_DOMINANT);

pub enum Figure {
    Lines {
        title: String,
        panels: Vec<LinePanel>,
    },
    Maps {
        title: String,
        maps: Vec<MapPanel>,
        note: String,
    },
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the plot failed: {e:?}")
}

/// Decimals that tell ticks over a span apart.
fn decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (1.0 - span.log10().floor()).clamp(0.0, 8.0) as usize
}

/// The span of the finite values, widened by `pad` of itself on each side.
fn range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    // Spans below a billionth of the values are rounding noise (ICI against z), not data.
    if hi - lo <= 1e-9 * hi.abs().max(lo.abs()).max(1e-300) {
        // A flat line (ICI against z): give it room so it reads as flat, not as noise.
        let pad = (hi.abs() * 0.1).max(1e-6);
        return (lo - pad, hi + pad);
    }
    let pad = pad * (hi - lo);
    (lo - pad, hi + pad)
}

pub fn trajectory_figure(spec: &PlotSpec, traj: &TrajectoryFile, rows: &[ExportRecord]) -> Figure {
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let legs = |f: &dyn Fn(&ExportRecord) -> [f64; 3], scale: f64| -> Vec<Series> {
        (0..3)
            .map(|i| Series {
                colour: LEG_COLOURS[i],
                dashed: i == 2,
                points: t
                    .iter()
                    .zip(rows)
                    .map(|(&t, r)| (t, f(r)[i] * scale))
                    .collect(),
            })
            .collect()
    };
    let panel = |title: &str, y_label: &str, series| LinePanel {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        series,
        zero_line: false,
    };
    let name = traj.name();
    match spec.kind {
        PlotKind::Sliders => Figure::Lines {
            title: format!("Slider motion along `{name}` — {}", spec.subtitle),
            panels: vec![
                panel("position", "h (mm)", legs(&|r| [r.h1, r.h2, r.h3], 1e3)),
                panel(
                    "velocity",
                    "ḣ (mm/s)",
                    legs(&|r| [r.hd1, r.hd2, r.hd3], 1e3),
                ),
                panel(
                    "acceleration",
                    "ḧ (mm/s²)",
                    legs(&|r| [r.hdd1, r.hdd2, r.hdd3], 1e3),
                ),
            ],
        },
        _ => Figure::Lines {
            title: format!("Actuator forces along `{name}` — {}", spec.subtitle),
            panels: vec![panel("", "τ (N)", legs(&|r| [r.tau1, r.tau2, r.tau3], 1.0))],
        },
    }
}

pub fn sweep_figure(spec: &PlotSpec, rows: &[SweepRecord]) -> Result<Figure> {
    let deg = f64::to_degrees;
    match spec.kind {
        PlotKind::IciZ | PlotKind::IciAlpha | PlotKind::IciBeta => {
            let (x_label, x_of, fixed): (&str, fn(&SweepRecord) -> f64, String) = match spec.kind {
                PlotKind::IciZ => (
                    "z (mm)",
                    |r| r.z * 1e3,
                    format!(
                        "α = {:.1}°, β = {:.1}°",
                        deg(spec.alpha.start),
                        deg(spec.beta.start)
                    ),
                ),
                PlotKind::IciAlpha => (
                    "α (°)",
                    |r| r.alpha.to_degrees(),
                    format!(
                        "β = {:.1}°, z = {:.1} mm",
                        deg(spec.beta.start),
                        spec.z.start * 1e3
                    ),
                ),
                _ => (
                    "β (°)",
                    |r| r.beta.to_degrees(),
                    format!(
                        "α = {:.1}°, z = {:.1} mm",
                        deg(spec.alpha.start),
                        spec.z.start * 1e3
                    ),
                ),
            };
            let series = |f: &dyn Fn(&SweepRecord) -> [Option<f64>; 3]| -> Vec<Series> {
                (0..3)
                    .map(|i| Series {
                        colour: LEG_COLOURS[i],
                        dashed: i == 2,
                        points: rows
                            .iter()
                            .filter_map(|r| f(r)[i].map(|v| (x_of(r), v)))
                            .collect(),
                    })
                    .collect()
            };
            let what = match spec.kind {
                PlotKind::IciZ => "against z",
                PlotKind::IciAlpha => "against α",
                _ => "against β",
            };
            Ok(Figure::Lines {
                title: format!("Inertia coupling {what} ({fixed}) — {}", spec.subtitle),
                panels: vec![
                    LinePanel {
                        title: "inertia coupling index".into(),
                        x_label: x_label.into(),
                        y_label: "ICI".into(),
                        series: series(&|r| [r.ici1, r.ici2, r.ici3]),
                        zero_line: false,
                    },
                    LinePanel {
                        title: "diagonal dominance (must stay above 0)".into(),
                        x_label: x_label.into(),
                        y_label: "M_i (kg)".into(),
                        series: series(&|r| [r.m1, r.m2, r.m3]),
                        zero_line: true,
                    },
                ],
            })
        }
        _ => {
            let x: Vec<f64> = spec.alpha.values().into_iter().map(deg).collect();
            let y: Vec<f64> = spec.beta.values().into_iter().map(deg).collect();
            // Maps are drawn at one z: the first of the axis (with vertical rails they do not depend
            // on z; with inclined ones that z is the map's, and the title says it).
            let nz = spec.z.count.max(1);
            let at_z: Vec<&SweepRecord> = rows.iter().step_by(nz).collect();
            let threshold = spec.singular_threshold_m2;
            let near_singular = |r: &SweepRecord| r.det_j.is_some_and(|d| d.abs() < threshold);
            let outline: Vec<bool> = at_z.iter().map(|r| near_singular(r)).collect();
            let det_positive: Vec<Option<bool>> =
                at_z.iter().map(|r| r.det_j.map(|d| d > 0.0)).collect();
            let map = |title: String,
                       label: &str,
                       f: &dyn Fn(&SweepRecord) -> Option<f64>,
                       zero| MapPanel {
                title,
                colorbar_label: label.into(),
                x: x.clone(),
                y: y.clone(),
                values: at_z.iter().map(|r| f(r)).collect(),
                det_positive: det_positive.clone(),
                outline: outline.clone(),
                zero_contour: zero,
                fixed_range: None,
                not_dominant: Vec::new(),
                marks: Vec::new(),
                classes: Vec::new(),
                legend: Vec::new(),
                // Every map but the limit map (its own classes) and the clearance map (the
                // clearance is its value wherever the legs reach).
                limited: if matches!(spec.kind, PlotKind::LimitMap | PlotKind::ClearanceMap) {
                    Vec::new()
                } else {
                    at_z.iter().map(|r| limited_colour(r)).collect()
                },
            };
            // The limits' colours some cell has, named in the note.
            let limited_note =
                limited_note(&at_z.iter().map(|r| limited_colour(r)).collect::<Vec<_>>());
            let ici_map = |panel: MapPanel| {
                let colormap = prsviz_render::IciColormap::default();
                MapPanel {
                    fixed_range: Some((colormap.min, colormap.max)),
                    not_dominant: at_z
                        .iter()
                        .map(|r| {
                            [r.m1, r.m2, r.m3]
                                .iter()
                                .any(|m| m.is_some_and(|m| m <= 0.0))
                        })
                        .collect(),
                    ..panel
                }
            };
            let maps = match spec.kind {
                PlotKind::LimitMap => vec![limit_map(
                    map(
                        "the limit that binds".into(),
                        "limited by",
                        &|_| None,
                        false,
                    ),
                    &at_z,
                )],
                PlotKind::ClearanceMap => {
                    // The contour is drawn at zero: the map is of the margin over the
                    // clearance allowed, so that the contour is where parts come too close.
                    let allowed_mm = 1e3 * spec.clearance_allowed_m;
                    vec![map(
                        format!(
                            "smallest clearance between parts, less the {} mm allowed",
                            prsviz_core::human::Num(allowed_mm)
                        ),
                        "margin (mm)",
                        &|r| {
                            r.limits
                                .and_then(|l| l.clearance_m)
                                .map(|c| 1e3 * c - allowed_mm)
                        },
                        true,
                    )]
                }
                PlotKind::IciMap => vec![ici_map(match spec.leg {
                    Some(i) => map(
                        format!("ICI of leg {}", i + 1),
                        "ICI",
                        &|r| [r.ici1, r.ici2, r.ici3][i],
                        false,
                    ),
                    None => map(
                        "largest ICI of the three legs".into(),
                        "max ICI",
                        &|r| Some(r.ici1?.max(r.ici2?).max(r.ici3?)),
                        false,
                    ),
                })],
                PlotKind::DetjMap => vec![map(
                    "det J".into(),
                    "det J (mm²)",
                    &|r| r.det_j.map(|d| d * 1e6),
                    true,
                )],
                PlotKind::DominanceMap => vec![map(
                    "smallest diagonal dominance min M_i (zero contour white)".into(),
                    "min M_i (kg)",
                    &|r| Some(r.m1?.min(r.m2?).min(r.m3?)),
                    true,
                )],
                _ => vec![
                    map(
                        "x".into(),
                        "x (mm)",
                        &|r| r.x.map(|v| v * 1e3).filter(|_| r.reachable),
                        false,
                    ),
                    map(
                        "y".into(),
                        "y (mm)",
                        &|r| r.y.map(|v| v * 1e3).filter(|_| r.reachable),
                        false,
                    ),
                    map(
                        "γ".into(),
                        "γ (°)",
                        &|r| r.gamma.map(deg).filter(|_| r.reachable),
                        false,
                    ),
                ],
            };
            Ok(Figure::Maps {
                title: format!(
                    "{} over (α, β) at z = {:.1} mm — {}",
                    match spec.kind {
                        PlotKind::IciMap => "Inertia coupling",
                        PlotKind::DetjMap => "det J",
                        PlotKind::DominanceMap => "Diagonal dominance",
                        PlotKind::LimitMap => "A built machine's limits",
                        PlotKind::ClearanceMap => "Clearance",
                        _ => "Parasitic motion",
                    },
                    spec.z.start * 1e3,
                    spec.subtitle
                ),
                maps,
                note: if spec.kind == PlotKind::LimitMap {
                    if rows.first().is_some_and(|r| r.limits.is_some()) {
                        "each cell: the limit that binds (joints, then parts, then drives; the \
                         largest excess) · grey: a leg cannot reach · red: J near-singular"
                            .into()
                    } else {
                        "this mechanism's file sets no joint, part or drive limits: every pose the legs \
                         reach on home's side of det J = 0 is free · grey: a leg cannot reach · \
                         red: J singular or near-singular"
                            .into()
                    }
                } else if spec.kind == PlotKind::ClearanceMap {
                    "the smallest gap between parts not joined, less the clearance allowed \
                     (white: zero; below it too close) · grey: a leg cannot reach · red: J \
                     near-singular"
                        .into()
                } else if spec.kind == PlotKind::IciMap {
                    if limited_note.is_empty() {
                        "grey: a leg cannot reach · lavender: M_i ≤ 0 (ICI not meaningful) · red: J \
                         singular (det J = 0) or near-singular · the 3D view's colour scale"
                            .into()
                    } else {
                        // Shorter, to leave room for the limits' colours.
                        format!(
                            "grey: a leg cannot reach · lavender: M_i ≤ 0 · red: J near-singular \
                             · the 3D view's colour scale{limited_note}"
                        )
                    }
                } else if limited_note.is_empty() {
                    "grey: a leg cannot reach · red: J singular (det J = 0) or near-singular · \
                       values beyond the colour bar saturate"
                        .into()
                } else {
                    format!(
                        "grey: a leg cannot reach · red: J near-singular · values beyond the \
                         colour bar saturate{limited_note}"
                    )
                },
            })
        }
    }
}

/// The crosstalk figure: the stepped slider against its set-point above, the disturbance of the
/// other two below, with the coupling at the pose in the titles.
pub fn crosstalk_figure(c: &super::crosstalk::Crosstalk, subtitle: &str) -> Figure {
    let i = c.step.leg;
    let others: Vec<usize> = (0..3).filter(|&j| j != i).collect();
    let t: Vec<f64> = c.samples.iter().map(|s| s.t_secs).collect();
    let moved = |j: usize, scale: f64| -> Vec<(f64, f64)> {
        t.iter()
            .zip(&c.samples)
            .map(|(&t, s)| (t, (s.heights_m[j] - c.held_heights_m[j]) * scale))
            .collect()
    };
    let set_point: Vec<(f64, f64)> = t
        .iter()
        .zip(&c.samples)
        .map(|(&t, s)| (t, (s.reference_heights_m[i] - c.held_heights_m[i]) * 1e3))
        .collect();
    let pose = &c.pose;
    let ici = c.analysis.coupling.ici;
    let peaks: Vec<String> = others
        .iter()
        .map(|&j| {
            format!(
                "leg {}: {:.1} µm ({:.1} %)",
                j + 1,
                c.peak_disturbance_m[j] * 1e6,
                100.0 * c.peak_disturbance_m[j] / c.step.delta_m.abs()
            )
        })
        .collect();
    Figure::Lines {
        title: format!(
            "Crosstalk: {} mm step on slider {} at α = {:.1}°, β = {:.1}°, z = {:.1} mm, {subtitle}",
            prsviz_core::human::Num(c.step.delta_m * 1e3),
            i + 1,
            pose.alpha_rad.to_degrees(),
            pose.beta_rad.to_degrees(),
            pose.z_m * 1e3
        ),
        panels: vec![
            LinePanel {
                title: format!(
                    "slider {} (stepped), PD K_p = {} N/m, K_d = {} N·s/m: set-point (grey) \
                     and travel",
                    i + 1,
                    prsviz_core::human::Num(c.gains.kp_n_per_m[i]),
                    prsviz_core::human::Num(c.gains.kd_ns_per_m[i])
                ),
                x_label: "t (s)".into(),
                y_label: "Δh (mm)".into(),
                series: vec![
                    Series {
                        colour: RGBColor(0x99, 0x99, 0x99),
                        points: set_point,
                        dashed: true,
                    },
                    Series {
                        colour: LEG_COLOURS[i],
                        points: moved(i, 1e3),
                        dashed: false,
                    },
                ],
                zero_line: false,
            },
            LinePanel {
                title: format!(
                    "the other sliders, held: ICI here {:.3} / {:.3} / {:.3}; peak {}",
                    ici[0],
                    ici[1],
                    ici[2],
                    peaks.join(", ")
                ),
                x_label: "t (s)".into(),
                y_label: "Δh (µm)".into(),
                series: others
                    .iter()
                    .map(|&j| Series {
                        colour: LEG_COLOURS[j],
                        points: moved(j, 1e6),
                        dashed: j == 2,
                    })
                    .collect(),
                zero_line: true,
            },
        ],
    }
}

/// A map's axes in degrees and its cells' det J marks: the sign (the singular curve between)
/// and the near-singular outline, from each cell's det J (`None` where unreachable).
struct MapGrid {
    x: Vec<f64>,
    y: Vec<f64>,
    det_positive: Vec<Option<bool>>,
    outline: Vec<bool>,
}

impl MapGrid {
    fn of(spec: &PlotSpec, det_j: impl Iterator<Item = Option<f64>> + Clone) -> Self {
        let deg = f64::to_degrees;
        let threshold = spec.singular_threshold_m2;
        Self {
            x: spec.alpha.values().into_iter().map(deg).collect(),
            y: spec.beta.values().into_iter().map(deg).collect(),
            det_positive: det_j.clone().map(|d| d.map(|d| d > 0.0)).collect(),
            outline: det_j
                .map(|d| d.is_some_and(|d| d.abs() < threshold))
                .collect(),
        }
    }
}

/// Encodes 8-bit RGB pixels as PNG into `out`.
pub fn write_png(out: &mut dyn std::io::Write, rgb: &[u8], width: u32, height: u32) -> Result<()> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(out).write_image(
        rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(())
}

/// The natural-frequency maps: one per mode, over (α, β).
///
/// `limited`: each row's binding limit's colour ([`limited_at_poses`]; empty: none), drawn over
/// the frequencies as the other maps draw it.
pub fn frequency_figure(
    spec: &PlotSpec,
    rows: &[super::FrequencyRecord],
    stiffness: [f64; 3],
    limited: &[Option<RGBColor>],
) -> Figure {
    let MapGrid {
        x,
        y,
        det_positive,
        outline,
    } = MapGrid::of(spec, rows.iter().map(|r| r.det_j));
    let maps = (0..3)
        .map(|k| MapPanel {
            title: format!("mode {} (f{})", k + 1, k + 1),
            colorbar_label: format!("f{} (Hz)", k + 1),
            x: x.clone(),
            y: y.clone(),
            values: rows
                .iter()
                .map(|r| [r.f1_hz, r.f2_hz, r.f3_hz][k])
                .collect(),
            det_positive: det_positive.clone(),
            outline: outline.clone(),
            zero_contour: false,
            fixed_range: None,
            not_dominant: Vec::new(),
            marks: Vec::new(),
            classes: Vec::new(),
            legend: Vec::new(),
            limited: limited.to_vec(),
        })
        .collect();
    let k = format!("k = {} N/m", prsviz_core::human::per_leg(&stiffness, " / "));
    Figure::Maps {
        title: format!(
            "Natural frequencies, det(K − ω² M_g) = 0, {k}, over (α, β) at z = {:.1} mm — {}",
            spec.z.start * 1e3,
            spec.subtitle
        ),
        maps,
        note: format!(
            "grey: a leg cannot reach or J is singular · red: J singular (det J = 0) or \
             near-singular · each map its own colour scale{}",
            limited_note(limited)
        ),
    }
}

/// `crosstalk-map`: the largest off-diagonal X of the linearised loop over (α, β), the
/// simulated value at the marked cells, and the largest ICI beside it on the ICI maps' scale.
///
/// `limited`: each cell's binding limit's colour ([`limited_at_poses`]; empty: none), drawn
/// over both maps as the other maps draw it.
pub fn crosstalk_map_figure(
    spec: &PlotSpec,
    cells: &[prsviz_core::crosstalk::map::MapCell],
    simulated: &[(usize, f64)],
    gains: &prsviz_core::simulate::PdGains,
    limited: &[Option<RGBColor>],
) -> Figure {
    let deg = f64::to_degrees;
    let MapGrid {
        x,
        y,
        det_positive,
        outline,
    } = MapGrid::of(spec, cells.iter().map(|c| c.det_j));
    let marks = simulated
        .iter()
        .map(|&(k, v)| {
            let p = cells[k].pose;
            (
                deg(p.alpha_rad),
                deg(p.beta_rad),
                format!("sim. {:.1}", v * 1e6),
            )
        })
        .collect();
    let colormap = prsviz_render::IciColormap::default();
    let panel = |title: &str, label: &str, values: Vec<Option<f64>>| MapPanel {
        title: title.into(),
        colorbar_label: label.into(),
        x: x.clone(),
        y: y.clone(),
        values,
        det_positive: det_positive.clone(),
        outline: outline.clone(),
        zero_contour: false,
        fixed_range: None,
        not_dominant: Vec::new(),
        marks: Vec::new(),
        classes: Vec::new(),
        legend: Vec::new(),
        limited: limited.to_vec(),
    };
    // The scale ends at the 95th percentile: by the singular curve X runs up without bound
    // (M_g diverges), which would wash the rest of the map out; beyond it the colour saturates.
    // Of the cells the machine may reach (a limited cell shows its limit).
    let free = |k: usize| limited.get(k).copied().flatten().is_none();
    let top = prsviz_core::map::percentile(
        cells
            .iter()
            .enumerate()
            .filter(|(k, _)| free(*k))
            .filter_map(|(_, c)| c.largest_m()),
        0.95,
    )
    .map_or(1.0, |x| x * 1e6);
    let crosstalk = MapPanel {
        marks,
        fixed_range: Some((0.0, top)),
        ..panel(
            "largest crosstalk X_ij (i ≠ j), linearised",
            "X (µm)",
            cells
                .iter()
                .map(|c| c.largest_m().map(|v| v * 1e6))
                .collect(),
        )
    };
    let ici = MapPanel {
        fixed_range: Some((colormap.min, colormap.max)),
        ..panel(
            "largest ICI of the three legs",
            "max ICI",
            cells.iter().map(|c| c.ici_max).collect(),
        )
    };
    let per_leg = |k: &[f64; 3]| prsviz_core::human::per_leg(k, "/");
    Figure::Maps {
        title: format!(
            "Crosstalk of a 1 mm set-point step, slider PD K_p = {} N/m, K_d = {} N·s/m, at z = {:.1} mm — {}",
            per_leg(&gains.kp_n_per_m),
            per_leg(&gains.kd_ns_per_m),
            spec.z.start * 1e3,
            spec.subtitle
        ),
        maps: vec![crosstalk, ici],
        note: format!(
            "marked: the simulated largest X at that cell (µm) · X's colours saturate above \
             its 95th percentile · grey: out of reach, beyond det J = 0, or a loop that does \
             not settle · red: J singular or near-singular{}",
            limited_note(limited)
        ),
    }
}

pub fn render_png(fig: &Figure, width: u32, height: u32) -> Result<Vec<u8>> {
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        draw(&root, fig)?;
        root.present().map_err(err)?;
    }
    Ok(buf)
}

pub fn render_svg(fig: &Figure, width: u32, height: u32) -> Result<String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (width, height)).into_drawing_area();
        draw(&root, fig)?;
        root.present().map_err(err)?;
    }
    Ok(s)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let s = (h as f64 / 720.0).min(w as f64 / 1080.0).max(0.5);
    let px = |v: f64| (v * s).round() as i32;
    let title = match fig {
        Figure::Lines { title, .. } | Figure::Maps { title, .. } => title,
    };
    let (top, body) = root.split_vertically(px(52.0) as u32);
    top.draw(&Text::new(
        title.clone(),
        (px(24.0), px(16.0)),
        (FONT, px(22.0) as f64).into_font().color(&INK),
    ))
    .map_err(err)?;
    if let Figure::Lines { .. } = fig {
        // One legend for every panel: the leg colours are the same throughout.
        let mut x = w as i32 - px(300.0);
        for (i, colour) in LEG_COLOURS.iter().enumerate() {
            let y = px(28.0);
            let style = colour.stroke_width(px(3.0).max(2) as u32);
            if i == 2 {
                for k in 0..2 {
                    let a = x + k * px(16.0);
                    top.draw(&PathElement::new([(a, y), (a + px(10.0), y)], style))
                        .map_err(err)?;
                }
            } else {
                top.draw(&PathElement::new([(x, y), (x + px(28.0), y)], style))
                    .map_err(err)?;
            }
            top.draw(&Text::new(
                format!("leg {}", i + 1),
                (x + px(36.0), y - px(9.0)),
                (FONT, px(16.0) as f64).into_font().color(&INK),
            ))
            .map_err(err)?;
            x += px(96.0);
        }
    }
    match fig {
        Figure::Lines { panels, .. } => {
            let areas = body.split_evenly((panels.len(), 1));
            for (panel, area) in panels.iter().zip(areas.iter()) {
                line_panel(area, panel, s)?;
            }
        }
        Figure::Maps { maps, note, .. } => {
            let (body, foot) = body.split_vertically(body.dim_in_pixel().1 - px(34.0) as u32);
            foot.draw(&Text::new(
                note.clone(),
                (px(24.0), px(6.0)),
                (FONT, px(15.0) as f64).into_font().color(&INK),
            ))
            .map_err(err)?;
            let areas = body.split_evenly((1, maps.len()));
            for (map, area) in maps.iter().zip(areas.iter()) {
                map_panel(area, map, s)?;
            }
        }
    }
    Ok(())
}

fn line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
    s: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let px = |v: f64| (v * s).round() as i32;
    let (x0, x1) = range(
        p.series.iter().flat_map(|se| se.points.iter().map(|q| q.0)),
        0.0,
    );
    let (mut y0, mut y1) = range(
        p.series.iter().flat_map(|se| se.points.iter().map(|q| q.1)),
        0.06,
    );
    if p.zero_line {
        y0 = y0.min(0.0);
        y1 = y1.max(0.0);
    }
    let xd = decimals(x1 - x0);
    let yd = decimals(y1 - y0);
    // Tiny values (the swapped preset's ICI near home) read better in scientific notation.
    let y_scientific = y0.abs().max(y1.abs()) < 1e-3;
    let mut chart = ChartBuilder::on(area)
        .margin(px(14.0))
        .margin_left(px(24.0))
        .caption(&p.title, (FONT, px(17.0) as f64).into_font().color(&INK))
        .x_label_area_size(px(46.0))
        .y_label_area_size(px(84.0))
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(GRID)
        .axis_style(INK.mix(0.6))
        .x_labels(8)
        .y_labels(6)
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&|v| format!("{v:.xd$}"))
        .y_label_formatter(&|v| {
            if y_scientific {
                format!("{v:.3e}")
            } else {
                format!("{v:.yd$}")
            }
        })
        .label_style((FONT, px(14.0) as f64).into_font().color(&INK))
        .axis_desc_style((FONT, px(15.0) as f64).into_font().color(&INK))
        .draw()
        .map_err(err)?;
    if p.zero_line {
        chart
            .draw_series(LineSeries::new(
                [(x0, 0.0), (x1, 0.0)],
                INK.mix(0.5).stroke_width(1),
            ))
            .map_err(err)?;
    }
    // Leg 3 is dashed, so where legs 2 and 3 coincide (by symmetry) both show.
    let width = px(2.2).max(1) as u32;
    for se in &p.series {
        let style = se.colour.stroke_width(width);
        if se.dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    se.points.iter().copied(),
                    px(9.0),
                    px(6.0),
                    style,
                ))
                .map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(se.points.iter().copied(), style))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// The colour range of a map: the 2nd to 98th percentile of its values, so a few extreme cells
/// near a singularity do not wash the rest out (values beyond saturate).
///
/// With `centre_zero` the range is symmetric about zero, its half-width twice the 75th
/// percentile of |value| (near a singularity M_i runs to ±10 kg against a typical 0.02), so the
/// sign and the ordinary values both read.
fn map_range(values: &[Option<f64>], centre_zero: bool) -> (f64, f64) {
    let mut v: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    if centre_zero {
        let mut mags: Vec<f64> = v.iter().map(|x| x.abs()).collect();
        mags.sort_by(f64::total_cmp);
        let m = 2.0 * mags[((mags.len() - 1) as f64 * 0.75).round() as usize].max(1e-12);
        return (-m, m);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    let (lo, hi) = (at(0.02), at(0.98));
    if hi - lo <= 1e-15 * hi.abs().max(1e-15) {
        return (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9));
    }
    (lo, hi)
}

fn viridis(u: f64) -> RGBColor {
    let c = colorous::VIRIDIS.eval_continuous(u.clamp(0.0, 1.0));
    RGBColor(c.r, c.g, c.b)
}

fn map_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, m: &MapPanel, s: f64) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let px = |v: f64| (v * s).round() as i32;
    // Square cells: the map takes a square (plus its label areas), the colour bar sits beside it
    // with its labels on its right.
    let (aw, ah) = area.dim_in_pixel();
    let bar_w = px(112.0) as u32;
    let map_w = (ah + px(40.0) as u32).min(aw.saturating_sub(bar_w));
    // Where the width is what limits (several maps side by side), shorten the height to match:
    // the x labels and caption take about 20 px more than the y labels.
    let map_h = ah.min(map_w + px(20.0) as u32);
    let (_, area) = area.split_vertically((ah - map_h) / 2);
    let (area, _) = area.split_vertically(map_h);
    let margin = (aw.saturating_sub(map_w + bar_w)) / 2;
    let (_, rest) = area.split_horizontally(margin);
    let (map_area, rest) = rest.split_horizontally(map_w);
    let (bar_area, _) = rest.split_horizontally(bar_w);
    let nx = m.x.len();
    let ny = m.y.len();
    let half = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[1] - v[0])
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(&m.x), half(&m.y));
    let xr = m.x[0] - hx..m.x[nx - 1] + hx;
    let yr = m.y[0] - hy..m.y[ny - 1] + hy;
    let mut chart = ChartBuilder::on(&map_area)
        .margin(px(14.0))
        .caption(&m.title, (FONT, px(17.0) as f64).into_font().color(&INK))
        .x_label_area_size(px(46.0))
        .y_label_area_size(px(56.0))
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(INK.mix(0.6))
        .x_labels(7)
        .y_labels(7)
        .x_desc("α (°)")
        .y_desc("β (°)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, px(14.0) as f64).into_font().color(&INK))
        .axis_desc_style((FONT, px(15.0) as f64).into_font().color(&INK))
        .draw()
        .map_err(err)?;
    // The colour scale spans what the machine may reach: a limited cell shows its limit.
    let (lo, hi) = m.fixed_range.unwrap_or_else(|| {
        let shown: Vec<Option<f64>> = m
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| v.filter(|_| m.limited.get(k).copied().flatten().is_none()))
            .collect();
        map_range(&shown, m.zero_contour)
    });
    let cell = |i: usize, j: usize| m.values[i * ny + j];
    let not_dominant =
        |i: usize, j: usize| m.not_dominant.get(i * ny + j).copied().unwrap_or(false);
    chart
        .draw_series(
            (0..nx)
                .flat_map(|i| (0..ny).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let limited = m.limited.get(i * ny + j).copied().flatten();
                    let colour = match cell(i, j) {
                        _ if !m.classes.is_empty() => m.classes[i * ny + j],
                        _ if limited.is_some() => limited.unwrap_or(MASK),
                        Some(_) if not_dominant(i, j) => NOT_DOMINANT,
                        Some(v) if v.is_finite() => viridis(((v - lo) / (hi - lo)).clamp(0.0, 1.0)),
                        _ => MASK,
                    };
                    Rectangle::new(
                        [(m.x[i] - hx, m.y[j] - hy), (m.x[i] + hx, m.y[j] + hy)],
                        colour.filled(),
                    )
                }),
        )
        .map_err(err)?;
    // Boundaries: between two cells whose flags differ (a cell without one, `None`, has no
    // boundary: a zero contour is not drawn along the edge of the reachable region), a segment
    // on their shared edge.
    let mut edges =
        |flag: &dyn Fn(usize, usize) -> Option<bool>, style: ShapeStyle| -> Result<()> {
            let differ = |a: Option<bool>, b: Option<bool>| a.zip(b).is_some_and(|(a, b)| a != b);
            let mut segs = Vec::new();
            for i in 0..nx {
                for j in 0..ny {
                    if i + 1 < nx && differ(flag(i, j), flag(i + 1, j)) {
                        let x = m.x[i] + hx;
                        segs.push([(x, m.y[j] - hy), (x, m.y[j] + hy)]);
                    }
                    if j + 1 < ny && differ(flag(i, j), flag(i, j + 1)) {
                        let y = m.y[j] + hy;
                        segs.push([(m.x[i] - hx, y), (m.x[i] + hx, y)]);
                    }
                }
            }
            chart
                .draw_series(
                    segs.into_iter()
                        .map(|p| PathElement::new(p.to_vec(), style)),
                )
                .map_err(err)?;
            Ok(())
        };
    if m.zero_contour {
        edges(
            &|i, j| cell(i, j).filter(|v| v.is_finite()).map(|v| v > 0.0),
            WHITE.stroke_width(px(2.0).max(1) as u32),
        )?;
    }
    let red = OUTLINE.stroke_width(px(2.0).max(1) as u32);
    edges(&|i, j| Some(m.outline[i * ny + j]), red)?;
    // det J changes sign across the singular curve; only between two reachable cells.
    let sign = |i: usize, j: usize| m.det_positive[i * ny + j];
    let mut segs = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            if i + 1 < nx
                && let (Some(a), Some(b)) = (sign(i, j), sign(i + 1, j))
                && a != b
            {
                let x = m.x[i] + hx;
                segs.push(vec![(x, m.y[j] - hy), (x, m.y[j] + hy)]);
            }
            if j + 1 < ny
                && let (Some(a), Some(b)) = (sign(i, j), sign(i, j + 1))
                && a != b
            {
                let y = m.y[j] + hy;
                segs.push(vec![(m.x[i] - hx, y), (m.x[i] + hx, y)]);
            }
        }
    }
    chart
        .draw_series(segs.into_iter().map(|p| PathElement::new(p, red)))
        .map_err(err)?;
    // The marked points: a ringed dot, its label on a pale box beside it (pixel offsets from
    // the point, which is in data coordinates).
    let font = (FONT, px(13.0) as f64).into_font().color(&INK);
    for (a, b, label) in &m.marks {
        let (tw, th) = map_area.estimate_text_size(label, &font).map_err(err)?;
        let (tw, th) = (tw as i32, th as i32);
        let (dx, dy) = (px(8.0), -px(8.0) - th);
        let mark = EmptyElement::at((*a, *b))
            + Circle::new((0, 0), px(5.0), WHITE.filled())
            + Circle::new((0, 0), px(5.0), INK.stroke_width(px(1.5).max(1) as u32))
            + Rectangle::new(
                [
                    (dx - px(2.0), dy - px(1.0)),
                    (dx + tw + px(2.0), dy + th + px(1.0)),
                ],
                WHITE.mix(0.85).filled(),
            )
            + Text::new(label.clone(), (dx, dy), font.clone());
        chart.draw_series(std::iter::once(mark)).map_err(err)?;
    }
    // A categorical map's legend instead of the colour bar: a swatch and a name a line.
    if !m.legend.is_empty() {
        bar_area
            .draw(&Text::new(
                m.colorbar_label.clone(),
                (px(8.0), px(44.0)),
                (FONT, px(14.0) as f64).into_font().color(&INK),
            ))
            .map_err(err)?;
        let font = (FONT, px(13.0) as f64).into_font().color(&INK);
        for (k, (colour, name)) in m.legend.iter().enumerate() {
            let y = px(66.0) + k as i32 * px(19.0);
            bar_area
                .draw(&Rectangle::new(
                    [(px(8.0), y), (px(22.0), y + px(13.0))],
                    colour.filled(),
                ))
                .map_err(err)?;
            bar_area
                .draw(&Rectangle::new(
                    [(px(8.0), y), (px(22.0), y + px(13.0))],
                    INK.mix(0.4).stroke_width(1),
                ))
                .map_err(err)?;
            bar_area
                .draw(&Text::new(name.clone(), (px(27.0), y), font.clone()))
                .map_err(err)?;
        }
        return Ok(());
    }
    // The colour bar.
    let d = decimals(hi - lo);
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(px(44.0))
        .margin_bottom(px(60.0))
        .margin_left(px(8.0))
        .margin_right(px(4.0))
        .right_y_label_area_size(px(72.0))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    // Its label above it, clear of the top value's label (a chart caption would touch it).
    bar_area
        .draw(&Text::new(
            m.colorbar_label.clone(),
            (px(8.0), px(14.0)),
            (FONT, px(14.0) as f64).into_font().color(&INK),
        ))
        .map_err(err)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| format!("{v:.d$}"))
        .label_style((FONT, px(13.0) as f64).into_font().color(&INK))
        .axis_style(INK.mix(0.6))
        .draw()
        .map_err(err)?;
    let steps = 120;
    bar.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(err)?;
    Ok(())
}

/// At most `buckets` pairs of points: each bucket's lowest and highest, in time order, so that
/// noise and peaks survive the thinning of a long run.
fn envelope(points: Vec<(f64, f64)>, buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points;
    }
    let size = points.len().div_ceil(buckets);
    points
        .chunks(size)
        .flat_map(|c| {
            let lo = c.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
            let hi = c.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
            let mut pair: Vec<(f64, f64)> = lo.into_iter().chain(hi).collect();
            pair.sort_by(|a, b| a.0.total_cmp(&b.0));
            pair
        })
        .collect()
}

/// A replayed run: the tracking error where it has commanded travels (else the travels), the
/// measured forces beside the model's, the residual, and the ICI along it.
pub fn replay_figure(replay: &prsviz_core::measured::replay::Replay, subtitle: &str) -> Figure {
    let rows = &replay.rows;
    let buckets = 1500;
    let legs = |f: &dyn Fn(&prsviz_core::measured::replay::ReplayRow) -> Option<[f64; 3]>,
                dashed: bool|
     -> Vec<Series> {
        (0..3)
            .map(|i| Series {
                colour: LEG_COLOURS[i],
                dashed: dashed || i == 2,
                points: envelope(
                    rows.iter()
                        .filter_map(|r| f(r).map(|v| (r.motion.t, v[i])))
                        .collect(),
                    buckets,
                ),
            })
            .collect()
    };
    let panel = |title: String, y_label: &str, series| LinePanel {
        title,
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        series,
        zero_line: false,
    };
    let first = rows.first();
    let has_forces = first.is_some_and(|r| r.measured_forces_n.is_some());
    let has_commanded = first.is_some_and(|r| r.commanded_m.is_some());
    let mut panels = Vec::new();
    if has_commanded {
        panels.push(panel(
            "tracking error h − h_ref (measured travel against the commanded)".into(),
            "h − h_ref (µm)",
            legs(
                &|r| {
                    let c = r.commanded_m?;
                    let h = r.measured_heights_m;
                    Some([(h.x - c.x) * 1e6, (h.y - c.y) * 1e6, (h.z - c.z) * 1e6])
                },
                false,
            ),
        ));
    } else {
        let h0 = first.map(|r| r.measured_heights_m).unwrap_or_default();
        panels.push(panel(
            "measured travel from the first sample".into(),
            "h − h(0) (mm)",
            legs(
                &|r| {
                    let h = r.measured_heights_m - h0;
                    Some([h.x * 1e3, h.y * 1e3, h.z * 1e3])
                },
                false,
            ),
        ));
    }
    let model = |r: &prsviz_core::measured::replay::ReplayRow| {
        Some([r.motion.tau1, r.motion.tau2, r.motion.tau3])
    };
    if has_forces {
        let mut series = legs(&|r| r.measured_forces_n.map(|f| [f.x, f.y, f.z]), false);
        // The model's forces in grey over them, so both read.
        for s in legs(&model, true) {
            series.push(Series {
                colour: RGBColor(0x30, 0x30, 0x30),
                ..s
            });
        }
        panels.push(panel(
            "forces: measured (leg colours) and the model's for the measured motion (dark, dashed)"
                .into(),
            "τ (N)",
            series,
        ));
        let rms = replay.residual_rms_n().unwrap_or_default();
        panels.push(LinePanel {
            zero_line: true,
            ..panel(
                format!(
                    "residual τ_measured − τ_model: RMS {:.3}, {:.3}, {:.3} mN",
                    rms.x * 1e3,
                    rms.y * 1e3,
                    rms.z * 1e3
                ),
                "residual (mN)",
                legs(
                    &|r| r.residual_n().map(|e| [e.x * 1e3, e.y * 1e3, e.z * 1e3]),
                    false,
                ),
            )
        });
    } else {
        panels.push(panel(
            "the model's forces for the measured motion".into(),
            "τ (N)",
            legs(&model, false),
        ));
    }
    panels.push(panel(
        "inertia coupling index along the run".into(),
        "ICI",
        legs(
            &|r| Some([r.motion.ici1, r.motion.ici2, r.motion.ici3]),
            false,
        ),
    ));
    if let Some(p) = panels.first_mut() {
        p.title = format!(
            "{} ({} samples; rates by a {:.1} ms smoothing window)",
            p.title,
            rows.len(),
            replay.window_secs * 1e3
        );
    }
    Figure::Lines {
        title: format!("Measured run replayed on the model — {subtitle}"),
        panels,
    }
}
