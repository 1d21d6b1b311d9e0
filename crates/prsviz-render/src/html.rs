//! One self-contained HTML page of a trajectory: the 3D mechanism drawn by three.js (bundled
//! into the page with its licence), coloured by the live ICI as the headless frames are, the
//! workspace map with the trajectory's path, the plots of ICI, τ and h, the readouts, and
//! play, pause, scrub, loop and speed. docs/html.md.
//!
//! The page shows the exported samples and nothing between them: each part's transform and
//! colour at every sample come from [`build_scene`](crate::build_scene) (the scene the wgpu
//! frames draw), the numbers from `export`'s rows. Time moves continuously; the pose shown is
//! the sample nearest to it. Nothing is fetched: the page's Content-Security-Policy allows no
//! request, and every byte it needs is inside it.

use std::sync::Arc;

use anyhow::{Context, Result, bail};
use base64::Engine;
use glam::Mat4;
use image::ImageEncoder;
use serde_json::{Value, json};

use super::camera::Camera;
use super::frames::{FrameStyle, compose};
use super::palette;
use super::scene::{IciColormap, Material, Part, Role, Shape};
use prsviz_core::export::ExportRecord;
use prsviz_core::model::{AnalysisOptions, Mechanism};
use prsviz_core::sweep::{Axis, analyse_tilts};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

/// three.js, the npm package `three` 0.170.0's `build/three.module.min.js` (vendor/three).
const THREE_JS: &str = include_str!("../../../vendor/three/three.module.min.js");
const THREE_LICENSE: &str = include_str!("../../../vendor/three/LICENSE");
const PAGE_JS: &str = include_str!("../html/page.js");
const PAGE_CSS: &str = include_str!("../html/page.css");

/// The most samples a page holds (each is about 1.2 KB of the page: 801 samples, the default of
/// `tilt-circle`, make a page of 1.68 MB; 20 001 about 24 MB).
pub const MAX_PAGE_SAMPLES: usize = 20_001;

/// The map's cells on each side (one every 2° over ±60°, as the window's crosstalk map).
pub const MAP_CELLS: usize = 61;
/// The map's range, ±60° in α and β (the window's).
pub const MAP_HALF_DEG: f64 = 60.0;

/// What the page shows and how.
#[derive(Clone, Debug)]
pub struct PageOptions {
    /// Samples over [0, duration], both ends included.
    pub samples: usize,
    /// The 3D view's size in CSS pixels.
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub colormap: IciColormap,
    /// A second design drawn as a translucent ghost at the same pose.
    pub ghost: Option<Arc<Mechanism>>,
    /// The page's title (default: the trajectory's name and the mechanism's).
    pub title: Option<String>,
}

impl Default for PageOptions {
    fn default() -> Self {
        Self {
            samples: 301,
            width: 800,
            height: 500,
            camera: Camera::default(),
            colormap: IciColormap::default(),
            ghost: None,
            title: None,
        }
    }
}

fn shape_name(shape: Shape) -> &'static str {
    match shape {
        Shape::Cylinder => "cylinder",
        Shape::Sphere => "sphere",
        Shape::Cube => "cube",
    }
}

fn material_name(material: Material) -> &'static str {
    match material {
        Material::Lit => "lit",
        Material::Floor => "floor",
        Material::Ghost => "ghost",
    }
}

/// The 3×4 affine part of a transform, column by column (three.js `Matrix4.set` takes rows:
/// the page transposes).
fn affine(m: &Mat4) -> [f32; 12] {
    let c = m.to_cols_array();
    [
        c[0], c[1], c[2], c[4], c[5], c[6], c[8], c[9], c[10], c[12], c[13], c[14],
    ]
}

