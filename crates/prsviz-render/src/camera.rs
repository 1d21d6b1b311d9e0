//! An orbit camera around the mechanism: azimuth, elevation, distance and target, perspective or
//! orthographic. Distances default to a multiple of the scene's extent.

use glam::{Mat4, Vec3};

use super::scene::Scene;

/// Where the camera is.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Camera {
    /// Angle about +Z from +X, degrees.
    pub azimuth_deg: f32,
    /// Angle above the XY plane, degrees.
    pub elevation_deg: f32,
    /// Distance from the target in metres; `None` frames the whole mechanism.
    pub distance_m: Option<f32>,
    /// The point looked at; `None` uses the scene's focus.
    pub target_m: Option<Vec3>,
    /// Vertical field of view, degrees (perspective only).
    pub fov_y_deg: f32,
    pub orthographic: bool,
}

impl Default for Camera {
    /// A three-quarter view, slightly above, with leg 1 in front and legs 2 and 3 either side
    /// of the platform: every leg is in sight.
    fn default() -> Self {
        Self {
            azimuth_deg: 75.0,
            elevation_deg: 24.0,
            distance_m: None,
            target_m: None,
            fov_y_deg: 30.0,
            orthographic: false,
        }
    }
}

impl Camera {
    /// The distance that frames the scene.
    pub fn distance(&self, scene: &Scene) -> f32 {
        self.distance_m
            .unwrap_or_else(|| 1.0 * scene.extent_m / (0.5 * self.fov_y_deg.to_radians()).sin())
    }

    /// The eye position.
    pub fn eye(&self, scene: &Scene) -> Vec3 {
        let target = self.target_m.unwrap_or(scene.focus);
        let (az, el) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        target
            + Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * self.distance(scene)
    }

    /// clip_from_world for an aspect ratio (width / height), and the eye. Depth runs 0..1 as
    /// wgpu expects (the directx convention).
    pub fn clip_from_world(&self, scene: &Scene, aspect: f32) -> (Mat4, Vec3) {
        let target = self.target_m.unwrap_or(scene.focus);
        let eye = self.eye(scene);
        let distance = self.distance(scene);
        let view_from_world = glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Z);
        let near = (distance - 4.0 * scene.extent_m).max(distance * 0.02);
        let far = distance + 30.0 * scene.extent_m;
        let clip_from_view = if self.orthographic {
            let half_h = 1.15 * scene.extent_m;
            let half_w = half_h * aspect;
            glam::camera::rh::proj::directx::orthographic(
                -half_w, half_w, -half_h, half_h, near, far,
            )
        } else {
            glam::camera::rh::proj::directx::perspective(
                self.fov_y_deg.to_radians(),
                aspect,
                near,
                far,
            )
        };
        (clip_from_view * view_from_world, eye)
    }
}
