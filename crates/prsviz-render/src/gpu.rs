//! The wgpu renderer. [`Renderer::render`] draws a [`Scene`] into any `Rgba8Unorm` texture view;
//! the window and the headless frames both go through it. [`Headless`] owns a device, renders
//! offscreen and reads the pixels back (rows padded to 256 bytes).

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::camera::Camera;
use super::mesh::{Mesh, Vertex};
use super::scene::{Material, Scene, Shape};

/// The colour format of every target: linear bytes, with sRGB encoding done in the shader (an
/// `Rgba8UnormSrgb` target would look too dark inside egui, and GL lacks `view_formats`).
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Samples a pixel under [`Antialiasing::Msaa4`].
pub const SAMPLES: u32 = 4;

/// The WGSL source of the mechanism shader.
pub const MECHANISM_WGSL: &str = include_str!("../../../shaders/mechanism.wgsl");

/// How a frame is shaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shading {
    /// Key, fill and rim lights; the look of every real frame.
    #[default]
    Lit,
    /// Albedo only, no lighting: for tests that read colours back.
    Albedo,
}

/// How a frame is sampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Antialiasing {
    /// 4× multisampling, resolved into the target: every still and sequence, and the window at
    /// rest.
    #[default]
    Msaa4,
    /// One sample a pixel, straight into the target. About twice as fast on a software
    /// rasteriser; the window uses it while a trajectory plays.
    Off,
}

impl Antialiasing {
    fn samples(self) -> u32 {
        match self {
            Self::Msaa4 => SAMPLES,
            Self::Off => 1,
        }
    }
}

/// The background (linear light): a neutral light grey.
pub const BACKGROUND: Vec3 = Vec3::new(0.80, 0.81, 0.83);

/// `Frame` in `shaders/mechanism.wgsl`: keep in sync.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    clip_from_world: [[f32; 4]; 4],
    light_from_world: [[f32; 4]; 4],
    camera_position: [f32; 4],
    floor: [f32; 4],
    background: [f32; 4],
    shadow: [f32; 4],
}

/// Towards the key light, the one that casts shadows: `KEY_DIR` in `shaders/mechanism.wgsl`,
/// keep in sync.
pub const KEY_LIGHT_DIR: Vec3 = Vec3::new(-0.35, 0.75, 0.75);

/// Texels on each side of the shadow map.
pub const SHADOW_MAP_SIZE: u32 = 512;

/// The key light's view of the scene: an orthographic box around the mechanism, looking along
/// the light, depth 0..1 (directx convention, as wgpu wants). Returns light_from_world and the
/// size of one shadow-map texel in metres.
pub fn light_from_world(scene: &Scene) -> (glam::Mat4, f32) {
    let radius = 1.2 * scene.extent_m;
    let centre = scene.focus;
    let dir = KEY_LIGHT_DIR.normalize();
    let eye = centre + dir * 2.0 * radius;
    let view = glam::camera::rh::view::look_at_mat4(eye, centre, Vec3::Z);
    let proj = glam::camera::rh::proj::directx::orthographic(
        -radius,
        radius,
        -radius,
        radius,
        0.0,
        4.0 * radius,
    );
    (proj * view, 2.0 * radius / SHADOW_MAP_SIZE as f32)
}

/// `Instance` in `shaders/mechanism.wgsl` (locations 2–9): keep in sync.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct InstanceRaw {
    world_from_part: [[f32; 4]; 4],
    normal_from_part: [[f32; 3]; 3],
    /// Linear albedo.
    colour: [f32; 3],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// The intermediate targets of one size and sample count.
struct Targets {
    size: (u32, u32),
    antialiasing: Antialiasing,
    /// The multisampled colour, resolved into the frame's target; none with one sample.
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

/// Where a frame goes: an `Rgba8Unorm` texture view of a size, and how it is sampled.
pub struct FrameTarget<'a> {
    pub view: &'a wgpu::TextureView,
    pub width: u32,
    pub height: u32,
    pub antialiasing: Antialiasing,
    /// The rows of a taller frame this target holds, when it holds a band of one
    /// ([`Gpu::render_rgba`] draws a large frame band by band); none for a whole frame.
    pub band: Option<Band>,
}

