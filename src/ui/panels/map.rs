//! The workspace map: the largest ICI over (α, β), computed on a worker thread whenever the
//! mechanism changes (it does not depend on z); a click moves the platform to that tilt.

use std::sync::mpsc;

use eframe::egui::{self, Color32, Sense, Vec2};

use crate::model::{AnalysisOptions, Mechanism, Pose};
use crate::render::IciColormap;
use crate::sweep::{self, Axis, TiltCell};
use crate::ui::session::Session;

/// The map's range: ±45° in α and β.
pub const MAP_HALF_DEG: f64 = 45.0;
/// Cells on each side.
pub const MAP_CELLS: usize = 121;

/// The map's texture and the job computing the next one.
#[derive(Default)]
pub struct WorkspaceMap {
    texture: Option<egui::TextureHandle>,
    job: Option<mpsc::Receiver<Vec<TiltCell>>>,
    /// The mechanism version the texture (or the job) is of.
    of_version: Option<u64>,
}

impl WorkspaceMap {
    /// Whether the map has been computed.
    pub fn ready(&self) -> bool {
        self.texture.is_some()
    }

    /// Whether a worker is computing it (the window keeps repainting to pick it up).
    pub fn computing(&self) -> bool {
        self.job.is_some()
    }

    /// Starts the computation for the session's mechanism, if it is not the one shown.
    pub fn follow(&mut self, session: &Session) {
        let version = session.mechanism_version();
        if self.of_version == Some(version) {
            return;
        }
        self.of_version = Some(version);
        self.texture = None;
        self.job = Some(start(session.mechanism().clone()));
    }

    fn poll(&mut self, ctx: &egui::Context, colormap: &IciColormap) {
        let Some(rx) = &self.job else { return };
        let Ok(cells) = rx.try_recv() else { return };
        self.job = None;
        // Image rows run top to bottom: β from +45° down; columns α from −45°.
        let mut rgba = Vec::with_capacity(MAP_CELLS * MAP_CELLS * 4);
        for row in 0..MAP_CELLS {
            let j = MAP_CELLS - 1 - row;
            for i in 0..MAP_CELLS {
                let r = &cells[i * MAP_CELLS + j].result;
                let c = if r.reachable && r.regular {
                    colormap.srgb8(r.ici[0].max(r.ici[1]).max(r.ici[2]))
                } else {
                    [0xd5, 0xd7, 0xdb]
                };
                rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        let image = egui::ColorImage::from_rgba_unmultiplied([MAP_CELLS, MAP_CELLS], &rgba);
        self.texture =
            Some(ctx.load_texture("workspace-map", image, egui::TextureOptions::NEAREST));
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session, colormap: &IciColormap) {
        self.follow(session);
        self.poll(ui.ctx(), colormap);
        ui.label(format!("largest ICI, α, β ∈ ±{MAP_HALF_DEG}°"));
        let Some(tex) = &self.texture else {
            ui.label("computing…");
            return;
        };
        let side = ui
            .available_height()
            .min(ui.available_width())
            .clamp(80.0, 240.0);
        let response = ui
            .add(
                egui::Image::new(egui::load::SizedTexture::new(tex.id(), Vec2::splat(side)))
                    .sense(Sense::click()),
            )
            .on_hover_text("Click to move the platform to that tilt");
        let rect = response.rect;
        let to_screen = |a: f64, b: f64| {
            egui::pos2(
                rect.left() + ((a + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.width(),
                rect.bottom() - ((b + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.height(),
            )
        };
        let pose = session.pose();
        let here = to_screen(pose.alpha_rad.to_degrees(), pose.beta_rad.to_degrees());
        ui.painter()
            .circle_stroke(here, 5.0, egui::Stroke::new(2.0, Color32::WHITE));
        ui.painter()
            .circle_stroke(here, 7.0, egui::Stroke::new(1.5, Color32::BLACK));
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
            && !session.is_playing()
        {
            let a = -MAP_HALF_DEG
                + (p.x - rect.left()) as f64 / rect.width() as f64 * 2.0 * MAP_HALF_DEG;
            let b = -MAP_HALF_DEG
                + (rect.bottom() - p.y) as f64 / rect.height() as f64 * 2.0 * MAP_HALF_DEG;
            session.move_to(Pose::new(a.to_radians(), b.to_radians(), pose.z_m));
        }
    }
}

/// The sweep over ±45° on a worker thread.
fn start(mech: Mechanism) -> mpsc::Receiver<Vec<TiltCell>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let axis = Axis {
            start: -MAP_HALF_DEG.to_radians(),
            stop: MAP_HALF_DEG.to_radians(),
            count: MAP_CELLS,
        };
        let _ = tx.send(sweep::analyse_tilts(
            &mech,
            &axis,
            &axis,
            &AnalysisOptions::default(),
        ));
    });
    rx
}
