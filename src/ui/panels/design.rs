//! The design: every dimension, the rail inclination θ, the rail ends, the masses and the
//! inertias, as sliders with typed values. Each edit is validated as a mechanism file would be
//! (`Mechanism::validated`); a refused edit leaves the last valid design in place and says why.
//! The 3D view, readouts and plots follow at once, and the workspace map is recomputed on its
//! worker. While the geometry changes, the home pose keeps every slider at the same travel h₀.
//! "Save as…" writes the design as a mechanism file that loads back to it; "reset" returns to
//! the preset or file it was edited from.

use eframe::egui::{self, SliderClamping};

use super::WARNING;
use crate::design::{self, GlobalIndices, INDEX_NAMES, Region};
use crate::model::mechanism::MechanismError;
use crate::model::{Kinematics, Mechanism, Pose};
use crate::toml_source::SourceError;
use crate::ui::session::Session;

/// One editable number of the design.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    BaseRadius,
    PlatformRadius,
    LinkLength,
    Inclination,
    HomeTravel,
    RailMin,
    RailMax,
    PlatformMass,
    PlatformIxx,
    PlatformIyy,
    PlatformIzz,
    LinkMass,
    LinkIxx,
    SliderMass,
}

impl Field {
    pub const ALL: [Field; 14] = [
        Field::BaseRadius,
        Field::PlatformRadius,
        Field::LinkLength,
        Field::Inclination,
        Field::HomeTravel,
        Field::RailMin,
        Field::RailMax,
        Field::PlatformMass,
        Field::PlatformIxx,
        Field::PlatformIyy,
        Field::PlatformIzz,
        Field::LinkMass,
        Field::LinkIxx,
        Field::SliderMass,
    ];

    /// The label, the unit shown, the factor from SI to it, the slider's range in that unit, and
    /// whether the slider is logarithmic.
    fn spec(self) -> (&'static str, &'static str, f64, (f64, f64), bool) {
        match self {
            Field::BaseRadius => ("R rails", " mm", 1e3, (5.0, 200.0), false),
            Field::PlatformRadius => ("r joints", " mm", 1e3, (5.0, 200.0), false),
            Field::LinkLength => ("l links", " mm", 1e3, (5.0, 200.0), false),
            Field::Inclination => ("θ rails", "°", 1.0, (0.0, 180.0), false),
            Field::HomeTravel => ("h₀ home", " mm", 1e3, (-50.0, 200.0), false),
            Field::RailMin => ("rail low end", " mm", 1e3, (-100.0, 300.0), false),
            Field::RailMax => ("rail high end", " mm", 1e3, (-100.0, 300.0), false),
            Field::PlatformMass => ("m platform", " g", 1e3, (1.0, 2000.0), true),
            Field::PlatformIxx => ("I_xx platform", " kg·mm²", 1e6, (0.1, 1e4), true),
            Field::PlatformIyy => ("I_yy platform", " kg·mm²", 1e6, (0.1, 1e4), true),
            Field::PlatformIzz => ("I_zz platform", " kg·mm²", 1e6, (0.1, 1e4), true),
            Field::LinkMass => ("m link", " g", 1e3, (0.01, 500.0), true),
            Field::LinkIxx => ("I link", " kg·mm²", 1e6, (1e-3, 1e3), true),
            Field::SliderMass => ("m slider", " g", 1e3, (0.01, 500.0), true),
        }
    }