fn srgb_bytes(c: glam::Vec3) -> [u8; 3] {
    let s = super::scene::linear_to_srgb(c);
    [s.x, s.y, s.z].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The HTML text of the page of `traj` on `mech`.
pub fn page(mech: &Mechanism, traj: &TrajectoryFile, options: &PageOptions) -> Result<String> {
    let n = options.samples;
    if !(2..=MAX_PAGE_SAMPLES).contains(&n) {
        bail!("a page holds 2 to {MAX_PAGE_SAMPLES} samples, not {n}");
    }
    let times = traj.sample_times(n);
    // A stop ([`prsviz_core::interrupt`]) is seen at every sample of each pass.
    let stop = || prsviz_core::interrupt::check(|| "while making the page".into());
    let rows: Vec<ExportRecord> = times
        .iter()
        .map(|&t| {
            stop()?;
            ExportRecord::at(mech, traj, t)
        })
        .collect::<Result<_>>()
        .with_context(|| format!("trajectory `{}` on `{}`", traj.name(), mech.name))?;
    // The rails as long in every sample as the highest slider needs (as a frame sequence).
    let highest = rows
        .iter()
        .flat_map(|r| [r.h1, r.h2, r.h3])
        .fold(f64::MIN, f64::max);
    let style = FrameStyle {
        width: options.width,
        height: options.height,
        camera: options.camera,
        colormap: options.colormap,
        highest_slider_m: Some(highest),
        ghost: options.ghost.clone(),
        ..Default::default()
    };
    let mut scenes = Vec::with_capacity(n);
    let mut warnings: Vec<Vec<String>> = Vec::with_capacity(n);
    for r in &rows {
        stop()?;
        let pose = prsviz_core::model::Pose::new(r.alpha, r.beta, r.z);
        let (scene, info) = compose(mech, pose, Some(r.t), &style)?;
        scenes.push(scene);
        warnings.push(info.warnings);
    }
    // The parts of the first scene: those the same in every sample are drawn once; the rest
    // carry their transform (and, where it changes, their colour) at every sample. A ghost
    // that cannot stand at a sample has no parts there: its parts are hidden at that sample.
    let first = &scenes[0];
    let base_count = first.parts.iter().filter(|p| p.role != Role::Ghost).count();
    let ghost_template: Option<Vec<Part>> = scenes
        .iter()
        .map(|s| {
            s.parts
                .iter()
                .filter(|p| p.role == Role::Ghost)
                .copied()
                .collect::<Vec<_>>()
        })
        .find(|g| !g.is_empty());
    let template: Vec<Part> = first
        .parts
        .iter()
        .filter(|p| p.role != Role::Ghost)
        .copied()
        .chain(ghost_template.iter().flatten().copied())
        .collect();
    let part_at = |s: &super::scene::Scene, k: usize| -> Option<Part> {
        if k < base_count {
            s.parts.get(k).copied().filter(|p| p.role != Role::Ghost)
        } else {
            s.parts
                .iter()
                .filter(|p| p.role == Role::Ghost)
                .nth(k - base_count)
                .copied()
        }
    };
    let mut parts_json = Vec::new();
    let mut moving_bytes: Vec<u8> = Vec::new();
    let mut colour_bytes: Vec<u8> = Vec::new();
    let (mut moving, mut coloured) = (Vec::new(), Vec::new());
    for (k, p) in template.iter().enumerate() {
        stop()?;
        let at: Vec<Option<Part>> = scenes.iter().map(|s| part_at(s, k)).collect();
        let fixed_place = at
            .iter()
            .all(|q| q.is_some_and(|q| q.world_from_part == p.world_from_part));
        let fixed_colour = at.iter().all(|q| q.is_none_or(|q| q.colour == p.colour));
        parts_json.push(json!({
            "shape": shape_name(p.shape),
            "material": material_name(p.material),
            "role": format!("{:?}", p.role),
            "colour": srgb_bytes(p.colour),
            "affine": affine(&p.world_from_part),
            "moving": !fixed_place,
            "coloured": !fixed_colour,
        }));
        if !fixed_place {
            moving.push(k);
        }
        if !fixed_colour {
            coloured.push(k);
        }
    }
    for s in &scenes {
        stop()?;
        for &k in &moving {
            // A part that is not there at this sample: a zero transform (nothing is drawn).
            let m = part_at(s, k).map_or([0.0; 12], |q| affine(&q.world_from_part));
            moving_bytes.extend(m.iter().flat_map(|v| v.to_le_bytes()));
        }
        for &k in &coloured {
            let c = part_at(s, k).map_or([0; 3], |q| srgb_bytes(q.colour));
            colour_bytes.extend(c);
        }
    }
    // The camera of the first scene (the rails' height fixed, every scene frames alike).
    let target = options.camera.target_m.unwrap_or(first.focus);
    let eye = options.camera.eye(first);
    let distance = options.camera.distance(first);
    let near = (distance - 4.0 * first.extent_m).max(distance * 0.02);
    let far = distance + 30.0 * first.extent_m;
    let camera = json!({
        "eye": eye.to_array(),
        "target": target.to_array(),
        "fov_y_deg": options.camera.fov_y_deg,
        "near": near,
        "far": far,
        "orthographic": options.camera.orthographic,
        "half_height": 1.15 * first.extent_m,
        "floor": [first.floor_z_m, first.base_radius_m, 8.0 * first.base_radius_m],
        "background": crate::gpu::BACKGROUND.to_array(),
    });
    let column = |f: fn(&ExportRecord) -> f64| -> Vec<f64> { rows.iter().map(f).collect() };
    let samples = json!({
        "t": column(|r| r.t),
        "alpha": column(|r| r.alpha),
        "beta": column(|r| r.beta),
        "z": column(|r| r.z),
        "h": [column(|r| r.h1), column(|r| r.h2), column(|r| r.h3)],
        "ici": [column(|r| r.ici1), column(|r| r.ici2), column(|r| r.ici3)],
        "tau": [column(|r| r.tau1), column(|r| r.tau2), column(|r| r.tau3)],
        "m": [column(|r| r.m1), column(|r| r.m2), column(|r| r.m3)],
    });
    let map = map_json(mech, rows[0].z, &options.colormap)?;
    let lut: Vec<u8> = (0..256)
        .flat_map(|k| {
            let ici = options.colormap.min
                + (options.colormap.max - options.colormap.min) * k as f64 / 255.0;
            options.colormap.srgb8(ici)
        })
        .collect();
    let title = options
        .title
        .clone()
        .unwrap_or_else(|| format!("{} on {} — prsviz", traj.name(), mech.name));
    let data: Value = json!({
        "title": title,
        "trajectory": {"name": traj.name(), "description": traj.description(),
                        "duration": traj.duration_secs()},
        "mechanism": {"name": mech.name, "description": mech.description},
        "ghost": options.ghost.as_ref().map(|g| g.name.clone()),
        "size": [options.width, options.height],
        "camera": camera,
        "parts": parts_json,
        "moving": moving,
        "coloured": coloured,
        "transforms": b64(&moving_bytes),
        "colours": b64(&colour_bytes),
        "samples": samples,
        "warnings": warnings,
        // The colour bar's ticks and labels are the overlay's (round steps, as the window and
        // the headless frames label theirs).
        "colormap": {
            "min": options.colormap.min,
            "max": options.colormap.max,
            "lut": b64(&lut),
            "ticks": crate::overlay::tick_labels(options.colormap.min, options.colormap.max),
        },
        "legs": palette::LEGS,
        "map": map,
        "version": env!("CARGO_PKG_VERSION"),
    });
    let data = serde_json::to_string(&data)?;
    Ok(assemble(&title, &data))
}

/// The workspace map at height `z_m` (α outer, β inner; the largest ICI or the class's
/// colour), as a PNG, with its axes.
fn map_json(mech: &Mechanism, z_m: f64, colormap: &IciColormap) -> Result<Value> {
    let axis = Axis {
        start: -MAP_HALF_DEG.to_radians(),
        stop: MAP_HALF_DEG.to_radians(),
        count: MAP_CELLS,
    };
    let cells = analyse_tilts(mech, &axis, &axis, z_m, &AnalysisOptions::default());
    // Image rows top to bottom are β from +60° down; columns α from −60°.
    let mut rgb = vec![0u8; MAP_CELLS * MAP_CELLS * 3];
    let mut ici = vec![f64::NAN; MAP_CELLS * MAP_CELLS];
    // A built machine's limits, made once for the map (docs/real-machine.md).
    let real = prsviz_core::model::RealLimits::of(mech);
    for (i, cell) in cells.iter().enumerate() {
        let (a, b) = (i / MAP_CELLS, i % MAP_CELLS);
        let (row, col) = (MAP_CELLS - 1 - b, a);
        let class = prsviz_core::map::CellClass::of_real(cell, mech, real.as_ref());
        rgb[(row * MAP_CELLS + col) * 3..][..3]
            .copy_from_slice(&palette::cell_srgb8(class, colormap));
        if let Some(v) = class.ici() {
            ici[row * MAP_CELLS + col] = v;
        }
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png).write_image(
        &rgb,
        MAP_CELLS as u32,
        MAP_CELLS as u32,
        image::ExtendedColorType::Rgb8,
    )?;
    let mut map = json!({
        "png": b64(&png),
        "cells": MAP_CELLS,
        "half_deg": MAP_HALF_DEG,
        "z": z_m,
        "any_z": mech.maps_hold_for_any_z(),
        "ici": ici.iter().map(|v| if v.is_finite() { (v * 1e4).round() / 1e4 } else { -1.0 }).collect::<Vec<_>>(),
    });
    // Only with limits (a page of a mechanism without them is as it was).
    if real.is_some() {
        map["limits"] = json!(true);
    }
    if mech.shapes.is_some() {
        map["parts"] = json!(true);
    }
    Ok(map)
}

/// Escapes text for HTML (element text and attribute values alike).
pub fn html_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page around its data: the three.js source and the page's script as inline scripts
/// (three.js imported from a blob: URL made of its own text), the data as JSON.
fn assemble(title: &str, data: &str) -> String {
    // Inside a <script>, only `</` could end it early: JSON and the scripts are escaped so.
    let data = data.replace("</", "<\\/");
    debug_assert!(!THREE_JS.contains("</script"));
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         script-src 'unsafe-inline' blob:; style-src 'unsafe-inline'; img-src data: blob:\">\n\
         <meta name=\"generator\" content=\"prsviz {version}\">\n\
         <title>{title}</title>\n<style>\n{css}</style>\n</head>\n<body>\n\
         <noscript>This page needs JavaScript (and WebGL) to show the mechanism.</noscript>\n\
         <script type=\"application/json\" id=\"prsviz-data\">{data}</script>\n\
         <script type=\"text/plain\" id=\"three-source\">{three}</script>\n\
         <script type=\"text/plain\" id=\"three-license\">{license}</script>\n\
         <script type=\"module\">\n{js}</script>\n</body>\n</html>\n",
        version = env!("CARGO_PKG_VERSION"),
        title = html_text(title),
        css = PAGE_CSS,
        three = THREE_JS,
        license = html_text(THREE_LICENSE),
        js = PAGE_JS,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_script_text_ends_its_element_early() {
        for text in [THREE_JS, PAGE_JS, THREE_LICENSE] {
            assert!(!text.to_ascii_lowercase().contains("</script"));
        }
    }
}
