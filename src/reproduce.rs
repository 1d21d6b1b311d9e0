//! `prsviz reproduce`: every figure of the paper (Figs. 2, 4, 5, 6, 7) made with the corrected
//! model for both presets, the workspace maps, and REPORT.md setting the paper's stated numbers
//! beside ours.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use prsviz_core::model::{AnalysisOptions, Mechanism};
use prsviz_core::output::write_atomically;
use prsviz_core::sweep::{Axis, SweepRecord};
use prsviz_core::trajectory;
use prsviz_plot::{self as plot, PlotKind, PlotSpec, default_axes};

/// Ranges over a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranges {
    pub ici: (f64, f64),
    pub m: (f64, f64),
    pub det_j: (f64, f64),
    /// Where the smallest ICI lies on the swept coordinate.
    pub ici_min_at: f64,
}

fn ranges(rows: &[SweepRecord], coordinate: impl Fn(&SweepRecord) -> f64) -> Ranges {
    let mut r = Ranges {
        ici: (f64::INFINITY, f64::NEG_INFINITY),
        m: (f64::INFINITY, f64::NEG_INFINITY),
        det_j: (f64::INFINITY, f64::NEG_INFINITY),
        ici_min_at: f64::NAN,
    };
    for row in rows {
        for (ici, m) in [(row.ici1, row.m1), (row.ici2, row.m2), (row.ici3, row.m3)] {
            if let (Some(ici), Some(m)) = (ici, m) {
                if ici < r.ici.0 {
                    r.ici.0 = ici;
                    r.ici_min_at = coordinate(row);
                }
                r.ici.1 = r.ici.1.max(ici);
                r.m = (r.m.0.min(m), r.m.1.max(m));
            }
        }
        if let Some(d) = row.det_j {
            r.det_j = (r.det_j.0.min(d), r.det_j.1.max(d));
        }
    }
    r
}

/// The numbers of one preset.
struct Numbers {
    det_home: f64,
    over_z: Ranges,
    over_alpha: Ranges,
    over_beta: Ranges,
}

fn numbers(mech: &Mechanism) -> Numbers {
    let sweep_of = |kind| {
        let (a, b, z) = default_axes(kind, mech);
        plot::sweep_rows(mech, &a, &b, &z)
    };
    let z0 = mech.geometry.home_z_m;
    let home = plot::sweep_rows(
        mech,
        &Axis::single(0.0),
        &Axis::single(0.0),
        &Axis::single(z0),
    );
    Numbers {
        det_home: home.first().and_then(|r| r.det_j).unwrap_or(f64::NAN),
        over_z: ranges(&sweep_of(PlotKind::IciZ), |r| r.z - z0),
        over_alpha: ranges(&sweep_of(PlotKind::IciAlpha), |r| r.alpha),
        over_beta: ranges(&sweep_of(PlotKind::IciBeta), |r| r.beta),
    }
}

/// The paper's Fig. 5: the smallest ICI, at z = −7.2 mm from home, of about 1e-3.
const FIG5_MIN_AT_M: f64 = -0.0072;
const FIG5_MIN_ICI: f64 = 1e-3;
/// The search's home: every slider at this travel at α = β = 0, as the paper's home has h = 0.05.
const FIG5_HOME_TRAVEL_M: f64 = 0.05;

/// One inclination of the Fig. 5 search: the ICI over z ∈ z0 ± 24 mm at α = β = 0 (where the three
/// legs' ICI are equal).
#[derive(Clone, Debug, PartialEq)]
pub struct Fig5Case {
    pub preset: &'static str,
    pub theta_deg: f64,
    pub home_z_m: f64,
    /// Where the smallest ICI lies, from home, and its value.
    pub min_at_m: f64,
    pub min_ici: f64,
    /// The ICI at z0 − 24 mm and z0 + 24 mm.
    pub ends: (f64, f64),
    /// The minimum lies strictly inside the range and the ICI rises towards both ends.
    pub interior: bool,
    /// The ICI does not change over the range (to 1e-9 relative): it has no minimum anywhere.
    pub flat: bool,
}

impl Fig5Case {
    /// How far the curve is from the paper's: the minimum's place in units of the half-range
    /// (two for a flat curve, which has no minimum: farther than any end), plus its level in
    /// decades; a minimum at an end of the range counts a whole extra unit.
    pub fn distance(&self) -> f64 {
        let place = if self.flat {
            2.0
        } else {
            (self.min_at_m - FIG5_MIN_AT_M).abs() / 0.024
        };
        place + (self.min_ici / FIG5_MIN_ICI).log10().abs() + if self.interior { 0.0 } else { 1.0 }
    }

    /// The mechanism of this case: the preset with rails at θ, no rail ends, home at h = 0.05.
    pub fn mechanism(&self) -> Result<Mechanism> {
        let mut m = Mechanism::preset(self.preset)?;
        m.geometry.rail_inclination_deg = self.theta_deg;
        m.geometry.rail_min_m = None;
        m.geometry.rail_max_m = None;
        m.geometry.home_z_m = self.home_z_m;
        m.name = format!("{} with rails at {}°", self.preset, self.theta_deg);
        Ok(m.validated("the Fig. 5 search")?)
    }
}

