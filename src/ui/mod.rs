//! The interactive visualiser: an eframe window with the live 3D view (the same wgpu renderer as
//! the headless frames), the α/β/z panel, trajectory playback, live plots and a workspace map.
//!
//! Layout (after egui's demo app and Rerun's viewer): [`session`] is the live model the panels
//! share, with the per-pose [`view_model`]; [`state`] the window's settings and the one value
//! remembered between runs (joined from the session, the settings and the panels' own when the
//! app saves); one file per panel under [`panels`], which share [`format`](mod@format), [`map_grid`],
//! [`plot_axes`], [`terms`] and [`workers`], not each other; `app` lays them out and handles keys;
//! `frame_history` measures. ARCHITECTURE.md says how a change flows.

mod app;
pub mod context;
mod fonts;
pub mod format;
mod frame_history;
pub mod log;
pub mod map_grid;
pub mod measured;
mod paint;
pub mod panels;
pub mod plot_axes;
pub mod session;
pub mod state;
pub mod terms;
pub mod view_model;
pub mod workbench;
pub mod workers;

use anyhow::{Result, anyhow};

pub use app::{PrsvizApp, ViewOptions, render_command, stamp};
pub use fonts::install_fonts;
pub use frame_history::{FrameTimes, frames_before_last};

/// Opens the window. Without a display, or without a graphics adapter, says so and points to
/// the headless commands instead of failing obscurely.
pub fn run(options: ViewOptions) -> Result<()> {
    let has_display = std::env::var_os("DISPLAY").is_some_and(|v| !v.is_empty())
        || std::env::var_os("WAYLAND_DISPLAY").is_some_and(|v| !v.is_empty());
    if !has_display {
        return Err(anyhow!(
            "no display to open a window on (neither DISPLAY nor WAYLAND_DISPLAY is set). \
             The headless commands work without one: `prsviz render` (PNG frames and GIFs), \
             `prsviz plot` and `prsviz reproduce` (figures), `prsviz pose`, `export`, `sweep`, \
             `check`. To see the window on a machine without a screen, run it under Xvfb \
             (`xvfb-run prsviz`)"
        ));
    }
    keep_freed_memory();
    let native = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_title("prsviz — 3-PRS inertia coupling")
            .with_inner_size([1280.0, 800.0]),
        renderer: eframe::Renderer::Wgpu,
        // The paint callbacks (`paint.rs`) draw into egui's pass: single-sampled, no depth.
        multisampling: 0,
        depth_buffer: 0,
        persist_window: true,
        ..Default::default()
    };
    eframe::run_native(
        "prsviz",
        native,
        Box::new(move |cc| Ok(Box::new(PrsvizApp::new(cc, options)?))),
    )
    .map_err(|e| {
        anyhow!(
            "the window could not start: {e}. Without a GPU install Mesa's lavapipe \
             (`apt-get install mesa-vulkan-drivers libvulkan1`); the headless commands \
             (`prsviz render`, `plot`, `pose`, …) need no window"
        )
    })
}

/// Asks glibc to keep freed memory rather than hand it back to the kernel at once, and to grow
/// its heaps in large steps. Every frame allocates and frees buffers of hundreds of kilobytes
/// (egui's meshes; on a software rasteriser, the rasteriser threads' bins and the image sent to
/// the X server). With glibc's defaults (trim beyond 128 KiB, no padding) the threads' heaps
/// shrink after each frame and fault their pages in again on the next (`perf`: page faults were
/// the largest item of the main thread after the X socket); what this saves is measured in
/// docs/visualiser.md ("Frame rate on a software rasteriser"). The memory kept is bounded by the
/// peak the window reached anyway, plus the padding.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const KEEP_BYTES: libc::c_int = 256 << 20;
        const PAD_BYTES: libc::c_int = 64 << 20;
        // SAFETY: mallopt only sets tuning parameters of the allocator; it is called before the
        // window's threads start.
        unsafe {
            libc::mallopt(libc::M_TRIM_THRESHOLD, KEEP_BYTES);
            libc::mallopt(libc::M_TOP_PAD, PAD_BYTES);
        }
    }
}