/// Rows `first..first + target height` of a frame `frame_height` rows tall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    pub first: u32,
    pub frame_height: u32,
}

impl Band {
    /// The clip-space map that takes the frame's rows of this band onto the whole of a target
    /// `rows` tall: y' = s·y + o·w with s = H / rows, the band's top edge (y_ndc = 1 − 2·first/H)
    /// going to 1. x, z and w are the frame's, so every pixel of the band samples the frame's
    /// scene at the frame's pixel position.
    fn clip_map(&self, rows: u32) -> Mat4 {
        let h = self.frame_height as f32;
        let s = h / rows as f32;
        let top = 1.0 - 2.0 * self.first as f32 / h;
        let o = 1.0 - s * top;
        Mat4::from_cols(
            glam::Vec4::X,
            glam::Vec4::new(0.0, s, 0.0, 0.0),
            glam::Vec4::Z,
            glam::Vec4::new(0.0, o, 0.0, 1.0),
        )
    }
}

/// The most pixels drawn in one submission: a larger frame is drawn in bands of rows this
/// many pixels at most, so that a stop is seen between bands (about 0.1 s of lavapipe's time
/// each here) and the multisampled targets stay small. 1280×720 (0.9 Mpx) is one band.
pub const BAND_PIXELS: u32 = 1 << 20;

/// Draws scenes. Holds the pipelines, the meshes and per-size multisample targets.
pub struct Renderer {
    /// For 4× multisampling; made with the renderer.
    pipelines: Pipelines,
    /// For one sample a pixel; made on first use.
    single_sample: Option<Pipelines>,
    shader: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    frame_buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The shadow pass: depth only, from the key light, into `shadow_map`.
    shadow_pipeline: wgpu::RenderPipeline,
    shadow_bind_group: wgpu::BindGroup,
    shadow_map: wgpu::TextureView,
    meshes: [GpuMesh; 3],
    instances: wgpu::Buffer,
    instance_capacity: usize,
    targets: Option<Targets>,
}

/// One pipeline per fragment entry point of `mechanism.wgsl`.
struct Pipelines {
    lit: wgpu::RenderPipeline,
    floor: wgpu::RenderPipeline,
    albedo: wgpu::RenderPipeline,
    /// Alpha-blended over what is drawn, testing depth but not writing it.
    ghost: wgpu::RenderPipeline,
}

impl Pipelines {
    fn new(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        pipeline_layout: &wgpu::PipelineLayout,
        samples: u32,
    ) -> Self {
        let pipeline = |entry_point: &str, blend: Option<wgpu::BlendState>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry_point),
                layout: Some(pipeline_layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &VERTEX_BUFFERS,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(blend.is_none()),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: shader,
                    entry_point: Some(entry_point),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: TARGET_FORMAT,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Self {
            lit: pipeline("fs_lit", None),
            floor: pipeline("fs_floor", None),
            albedo: pipeline("fs_albedo", None),
            ghost: pipeline("fs_ghost", Some(wgpu::BlendState::ALPHA_BLENDING)),
        }
    }

    fn of(&self, material: Material, shading: Shading) -> &wgpu::RenderPipeline {
        match (shading, material) {
            (_, Material::Ghost) => &self.ghost,
            (Shading::Albedo, _) => &self.albedo,
            (Shading::Lit, Material::Lit) => &self.lit,
            (Shading::Lit, Material::Floor) => &self.floor,
        }
    }
}

/// The mesh vertex (position, normal) and the instance (`InstanceRaw`, locations 2–9), as
/// every pipeline of `mechanism.wgsl` reads them.
const VERTEX_BUFFERS: [Option<wgpu::VertexBufferLayout<'static>>; 2] = [
    Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
    }),
    Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<InstanceRaw>() as u64,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
            6 => Float32x3, 7 => Float32x3, 8 => Float32x3, 9 => Float32x3
        ],
    }),
];