    fn help(self) -> &'static str {
        match self {
            Field::BaseRadius => "R: distance from the base centre to each rail's foot",
            Field::PlatformRadius => "r: distance from the platform centre to each spherical joint",
            Field::LinkLength => "l: length of each link, revolute joint to spherical joint",
            Field::Inclination => {
                "θ: the rails' angle from the base plane. 90° is vertical (the paper's); below, \
                 they lean inward as they rise, above, outward"
            }
            Field::HomeTravel => {
                "h₀: every slider's travel along its rail at the home pose (α = β = 0). The home \
                 height follows from it, and keeps it while the geometry changes"
            }
            Field::RailMin => "The rail's lower end: the least travel h of a slider",
            Field::RailMax => "The rail's upper end: the greatest travel h of a slider",
            Field::PlatformMass => "The platform's mass",
            Field::PlatformIxx => "The platform's moment of inertia about its x axis",
            Field::PlatformIyy => "The platform's moment of inertia about its y axis",
            Field::PlatformIzz => "The platform's moment of inertia about its normal",
            Field::LinkMass => "Each link's mass (centre of mass at its middle)",
            Field::LinkIxx => {
                "Each link's moment of inertia about its revolute axis: the only one that enters \
                 the dynamics, as the link turns about that axis alone"
            }
            Field::SliderMass => "Each slider's mass (a point mass moving along its rail)",
        }
    }

    /// The value in SI units; `None` for a rail end the design does not have.
    pub fn get(self, mech: &Mechanism) -> Option<f64> {
        let g = &mech.geometry;
        Some(match self {
            Field::BaseRadius => g.base_radius_m,
            Field::PlatformRadius => g.platform_radius_m,
            Field::LinkLength => g.link_length_m,
            Field::Inclination => g.rail_inclination_deg,
            Field::HomeTravel => home_travel(mech)?,
            Field::RailMin => g.rail_min_m?,
            Field::RailMax => g.rail_max_m?,
            Field::PlatformMass => mech.platform.mass_kg,
            Field::PlatformIxx => mech.platform.inertia_kgm2[(0, 0)],
            Field::PlatformIyy => mech.platform.inertia_kgm2[(1, 1)],
            Field::PlatformIzz => mech.platform.inertia_kgm2[(2, 2)],
            Field::LinkMass => mech.link.mass_kg,
            Field::LinkIxx => mech.link.inertia_kgm2[(0, 0)],
            Field::SliderMass => mech.slider_mass_kg,
        })
    }

    /// The design with this field set to `value` (SI). A change of the geometry keeps the
    /// sliders at the home travel h₀; `Err` says why no home does.
    pub fn set(self, mech: &Mechanism, value: f64) -> Result<Mechanism, String> {
        let mut m = mech.clone();
        let h0 = home_travel(mech);
        let g = &mut m.geometry;
        let geometry = matches!(
            self,
            Field::BaseRadius | Field::PlatformRadius | Field::LinkLength | Field::Inclination
        );
        match self {
            Field::BaseRadius => g.base_radius_m = value,
            Field::PlatformRadius => g.platform_radius_m = value,
            Field::LinkLength => g.link_length_m = value,
            Field::Inclination => g.rail_inclination_deg = value,
            Field::HomeTravel => set_home(&mut m, value)?,
            Field::RailMin => g.rail_min_m = Some(value),
            Field::RailMax => g.rail_max_m = Some(value),
            Field::PlatformMass => m.platform.mass_kg = value,
            Field::PlatformIxx => m.platform.inertia_kgm2[(0, 0)] = value,
            Field::PlatformIyy => m.platform.inertia_kgm2[(1, 1)] = value,
            Field::PlatformIzz => m.platform.inertia_kgm2[(2, 2)] = value,
            Field::LinkMass => m.link.mass_kg = value,
            Field::LinkIxx => m.link.inertia_kgm2[(0, 0)] = value,
            Field::SliderMass => m.slider_mass_kg = value,
        }
        // A length or angle that is itself invalid is left to the validation, which names
        // the field; only a valid geometry gets its home recomputed.
        let plausible = value.is_finite()
            && match self {
                Field::Inclination => (0.0..=180.0).contains(&value),
                _ => value > 0.0,
            };
        if geometry
            && plausible
            && let Some(h0) = h0
        {
            set_home(&mut m, h0)?;
        }
        Ok(m)
    }
}

/// Every slider's travel at the home pose, if the home is at zero tilt and reachable.
pub fn home_travel(mech: &Mechanism) -> Option<f64> {
    let k = Kinematics::at(mech, Pose::new(0.0, 0.0, mech.geometry.home_z_m)).ok()?;
    Some(k.legs[0].slider_height_m)
}

