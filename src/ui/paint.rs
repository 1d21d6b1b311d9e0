//! Paint callbacks for the window's large areas: the 3D view and the panel backgrounds, drawn
//! inside egui's render pass with `shaders/window.wgsl` rather than as egui meshes.
//!
//! On a GPU either way is cheap. On Mesa's lavapipe, the software rasteriser this project's CI
//! and headless machines use, each pixel egui fills is costly (stock egui-wgpu's shader runs
//! both sides of its texture-filtering branch, see `shaders/window.wgsl`; the patched copy in
//! `vendor/` still pays several times what these pipelines do). What drawing the view and the
//! panel backgrounds here saves is measured in docs/visualiser.md ("Frame rate on a software
//! rasteriser"). egui still draws the text, widgets, plots and the map.
//!
//! The pipelines assume egui's pass is single-sampled with no depth buffer: eframe's defaults,
//! which `ui::run` sets explicitly, and what egui_kittest renders into.

use eframe::egui;
use eframe::egui_wgpu::{self, wgpu};

pub const WINDOW_WGSL: &str = include_str!("../../shaders/window.wgsl");

/// The pipelines, made once per egui render state and kept in its callback resources.
pub struct WindowPipelines {
    view: wgpu::RenderPipeline,
    fill: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    /// The target encodes to sRGB on store, so fills are given in linear light.
    srgb_target: bool,
}

impl WindowPipelines {
    /// Makes the pipelines for `state`'s target format and keeps them in its renderer.
    pub fn install(state: &egui_wgpu::RenderState) {
        let pipelines = Self::new(&state.device, state.target_format);
        state.renderer.write().callback_resources.insert(pipelines);
    }

    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("window.wgsl"),
            source: wgpu::ShaderSource::Wgsl(WINDOW_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("3d view texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline = |entry_point: &str, layouts: &[Option<&wgpu::BindGroupLayout>], blend| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry_point),
                bind_group_layouts: layouts,
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry_point),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(entry_point),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let constant = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Constant,
            dst_factor: wgpu::BlendFactor::Zero,
            operation: wgpu::BlendOperation::Add,
        };
        let srgb_target = format.is_srgb();
        Self {
            view: pipeline(
                if srgb_target {
                    "fs_view_linear"
                } else {
                    "fs_view_encoded"
                },
                &[Some(&layout)],
                None,
            ),
            fill: pipeline(
                "fs_fill",
                &[],
                Some(wgpu::BlendState {
                    color: constant,
                    alpha: constant,
                }),
            ),
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("3d view sampler"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
            layout,
            srgb_target,
        }
    }

    /// The bind group that shows `view` (an `Rgba8Unorm` texture the renderer drew).
    pub fn bind_view(&self, device: &wgpu::Device, view: &wgpu::TextureView) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("3d view"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        })
    }
}

/// What a callback draws over its rectangle.
enum WindowCallback {
    /// The 3D view's texture, stretched.
    View(wgpu::BindGroup),
    /// One opaque colour.
    Fill(egui::Color32),
}

impl egui_wgpu::CallbackTrait for WindowCallback {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(p) = resources.get::<WindowPipelines>() else {
            return;
        };
        match self {
            Self::View(bind_group) => {
                pass.set_pipeline(&p.view);
                pass.set_bind_group(0, bind_group, &[]);
            }
            Self::Fill(colour) => {
                let [r, g, b, a] = if p.srgb_target {
                    egui::Rgba::from(*colour).to_array()
                } else {
                    colour.to_normalized_gamma_f32()
                };
                pass.set_pipeline(&p.fill);
                pass.set_blend_constant(wgpu::Color {
                    r: r as f64,
                    g: g as f64,
                    b: b as f64,
                    a: a as f64,
                });
            }
        }
        pass.draw(0..3, 0..1);
    }
}

/// A shape that shows the 3D view's texture (bound by [`WindowPipelines::bind_view`]) in `rect`.
pub fn show_view(rect: egui::Rect, bind_group: wgpu::BindGroup) -> egui::Shape {
    egui_wgpu::Callback::new_paint_callback(rect, WindowCallback::View(bind_group)).into()
}

/// A shape that fills `rect` with an opaque `colour`.
pub fn fill(rect: egui::Rect, colour: egui::Color32) -> egui::Shape {
    egui_wgpu::Callback::new_paint_callback(rect, WindowCallback::Fill(colour)).into()
}
