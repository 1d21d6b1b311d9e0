//! The 3D view: the renderer's frame of the current pose in a texture the window shows, with
//! orbit, pan and zoom, the colour bar and the warnings over it. Screenshots render with the
//! window's own device.

use eframe::egui::{self, Color32, Sense};
use eframe::egui_wgpu::{self, wgpu};

use super::leg_colour;
use crate::ui::paint::{self, WindowPipelines};
use crate::ui::session::Session;
use crate::ui::state::Settings;
use prsviz_render::frames::{self, Frame, FrameStyle};
use prsviz_render::overlay::{ColourBarLayout, OverlayInfo};
use prsviz_render::scene::Scene;
use prsviz_render::{
    Antialiasing, Camera, Gpu, IciColormap, Renderer, Shading, ViewTarget, palette,
};

/// What a drawn view shows; it is drawn again only when this changes.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Shows {
    generation: u64,
    mechanism: u64,
    /// The version of the design drawn as a ghost, if one is.
    ghost: Option<u64>,
    camera: Camera,
    size: (u32, u32),
    antialiasing: Antialiasing,
}

/// The view's target and the bind group that shows it.
struct Shown {
    target: ViewTarget,
    bind_group: wgpu::BindGroup,
    shows: Option<Shows>,
    scene: Scene,
    info: OverlayInfo,
}

/// The 3D view's GPU state (none in a detached app without a renderer).
pub struct View3d {
    renderer: Option<Renderer>,
    /// The adapter is a CPU (lavapipe, llvmpipe): the view is drawn cheaper while playing.
    software_rasteriser: bool,
    shown: Option<Shown>,
    /// The readback target of screenshots.
    screenshot_target: Option<ViewTarget>,
    /// Where the view's warnings begin, from the top, as last drawn: notifications go above.
    overlay_top: Option<f32>,
}

impl View3d {
    /// The view on the window's render state; `None` (a detached app in tests) has no renderer.
    pub fn new(render_state: Option<&egui_wgpu::RenderState>) -> Self {
        Self {
            renderer: render_state.map(|rs| {
                WindowPipelines::install(rs);
                Renderer::new(&rs.device)
            }),
            software_rasteriser: render_state
                .is_some_and(|rs| rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu),
            shown: None,
            screenshot_target: None,
            overlay_top: None,
        }
    }

    /// Whether the window draws on a CPU adapter (lavapipe, llvmpipe).
    pub fn software_rasteriser(&self) -> bool {
        self.software_rasteriser
    }

    /// The frame size and sampling: on a software rasteriser, while a trajectory plays, half
    /// resolution (a quarter of the pixels; the blit scales it up) and one sample a pixel, so
    /// the frame rate keeps up; the still frame is sharp and antialiased again the moment
    /// playback stops. A GPU draws every frame whole.
    fn resolution(&self, ui: &egui::Ui, playing: bool) -> ((u32, u32), Antialiasing) {
        let (scale, antialiasing) = if self.software_rasteriser && playing {
            (0.5, Antialiasing::Off)
        } else {
            (1.0, Antialiasing::Msaa4)
        };
        let size = ui.available_size();
        let ppp = ui.ctx().pixels_per_point() * scale;
        let px = (
            (size.x * ppp).max(16.0) as u32,
            (size.y * ppp).max(16.0) as u32,
        );
        (px, antialiasing)
    }

