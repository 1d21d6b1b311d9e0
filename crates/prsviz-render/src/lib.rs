//! The wgpu renderer of the mechanism. It knows the model (to build a scene from a pose) and
//! wgpu; it knows nothing of the window or egui. Shaders live in `shaders/`.

#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::todo,
    clippy::unimplemented
)]

pub mod camera;
pub mod frames;
pub mod gpu;
pub mod html;
pub mod mesh;
pub mod overlay;
pub mod palette;
pub mod runtime_dir;
pub mod scene;
pub mod video;

pub use camera::Camera;
pub use gpu::{Antialiasing, Gpu, Headless, RenderError, Renderer, Shading, ViewTarget};
pub use scene::{IciColormap, Palette, Scene, build_scene};
