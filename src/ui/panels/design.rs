//! The design: every dimension, the rail inclination θ, the rail ends, the masses and the
//! inertias, as sliders with typed values. Each edit is validated as a mechanism file would be
//! (through `design::design`, as a design sweep does); a refused edit leaves the last valid design in place and says why.
//! The 3D view, readouts and plots follow at once, and the workspace map is recomputed on its
//! worker. While the geometry changes, the home pose keeps every slider at the same travel h₀.
//! "Save as…" writes the design as a mechanism file that loads back to it; "reset" returns to
//! the preset or file it was edited from.

use eframe::egui::{self, SliderClamping};

use super::WARNING;
use crate::ui::context::{Action, Panel, PanelContext};
use crate::ui::format::unsigned_zero;
use crate::ui::session::Session;
pub use prsviz_core::design::home_travel;
use prsviz_core::design::{self, DesignField, GlobalIndices, Region, Xyz};
use prsviz_core::model::Mechanism;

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

    /// The decimals the field shows, fixed per quantity (no 85.0025 beside 0.9738 and 2.705):
    /// micrometres for lengths, a thousandth of a degree as the pose's angles, a tenth of a
    /// milligram (the presets' masses to their printed digits), a thousandth of a kg·mm².
    fn decimals(self) -> usize {
        match self {
            Field::PlatformMass | Field::LinkMass | Field::SliderMass => 4,
            _ => 3,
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

    /// The mechanism-file field it edits; `None` for the home travel h₀, which moves the home
    /// height rather than a field of its own.
    fn design_field(self) -> Option<DesignField> {
        Some(match self {
            Field::BaseRadius => DesignField::BaseRadius,
            Field::PlatformRadius => DesignField::PlatformRadius,
            Field::LinkLength => DesignField::LinkLength,
            Field::Inclination => DesignField::RailInclination,
            Field::HomeTravel => return None,
            Field::RailMin => DesignField::RailMin,
            Field::RailMax => DesignField::RailMax,
            Field::PlatformMass => DesignField::PlatformMass,
            Field::PlatformIxx => DesignField::PlatformInertia(Xyz::X),
            Field::PlatformIyy => DesignField::PlatformInertia(Xyz::Y),
            Field::PlatformIzz => DesignField::PlatformInertia(Xyz::Z),
            Field::LinkMass => DesignField::LinkMass,
            Field::LinkIxx => DesignField::LinkInertia(Xyz::X),
            Field::SliderMass => DesignField::SliderMass,
        })
    }

    /// The value in SI units; `None` for a rail end the design does not have.
    pub fn get(self, mech: &Mechanism) -> Option<f64> {
        match self.design_field() {
            Some(f) => f.get(mech),
            None => home_travel(mech),
        }
    }

    /// The design with this field set to `value` (SI), validated as a file would be, through
    /// [`design::design`] as a design sweep does: a change of the geometry keeps the sliders at
    /// the home travel h₀. `Err` says why in one line.
    pub fn set(self, mech: &Mechanism, value: f64) -> Result<Mechanism, String> {
        match self.design_field() {
            Some(f) => design::design(mech, &[(f, value)]),
            None => {
                let mut m = mech.clone();
                design::set_home_travel(&mut m, value).and_then(|()| design::validated(&m))
            }
        }
        .map_err(|e| e.0)
    }
}

/// The design panel's own state: the last refusal, and the file field of "Save as…".
#[derive(Default)]
pub struct DesignPanel {
    /// The last refusal: of which field (none: a reset that failed), and why.
    error: Option<(Option<Field>, String)>,
    save_path: String,
    /// The global indices of the design pinned as A over the default region, and the version
    /// of A they are of.
    pinned: Option<(u64, GlobalIndices)>,
    /// The session's design (B): its indices, and the mechanism version they are of.
    current: Option<(u64, GlobalIndices)>,
}

/// One row of the A/B comparison: the index, A's value, B's, and B − A relative to A.
pub type Comparison = (&'static str, Option<f64>, Option<f64>, Option<f64>);

impl DesignPanel {
    /// The reason the last edit was refused, if it was.
    pub fn error(&self) -> Option<&str> {
        self.error.as_ref().map(|(_, e)| e.as_str())
    }

    /// Applies `value` (SI) to `field`, or refuses it with the reason; the session keeps the
    /// last valid design. (The window calls this for every edit; tests call it directly.)
    pub fn edit(&mut self, session: &mut Session, field: Field, value: f64) {
        let (label, unit, scale, _, _) = field.spec();
        let shown = format!("{}{unit}", prsviz_core::human::Num(value * scale));
        match field.set(session.mechanism(), value) {
            Ok(mut m) => {
                if !m.name.ends_with("(edited)") {
                    m.name = format!("{} (edited)", m.name);
                }
                session.set_design(m);
                self.error = None;
            }
            Err(why) => {
                let kept = field.get(session.mechanism()).map_or_else(
                    || "unbounded".to_owned(),
                    |v| format!("{}{unit}", prsviz_core::human::Num(v * scale)),
                );
                let text = format!("{} = {shown} refused: {why}; {kept} stays", label.trim());
                session.refuse(&format!("design {}", label.trim()), text.clone());
                self.error = Some((Some(field), text));
            }
        }
    }

    /// Saves the design as a mechanism file at `path`.
    pub fn save(&mut self, session: &mut Session, path: &str) {
        let path = path.trim();
        if path.is_empty() {
            session.refuse("save as", "save as…: give a file name");
            return;
        }
        let text = session.mechanism().to_toml();
        let result = prsviz_core::output::write_atomically(std::path::Path::new(path), |out| {
            out.write_all(text.as_bytes())?;
            Ok(())
        });
        // Named by its absolute path, here and in the log (a notification over the view).
        let shown =
            std::path::absolute(path).map_or_else(|_| path.to_owned(), |p| p.display().to_string());
        match result {
            Ok(()) => {
                session.notify(format!("design saved to {shown}"));
            }
            Err(e) => {
                session.refuse("save as", format!("save as… failed: {e:#}"));
            }
        }
    }

    /// Pins the session's design as A: later edits are B, compared with it (in this table,
    /// in the A/B window's maps, and as a ghost in the 3D view).
    pub fn pin(&mut self, session: &mut Session) {
        let m = session.mechanism().clone();
        session.set_design_a(Some(m));
    }

    /// Forgets A.
    pub fn unpin(&mut self, session: &mut Session) {
        session.set_design_a(None);
    }

    /// A's and B's global indices over the default region (α, β ∈ ±10°, 21 × 21, at each one's
    /// home height), row by row, with B − A relative to A; `None` with nothing pinned. B's are
    /// computed once per design (a 21 × 21 evaluation takes a tenth of a millisecond).
    pub fn comparison(&mut self, session: &Session) -> Option<Vec<Comparison>> {
        let a_mech = session.design_a()?;
        let a_version = session.design_a_version();
        if self.pinned.is_none_or(|(v, _)| v != a_version) {
            self.pinned = Some((a_version, design::evaluate(a_mech, &Region::default())));
        }
        let (_, a) = self.pinned?;
        let version = session.mechanism_version();
        if self.current.is_none_or(|(v, _)| v != version) {
            self.current = Some((
                version,
                design::evaluate(session.mechanism(), &Region::default()),
            ));
        }
        let (_, b) = self.current?;
        // The crosstalk indices are left out: at ten to twenty times the cost of the rest
        // they would hold up every edit of B (the command line's `design evaluate
        // --crosstalk` has them).
        // With a built machine's limits on either side, its real fraction too.
        let mut names = design::index_names(session.mechanism());
        for name in design::index_names(a_mech) {
            if !names.contains(&name) {
                names.push(name);
            }
        }
        Some(
            names
                .iter()
                .filter(|name| !design::is_crosstalk_index(name))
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
        let Some(source) = session.mechanism_source().map(|s| s.base().clone()) else {
            let mech = Mechanism::paper();
            session.set_mechanism(mech, None);
            self.error = None;
            return;
        };
        self.error = session
            .load_mechanism(source)
            .err()
            .map(|e| (None, format!("reset failed: {e}")));
        if let Some((_, e)) = &self.error {
            session.refuse("mechanism", e.clone());
        }
    }

    /// The design's fields and actions; it asks the app to draw A as a ghost, or not, and to
    /// open the A/B pane.
    fn draw(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        // A refusal's note goes at the next click (it covers the rows under its field); the
        // log keeps it.
        if ui.input(|i| i.pointer.any_pressed()) && matches!(self.error, Some((Some(_), _))) {
            self.error = None;
        }
        // The actions first (in view at 1024×640), then the fields, then the A/B table.
        self.actions_ui(ui, cx);
        let session = &mut *cx.session;
        ui.separator();
        let locked = session.pose_locked();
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
                .max_decimals(field.decimals())
                .custom_formatter(move |v, _| unsigned_zero(v, field.decimals()));
            // While a refusal of this field is explained under it, its tooltip (which would
            // cover the note) waits.
            let refused = matches!(&self.error, Some((Some(f), _)) if *f == field);
            let response = ui.add_enabled(!locked, slider);
            let response = if refused {
                response
            } else {
                response.on_hover_text(field.help())
            };
            // A field hands back its shown (rounded) value when it loses focus: only a value
            // that differs from what was shown is an edit, so rounding never changes the design.
            let step = 10f64.powi(field.decimals() as i32);
            if response.changed() && (shown * step).round() != (si * scale * step).round() {
                edit = Some((field, shown / scale));
            }
            // A refusal is explained right under the field that was edited, over the rows
            // below (nothing moves), until the next edit; the field shows the value in force.
            if let Some((Some(f), why)) = &self.error
                && *f == field
            {
                refusal(ui, &response, why);
            }
        }
        if let Some((field, value)) = edit {
            self.edit(session, field, value);
        }
        if locked {
            ui.weak("pause the trajectory to edit the design");
        }
        if let Some((None, e)) = &self.error {
            ui.colored_label(WARNING, e);
        }
        self.table_ui(ui, session);
    }

    /// Save as…, reset, pin as A, and the A/B pane.
    fn actions_ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let (session, actions) = (&mut *cx.session, &mut *cx.actions);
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
            let base = session.mechanism_source().map_or_else(
                || prsviz_core::model::mechanism::DEFAULT_PRESET.to_owned(),
                |s| s.base().label(),
            );
            if ui
                .button("reset")
                .on_hover_text(format!("Back to {base}, as it was loaded"))
                .clicked()
            {
                self.reset(session);
            }
        });
        // One row: pin, unpin, the ghost, the A/B pane (A's name is on unpin's hover and
        // above the A/B table, below the fields): at 1024×640 the fields start in view.
        let a_name = session.design_a().map(|m| m.name.clone());
        ui.horizontal(|ui| {
            if ui
                .button("pin as A")
                .on_hover_text(
                    "Keep this design as A; edit on, and compare the global indices over \
                     α, β ∈ ±10° (docs/design-study.md)",
                )
                .clicked()
            {
                self.pin(session);
            }
            if ui
                .add_enabled(a_name.is_some(), egui::Button::new("unpin"))
                .on_hover_text(a_name.as_deref().map_or_else(
                    || "No design is pinned as A".to_owned(),
                    |name| format!("Forget A ({name})"),
                ))
                .clicked()
            {
                self.unpin(session);
            }
            // Unticked while nothing is pinned (there is no ghost to show); the setting stays.
            let mut ghost = cx.settings.ghost && a_name.is_some();
            if ui
                .add_enabled(a_name.is_some(), egui::Checkbox::new(&mut ghost, "ghost A"))
                .on_hover_text("Show A as a translucent ghost at B's pose in the 3D view")
                .changed()
            {
                actions.push(Action::SetGhost(ghost));
            }
            if ui
                .button("A/B maps")
                .on_hover_text(
                    "Show the Designs A and B pane: A's and B's workspace maps side by side, \
                     their difference, and a designs CSV as a Pareto plot whose points load as B",
                )
                .clicked()
            {
                actions.push(Action::ShowPane(crate::ui::workbench::Pane::Compare));
            }
        });
    }

    /// A against the current design B, index by index.
    fn table_ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let Some(rows) = self.comparison(session) else {
            return;
        };
        let show =
            |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| prsviz_core::human::fit(x, 4, 9));
        if let Some(a) = session.design_a() {
            let text = format!("A: {}", a.name);
            ui.add(
                egui::Label::new(egui::RichText::new(&text).strong())
                    .truncate()
                    .show_tooltip_when_elided(false),
            )
            .on_hover_text(text);
        }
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
                    ui.label(design::index_label(name).unwrap_or(name))
                        .on_hover_text(format!("`{name}` in designs CSVs and JSON"));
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

/// Why an edit of the field at `field` was refused, in a frame painted just under it, over
/// what is below (so that nothing moves), as wide as the inspector.
fn refusal(ui: &egui::Ui, field: &egui::Response, why: &str) {
    let width = ui.max_rect().width();
    egui::Area::new(field.id.with("refused"))
        .order(egui::Order::Foreground)
        .fixed_pos(egui::pos2(ui.max_rect().left(), field.rect.bottom() + 2.0))
        .interactable(false)
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_max_width(width - 16.0);
                ui.add(
                    egui::Label::new(egui::RichText::new(format!("⚠ {why}")).color(WARNING)).wrap(),
                );
            });
        });
}

impl Panel for DesignPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        self.draw(ui, cx);
    }
}
