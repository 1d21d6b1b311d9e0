//! The window's fonts.

use eframe::egui;

/// Adds DejaVu Sans behind egui's fonts, for the symbols they lack (▶ ⏸ ← → ⁻ᵀ ∈ ⚠).
pub fn install_fonts(ctx: &egui::Context) {
    let mut fonts = egui::FontDefinitions::default();
    fonts.font_data.insert(
        "dejavu".into(),
        std::sync::Arc::new(egui::FontData::from_static(
            prsviz_render::overlay::FONT_TTF,
        )),
    );
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts
            .families
            .entry(family)
            .or_default()
            .push("dejavu".into());
    }
    ctx.set_fonts(fonts);
}