fn set_home(mech: &mut Mechanism, h0: f64) -> Result<(), String> {
    let g = &mut mech.geometry;
    g.home_z_m = g.home_z_for_travel(h0).ok_or_else(|| {
        format!(
            "no platform height puts the sliders at h₀ = {:.2} mm with R = {:.2} mm, r = {:.2} mm, \
             l = {:.2} mm and θ = {}°: the links cannot reach",
            h0 * 1e3,
            g.base_radius_m * 1e3,
            g.platform_radius_m * 1e3,
            g.link_length_m * 1e3,
            g.rail_inclination_deg
        )
    })?;
    Ok(())
}

/// A validation error in one line, without the line number of the generated file.
fn reason(e: &MechanismError) -> String {
    match e {
        MechanismError::Source(SourceError::Invalid { field, message, .. }) => {
            format!("{field} {message}")
        }
        MechanismError::NoReachablePose { reason, .. } => format!("no reachable pose: {reason}"),
        other => other.to_string(),
    }
}

/// The design panel's own state: the last refusal, and the file field of "Save as…".
#[derive(Default)]
pub struct DesignPanel {
    error: Option<String>,
    save_path: String,
    saved: Option<String>,
    /// A design pinned as A, with its global indices over the default region.
    pinned: Option<(Mechanism, GlobalIndices)>,
    /// The session's design (B): its indices, and the mechanism version they are of.
    current: Option<(u64, GlobalIndices)>,
}