/// The depth-only pipeline of the shadow pass (`vs_shadow`, no fragment stage). Only the faces
/// turned away from the light are drawn: half the triangles, and the depth stored is that of
/// the far side, which keeps lit surfaces clear of acne; a slope-scaled bias does the rest.
fn shadow_pipeline(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow pipeline layout"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &VERTEX_BUFFERS,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: Some(wgpu::Face::Front),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            },
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

fn shape_index(shape: Shape) -> usize {
    match shape {
        Shape::Cylinder => 0,
        Shape::Sphere => 1,
        Shape::Cube => 2,
    }
}

const SHAPES: [Shape; 3] = [Shape::Cylinder, Shape::Sphere, Shape::Cube];
/// In drawing order: the translucent ghost last, over everything opaque.
const MATERIALS: [Material; 3] = [Material::Lit, Material::Floor, Material::Ghost];

impl Renderer {
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mechanism.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MECHANISM_WGSL.into()),
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame layout"),
            entries: &[
                uniform_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let shadow_map = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: SHADOW_MAP_SIZE,
                    height: SHADOW_MAP_SIZE,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame bind group"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_map),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        // The shadow pass binds the uniform alone: the shadow map is its depth attachment.
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow layout"),
            entries: &[uniform_entry],
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow bind group"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let shadow_pipeline = shadow_pipeline(device, &shader, &shadow_layout);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mechanism layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipelines = Pipelines::new(device, &shader, &pipeline_layout, SAMPLES);
        let meshes = SHAPES.map(|shape| {
            let mesh = Mesh::of(shape);
            GpuMesh {
                vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("vertices"),
                    contents: bytemuck::cast_slice(&mesh.vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("indices"),
                    contents: bytemuck::cast_slice(&mesh.indices),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                index_count: mesh.indices.len() as u32,
            }
        });
        let instance_capacity = 64;
        Self {
            pipelines,
            single_sample: None,
            shader,
            pipeline_layout,
            frame_buffer,
            bind_group,
            shadow_pipeline,
            shadow_bind_group,
            shadow_map,
            meshes,
            instances: Self::instance_buffer(device, instance_capacity),
            instance_capacity,
            targets: None,
        }
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (capacity * std::mem::size_of::<InstanceRaw>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn targets(
        &mut self,
        device: &wgpu::Device,
        size: (u32, u32),
        antialiasing: Antialiasing,
    ) -> &Targets {
        if self
            .targets
            .as_ref()
            .is_none_or(|t| t.size != size || t.antialiasing != antialiasing)
        {
            let make = |format, label| {
                device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some(label),
                        size: wgpu::Extent3d {
                            width: size.0,
                            height: size.1,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: antialiasing.samples(),
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
            };
            self.targets = Some(Targets {
                size,
                antialiasing,
                msaa: (antialiasing == Antialiasing::Msaa4)
                    .then(|| make(TARGET_FORMAT, "msaa colour")),
                depth: make(DEPTH_FORMAT, "depth"),
            });
        }
        // Just set above when missing.
        #[allow(clippy::unwrap_used)]
        self.targets.as_ref().unwrap()
    }

    /// Draws `scene` seen by `camera` into `target`, resolving the 4× multisampled image into
    /// it.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &FrameTarget<'_>,
        scene: &Scene,
        camera: &Camera,
        shading: Shading,
    ) {
        let size = (target.width, target.height);
        let frame_height = target.band.map_or(size.1, |b| b.frame_height);
        let aspect = size.0 as f32 / frame_height.max(1) as f32;
        let (clip_from_world, eye) = camera.clip_from_world(scene, aspect);
        let clip_from_world = match target.band {
            Some(band) => band.clip_map(size.1) * clip_from_world,
            None => clip_from_world,
        };
        let (light, texel_m) = light_from_world(scene);
        let uniform = FrameUniform {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            light_from_world: light.to_cols_array_2d(),
            camera_position: eye.extend(1.0).to_array(),
            floor: [
                scene.floor_z_m,
                scene.base_radius_m,
                0.0,
                8.0 * scene.base_radius_m,
            ],
            background: BACKGROUND.extend(1.0).to_array(),
            // A lookup one and a half texels out along the normal, and a depth bias of two
            // texels along the light (depth runs 0..1 over four radii): no self-shadowing
            // acne on the curved parts, and contact shadows that still touch.
            shadow: [
                1.5 * texel_m,
                2.0 * texel_m / (4.0 * 1.2 * scene.extent_m),
                1.0 / SHADOW_MAP_SIZE as f32,
                0.0,
            ],
        };
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
        // Instances grouped by mesh and material, so each pair is one instanced draw; the
        // opaque materials by shape as before, then the ghost.
        let mut raw = Vec::with_capacity(scene.parts.len());
        let mut groups = Vec::with_capacity(SHAPES.len() * MATERIALS.len());
        let opaque = SHAPES
            .iter()
            .flat_map(|s| MATERIALS[..2].iter().map(move |m| (*s, *m)));
        let ghost = SHAPES.iter().map(|s| (*s, Material::Ghost));
        for (shape, material) in opaque.chain(ghost) {
            let start = raw.len() as u32;
            for part in scene
                .parts
                .iter()
                .filter(|p| p.shape == shape && p.material == material)
            {
                let normal = Mat3::from_mat4(part.world_from_part).inverse().transpose();
                raw.push(InstanceRaw {
                    world_from_part: part.world_from_part.to_cols_array_2d(),
                    normal_from_part: normal.to_cols_array_2d(),
                    colour: part.colour.to_array(),
                });
            }
            if raw.len() as u32 > start {
                groups.push((shape, material, start..raw.len() as u32));
            }
        }
        if raw.len() > self.instance_capacity {
            self.instance_capacity = raw.len().next_power_of_two();
            self.instances = Self::instance_buffer(device, self.instance_capacity);
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&raw));
        let bg = super::scene::linear_to_srgb(BACKGROUND);
        let mut encoder = device.create_command_encoder(&Default::default());
        if shading == Shading::Lit {
            // Every part but the floor casts: platform, links, sliders and joints shadow the
            // base and the floor, and one another.
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_map,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.shadow_bind_group, &[]);
            pass.set_vertex_buffer(1, self.instances.slice(..));
            for (shape, material, instances) in &groups {
                if matches!(material, Material::Floor | Material::Ghost) {
                    continue;
                }
                let mesh = &self.meshes[shape_index(*shape)];
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, instances.clone());
            }
        }
        {
            let targets = self.targets(device, size, target.antialiasing);
            let (msaa, depth) = (targets.msaa.clone(), targets.depth.clone());
            let (view, resolve_target, store) = match &msaa {
                Some(msaa) => (msaa, Some(target.view), wgpu::StoreOp::Discard),
                None => (target.view, None, wgpu::StoreOp::Store),
            };
            let pipelines = match target.antialiasing {
                Antialiasing::Msaa4 => &self.pipelines,
                Antialiasing::Off => &*self.single_sample.get_or_insert_with(|| {
                    Pipelines::new(device, &self.shader, &self.pipeline_layout, 1)
                }),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mechanism pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg.x as f64,
                            g: bg.y as f64,
                            b: bg.z as f64,
                            a: 1.0,
                        }),
                        store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(1, self.instances.slice(..));
            for (shape, material, instances) in groups {
                let mesh = &self.meshes[shape_index(shape)];
                pass.set_pipeline(pipelines.of(material, shading));
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, instances);
            }
        }
        queue.submit([encoder.finish()]);
    }
}