/// The search over θ for a z-curve like the paper's Fig. 5, for both inertia readings: θ from 0°
/// to 180° in 0.5° steps, home at h = 0.05 m, 97 heights over z0 ± 24 mm. A θ where some height
/// of the range is unreachable, J near-singular or M_i ≤ 0 is left out (the paper's figure holds
/// over the whole range). Returns the cases kept, and how many inclinations were tried.
pub fn fig5_search() -> Result<(Vec<Fig5Case>, usize)> {
    let mut cases = Vec::new();
    let mut tried = 0;
    for preset in ["paper", "paper-swapped-inertia"] {
        let base = Mechanism::preset(preset)?;
        for k in 0..=360 {
            let theta_deg = 0.5 * k as f64;
            tried += 1;
            let mut m = base.clone();
            m.geometry.rail_inclination_deg = theta_deg;
            m.geometry.rail_min_m = None;
            m.geometry.rail_max_m = None;
            let Some(z0) = m.geometry.home_z_for_travel(FIG5_HOME_TRAVEL_M) else {
                continue;
            };
            m.geometry.home_z_m = z0;
            let rows = plot::sweep_rows(
                &m,
                &Axis::single(0.0),
                &Axis::single(0.0),
                &Axis {
                    start: z0 - 0.024,
                    stop: z0 + 0.024,
                    count: 97,
                },
            );
            if !rows.iter().all(|r| r.class(&m).is_usable()) {
                continue;
            }
            let ici: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| Some((r.z - z0, r.ici1?)))
                .collect();
            let (min_at_m, min_ici) = ici
                .iter()
                .copied()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((f64::NAN, f64::NAN));
            let ends = (ici[0].1, ici[ici.len() - 1].1);
            let max_ici = ici.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let flat = max_ici - min_ici <= 1e-9 * max_ici;
            let interior =
                !flat && min_at_m.abs() < 0.024 - 1e-9 && ends.0 > min_ici && ends.1 > min_ici;
            cases.push(Fig5Case {
                preset,
                theta_deg,
                home_z_m: z0,
                min_at_m,
                min_ici,
                ends,
                interior,
                flat,
            });
        }
    }
    Ok((cases, tried))
}

/// A report figure of `kind` for `mech`: the kind's default size and axes.
fn figure_spec(
    kind: PlotKind,
    mech: &Mechanism,
    trajectory: Option<trajectory::TrajectoryFile>,
    subtitle: String,
) -> PlotSpec {
    let (alpha, beta, z) = default_axes(kind, mech);
    let (width, height) = kind.default_size();
    PlotSpec {
        kind,
        width,
        height,
        samples: trajectory::DEFAULT_SAMPLES as usize,
        trajectory,
        alpha,
        beta,
        z,
        leg: None,
        subtitle,
        singular_threshold_m2: AnalysisOptions::default().singular_threshold_m2(mech),
        clearance_allowed_m: prsviz_core::model::shapes::Shapes::of(mech).clearance_m,
        crosstalk: None,
        stiffness: None,
    }
}

/// Writes the figures, their CSVs and REPORT.md into `dir`; returns how many files it wrote.
pub fn reproduce(dir: &Path, study: &StudySize) -> Result<usize> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let presets = ["paper", "paper-swapped-inertia"];
    let mut files = 0;
    let mut figures: Vec<(String, String)> = Vec::new();
    for preset in presets {
        let mech = Mechanism::preset(preset)?;
        let jobs: &[(PlotKind, Option<&str>, &str, &str)] = &[
            (
                PlotKind::Sliders,
                Some("paper-eq23"),
                "fig2-sliders",
                "Fig. 2: slider h, ḣ, ḧ along eq. 23",
            ),
            (
                PlotKind::Forces,
                Some("paper-eq29"),
                "fig4-forces",
                "Fig. 4: actuator forces along eq. 29",
            ),
            (
                PlotKind::IciZ,
                None,
                "fig5-ici-z",
                "Fig. 5: ICI and M_i against z (α = β = 0)",
            ),
            (
                PlotKind::IciAlpha,
                None,
                "fig6-ici-alpha",
                "Fig. 6: ICI and M_i against α (β = 0)",
            ),
            (
                PlotKind::IciBeta,
                None,
                "fig7-ici-beta",
                "Fig. 7: ICI and M_i against β (α = 0)",
            ),
            (PlotKind::IciMap, None, "map-ici", "Largest ICI over (α, β)"),
            (
                PlotKind::DominanceMap,
                None,
                "map-dominance",
                "min M_i over (α, β)",
            ),
            (PlotKind::DetjMap, None, "map-detj", "det J over (α, β)"),
            (
                PlotKind::Parasitic,
                None,
                "map-parasitic",
                "Parasitic x, y, γ over (α, β)",
            ),
        ];
        for &(kind, traj, stem, caption) in jobs {
            // Kinematic figures do not depend on the masses: once, with the first preset.
            let kinematic = matches!(
                kind,
                PlotKind::Sliders | PlotKind::DetjMap | PlotKind::Parasitic
            );
            if kinematic && preset != presets[0] {
                continue;
            }
            let trajectory = traj.map(trajectory::builtin).transpose()?.cloned();
            let spec = figure_spec(kind, &mech, trajectory, format!("mechanism `{preset}`"));
            let name = format!("{stem}-{preset}.png");
            plot::plot(&mech, &spec, &dir.join(&name))?;
            files += 2;
            figures.push((name, format!("{caption}, `{preset}`")));
        }
    }
    // Is Fig. 5 an inclined mechanism? The closest case of each reading, drawn.
    let (cases, tried) = fig5_search()?;
    let mut closest: Vec<(Fig5Case, String)> = Vec::new();
    for preset in presets {
        let Some(best) = cases
            .iter()
            .filter(|c| c.preset == preset)
            .min_by(|a, b| a.distance().total_cmp(&b.distance()))
        else {
            continue;
        };
        let mech = best.mechanism()?;
        let subtitle = format!("`{preset}`, rails at θ = {}°", best.theta_deg);
        let spec = figure_spec(PlotKind::IciZ, &mech, None, subtitle);
        let name = format!("fig5-search-closest-{preset}.png");
        plot::plot(&mech, &spec, &dir.join(&name))?;
        files += 2;
        closest.push((best.clone(), name));
    }
    let paper = numbers(&Mechanism::preset("paper")?);
    let swapped = numbers(&Mechanism::preset("paper-swapped-inertia")?);
    let (corrections, copied) = corrections_link(dir)?;
    let mut report = report(&paper, &swapped, &figures, &corrections);
    report += &fig5_section(&cases, tried, &closest);
    let (section, written) = optimum_section(dir)?;
    report += &section;
    files += written;
    let (section, written) = crosstalk_section(dir, &presets, study)?;
    report += &section;
    files += written;
    write_atomically(&dir.join("REPORT.md"), |out| {
        Ok(out.write_all(report.as_bytes())?)
    })?;
    Ok(files + 1 + usize::from(copied))
}

