//! The help overlay (`?` or F1): every shortcut and what the numbers mean.

use eframe::egui;

use crate::ui::terms::{DET_J_HELP, DOMINANCE_HELP, ICI_HELP, SIMULATION_HELP, WARNING_HELP};

/// Every shortcut, as the overlay lists it (docs/visualiser.md lists the same).
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("space", "play or pause the trajectory"),
    ("← / →", "step the trajectory by a hundredth"),
    ("R", "reset the camera"),
    ("O", "orthographic or perspective"),
    ("S", "save the whole window as a PNG"),
    ("? or F1", "this help"),
    ("Escape", "leave a text field; close this help"),
    ("Ctrl+Q", "quit"),
    ("drag", "orbit the camera"),
    ("shift + drag, middle drag", "pan"),
    ("wheel, right drag", "zoom"),
    ("Enter in a file field", "load that file"),
];

/// Shows the overlay while `open`; Escape or the button closes it.
pub fn ui(ctx: &egui::Context, open: &mut bool) {
    if !*open {
        return;
    }
    if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        *open = false;
        return;
    }
    egui::Window::new("prsviz — help")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .open(open)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (key, what) in SHORTCUTS {
                    ui.strong(*key);
                    ui.label(*what);
                    ui.end_row();
                }
            });
            ui.separator();
            for (name, text) in [
                ("ICI", ICI_HELP),
                ("M_i", DOMINANCE_HELP),
                ("det J", DET_J_HELP),
                ("warnings", WARNING_HELP),
                ("simulation", SIMULATION_HELP),
            ] {
                ui.horizontal_wrapped(|ui| {
                    ui.strong(name);
                    ui.label(text);
                });
            }
        });
}