/// Why no GPU device could be had.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found ({0}). prsviz renders with wgpu, which needs Vulkan, GL or a \
         GPU driver; on a machine without a GPU install Mesa's software rasterisers: \
         `apt-get install mesa-vulkan-drivers libvulkan1` (lavapipe), or `libegl1 libgl1-mesa-dri` \
         (llvmpipe through EGL). The commands that need no GPU (pose, export, sweep, check) keep \
         working"
    )]
    NoAdapter(String),
    #[error("the graphics adapter `{adapter}` refused a device: {reason}")]
    NoDevice { adapter: String, reason: String },
    #[error("reading the frame back failed: {0}")]
    Readback(String),
    #[error("the frame size {width}×{height} is not supported (1 to {max} pixels a side)")]
    BadSize { width: u32, height: u32, max: u32 },
    #[error(
        "WGPU_BACKEND = {value:?}: {unknown:?} is not a backend wgpu knows (vulkan, gl, dx12, \
         metal, webgpu, noop; a comma-separated list); unset it to let wgpu choose"
    )]
    UnknownBackend { value: String, unknown: String },
    /// A stop was asked while a large frame was drawn band by band.
    #[error("interrupted")]
    Interrupted,
}

/// A texture a frame is drawn into, with its view: `Rgba8Unorm`, one sample a pixel, and a
/// readback buffer. The window samples it (`TEXTURE_BINDING`) to show its 3D view; headless
/// rendering and the window's screenshots read it back to RGBA bytes with [`ViewTarget::read_rgba`].
pub struct ViewTarget {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    width: u32,
    height: u32,
}

