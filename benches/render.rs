//! Criterion benchmarks of the headless renderer at 1280×720: render-only (draw + readback +
//! overlay), PNG encoding alone, and a whole sequence written to disk with the encoder pool.
//! `WGPU_BACKEND=vulkan cargo bench --bench render` (lavapipe on a machine without a GPU).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use prsviz_core::model::{Mechanism, Pose};
use prsviz_core::trajectory;
use prsviz_render::Headless;
use prsviz_render::frames::{self, FrameStyle};

fn render(c: &mut Criterion) {
    let Ok(mut gpu) = Headless::new() else {
        eprintln!("no graphics adapter: render benchmarks skipped");
        return;
    };
    eprintln!("adapter: {}", gpu.adapter_description());
    let mech = Mechanism::paper();
    let style = FrameStyle::default();
    let traj = trajectory::builtin("tilt-circle").expect("built-in");
    let mut g = c.benchmark_group("render_1280x720");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    let mut k = 0usize;
    g.bench_function("render_only", |b| {
        b.iter(|| {
            k += 1;
            let pose = Pose::new(0.1 * (k as f64 * 0.1).sin(), 0.05, mech.geometry.home_z_m);
            black_box(
                frames::render_pose(&mut gpu.gpu(), &mech, pose, None, &style)
                    .map(|f| f.rgba.len())
                    .ok(),
            )
        })
    });
    let frame = frames::render_pose(
        &mut gpu.gpu(),
        &mech,
        Pose::new(0.0, 0.0, mech.geometry.home_z_m),
        None,
        &style,
    )
    .expect("frame");
    g.bench_function("png_encode", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(1 << 20);
            black_box(frames::encode_png(&frame, &mut out).map(|_| out.len()).ok())
        })
    });
    let dir = tempfile::tempdir().expect("temp dir");
    let frames_per_run = 30;
    g.throughput(Throughput::Elements(frames_per_run as u64));
    g.bench_function("sequence_end_to_end_30_frames", |b| {
        b.iter(|| {
            black_box(
                frames::render_sequence(
                    &mut gpu,
                    &mech,
                    traj,
                    frames_per_run,
                    &style,
                    Some(dir.path()),
                    2,
                    None,
                    None,
                    &|_| {},
                )
                .ok(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
