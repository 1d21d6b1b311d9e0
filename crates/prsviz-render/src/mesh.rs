//! The unit meshes every part is drawn from, generated once.

use std::f32::consts::TAU;

use bytemuck::{Pod, Zeroable};

use super::scene::Shape;

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Triangles as vertices and indices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl Mesh {
    fn push(&mut self, position: [f32; 3], normal: [f32; 3]) -> u32 {
        self.vertices.push(Vertex { position, normal });
        (self.vertices.len() - 1) as u32
    }

    /// The mesh of a shape.
    pub fn of(shape: Shape) -> Self {
        match shape {
            Shape::Cylinder => cylinder(32),
            Shape::Sphere => sphere(24, 12),
            Shape::Cube => cube(),
        }
    }
}

/// Radius 1, z from 0 to 1, with flat caps.
fn cylinder(segments: u32) -> Mesh {
    let mut m = Mesh::default();
    for k in 0..=segments {
        let a = TAU * k as f32 / segments as f32;
        let (s, c) = a.sin_cos();
        m.push([c, s, 0.0], [c, s, 0.0]);
        m.push([c, s, 1.0], [c, s, 0.0]);
    }
    for k in 0..segments {
        let i = 2 * k;
        m.indices
            .extend_from_slice(&[i, i + 2, i + 1, i + 1, i + 2, i + 3]);
    }
    for (z, nz) in [(0.0, -1.0), (1.0, 1.0)] {
        let centre = m.push([0.0, 0.0, z], [0.0, 0.0, nz]);
        let first = m.vertices.len() as u32;
        for k in 0..=segments {
            let a = TAU * k as f32 / segments as f32;
            let (s, c) = a.sin_cos();
            m.push([c, s, z], [0.0, 0.0, nz]);
        }
        for k in 0..segments {
            let (a, b) = (first + k, first + k + 1);
            if nz > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

/// Radius 1, a latitude–longitude grid.
fn sphere(segments: u32, rings: u32) -> Mesh {
    let mut m = Mesh::default();
    for ring in 0..=rings {
        let theta = std::f32::consts::PI * ring as f32 / rings as f32;
        // The poles exactly (f32's π leaves sin(π) at −8.7e-8).
        let (st, ct) = match ring {
            0 => (0.0, 1.0),
            r if r == rings => (0.0, -1.0),
            _ => theta.sin_cos(),
        };
        for k in 0..=segments {
            let phi = TAU * k as f32 / segments as f32;
            let (sp, cp) = phi.sin_cos();
            let p = [st * cp, st * sp, ct];
            m.push(p, p);
        }
    }
    let row = segments + 1;
    for ring in 0..rings {
        for k in 0..segments {
            let a = ring * row + k;
            let b = a + row;
            // The ring at each pole is a fan: one of its two triangles would have no area.
            if ring != 0 {
                m.indices.extend_from_slice(&[a, b, a + 1]);
            }
            if ring != rings - 1 {
                m.indices.extend_from_slice(&[a + 1, b, b + 1]);
            }
        }
    }
    m
}

/// The cube [−1, 1]³ with a normal per face.
fn cube() -> Mesh {
    let mut m = Mesh::default();
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (n, u, v) in faces {
        let corner = |su: f32, sv: f32| {
            [
                n[0] + su * u[0] + sv * v[0],
                n[1] + su * u[1] + sv * v[1],
                n[2] + su * u[2] + sv * v[2],
            ]
        };
        let a = m.push(corner(-1.0, -1.0), n);
        let b = m.push(corner(1.0, -1.0), n);
        let c = m.push(corner(1.0, 1.0), n);
        let d = m.push(corner(-1.0, 1.0), n);
        m.indices.extend_from_slice(&[a, b, c, a, c, d]);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle winds counter-clockwise seen from outside: its geometric normal points the
    /// same way as the vertex normals.
    #[test]
    fn triangles_face_outwards() {
        for shape in [Shape::Cylinder, Shape::Sphere, Shape::Cube] {
            let m = Mesh::of(shape);
            for tri in m.indices.chunks(3) {
                let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| m.vertices[i as usize]);
                let p = |v: Vertex| glam::Vec3::from(v.position);
                let n = (p(b) - p(a)).cross(p(c) - p(a));
                assert!(n.length() > 1e-6, "{shape:?}: degenerate triangle {tri:?}");
                let avg = glam::Vec3::from(a.normal)
                    + glam::Vec3::from(b.normal)
                    + glam::Vec3::from(c.normal);
                assert!(n.dot(avg) > 0.0, "{shape:?}: inward triangle {tri:?}");
            }
        }
    }
}