    fn draw(
        &mut self,
        ui: &mut egui::Ui,
        frame: &eframe::Frame,
        session: &Session,
        colormap: &IciColormap,
        settings: &Settings,
    ) -> Option<Camera> {
        let (mut px, antialiasing) = self.resolution(ui, session.is_moving());
        // A layout that breathes by a pixel (a panel edge rounding one way, then the other)
        // keeps the target it has: re-making it would redraw the view every frame.
        if let Some(shown) = &self.shown {
            let (w, h) = shown.target.size();
            if w.abs_diff(px.0) <= 2 && h.abs_diff(px.1) <= 2 {
                px = (w, h);
            }
        }
        let (Some(rs), Some(renderer)) = (frame.wgpu_render_state(), self.renderer.as_mut()) else {
            ui.label("No wgpu render state: the 3D view needs the wgpu renderer.");
            return None;
        };
        let Ok(kin) = &session.view().kinematics else {
            ui.label("the pose is unreachable");
            return None;
        };
        let shows = Shows {
            generation: session.view().generation,
            mechanism: session.mechanism_version(),
            ghost: ghost(session, settings.ghost).map(|_| session.design_a_version()),
            camera: settings.camera,
            size: px,
            antialiasing,
        };
        let style = FrameStyle {
            width: px.0,
            height: px.1,
            camera: shows.camera,
            colormap: *colormap,
            ghost: ghost(session, settings.ghost),
            ..Default::default()
        };
        let compose = || {
            let coupling = session.view().analysis.map(|a| a.coupling);
            frames::compose_analysed(session.mechanism(), kin, coupling, None, &style)
        };
        if self.shown.as_ref().is_none_or(|s| s.target.size() != px) {
            let Ok(target) = ViewTarget::new(&rs.device, px.0, px.1) else {
                ui.label("The view is larger than the GPU allows.");
                return None;
            };
            let bind_group = {
                let egui_renderer = rs.renderer.read();
                let Some(pipelines) = egui_renderer.callback_resources.get::<WindowPipelines>()
                else {
                    ui.label("The window's pipelines are missing.");
                    return None;
                };
                pipelines.bind_view(&rs.device, target.view())
            };
            let (scene, info) = compose();
            self.shown = Some(Shown {
                target,
                bind_group,
                shows: None,
                scene,
                info,
            });
        }
        let Some(shown) = &mut self.shown else {
            return None;
        };
        if shown.shows != Some(shows) {
            (shown.scene, shown.info) = compose();
            renderer.render(
                &rs.device,
                &rs.queue,
                &shown.target.frame(antialiasing),
                &shown.scene,
                &shows.camera,
                Shading::Lit,
            );
            shown.shows = Some(shows);
        }
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        ui.painter()
            .add(paint::show_view(rect, shown.bind_group.clone()));
        let mut camera = settings.camera;
        steer(ui, &response, &mut camera, &shown.scene);
        let painter = ui.painter_at(response.rect);
        leg_numbers(&painter, response.rect, px, &shown.info);
        limit_marks(&painter, response.rect, px, &shown.info);
        axis_triad(&painter, response.rect, &camera);
        colour_bar(&painter, response.rect, colormap, &shown.info);
        self.overlay_top = Some(warnings(&painter, response.rect, &session.view().warnings));
        // A view drawn cheap while the pose moved is drawn again in full once it rests: one
        // more frame a quarter second on, which finds it still (an idle window then draws no
        // frame at all).
        if matches!(antialiasing, Antialiasing::Off) {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(250));
        }
        (camera != settings.camera).then_some(camera)
    }

    /// The headless still of the current pose with the window's camera, rendered on the
    /// window's device (no second GPU device is opened).
    pub fn screenshot(
        &mut self,
        frame: &eframe::Frame,
        session: &Session,
        colormap: &IciColormap,
        settings: &Settings,
    ) -> anyhow::Result<Frame> {
        let (Some(rs), Some(renderer)) = (frame.wgpu_render_state(), self.renderer.as_mut()) else {
            anyhow::bail!("the window has no wgpu renderer");
        };
        let style = FrameStyle {
            camera: settings.camera,
            colormap: *colormap,
            ghost: ghost(session, settings.ghost),
            ..Default::default()
        };
        let view = session.view();
        let kin = view
            .kinematics
            .as_ref()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let coupling = view.analysis.map(|a| a.coupling);
        let (scene, info) =
            frames::compose_analysed(session.mechanism(), kin, coupling, view.time_secs, &style);
        let mut gpu = Gpu {
            device: &rs.device,
            queue: &rs.queue,
            renderer,
            target: &mut self.screenshot_target,
        };
        Ok(frames::render_composed(&mut gpu, &scene, &info, &style)?)
    }
}

/// The design drawn as a ghost: A, when one is pinned and the ghost is on (`shown`).
pub fn ghost(
    session: &Session,
    shown: bool,
) -> Option<std::sync::Arc<prsviz_core::model::Mechanism>> {
    session.design_a_shared().filter(|_| shown)
}