impl ViewTarget {
    /// A target of `width` × `height` pixels, each side at least 1 and at most the device's
    /// limit.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<Self, RenderError> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("view target"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view target readback"),
            size: (padded_bytes_per_row(width) * height) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let view = texture.create_view(&Default::default());
        Ok(Self {
            texture,
            view,
            readback,
            width,
            height,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The texture's view, to sample it.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Where [`Renderer::render`] draws.
    pub fn frame(&self, antialiasing: Antialiasing) -> FrameTarget<'_> {
        FrameTarget {
            view: &self.view,
            width: self.width,
            height: self.height,
            antialiasing,
            band: None,
        }
    }

    /// Where [`Renderer::render`] draws the band of a taller frame that begins at `first`.
    pub fn band(&self, antialiasing: Antialiasing, band: Band) -> FrameTarget<'_> {
        FrameTarget {
            band: Some(band),
            ..self.frame(antialiasing)
        }
    }

    /// The pixels, RGBA, rows top to bottom, sRGB encoded (waits for the GPU).
    pub fn read_rgba(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<u8>, RenderError> {
        let mut pixels = Vec::with_capacity((self.width * self.height * 4) as usize);
        self.read_rows_into(device, queue, self.height, &mut pixels)?;
        Ok(pixels)
    }

    /// Appends the first `rows` rows of pixels to `pixels` (waits for the GPU).
    fn read_rows_into(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rows: u32,
        pixels: &mut Vec<u8>,
    ) -> Result<(), RenderError> {
        let (width, height) = (self.width, rows.min(self.height));
        let padded = padded_bytes_per_row(width);
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            for row in data.chunks(padded as usize).take(height as usize) {
                pixels.extend_from_slice(&row[..(width * 4) as usize]);
            }
        }
        self.readback.unmap();
        Ok(())
    }
}

/// A device and a renderer on it: the headless one's, or the window's.
pub struct Gpu<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub renderer: &'a mut Renderer,
    /// The readback target, reused while the size stays.
    pub target: &'a mut Option<ViewTarget>,
}

