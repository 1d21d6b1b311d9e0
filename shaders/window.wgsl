// The window's own large areas, drawn inside egui's render pass by paint callbacks: the 3D view's
// texture copied into its rectangle, and flat panel backgrounds.
//
// Why not egui's own shader: its fragment stage holds a branch on a uniform (its
// "predictable texture filtering" option) whose other side does four texel loads and integer
// modulo wrapping. A software rasteriser (Mesa lavapipe) runs both sides of a branch for every
// block of pixels, which made each pixel egui fills cost about 53 ns: 55 ms for one layer over
// a 1280×800 window (stock egui-wgpu; `vendor/` patches it). These entry points have no
// branches.
//
// The viewport is the callback's rectangle, so one triangle over the whole clip space covers it.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    // (−1, −1), (3, −1), (−1, 3): one triangle whose inside holds the whole of clip space.
    let x = f32(i32(index & 1u) * 4 - 1);
    let y = f32(i32(index >> 1u) * 4 - 1);
    var out: VertexOut;
    out.clip = vec4<f32>(x, y, 0.0, 1.0);
    out.uv = vec2<f32>(0.5 * (x + 1.0), 0.5 * (1.0 - y));
    return out;
}

@group(0) @binding(0) var view_texture: texture_2d<f32>;
@group(0) @binding(1) var view_sampler: sampler;

// sRGB-encoded values, as the mechanism shader stores them, into a target that stores
// encoded values (egui's usual `…Unorm` surface).
@fragment
fn fs_view_encoded(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(view_texture, view_sampler, in.uv).rgb, 1.0);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// The same into a `…UnormSrgb` target, which encodes on store: decode first.
@fragment
fn fs_view_linear(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(srgb_to_linear(textureSample(view_texture, view_sampler, in.uv).rgb), 1.0);
}

// A flat fill. The colour is the render pass's blend constant (the pipeline blends
// `constant × 1 + destination × 0`), so a fill needs no buffer of its own.
@fragment
fn fs_fill(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