/// Orbit with the left button; pan with the middle button or shift + left; zoom with the wheel
/// or the right button.
fn steer(ui: &egui::Ui, response: &egui::Response, camera: &mut Camera, scene: &Scene) {
    let shift = ui.input(|i| i.modifiers.shift);
    let panning = response.dragged_by(egui::PointerButton::Middle)
        || (shift && response.dragged_by(egui::PointerButton::Primary));
    if panning {
        let d = response.drag_delta();
        let distance = camera.distance(scene);
        let az = camera.azimuth_deg.to_radians();
        let el = camera.elevation_deg.to_radians();
        // Screen right and up in the world, at the target.
        let right = glam::Vec3::new(-az.sin(), az.cos(), 0.0);
        let up = glam::Vec3::new(-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos());
        let per_px = distance * (0.5 * camera.fov_y_deg.to_radians()).tan() * 2.0
            / response.rect.height().max(1.0);
        let target = camera.target_m.unwrap_or(scene.focus);
        camera.target_m = Some(target - right * d.x * per_px + up * d.y * per_px);
    } else if response.dragged_by(egui::PointerButton::Primary) {
        let d = response.drag_delta();
        camera.azimuth_deg -= d.x * 0.4;
        camera.elevation_deg = (camera.elevation_deg + d.y * 0.3).clamp(-5.0, 89.0);
    }
    let scroll = ui.input(|i| i.smooth_scroll_delta.y)
        + if response.dragged_by(egui::PointerButton::Secondary) {
            -response.drag_delta().y
        } else {
            0.0
        };
    if response.hovered() && scroll != 0.0 {
        let d = camera.distance(scene) * (-scroll * 0.002).exp();
        camera.distance_m = Some(d.clamp(0.05, 5.0));
    }
}

/// The ICI colour bar at the view's right, laid out as the headless frames lay it out
/// ([`ColourBarLayout`]), with ticks over the colour map's range and a mark for each leg's
/// value; its text is never smaller than 12 points.
fn colour_bar(
    painter: &egui::Painter,
    rect: egui::Rect,
    colormap: &IciColormap,
    info: &OverlayInfo,
) {
    let scale = ColourBarLayout::scale_for(rect.height(), 0.75);
    let label_font = egui::FontId::proportional(16.0 * scale);
    let label_w = painter
        .layout_no_wrap("0.00".into(), label_font.clone(), Color32::PLACEHOLDER)
        .size()
        .x;
    let layout = ColourBarLayout::new(rect.width(), rect.height(), scale, label_w);
    let bar = egui::Rect::from_min_size(
        rect.min + egui::vec2(layout.x, layout.y),
        egui::vec2(layout.w, layout.h),
    );
    let steps = 64;
    for k in 0..steps {
        let u = 1.0 - k as f64 / (steps - 1) as f64;
        let ici = colormap.min + u * (colormap.max - colormap.min);
        let [r, g, b] = colormap.srgb8(ici);
        let y0 = bar.top() + bar.height() * k as f32 / steps as f32;
        painter.rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(bar.left(), y0),
                egui::pos2(bar.right(), y0 + bar.height() / steps as f32 + 0.5),
            ),
            0.0,
            Color32::from_rgb(r, g, b),
        );
    }
    let ink = super::srgb(palette::INK);
    let muted = super::srgb(palette::MUTED);
    if let Some(name) = &info.ghost {
        let y = bar.bottom() + 30.0 * scale;
        let galley = painter.layout_no_wrap(
            format!("ghost: A, {name}"),
            egui::FontId::proportional(13.0_f32.max(16.0 * scale)),
            ink,
        );
        let at = egui::pos2(rect.right() - 12.0 - galley.size().x, y);
        painter.rect_filled(
            egui::Rect::from_min_size(at - egui::vec2(16.0, -2.0), egui::vec2(11.0, 11.0)),
            1.0,
            super::srgb(palette::GHOST),
        );
        painter.galley(at, galley, ink);
    }
    painter.text(
        bar.center_top() - egui::vec2(0.0, 6.0 * scale),
        egui::Align2::CENTER_BOTTOM,
        "ICI",
        egui::FontId::proportional(layout.title_size),
        ink,
    );
    for (y, label) in layout.ticks(colormap) {
        let y = rect.top() + y;
        painter.line_segment(
            [
                egui::pos2(bar.right(), y),
                egui::pos2(bar.right() + 5.0 * scale, y),
            ],
            egui::Stroke::new(1.0, muted),
        );
        painter.text(
            egui::pos2(bar.right() + 9.0 * scale, y),
            egui::Align2::LEFT_CENTER,
            label,
            label_font.clone(),
            muted,
        );
    }
    if let Some((ici, _)) = info.coupling {
        // Legs whose marks would overlap share one label ("2 3 ▶"), in the first one's colour.
        for (y, legs) in layout.leg_groups(colormap, ici) {
            let y = rect.top() + y;
            let mut job = egui::text::LayoutJob::default();
            for (k, &i) in legs.iter().enumerate() {
                let sep = if k == 0 { "" } else { " " };
                job.append(
                    &format!("{sep}{}", i + 1),
                    0.0,
                    egui::TextFormat::simple(label_font.clone(), leg_colour(i)),
                );
            }
            job.append(
                " ▶",
                0.0,
                egui::TextFormat::simple(label_font.clone(), leg_colour(legs[0])),
            );
            let galley = painter.layout_job(job);
            let at = egui::pos2(
                bar.left() - 4.0 - galley.size().x,
                y - 0.5 * galley.size().y,
            );
            painter.galley(at, galley, Color32::PLACEHOLDER);
        }
    }
}