impl Gpu<'_> {
    /// Renders one frame and returns its pixels, RGBA, rows top to bottom, sRGB encoded.
    pub fn render_rgba(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        width: u32,
        height: u32,
        shading: Shading,
        antialiasing: Antialiasing,
    ) -> Result<Vec<u8>, RenderError> {
        self.render_rgba_in_bands(
            scene,
            camera,
            (width, height),
            shading,
            antialiasing,
            BAND_PIXELS,
        )
    }

    /// [`Self::render_rgba`], drawing bands of at most `band_pixels` pixels (at least a row):
    /// one submission when the frame fits, else band after band, each read back before the
    /// next, and a stop asked between two bands ([`prsviz_core::interrupt`]) ends it with
    /// [`RenderError::Interrupted`].
    pub fn render_rgba_in_bands(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        (width, height): (u32, u32),
        shading: Shading,
        antialiasing: Antialiasing,
        band_pixels: u32,
    ) -> Result<Vec<u8>, RenderError> {
        let max = self.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        let rows = (band_pixels / width).clamp(1, height);
        // The target of the last frame serves again at the same size.
        let target = match self.target.take() {
            Some(t) if t.size() == (width, rows) => t,
            _ => ViewTarget::new(self.device, width, rows)?,
        };
        let target = &*self.target.insert(target);
        if rows == height {
            self.renderer.render(
                self.device,
                self.queue,
                &target.frame(antialiasing),
                scene,
                camera,
                shading,
            );
            return target.read_rgba(self.device, self.queue);
        }
        let mut pixels = Vec::with_capacity(width as usize * height as usize * 4);
        for first in (0..height).step_by(rows as usize) {
            if prsviz_core::interrupt::requested() {
                return Err(RenderError::Interrupted);
            }
            let band = Band {
                first,
                frame_height: height,
            };
            self.renderer.render(
                self.device,
                self.queue,
                &target.band(antialiasing, band),
                scene,
                camera,
                shading,
            );
            target.read_rows_into(
                self.device,
                self.queue,
                rows.min(height - first),
                &mut pixels,
            )?;
        }
        Ok(pixels)
    }
}

/// An offscreen renderer with its own device: frames to RGBA bytes, no window.
pub struct Headless {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    renderer: Renderer,
    target: Option<ViewTarget>,
}

/// Bytes per row of a readback, padded to wgpu's 256-byte alignment.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

impl Headless {
    /// Finds an adapter (honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`) and opens a device.
    pub fn new() -> Result<Self, RenderError> {
        // wgpu ignores the names it does not know, and an empty list asks for no backend at all:
        // a typo in WGPU_BACKEND would read as "no graphics adapter found".
        if let Some(names) = std::env::var_os("WGPU_BACKEND") {
            let names = names.to_string_lossy().into_owned();
            let unknown: Vec<&str> = names
                .split(',')
                .map(str::trim)
                .filter(|n| wgpu::Backends::from_comma_list(n).is_empty())
                .collect();
            if !unknown.is_empty() {
                return Err(RenderError::UnknownBackend {
                    unknown: unknown.join(", "),
                    value: names.clone(),
                });
            }
        }
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
            &instance, None,
        ))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let adapter_info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("prsviz headless"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoDevice {
            adapter: adapter_info.name.clone(),
            reason: e.to_string(),
        })?;
        let renderer = Renderer::new(&device);
        Ok(Self {
            device,
            queue,
            adapter_info,
            renderer,
            target: None,
        })
    }

    /// A one-line description of the adapter, e.g. `llvmpipe (LLVM 19.1.7, 256 bits) (Vulkan)`.
    pub fn adapter_description(&self) -> String {
        format!(
            "{} ({:?})",
            self.adapter_info.name, self.adapter_info.backend
        )
    }

    /// The device and renderer, to draw with.
    pub fn gpu(&mut self) -> Gpu<'_> {
        Gpu {
            device: &self.device,
            queue: &self.queue,
            renderer: &mut self.renderer,
            target: &mut self.target,
        }
    }

    /// Renders one frame and returns its pixels, RGBA, rows top to bottom, sRGB encoded.
    pub fn render_rgba(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        width: u32,
        height: u32,
        shading: Shading,
        antialiasing: Antialiasing,
    ) -> Result<Vec<u8>, RenderError> {
        self.gpu()
            .render_rgba(scene, camera, width, height, shading, antialiasing)
    }
}

/// Projects a world point to pixel coordinates (x right, y down) for `camera` at `size`.
pub fn project(
    scene: &Scene,
    camera: &Camera,
    size: (u32, u32),
    world: Vec3,
) -> Option<(f32, f32)> {
    let (clip_from_world, _) = camera.clip_from_world(scene, size.0 as f32 / size.1 as f32);
    let clip = clip_from_world * world.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some((
        (ndc.x * 0.5 + 0.5) * size.0 as f32,
        (0.5 - ndc.y * 0.5) * size.1 as f32,
    ))
}