/// The corrections page, as the binary carries it.
pub const CORRECTIONS: &str = include_str!("../docs/corrections.md");

/// Where REPORT.md links for the corrections: `../corrections.md` when the report is written
/// into the repository's `docs/reproduction/` (the same page sits one folder up), otherwise a
/// copy written beside the report, so the link holds wherever the report goes. Returns the link
/// and whether a copy was written.
fn corrections_link(dir: &Path) -> Result<(String, bool)> {
    let above = dir.join("..").join("corrections.md");
    if std::fs::read_to_string(&above).is_ok_and(|text| text == CORRECTIONS) {
        return Ok(("../corrections.md".into(), false));
    }
    write_atomically(&dir.join("corrections.md"), |out| {
        Ok(out.write_all(CORRECTIONS.as_bytes())?)
    })?;
    Ok(("corrections.md".into(), true))
}

fn number(v: f64, digits: usize) -> String {
    if v != 0.0 && v.abs() < 10f64.powi(-(digits as i32) + 1) {
        format!("{v:.2e}")
    } else {
        format!("{v:.digits$}")
    }
}

fn range_text(r: (f64, f64), digits: usize) -> String {
    format!("{} … {}", number(r.0, digits), number(r.1, digits))
}

/// Whether [lo, hi] lies inside the paper's band.
fn inside(r: (f64, f64), band: (f64, f64)) -> &'static str {
    if r.0 >= band.0 && r.1 <= band.1 {
        "inside the paper's band"
    } else {
        "not inside the paper's band"
    }
}

fn report(p: &Numbers, s: &Numbers, figures: &[(String, String)], corrections: &str) -> String {
    let mut o = String::new();
    let deg = f64::to_degrees;
    let _ = writeln!(
        o,
        "# Reproducing Ni & Tian (2021) with the corrected model\n\n\
         Made by `prsviz reproduce`; every number and figure below comes from the model in this \
         repository, for the two presets: `paper` (Table 1 as printed) and `paper-swapped-inertia` \
         (platform tilt inertia = I_zz = m_p r²/2). The corrections behind the differences are \
         in [corrections.md]({corrections}).\n"
    );
    let _ = writeln!(o, "## The paper's numbers beside ours\n");
    let _ = writeln!(
        o,
        "| quantity | paper | `paper` | `paper-swapped-inertia` | why they differ |"
    );
    let _ = writeln!(o, "| --- | --- | --- | --- | --- |");
    let _ = writeln!(
        o,
        "| \\|J\\| at home | 0.00324 | {:.7} | {:.7} | reproduced: (3√3/2) r² = 0.0032485; kinematics only, the same for both |",
        p.det_home, s.det_home
    );
    let _ = writeln!(
        o,
        "| M_i over z ∈ ±24 mm (α = β = 0) | 0.025 < M_i < 0.033 | {} | {} | with Table 1 as printed M_i ≈ 0.014; the swapped tilt inertia lands in the paper's band. M_i does not change with z at all (correction 4) |",
        range_text(p.over_z.m, 5),
        range_text(s.over_z.m, 5)
    );
    let _ = writeln!(
        o,
        "| ICI over z | minimum ≈ 1e-3 at z = −7.2 mm, rising towards the ends | {} (flat) | {} (flat) | the rails are vertical, so nothing but h depends on z: Fig. 5 cannot come from this mechanism |",
        range_text(p.over_z.ici, 6),
        range_text(s.over_z.ici, 8)
    );
    let _ = writeln!(
        o,
        "| M_i over α ∈ ±10° (β = 0) | 0.031 < M_i < 0.033 | {} | {} | `paper` {}, `paper-swapped-inertia` {}: the printed tilt inertia couples the legs through the platform; the swapped one brackets the paper's band but spreads wider |",
        range_text(p.over_alpha.m, 5),
        range_text(s.over_alpha.m, 5),
        inside(p.over_alpha.m, (0.031, 0.033)),
        inside(s.over_alpha.m, (0.031, 0.033))
    );
    let _ = writeln!(
        o,
        "| \\|J\\| over α ∈ ±10° | 0.0032 < \\|J\\| < 0.0034 | {} | {} | kinematics only, the same for both presets; {}: det J falls with the tilt to {:.5} at the ends and never exceeds its home value |",
        range_text(p.over_alpha.det_j, 5),
        range_text(s.over_alpha.det_j, 5),
        inside(p.over_alpha.det_j, (0.0032, 0.0034)),
        p.over_alpha.det_j.0
    );
    let _ = writeln!(
        o,
        "| ICI over α ∈ ±10° | legs 2, 3 alike, leg 1 varies most | {} | {} | the pattern of the legs is reproduced (legs 2 and 3 coincide, leg 1 varies most); the levels follow the inertia reading, and neither reading gives the paper's curves exactly |",
        range_text(p.over_alpha.ici, 4),
        range_text(s.over_alpha.ici, 4)
    );
    let _ = writeln!(
        o,
        "| M_i over β ∈ ±10° (α = 0) | 0.031 < M_i < 0.033 | {} | {} | as for α |",
        range_text(p.over_beta.m, 5),
        range_text(s.over_beta.m, 5)
    );
    let _ = writeln!(
        o,
        "| \\|J\\| over β ∈ ±10° | 0.0032 < \\|J\\| < 0.0034 | {} | {} | as over α, {}: det J falls to {:.5} at ±10° |",
        range_text(p.over_beta.det_j, 5),
        range_text(s.over_beta.det_j, 5),
        inside(p.over_beta.det_j, (0.0032, 0.0034)),
        p.over_beta.det_j.0
    );
    let _ = writeln!(
        o,
        "| ICI over β ∈ ±10° | legs 2, 3 mirror each other | {} (min at β = {:.1}°) | {} | reproduced: legs 2 and 3 are mirror images in β |",
        range_text(p.over_beta.ici, 4),
        deg(p.over_beta.ici_min_at),
        range_text(s.over_beta.ici, 4)
    );
    let _ = writeln!(
        o,
        "\n## What each difference means\n\n\
         - **det J** agrees: the kinematics, with eq. 7's J_b corrected (ρ_i from the platform \
         centre), matches the paper.\n\
         - **M_i and the ICI levels** do not follow from Table 1 as printed. With the tilt inertia \
         2.838e-5 kg·m², the platform adds m_p/9 − 2 I_tilt/(9 r²) = 0.0044 kg to every \
         off-diagonal entry of M_g, and the ICI is about 0.32 at home. If the tilt inertia is \
         I_zz = 5.314e-5 = m_p r²/2, that term vanishes, M_i rises into the paper's 0.025–0.033 kg \
         band and the ICI at home falls to the 1e-5–1e-3 scale of the paper's figures (it grows \
         to about 0.16 at 10° of tilt, where the links' share of M_g dominates). prsviz ships \
         both and tunes nothing to the figures.\n\
         - **Fig. 5** (ICI against z) is flat here for both presets: h_i = z + f_i(α, β), so J, M, \
         M_g and the ICI do not depend on z. The paper's curve, with its minimum at −7.2 mm, \
         cannot come from the mechanism it describes.\n\
         - **Euler rates**: the paper takes (α̇, β̇, γ̇) for the angular velocity, exact only at \
         β = γ = 0, where all its test trajectories lie; prsviz uses the true angular velocity, \
         which matters off β = 0 (the maps).\n"
    );
    let _ = writeln!(o, "## Figures\n");
    for (file, caption) in figures {
        let _ = writeln!(o, "### {caption}\n\n![{caption}]({file})\n");
    }
    o
}