/// Each leg's number beside its slider, where the renderer projected it (in the target's
/// pixels, scaled to the view's rectangle), as the headless frames have them.
fn leg_numbers(painter: &egui::Painter, rect: egui::Rect, px: (u32, u32), info: &OverlayInfo) {
    for (i, at) in info.leg_labels.iter().enumerate() {
        let Some((x, y)) = at else { continue };
        let p = rect.min
            + egui::vec2(
                x / px.0 as f32 * rect.width(),
                y / px.1 as f32 * rect.height(),
            )
            + egui::vec2(14.0, 0.0);
        let font = egui::FontId::proportional(16.0);
        halo_text(
            painter,
            p,
            egui::Align2::LEFT_CENTER,
            &(i + 1).to_string(),
            &font,
            Color32::from_gray(30),
        );
    }
}

/// Text with a white halo (readable over the scene's light floor and dark parts alike),
/// anchored at `p` by `align`.
fn halo_text(
    painter: &egui::Painter,
    p: egui::Pos2,
    align: egui::Align2,
    text: &str,
    font: &egui::FontId,
    colour: Color32,
) {
    for d in [
        egui::vec2(1.0, 1.0),
        egui::vec2(-1.0, -1.0),
        egui::vec2(1.0, -1.0),
        egui::vec2(-1.0, 1.0),
    ] {
        painter.text(p + d, align, text, font.clone(), Color32::WHITE);
    }
    painter.text(p, align, text, font.clone(), colour);
}

/// A built machine's marks (docs/real-machine.md), where the renderer projected them: a ring
/// on each joint at or near its limit with its angle, and a line between the two parts that
/// come closest with the clearance; amber near a limit, the warning colour beyond it. Each
/// label takes the first place beside its mark that no earlier mark or label covers
/// ([`prsviz_render::overlay::label_place`], as the headless frames place theirs).
fn limit_marks(painter: &egui::Painter, rect: egui::Rect, px: (u32, u32), info: &OverlayInfo) {
    let to_view = |(x, y): (f32, f32)| {
        rect.min
            + egui::vec2(
                x / px.0 as f32 * rect.width(),
                y / px.1 as f32 * rect.height(),
            )
    };
    let amber = super::srgb(prsviz_render::palette::NEAR_LIMIT);
    let font = egui::FontId::proportional(14.0);
    let mut taken: Vec<egui::Rect> = Vec::new();
    let mut lines: Vec<[f32; 4]> = Vec::new();
    for m in &info.marks {
        let colour = if m.broken { super::WARNING } else { amber };
        let at = to_view(m.at);
        let anchor = match m.to {
            Some(to) => {
                let to = to_view(to);
                painter.line_segment([at, to], egui::Stroke::new(2.0, colour));
                for p in [at, to] {
                    painter.circle_filled(p, 3.0, colour);
                }
                lines.push([at.x, at.y, to.x, to.y]);
                egui::pos2(0.5 * (at.x + to.x), 0.5 * (at.y + to.y))
            }
            None => {
                painter.circle_stroke(at, 9.0, egui::Stroke::new(2.0, colour));
                taken.push(egui::Rect::from_center_size(at, egui::vec2(22.0, 22.0)));
                at
            }
        };
        let size = painter
            .layout_no_wrap(m.text.clone(), font.clone(), colour)
            .size();
        let boxes: Vec<[f32; 4]> = taken
            .iter()
            .map(|r| [r.min.x, r.min.y, r.max.x, r.max.y])
            .collect();
        let (x, y) = prsviz_render::overlay::label_place(
            (anchor.x, anchor.y),
            (size.x, size.y),
            (0.0, 0.0),
            (12.0, 6.0),
            &boxes,
            &lines,
            4.0,
        );
        let place = egui::pos2(x, y);
        taken.push(egui::Rect::from_min_size(place, size));
        halo_text(
            painter,
            place,
            egui::Align2::LEFT_TOP,
            &m.text,
            &font,
            colour,
        );
    }
}

