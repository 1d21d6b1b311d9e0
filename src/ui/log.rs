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
    /// How many times it came in a row (a drag refused at every frame is one entry).
    pub repeats: u32,
    /// What it is one of: the next entry of the same kind, right after it, replaces it
    /// (counted in `repeats`) rather than adding a line. `None`: only the same text does.
    pub kind: Option<String>,
    /// The state of the model it is about (a refusal says what stays): its notification over
    /// the view goes as soon as the model changes from it. `None`: it never goes stale.
    pub about: Option<u64>,
}

impl Entry {
    /// Its text, with how many times it came when more than once.
    pub fn shown(&self) -> String {
        if self.repeats > 1 {
            format!("{} (×{})", self.text, self.repeats)
        } else {
            self.text.clone()
        }
    }
}

/// The notifications of this run, newest last.
#[derive(Default)]
pub struct Log {
    entries: VecDeque<Entry>,
}

/// The time of day now, `HH:MM:SS` UTC (the file names' stamps are UTC too).
fn clock_now() -> String {
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    // `2026-12-22T04:55:15Z`: the part between `T` and `Z`.
    now.get(11..19).unwrap_or("00:00:00").to_owned()
}

impl Log {
    /// Adds a notification; one with the text and level of the latest entry is that entry
    /// again (counted, and shown anew).
    pub fn push(&mut self, level: Level, text: impl Into<String>) {
        self.push_entry(level, text.into(), None, None);
    }

    /// Adds a notification of a `kind` about the model's state `about` (see [`Entry`]): the
    /// latest entry, when of the same kind, is replaced by it and counted.
    pub fn push_about(&mut self, level: Level, kind: &str, about: u64, text: impl Into<String>) {
        self.push_entry(level, text.into(), Some(kind.to_owned()), Some(about));
    }

    fn push_entry(&mut self, level: Level, text: String, kind: Option<String>, about: Option<u64>) {
        if let Some(last) = self.entries.back_mut()
            && last.level == level
            && (last.text == text || (kind.is_some() && last.kind == kind))
        {
            last.text = text;
            last.kind = kind;
            last.about = about;
            last.repeats += 1;
            last.at = Instant::now();
            last.clock = clock_now();
            return;
        }
        if self.entries.len() == MAX_ENTRIES {
            self.entries.pop_front();
        }
        self.entries.push_back(Entry {
            level,
            text,
            at: Instant::now(),
            clock: clock_now(),
            repeats: 1,
            kind,
            about,
        });
    }

    pub fn latest(&self) -> Option<&Entry> {
        self.entries.back()
    }

    pub fn entries(&self) -> impl DoubleEndedIterator<Item = &Entry> {
        self.entries.iter()
    }

    /// The notification to show over the view now, with the model in state `now` (see
    /// [`Entry::about`]), and how long until it goes.
    pub fn toast(&self, now: u64) -> Option<(&Entry, Duration)> {
        let e = self.latest()?;
        let left = TOAST_SECS - e.at.elapsed().as_secs_f64();
        (left > 0.0 && e.about.is_none_or(|a| a == now)).then(|| (e, Duration::from_secs_f64(left)))
    }

    /// Paints the current notification (with the model in state `now`) over `rect` (the 3D
    /// view), wrapped to its width, its bottom at `bottom` (above the view's own warnings);
    /// asks for a repaint when it is due to go.
    pub fn toast_ui(&self, ui: &egui::Ui, rect: egui::Rect, bottom: f32, now: u64) {
        let Some((entry, left)) = self.toast(now) else {
            return;
        };
        ui.ctx().request_repaint_after(left);
        let colour = match entry.level {
            Level::Info => ui.visuals().strong_text_color(),
            Level::Warning => super::panels::WARNING,
        };
        // Left of the colour bar and its labels (the right 120 points), as the warnings.
        let width = (rect.width() - 72.0 - 120.0).max(80.0);
        let galley = ui.painter().layout(
            entry.shown(),
            egui::FontId::proportional(14.0),
            colour,
            width - 16.0,
        );
        let size = galley.size() + egui::vec2(16.0, 12.0);
        let at = egui::pos2(rect.left() + 72.0, (bottom - size.y).max(rect.top() + 4.0));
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
                        let text = egui::RichText::new(e.shown());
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