/// REPORT.md's section on the Fig. 5 search: what was searched, the cases at every 10°, the
/// closest case of each reading with its figure, and what that says, from the numbers.
fn fig5_section(cases: &[Fig5Case], tried: usize, closest: &[(Fig5Case, String)]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\n## Is Fig. 5 an inclined mechanism?\n\n\
         With vertical rails the ICI cannot depend on z, yet the paper's Fig. 5 has a minimum of \
         ICI ≈ 1e-3 at z = −7.2 mm, rising towards both ends of ±24 mm. Rails that lean make the \
         coupling depend on z (docs/inclined-rails.md), so prsviz searched the inclinations: θ \
         from 0° to 180° in 0.5° steps, for both inertia readings ({tried} cases), each with its \
         home at h = 0.05 m along the rails (as the paper's home), no rail ends, and the ICI at \
         α = β = 0 over z0 ± 24 mm (97 heights; the three legs are alike there). An inclination \
         is kept only where the whole range is reachable, J regular and every M_i > 0, as the \
         paper's figure requires. A case's distance from Fig. 5 is the minimum's offset from \
         −7.2 mm in half-ranges, plus its level's distance from 1e-3 in decades, plus 1 when the \
         minimum sits at an end of the range (a flat curve, with no minimum, counts its place as 2).\n"
    );
    for preset in ["paper", "paper-swapped-inertia"] {
        let kept: Vec<&Fig5Case> = cases.iter().filter(|c| c.preset == preset).collect();
        let (Some(first), Some(last)) = (kept.first(), kept.last()) else {
            let _ = writeln!(
                o,
                "`{preset}`: no inclination keeps the whole range valid.\n"
            );
            continue;
        };
        let interior = kept.iter().filter(|c| c.interior).count();
        let lo = kept.iter().map(|c| c.min_ici).fold(f64::INFINITY, f64::min);
        let hi = kept
            .iter()
            .map(|c| c.min_ici)
            .fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            o,
            "### `{preset}`\n\n{} inclinations keep the range valid, θ = {}° to {}°. Of them {} \
             have the smallest ICI inside the range; the smallest ICI over the range lies \
             between {} and {}.\n",
            kept.len(),
            first.theta_deg,
            last.theta_deg,
            interior,
            number(lo, 4),
            number(hi, 4)
        );
        let _ = writeln!(
            o,
            "| θ | smallest ICI | at z − z0 | ICI at −24 mm | ICI at +24 mm | shape |"
        );
        let _ = writeln!(o, "| --- | --- | --- | --- | --- | --- |");
        let best = closest.iter().find(|(c, _)| c.preset == preset);
        for c in kept.iter().filter(|c| {
            c.theta_deg % 10.0 == 0.0 || best.is_some_and(|(b, _)| b.theta_deg == c.theta_deg)
        }) {
            let shape = if c.flat {
                "flat"
            } else if c.interior {
                "minimum inside"
            } else if c.ends.0 > c.ends.1 {
                "falls with z"
            } else {
                "rises with z"
            };
            let mark = if best.is_some_and(|(b, _)| b.theta_deg == c.theta_deg) {
                " (closest)"
            } else {
                ""
            };
            let at = if c.flat {
                "anywhere".to_owned()
            } else {
                format!("{:+.1} mm", c.min_at_m * 1e3)
            };
            let _ = writeln!(
                o,
                "| {}°{mark} | {} | {at} | {} | {} | {shape} |",
                c.theta_deg,
                number(c.min_ici, 4),
                number(c.ends.0, 4),
                number(c.ends.1, 4)
            );
        }
        if let Some((b, file)) = best {
            let verdict = if b.interior && (b.min_ici / FIG5_MIN_ICI).log10().abs() < 0.3 {
                "a curve of Fig. 5's shape and level"
            } else if b.interior {
                "a minimum inside the range, but not at Fig. 5's level"
            } else {
                "no minimum inside the range; the ICI is lowest at an end, and this case's \
                 lowest value comes nearest to 1e-3"
            };
            let _ = writeln!(
                o,
                "\nClosest: θ = {}°, smallest ICI {} at z − z0 = {:+.1} mm (distance {:.2}): \
                 {verdict}.\n\n![closest to Fig. 5, `{preset}`]({file})\n",
                b.theta_deg,
                number(b.min_ici, 4),
                b.min_at_m * 1e3,
                b.distance()
            );
        }
    }
    let any_like = closest
        .iter()
        .any(|(c, _)| c.interior && (c.min_ici / FIG5_MIN_ICI).log10().abs() < 0.3);
    let _ = writeln!(
        o,
        "**What it finds.** {}\n",
        if any_like {
            "An inclination reproduces Fig. 5's shape and level (above); the paper does not say \
             its rails lean, so this is a candidate reading, not a confirmation."
        } else {
            "No inclination, with either inertia reading, gives Fig. 5: with the rails leaning \
             the ICI does change with z, but monotonically over z0 ± 24 mm (or with a minimum \
             far from 1e-3), never with a minimum of about 1e-3 near −7.2 mm and rising to both \
             ends. Inclined rails do not explain the figure; it remains unexplained by the \
             mechanism the paper describes."
        }
    );
    o
}