/// One row of the A/B comparison: the index, A's value, B's, and B − A relative to A.
pub type Comparison = (&'static str, Option<f64>, Option<f64>, Option<f64>);

impl DesignPanel {
    /// The reason the last edit was refused, if it was.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Applies `value` (SI) to `field`, or refuses it with the reason; the session keeps the
    /// last valid design. (The window calls this for every edit; tests call it directly.)
    pub fn edit(&mut self, session: &mut Session, field: Field, value: f64) {
        let (label, unit, scale, _, _) = field.spec();
        let shown = format!("{}{unit}", crate::human::Num(value * scale));
        let candidate = field
            .set(session.mechanism(), value)
            .and_then(|m| m.validated("the design").map_err(|e| reason(&e)));
        match candidate {
            Ok(mut m) => {
                if !m.name.ends_with("(edited)") {
                    m.name = format!("{} (edited)", m.name);
                }
                session.set_design(m);
                self.error = None;
            }
            Err(why) => {
                self.error = Some(format!("{} = {shown} refused: {why}", label.trim()));
            }
        }
    }

    /// Saves the design as a mechanism file at `path`.
    pub fn save(&mut self, session: &mut Session, path: &str) {
        let path = path.trim();
        if path.is_empty() {
            self.saved = Some("save as…: give a file name".into());
            return;
        }
        let text = session.mechanism().to_toml();
        let result = crate::output::write_atomically(std::path::Path::new(path), |out| {
            out.write_all(text.as_bytes())?;
            Ok(())
        });
        self.saved = Some(match result {
            Ok(()) => format!("saved to {path}"),
            Err(e) => format!("save as… failed: {e:#}"),
        });
    }

    /// Pins the session's design as A: later edits are B, compared with it.
    pub fn pin(&mut self, session: &Session) {
        let m = session.mechanism().clone();
        let g = design::evaluate(&m, &Region::default());
        self.pinned = Some((m, g));
    }

    /// Forgets A.
    pub fn unpin(&mut self) {
        self.pinned = None;
    }

    /// The pinned design A, if any.
    pub fn pinned(&self) -> Option<&Mechanism> {
        self.pinned.as_ref().map(|(m, _)| m)
    }

    /// A's and B's global indices over the default region (α, β ∈ ±10°, 21 × 21, at each one's
    /// home height), row by row, with B − A relative to A; `None` with nothing pinned. B's are
    /// computed once per design (a 21 × 21 evaluation takes a tenth of a millisecond).
    pub fn comparison(&mut self, session: &Session) -> Option<Vec<Comparison>> {
        let (_, a) = self.pinned.as_ref()?;
        let version = session.mechanism_version();
        if self.current.is_none_or(|(v, _)| v != version) {
            self.current = Some((
                version,
                design::evaluate(session.mechanism(), &Region::default()),
            ));
        }
        let (_, b) = self.current?;
        Some(
            INDEX_NAMES
                .iter()
                .map(|&name| {
                    let (x, y) = (a.get(name), b.get(name));
                    let change = match (x, y) {
                        (Some(x), Some(y)) if x != 0.0 => Some((y - x) / x.abs()),
                        _ => None,
                    };
                    (name, x, y, change)
                })
                .collect(),
        )
    }

    /// Back to the preset or file the design was edited from.
    pub fn reset(&mut self, session: &mut Session) {
        let Some(source) = session.state.mechanism.as_ref().map(|s| s.base().clone()) else {
            let mech = Mechanism::paper();
            session.set_mechanism(mech, None);
            self.error = None;
            return;
        };
        self.error = session
            .load_mechanism(source)
            .err()
            .map(|e| format!("reset failed: {e}"));
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let locked = session.is_playing();
        let mut edit = None;
        for field in Field::ALL {
            let (label, unit, scale, (lo, hi), log) = field.spec();
            let Some(si) = field.get(session.mechanism()) else {
                ui.horizontal(|ui| {
                    ui.weak("none: unbounded");
                    ui.label(label);
                });
                continue;
            };
            let mut shown = si * scale;
            // Slider, typed value, label: the layout of the pose sliders.
            let slider = egui::Slider::new(&mut shown, lo..=hi)
                .suffix(unit)
                .text(label)
                .logarithmic(log)
                .clamping(SliderClamping::Never)
                // A typed value applies when the field is left (Enter or focus), not at each
                // keystroke: "120" must not be tried as 1 and 12 on the way.
                .update_while_editing(false)
                .max_decimals(4);
            let response = ui.add_enabled(!locked, slider).on_hover_text(field.help());
            if response.changed() && (shown / scale - si).abs() > 1e-15 * si.abs() {
                edit = Some((field, shown / scale));
            }
        }
        if let Some((field, value)) = edit {
            self.edit(session, field, value);
        }
        if locked {
            ui.weak("pause the trajectory to edit the design");
        }
        if let Some(e) = &self.error {
            ui.colored_label(WARNING, e);
        }
        ui.horizontal(|ui| {
            let edit = ui.add(
                egui::TextEdit::singleline(&mut self.save_path)
                    .hint_text("design.toml")
                    .desired_width((ui.available_width() - 130.0).max(60.0)),
            );
            let entered = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            let save = ui
                .button("save as…")
                .on_hover_text("Write the design as a mechanism file that loads back to it")
                .clicked();
            if save || entered {
                let path = self.save_path.clone();
                self.save(session, &path);
            }
            let base = session
                .state
                .mechanism
                .as_ref()
                .map_or_else(|| "paper".to_owned(), |s| s.base().label());
            if ui
                .button("reset")
                .on_hover_text(format!("Back to {base}, as it was loaded"))
                .clicked()
            {
                self.reset(session);
            }
        });
        if let Some(s) = &self.saved {
            ui.label(s);
        }
        self.compare_ui(ui, session);
    }

    /// Pin as A, and A against the current design B, index by index.
    fn compare_ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        ui.horizontal(|ui| {
            if ui
                .button("pin as A")
                .on_hover_text(
                    "Keep this design as A; edit on, and compare the global indices over \
                     α, β ∈ ±10° (README, \"Design study\")",
                )
                .clicked()
            {
                self.pin(session);
            }
            if let Some(m) = self.pinned() {
                let name = m.name.clone();
                ui.label(format!("A: {name}"));
                if ui.small_button("unpin").clicked() {
                    self.unpin();
                }
            }
        });
        let Some(rows) = self.comparison(session) else {
            return;
        };
        let show = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| format!("{x:.4}"));
        egui::Grid::new("a-b")
            .striped(true)
            .num_columns(4)
            .min_col_width(52.0)
            .spacing([10.0, 2.0])
            .show(ui, |ui| {
                for h in ["index", "A", "B", "B − A"] {
                    ui.strong(h);
                }
                ui.end_row();
                for (name, a, b, change) in rows {
                    ui.label(name);
                    ui.monospace(show(a));
                    ui.monospace(show(b));
                    ui.monospace(
                        change.map_or_else(|| "—".to_owned(), |c| format!("{:+.1} %", 100.0 * c)),
                    );
                    ui.end_row();
                }
            });
    }
}
