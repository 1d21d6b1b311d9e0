// The mechanism: unit meshes (cylinder, sphere, cube) placed per instance, lit by a key, a fill
// and a rim light over a hemisphere ambient, and a floor with a grid. The key light casts real
// shadows: a depth pass from the light (`vs_shadow`) fills a shadow map that the lit parts and
// the floor sample with percentage-closer filtering.
// The target is Rgba8Unorm: colours are computed in linear light and encoded to sRGB here.

// `FrameUniform` in src/render/gpu.rs: keep in sync.
struct Frame {
    clip_from_world: mat4x4<f32>,
    // The key light's orthographic clip space (depth 0..1), for the shadow map.
    light_from_world: mat4x4<f32>,
    camera_position: vec4<f32>,
    // x: floor height, y: base radius (grid spacing and shadow size), z: unused, w: distance at which the floor fades
    // into the background.
    floor: vec4<f32>,
    background: vec4<f32>,
    // x: normal offset (m), y: depth bias, z: one shadow-map texel in uv, w: unused.
    shadow: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

struct Instance {
    @location(2) world_from_part_0: vec4<f32>,
    @location(3) world_from_part_1: vec4<f32>,
    @location(4) world_from_part_2: vec4<f32>,
    @location(5) world_from_part_3: vec4<f32>,
    @location(6) normal_0: vec3<f32>,
    @location(7) normal_1: vec3<f32>,
    @location(8) normal_2: vec3<f32>,
    // Linear albedo. The material (lit or floor) picks the pipeline on the CPU.
    @location(9) colour: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VertexOut {
    let world_from_part = mat4x4<f32>(
        inst.world_from_part_0, inst.world_from_part_1, inst.world_from_part_2, inst.world_from_part_3
    );
    let normal_from_part = mat3x3<f32>(inst.normal_0, inst.normal_1, inst.normal_2);
    let world = world_from_part * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_world * world;
    out.world = world.xyz;
    out.normal = normal_from_part * normal;
    out.colour = inst.colour;
    return out;
}

// The shadow pass: depth only, from the key light.
@vertex
fn vs_shadow(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> @builtin(position) vec4<f32> {
    let world_from_part = mat4x4<f32>(
        inst.world_from_part_0, inst.world_from_part_1, inst.world_from_part_2, inst.world_from_part_3
    );
    return frame.light_from_world * (world_from_part * vec4<f32>(position, 1.0));
}

// How much of the key light reaches a point (1 lit, 0 in shadow): one comparison tap, which the
// linear comparison sampler filters over 2×2 texels (percentage-closer filtering), looked up a
// little out along the normal against acne. Outside the shadow map everything is lit. No
// branches: `select` picks, so a software rasteriser does not run two paths. (Four taps looked
// a little softer and cost a tenth of the frame on lavapipe.)
fn key_light(world: vec3<f32>, n: vec3<f32>) -> f32 {
    let p = frame.light_from_world * vec4<f32>(world + n * frame.shadow.x, 1.0);
    let uv = vec2<f32>(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5);
    let lit = textureSampleCompareLevel(shadow_map, shadow_sampler, uv, p.z - frame.shadow.y);
    let inside = all(uv > vec2<f32>(0.0)) && all(uv < vec2<f32>(1.0)) && p.z < 1.0;
    return select(1.0, lit, inside);
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// A gentle filmic curve: keeps mid-tones, rolls highlights off instead of clipping them.
fn tone_map(c: vec3<f32>) -> vec3<f32> {
    let a = 2.51;
    let b = 0.03;
    let cc = 2.43;
    let d = 0.59;
    let e = 0.14;
    return clamp((c * (a * c + b)) / (c * (cc * c + d) + e), vec3<f32>(0.0), vec3<f32>(1.0));
}

const KEY_DIR: vec3<f32> = vec3<f32>(-0.35, 0.75, 0.75);
const FILL_DIR: vec3<f32> = vec3<f32>(0.90, 0.10, 0.35);
const RIM_DIR: vec3<f32> = vec3<f32>(-0.26, -0.97, 0.45);

fn shade(albedo: vec3<f32>, n: vec3<f32>, v: vec3<f32>, key_lit: f32) -> vec3<f32> {
    let key = normalize(KEY_DIR);
    let fill = normalize(FILL_DIR);
    let rim = normalize(RIM_DIR);
    let sky = vec3<f32>(0.55, 0.60, 0.68);
    let ground = vec3<f32>(0.30, 0.28, 0.26);
    let ambient = mix(ground, sky, 0.5 + 0.5 * n.z) * 0.35;
    let diffuse = vec3<f32>(1.0, 0.96, 0.90) * 1.35 * key_lit * max(dot(n, key), 0.0)
        + vec3<f32>(0.80, 0.88, 1.0) * 0.45 * max(dot(n, fill), 0.0)
        + vec3<f32>(1.0) * 0.30 * max(dot(n, rim), 0.0);
    let h_key = normalize(key + v);
    let h_fill = normalize(fill + v);
    let specular = 0.35 * key_lit * pow(max(dot(n, h_key), 0.0), 64.0) + 0.12 * pow(max(dot(n, h_fill), 0.0), 32.0);
    return albedo * (ambient + diffuse) + vec3<f32>(specular);
}

// Three entry points, one pipeline each, rather than branches in one: a software rasteriser
// (lavapipe) runs both sides of a branch for every 4×4 block of pixels, so one shader holding
// the floor, the lit parts and the albedo mode paid for all three at every pixel.

// Albedo only, no lighting (the tests that read colours back).
@fragment
fn fs_albedo(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(linear_to_srgb(in.colour), 1.0);
}

// The floor: a fine and a coarse grid, antialiased by the screen-space derivative, the key
// light's shadows, and a faint contact shadow (ambient occlusion) around the base plate.
@fragment
fn fs_floor(in: VertexOut) -> @location(0) vec4<f32> {
    let albedo = in.colour;
    let spacing = frame.floor.y * 0.5;
    let p = in.world.xy / spacing;
    let fine = abs(fract(p - 0.5) - 0.5) / fwidth(p);
    let coarse_p = p / 4.0;
    let coarse = abs(fract(coarse_p - 0.5) - 0.5) / fwidth(coarse_p);
    let line = 1.0 - min(min(fine.x, fine.y), 1.0);
    let coarse_line = 1.0 - min(min(coarse.x, coarse.y), 1.0);
    let r = length(in.world.xy) / frame.floor.y;
    let occlusion = 1.0 - 0.25 * exp(-pow(max(r - 0.55, 0.0) / 0.45, 2.0));
    let shadow = mix(0.58, 1.0, key_light(in.world, vec3<f32>(0.0, 0.0, 1.0)));
    let base = albedo * (0.92 - 0.10 * line - 0.16 * coarse_line) * occlusion * shadow;
    var colour = base * 1.05;
    // Fade into the background with distance, so the horizon disappears.
    let fade = smoothstep(0.35, 1.0, length(in.world.xy) / frame.floor.w);
    colour = mix(colour, frame.background.rgb, fade);
    return vec4<f32>(linear_to_srgb(colour), 1.0);
}

// The mechanism's parts, lit; two-sided, so open ends and cut surfaces still shade.
@fragment
fn fs_lit(in: VertexOut) -> @location(0) vec4<f32> {
    let v = normalize(frame.camera_position.xyz - in.world);
    var n = normalize(in.normal);
    n = select(n, -n, dot(n, v) < 0.0);
    let colour = tone_map(shade(in.colour, n, v, key_light(in.world, n)));
    return vec4<f32>(linear_to_srgb(colour), 1.0);
}

// A ghost (a second design over the first): lit without shadows, half opaque, blended over
// what is drawn. Its own pipeline, so the opaque shaders stay branch-free.
@fragment
fn fs_ghost(in: VertexOut) -> @location(0) vec4<f32> {
    let v = normalize(frame.camera_position.xyz - in.world);
    var n = normalize(in.normal);
    n = select(n, -n, dot(n, v) < 0.0);
    let colour = tone_map(shade(in.colour, n, v, 1.0));
    return vec4<f32>(linear_to_srgb(colour), 0.5);
}