/// The world axes X (red), Y (green), Z (blue) as the camera sees them, at the view's bottom
/// left.
fn axis_triad(painter: &egui::Painter, rect: egui::Rect, camera: &Camera) {
    let az = camera.azimuth_deg.to_radians();
    let el = camera.elevation_deg.to_radians();
    // Screen right and up in world coordinates (the orbit camera looks at its target).
    let right = glam::Vec3::new(-az.sin(), az.cos(), 0.0);
    let up = glam::Vec3::new(-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos());
    let origin = egui::pos2(rect.left() + 44.0, rect.bottom() - 44.0);
    let length = 28.0;
    for (axis, name, colour) in [
        (glam::Vec3::X, "X", Color32::from_rgb(0xd6, 0x27, 0x28)),
        (glam::Vec3::Y, "Y", Color32::from_rgb(0x2c, 0xa0, 0x2c)),
        (glam::Vec3::Z, "Z", Color32::from_rgb(0x1f, 0x5f, 0xd0)),
    ] {
        let d = egui::vec2(axis.dot(right), -axis.dot(up)) * length;
        painter.line_segment([origin, origin + d], egui::Stroke::new(2.0, colour));
        painter.text(
            origin + d * 1.3,
            egui::Align2::CENTER_CENTER,
            name,
            egui::FontId::proportional(12.0),
            colour,
        );
    }
}

/// The warnings at the view's bottom left, the newest lowest, each wrapped to the room left of
/// the colour bar (never cut at the view's edge); returns the top of the topmost (the
/// notification over the view goes above it).
fn warnings(painter: &egui::Painter, rect: egui::Rect, warnings: &[String]) -> f32 {
    let left = rect.left() + 96.0;
    // The colour bar and its labels take the right 120 points.
    let width = (rect.right() - 120.0 - left).max(120.0);
    let mut y = rect.bottom() - 12.0;
    for w in warnings.iter().rev() {
        let galley = painter.layout(
            format!("⚠ {w}"),
            egui::FontId::proportional(15.0),
            super::WARNING,
            width,
        );
        y -= galley.size().y;
        painter.galley(egui::pos2(left, y), galley, super::WARNING);
        y -= 4.0;
    }
    y
}

impl View3d {
    /// Forgets where the warnings were (called before each draw: a view not drawn has none).
    pub fn overlay_cleared(&mut self) {
        self.overlay_top = None;
    }

    /// Where the view's warnings begin, from the top, as last drawn (for tests).
    pub fn warnings_top(&self) -> Option<f32> {
        self.overlay_top
    }

    /// Where the notification over the view ends, at the bottom: above the view's warnings
    /// (12 points above the bottom when there are none, or no view was drawn).
    pub fn toast_bottom(&self, rect: egui::Rect) -> f32 {
        self.overlay_top.unwrap_or(rect.bottom() - 12.0) - 8.0
    }
}

impl crate::ui::context::Panel for View3d {
    /// The 3D view; an orbit, pan or zoom asks the app for the new camera.
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        let Some(frame) = cx.frame else {
            ui.label("No window frame: the 3D view needs the window's renderer.");
            return;
        };
        if let Some(camera) = self.draw(ui, frame, cx.session, cx.colormap, cx.settings) {
            cx.act(crate::ui::context::Action::SetCamera(camera));
        }
    }
}
