//! What the window tells the user: each result of an action (a file saved, the printed
//! `prsviz render` command, a trajectory dropped or restored, a refusal) is a notification shown
//! for a few seconds over the bottom of the 3D view, where the user is looking, and kept in the
//! Log pane with its time, whole and copyable. Nothing in the inspector moves when one comes or
//! goes: notifications are painted over the view, never laid out among the controls.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use eframe::egui;

/// How long a notification stays over the view.
pub const TOAST_SECS: f64 = 8.0;

/// Entries the log keeps (the oldest go first): a long session's worth, a few hundred kB.
pub const MAX_ENTRIES: usize = 500;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
}

#[derive(Clone, Debug)]
pub struct Entry {
    pub level: Level,
    pub text: String,
    /// When it came (for the toast's age).
    pub at: Instant,
    /// The wall-clock time it came, `HH:MM:SS` UTC, as the log shows it.
    pub clock: String,
}

/// The notifications of this run, newest last.
#[derive(Default)]
pub struct Log {
    entries: VecDeque<Entry>,
}

fn clock_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let day = secs % 86_400;
    format!("{:02}:{:02}:{:02}", day / 3600, day / 60 % 60, day % 60)
}

impl Log {
    pub fn push(&mut self, level: Level, text: impl Into<String>) {
        if self.entries.len() == MAX_ENTRIES {
            self.entries.pop_front();
        }
        self.entries.push_back(Entry {
            level,
            text: text.into(),
            at: Instant::now(),
            clock: clock_now(),
        });
    }

    pub fn latest(&self) -> Option<&Entry> {
        self.entries.back()
    }

    pub fn entries(&self) -> impl DoubleEndedIterator<Item = &Entry> {
        self.entries.iter()
    }

    /// The notification to show over the view now, and how long until it goes.
    pub fn toast(&self) -> Option<(&Entry, Duration)> {
        let e = self.latest()?;
        let left = TOAST_SECS - e.at.elapsed().as_secs_f64();
        (left > 0.0).then(|| (e, Duration::from_secs_f64(left)))
    }

    /// Paints the current notification over the bottom of `rect` (the 3D view), wrapped to its
    /// width; asks for a repaint when it is due to go.
    pub fn toast_ui(&self, ui: &egui::Ui, rect: egui::Rect) {
        let Some((entry, left)) = self.toast() else {
            return;
        };
        ui.ctx().request_repaint_after(left);
        let colour = match entry.level {
            Level::Info => ui.visuals().strong_text_color(),
            Level::Warning => super::panels::WARNING,
        };
        let width = (rect.width() - 96.0).max(80.0);
        let galley = ui.painter().layout(
            entry.text.clone(),
            egui::FontId::proportional(14.0),
            colour,
            width - 16.0,
        );
        let size = galley.size() + egui::vec2(16.0, 12.0);
        let at = egui::pos2(rect.left() + 72.0, rect.bottom() - 12.0 - size.y);
        let frame = egui::Rect::from_min_size(at, size);
        let painter = ui.painter_at(rect);
        painter.rect_filled(
            frame,
            6.0,
            ui.visuals().extreme_bg_color.gamma_multiply(0.92),
        );
        painter.rect_stroke(
            frame,
            6.0,
            ui.visuals().window_stroke(),
            egui::StrokeKind::Inside,
        );
        painter.galley(at + egui::vec2(8.0, 6.0), galley, colour);
    }

    /// The Log pane: every notification with its time, newest at the bottom, each selectable
    /// and with a button that copies it whole.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let n = self.entries.len();
            ui.label(format!("{n} notification{}", if n == 1 { "" } else { "s" }));
            if ui
                .add_enabled(!self.entries.is_empty(), egui::Button::new("clear"))
                .clicked()
            {
                self.entries.clear();
            }
        });
        ui.separator();
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .stick_to_bottom(true)
            .show(ui, |ui| {
                for e in &self.entries {
                    ui.horizontal_top(|ui| {
                        ui.label(egui::RichText::new(&e.clock).monospace().weak());
                        if ui
                            .small_button("copy")
                            .on_hover_text("Copy this notification")
                            .clicked()
                        {
                            ui.ctx().copy_text(e.text.clone());
                        }
                        let text = egui::RichText::new(&e.text);
                        let text = match e.level {
                            Level::Info => text,
                            Level::Warning => text.color(super::panels::WARNING),
                        };
                        ui.add(egui::Label::new(text).selectable(true).wrap());
                    });
                }
            });
    }
}