/// The box around the paper's design that the report's optimisation searches: (field, min, max).
pub const OPTIMUM_BOX: [(prsviz_core::design::DesignField, f64, f64); 4] = {
    use prsviz_core::design::DesignField::*;
    [
        (BaseRadius, 0.045, 0.065),
        (PlatformRadius, 0.028, 0.042),
        (LinkLength, 0.032, 0.048),
        (RailInclination, 60.0, 100.0),
    ]
};

/// The paper's design against the optimum of [`OPTIMUM_BOX`]: least `ici_mean` over α, β ∈ ±10°
/// at the home height with every cell usable, seed 1. Writes the optimum as a mechanism file and
/// its ICI map; returns the report's section and the files written.
fn optimum_section(dir: &Path) -> Result<(String, usize)> {
    use prsviz_core::design::optimise::{Bound, OptimiseOptions, Problem, Requirement, optimise};
    use prsviz_core::design::{INDEX_NAMES, Region, evaluate};
    let paper = Mechanism::preset("paper")?;
    let bounds: Vec<Bound> = OPTIMUM_BOX
        .iter()
        .map(|&(field, min, max)| Bound {
            path: field.path().into(),
            field,
            min,
            max,
        })
        .collect();
    let region = Region::default();
    let requirements = [Requirement {
        index: "usable_fraction".into(),
        at_least: true,
        value: 1.0,
    }];
    let problem = Problem {
        base: &paper,
        bounds: &bounds,
        region: &region,
        index: "ici_mean",
        maximise: false,
        requirements: &requirements,
    };
    let best = optimise(&problem, &OptimiseOptions::default())
        .map_err(|e| anyhow::anyhow!("the report's optimisation: {e}"))?;
    let mut optimum = best.mechanism.clone();
    optimum.name = "paper (optimised in the report's box)".into();
    optimum.description = "least ici_mean over α, β ∈ ±10° with every cell usable".into();
    write_atomically(&dir.join("design-optimum.toml"), |out| {
        Ok(out.write_all(optimum.to_toml().as_bytes())?)
    })?;
    let subtitle = "the optimum of the report's box".to_owned();
    let spec = figure_spec(PlotKind::IciMap, &optimum, None, subtitle);
    let map = "design-optimum-map-ici.png";
    plot::plot(&optimum, &spec, &dir.join(map))?;
    // Both judged for their crosstalk as well (the optimiser itself was not asked to).
    let judged = Region {
        crosstalk_gains: Some(prsviz_core::design::CROSSTALK_GAINS),
        ..region
    };
    let g_paper = evaluate(&paper, &judged);
    let g_best = evaluate(&best.mechanism, &judged);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\n## How far is the paper's design from the least coupled one?\n\n\
         `prsviz design optimise` over a box around the paper's dimensions, with Table 1's \
         masses and inertias as printed: minimise `ici_mean` (the mean over α, β ∈ ±10° at the \
         home height, 21 × 21, of the largest ICI) with every cell usable, seed 1, the home \
         height following the geometry so that the sliders stay at h = 0.05 m \
         (docs/design-study.md). The optimum is written beside this report as \
         `design-optimum.toml`.\n"
    );
    let _ = writeln!(o, "| field | box | paper | optimum |");
    let _ = writeln!(o, "| --- | --- | --- | --- |");
    for (b, v) in bounds.iter().zip(&best.values) {
        let _ = writeln!(
            o,
            "| `{}` | {} … {} | {} | {} |",
            b.path,
            b.min,
            b.max,
            number(b.field.get(&paper).unwrap_or(f64::NAN), 5),
            number(*v, 5)
        );
    }
    let _ = writeln!(o, "\n| index | paper | optimum | change |");
    let _ = writeln!(o, "| --- | --- | --- | --- |");
    for name in INDEX_NAMES {
        let (a, b) = (g_paper.get(name), g_best.get(name));
        let change = match (a, b) {
            (Some(a), Some(b)) if a != 0.0 => format!("{:+.1} %", 100.0 * (b - a) / a.abs()),
            _ => "—".into(),
        };
        let show = |x: Option<f64>| x.map_or_else(|| "—".into(), |x| number(x, 5));
        let _ = writeln!(o, "| `{name}` | {} | {} | {change} |", show(a), show(b));
    }
    let at_edge: Vec<&str> = bounds
        .iter()
        .zip(&best.values)
        .filter(|(b, v)| {
            (**v - b.min).abs() <= 1e-2 * (b.max - b.min)
                || (**v - b.max).abs() <= 1e-2 * (b.max - b.min)
        })
        .map(|(b, _)| b.path.as_str())
        .collect();
    if !at_edge.is_empty() {
        let _ = writeln!(
            o,
            "\nThe optimum lies at (within 1 % of) the box's edge for {}: the box, not the \
             mechanism, stops \
             the search there, and a wider box would find less coupling still (whether such a \
             design can be built is outside the model).",
            at_edge
                .iter()
                .map(|p| format!("`{p}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(
        o,
        "\n{} evaluations. The paper's map is `map-ici-paper.png` above; the optimum's:\n\n\
         ![Largest ICI over (α, β), the optimum of the report's box]({map})\n",
        best.log.len()
    );
    Ok((o, 3))
}

/// The study grid of "Does the ICI predict crosstalk?": α, β ∈ ±30°, 21 × 21, home height.
const STUDY_TILTS: (f64, usize) = (30.0, 21);
/// The simulated part of the study, and its design sweep.
#[derive(Clone, Copy, Debug)]
pub struct StudySize {
    /// α, β ∈ ±(this many degrees) on n × n for each preset.
    pub simulated_tilts: (f64, usize),
    /// The paper's design with its platform's mass and radius at these multiples of Table 1's
    /// (0.085 kg, 35.36 mm): the mass the legs carry and the lever they act through.
    pub design_masses: &'static [f64],
    pub design_radii: &'static [f64],
    /// Each design simulated over α, β ∈ ±(degrees) on n × n.
    pub design_tilts: (f64, usize),
    /// The regions of "By region" (α, β ∈ ±each, degrees), and the grids within each: the
    /// linearised X on n × n, the simulated on m × m (`paper` only); and the bootstrap's
    /// resamples.
    pub regions_deg: &'static [f64],
    pub region_grids: (usize, usize),
    pub resamples: usize,
}

impl StudySize {
    /// The report's: 11 × 11 over ±30° for each preset, nine designs over ±20° on 5 × 5 (about
    /// 3 ms a pose in a release build, 1.5 s in all).
    pub const REPORT: Self = Self {
        simulated_tilts: (30.0, 11),
        design_masses: &[0.5, 1.0, 2.0],
        design_radii: &[0.85, 1.0, 1.15],
        design_tilts: (20.0, 5),
        regions_deg: &[10.0, 20.0, 30.0],
        region_grids: (21, 11),
        resamples: 1000,
    };
    /// `reproduce --quick`: 3 × 3 for each preset, two designs on 3 × 3 (the test suite's: its
    /// debug build simulates a pose in about a second).
    pub const QUICK: Self = Self {
        simulated_tilts: (30.0, 3),
        design_masses: &[0.5, 2.0],
        design_radii: &[1.0],
        design_tilts: (20.0, 3),
        regions_deg: &[10.0, 30.0],
        region_grids: (5, 3),
        resamples: 200,
    };
}

/// The tilts of a study grid: `n` values over ±`half_deg`, in radians.
fn study_tilts((half_deg, n): (f64, usize)) -> Vec<f64> {
    (0..n)
        .map(|k| (-half_deg + 2.0 * half_deg * k as f64 / (n - 1) as f64).to_radians())
        .collect()
}

/// "Does the ICI predict crosstalk?": over the workspace of each preset, the Spearman rank
/// correlation of each candidate index with the crosstalk X (linearised, slider PD at
/// `prsviz crosstalk`'s default gains) it should predict (docs/crosstalk.md).
fn crosstalk_section(dir: &Path, presets: &[&str], study: &StudySize) -> Result<(String, usize)> {
    use prsviz_core::crosstalk::{CrosstalkSettings, study};
    let gains = prsviz_core::simulate::PdGains {
        kp_n_per_m: [2000.0; 3],
        kd_ns_per_m: [4.0; 3],
    };
    let (half, n) = STUDY_TILTS;
    let tilts = study_tilts(STUDY_TILTS);
    let settings = CrosstalkSettings::default();
    let mut results = Vec::new();
    let mut pictures = Vec::new();
    for preset in presets {
        let mech = Mechanism::preset(preset)?;
        let cells = study::linear_cells(&mech, &tilts, &gains, &CrosstalkSettings::default());
        let c = study::correlate(&mech, &cells);
        // The scatter of X_ij against the ICI of the disturbed leg and against κ_ij.
        let samples = study::pair_samples(&mech, &cells);
        let rho = |k: usize| {
            c.pair[k]
                .1
                .map_or_else(|| "—".to_owned(), |r| format!("{r:+.3}"))
        };
        let panel = |k: usize, label: &str| prsviz_plot::study::ScatterPanel {
            title: format!("{}: Spearman ρ = {}", study::PAIR_CANDIDATES[k], rho(k)),
            x_label: label.to_owned(),
            points: samples.iter().map(|(x, v)| (v[k], x * 1e6)).collect(),
        };
        let name = format!("crosstalk-study-{preset}.png");
        prsviz_plot::study::scatter_png(
            &dir.join(&name),
            &format!(
                "`{preset}`: crosstalk X_ij of a 1 mm step (linearised) against two indices, \
                 {} pairs of {} poses",
                samples.len(),
                c.poses
            ),
            "X_ij (µm)",
            &[panel(0, "ICI_j"), panel(4, "κ_ij")],
            (1440, 600),
            &[
                ("x_ij_m", samples.iter().map(|(x, _)| *x).collect()),
                ("ici_j", samples.iter().map(|(_, v)| v[0]).collect()),
                ("ici_i", samples.iter().map(|(_, v)| v[1]).collect()),
                ("delta_j", samples.iter().map(|(_, v)| v[2]).collect()),
                ("delta_i", samples.iter().map(|(_, v)| v[3]).collect()),
                ("kappa_ij", samples.iter().map(|(_, v)| v[4]).collect()),
                ("m_j_kg", samples.iter().map(|(_, v)| v[5]).collect()),
                ("rho_j", samples.iter().map(|(_, v)| v[6]).collect()),
                ("cond_mg", samples.iter().map(|(_, v)| v[7]).collect()),
            ],
        )?;
        pictures.push((*preset, name));
        results.push((format!("`{preset}`, linearised"), c));
    }
    // The same question with the simulated X: over the workspace of each preset, and over the
    // designs of a design sweep.
    let (sim_half, sim_n) = study.simulated_tilts;
    for preset in presets {
        let mech = Mechanism::preset(preset)?;
        let poses = study::grid(&study_tilts(study.simulated_tilts), mech.geometry.home_z_m);
        let cells = study::simulated_cells(&mech, &poses, &gains, &settings);
        results.push((
            format!("`{preset}`, simulated"),
            study::correlate(&mech, &cells),
        ));
    }
    let (masses, radii, design_tilts) =
        (study.design_masses, study.design_radii, study.design_tilts);
    let paper = Mechanism::preset("paper")?;
    let mut designs = Vec::new();
    let (mass0, radius0) = (paper.platform.mass_kg, paper.geometry.platform_radius_m);
    for &mass in masses {
        for &radius in radii {
            use prsviz_core::design::DesignField;
            let m = prsviz_core::design::design(
                &paper,
                &[
                    (DesignField::PlatformMass, mass * mass0),
                    (DesignField::PlatformRadius, radius * radius0),
                ],
            )
            .map_err(|e| anyhow::anyhow!("the study's design sweep: {e}"))?;
            let poses = study::grid(&study_tilts(design_tilts), m.geometry.home_z_m);
            let cells = study::simulated_cells(&m, &poses, &gains, &settings);
            designs.push((m, cells));
        }
    }
    let sets: Vec<(&Mechanism, &[study::Cell])> =
        designs.iter().map(|(m, c)| (m, c.as_slice())).collect();
    results.push((
        format!("{} designs, simulated", designs.len()),
        study::correlate_designs(&sets),
    ));
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\n## Does the ICI predict crosstalk?\n\n\
         Under slider PD (K_p = 2000 N/m, K_d = 4 N·s/m, static feedforward), a 1 mm step of leg \
         i's set-point disturbs leg j by X_ij (`prsviz crosstalk`, docs/crosstalk.md). Over α, β \
         ∈ ±{half}° ({n} × {n}, home height, the poses where the ICI is meaningful), each \
         candidate index's Spearman rank correlation with the crosstalk it should predict: \
         X_ij itself, every ordered pair i ≠ j of every pose; and the total Σ_j X_ij that one \
         leg's step causes. Two routes give X: the linearised loop's (fast, on the {n} × {n} \
         grid), which agrees with the simulation to about 2 % on large entries but can be half \
         the simulated value on the smallest (docs/crosstalk.md, \"How the two routes \
         agree\"), and the simulation itself (on α, β ∈ ±{sim_half}°, {sim_n} × {sim_n}). \
         The last column pools the designs of a design sweep, each simulated over α, β ∈ \
         ±{}°, {} × {}: the paper's design with its platform's mass at {:?} times Table 1's \
         and its radius at {:?} times, each design's poses judged by its own indices. 1 is a perfect ranking, 0 \
         none, negative the wrong way round. With the same gains on every leg the linearised X \
         is symmetric (X_ij = X_ji: the loop's transfer matrix is), so an index of the disturbed \
         leg and the same index of the stepped leg rank it alike there; the simulated X is not \
         quite symmetric.\n",
        design_tilts.0, design_tilts.1, design_tilts.1, masses, radii
    );
    let header = |o: &mut String, what: &str| {
        let _ = write!(o, "| {what} |");
        for (p, c) in &results {
            let _ = write!(o, " {p} ({} poses) |", c.poses);
        }
        let _ = writeln!(o);
        let _ = writeln!(o, "|---|{}", "---|".repeat(results.len()));
    };
    let show = |r: Option<f64>| r.map_or_else(|| "—".to_owned(), |r| format!("{r:+.3}"));
    header(&mut o, "predicts X_ij (leg j disturbed by leg i)");
    // A `|` inside a table cell is escaped.
    let cell = |name: &str| name.replace('|', "\\|");
    for (k, name) in study::PAIR_CANDIDATES.iter().enumerate() {
        let _ = write!(o, "| {} |", cell(name));
        for (_, c) in &results {
            let _ = write!(o, " {} |", show(c.pair[k].1));
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o);
    header(&mut o, "predicts Σ_j X_ij (all that leg i's step disturbs)");
    for (k, name) in study::ROW_CANDIDATES.iter().enumerate() {
        let _ = write!(o, "| {} |", cell(name));
        for (_, c) in &results {
            let _ = write!(o, " {} |", show(c.row[k].1));
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o);
    for (preset, name) in &pictures {
        let _ = writeln!(
            o,
            "![`{preset}`: X_ij against the disturbed leg's ICI and against κ_ij]({name})\n"
        );
    }
    // Which predicts best, said plainly: the largest |ρ| of each table, for each preset.
    let best = |list: &[(&'static str, Option<f64>)]| {
        list.iter()
            .filter_map(|(n, r)| Some((*n, (*r)?)))
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    };
    let _ = writeln!(o);
    for (p, c) in &results {
        let ici_j = c.pair[0].1;
        if let (Some((name, r)), Some((row_name, row_r))) = (best(&c.pair), best(&c.row)) {
            let _ = writeln!(
                o,
                "For {p}: the disturbance of one leg by another is best ranked by {name} \
                 (ρ = {r:+.3}); the disturbed leg's own ICI ranks it at {}. All that a step \
                 disturbs is best ranked by {row_name} (ρ = {row_r:+.3}).\n",
                show(ici_j)
            );
        }
    }
    region_section(&mut o, study, &gains, &settings)?;
    // Each picture and its CSV.
    Ok((o, 2 * pictures.len()))
}

/// "By region": the key candidates' rank correlations for `paper` within α, β ∈ ±w for each
/// region, by both routes, each with its 95 % bootstrap interval over poses.
fn region_section(
    o: &mut String,
    study: &StudySize,
    gains: &prsviz_core::simulate::PdGains,
    settings: &prsviz_core::crosstalk::CrosstalkSettings,
) -> Result<()> {
    use prsviz_core::crosstalk::study;
    let mech = Mechanism::preset("paper")?;
    let (linear_n, simulated_n) = study.region_grids;
    let _ = writeln!(
        o,
        "### By region\n\n\
         Which index ranks crosstalk depends on where in the workspace one looks. For `paper`, \
         within α, β ∈ ±w of home for each w: the linearised X on a {linear_n} × {linear_n} \
         grid over the region and the simulated X on {simulated_n} × {simulated_n}, each \
         candidate's Spearman ρ with its 95 % bootstrap interval ({} resamples of the poses \
         with replacement, seeded: the six pairs and three totals of one pose are not \
         independent, so poses are what is resampled).\n",
        study.resamples
    );
    let mut rows: Vec<(f64, &str, study::RankedCorrelations)> = Vec::new();
    for &w in study.regions_deg {
        let linear = study::linear_cells(&mech, &study_tilts((w, linear_n)), gains, settings);
        rows.push((
            w,
            "linearised",
            study::correlate_with_intervals(&mech, &linear, study.resamples, 37),
        ));
        let poses = study::grid(&study_tilts((w, simulated_n)), mech.geometry.home_z_m);
        let simulated = study::simulated_cells(&mech, &poses, gains, settings);
        rows.push((
            w,
            "simulated",
            study::correlate_with_intervals(&mech, &simulated, study.resamples, 37),
        ));
    }
    let show = |r: &study::Ranked| match (r.rho, r.interval) {
        (Some(rho), Some((lo, hi))) => format!("{rho:+.2} [{lo:+.2}, {hi:+.2}]"),
        (Some(rho), None) => format!("{rho:+.2}"),
        _ => "—".to_owned(),
    };
    let cell = |name: &str| name.replace('|', "\\|");
    // (which table, candidate index) of the key candidates.
    let pair_keys = [4usize, 0, 1];
    let row_keys = [0usize, 2, 4];
    let _ = write!(o, "| region | route | poses |");
    for &k in &pair_keys {
        let _ = write!(o, " X_ij by {} |", cell(study::PAIR_CANDIDATES[k]));
    }
    for &k in &row_keys {
        let _ = write!(o, " Σ_j X_ij by {} |", cell(study::ROW_CANDIDATES[k]));
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "|---|---|---|{}",
        "---|".repeat(pair_keys.len() + row_keys.len())
    );
    for (w, route, c) in &rows {
        let _ = write!(o, "| ±{w}° | {route} | {} |", c.poses);
        for &k in &pair_keys {
            let _ = write!(o, " {} |", show(&c.pair[k].1));
        }
        for &k in &row_keys {
            let _ = write!(o, " {} |", show(&c.row[k].1));
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o);
    // What the numbers say, region by region, for the paper's ICI against the total.
    for (w, route, c) in rows.iter().filter(|(_, r, _)| *r == "simulated") {
        let (ici, kappa) = (&c.row[0].1, &c.pair[4].1);
        let _ = writeln!(
            o,
            "Within ±{w}° ({route}): the stepped leg's ICI ranks all that its step disturbs at \
             {}; κ_ij ranks which leg is disturbed at {}.\n",
            show(ici),
            show(kappa)
        );
    }
    Ok(())
}
