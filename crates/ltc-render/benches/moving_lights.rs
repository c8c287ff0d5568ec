//! What moving lights costs: `LtcLighting::update_lights` for 64 lights (and for the default
//! scene's six, one of them textured, moved with its frame) and `Renderer::update` of the
//! default scene's lights, against a full `Renderer::prepare` of the default scene, each timed
//! to completion on the GPU (submit + wait):
//!
//! ```text
//! cargo bench -p ltc-render --bench moving_lights
//! ```
//!
//! At the end it prints the ratio from 15 interleaved rounds in this run (the machine's load
//! drifts): one prepare against the mean of 32 consecutive moves of the 64 lights, with and
//! without the submit + wait round trip every frame pays whether lights move or not.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use ltc_render::{AreaLight, GpuContext, LtcLighting, Renderer, Scene};
use std::time::Instant;

fn wait(gpu: &GpuContext) {
    gpu.queue.submit([]);
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("device poll");
}

fn moved(lights: &[AreaLight], k: usize) -> Vec<AreaLight> {
    let offset = Vec3::new(0.001 * (k % 100) as f32, 0.0, 0.0);
    lights
        .iter()
        .map(|l| {
            let mut l = l.clone();
            let v: Vec<Vec3> = l.light.polygon.vertices().iter().map(|p| *p + offset).collect();
            l.light.polygon = ltc_core::Polygon::new(&v);
            if let Some(t) = &mut l.texture {
                t.frame.origin += offset;
            }
            l
        })
        .collect()
}

fn setup() -> Option<(GpuContext, Renderer, Scene, Vec<AreaLight>)> {
    let gpu = match GpuContext::new_headless() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return None;
        }
    };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).ok()?;
    let scene =
        Scene::load_gltf(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/default.gltf"))
            .expect("default scene");
    let grid = ltc_render::bench::light_grid_scene(64, false).lights;
    Some((gpu, renderer, scene, grid))
}

fn bench(c: &mut Criterion) {
    let Some((gpu, renderer, scene, grid)) = setup() else { return };
    let mut lighting = LtcLighting::new(&gpu.device, &gpu.queue, ltc_core::defaults::ggx(), None).expect("layer");
    let mut g = c.benchmark_group("moving_lights");
    g.sample_size(20);
    g.bench_function("prepare_default_scene", |b| {
        b.iter(|| {
            let p = renderer.prepare(&scene).expect("prepare");
            wait(&gpu);
            p
        });
    });
    // The moved light sets are made outside the timing (that is the caller's animation).
    let grids: Vec<Vec<AreaLight>> = (0..8).map(|k| moved(&grid, k)).collect();
    let scenes: Vec<Vec<AreaLight>> = (0..8).map(|k| moved(&scene.lights, k)).collect();
    g.bench_function("submit_and_wait_only", |b| b.iter(|| wait(&gpu)));
    let mut k = 0;
    g.bench_function("update_lights_64", |b| {
        b.iter(|| {
            k += 1;
            lighting.update_lights(&gpu.queue, &grids[k % grids.len()], &[]).expect("update");
            wait(&gpu);
        });
    });
    g.bench_function("update_lights_default_scene", |b| {
        b.iter(|| {
            k += 1;
            lighting.update_lights(&gpu.queue, &scenes[k % scenes.len()], &scene.light_images).expect("update");
            wait(&gpu);
        });
    });
    // Through the renderer: the default scene's lights moved in its prepared scene.
    let mut prepared = renderer.prepare(&scene).expect("prepare");
    let moved_scenes: Vec<Scene> = scenes
        .iter()
        .map(|lights| {
            let mut s = scene.clone();
            s.lights.clone_from(lights);
            s
        })
        .collect();
    g.bench_function("renderer_update_default_scene", |b| {
        b.iter(|| {
            k += 1;
            renderer.update(&mut prepared, &moved_scenes[k % moved_scenes.len()]).expect("update");
            wait(&gpu);
        });
    });
    g.finish();

    // Interleaved rounds: the ratio this run measured. Each round times one full prepare and the
    // mean of a run of consecutive light moves (a frame loop: steady state, as an animation
    // pays it) and of as many empty submits + waits.
    const MOVES: usize = 32;
    let (mut prepare, mut update, mut floor) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..15 {
        let t = Instant::now();
        let p = renderer.prepare(&scene).expect("prepare");
        wait(&gpu);
        prepare.push(t.elapsed().as_secs_f64());
        drop(p);
        wait(&gpu);
        let t = Instant::now();
        for _ in 0..MOVES {
            wait(&gpu);
        }
        floor.push(t.elapsed().as_secs_f64() / MOVES as f64);
        let t = Instant::now();
        for k in 0..MOVES {
            lighting.update_lights(&gpu.queue, &grids[(round + k) % grids.len()], &[]).expect("update");
            wait(&gpu);
        }
        update.push(t.elapsed().as_secs_f64() / MOVES as f64);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (p, u, f) = (median(&mut prepare), median(&mut update), median(&mut floor));
    println!(
        "\nmoving 64 lights (update_lights + submit + wait): {:.1} µs = {:.3}% of a full prepare of the default scene \
         ({:.2} ms); an empty submit + wait is {:.1} µs, so what moving adds to a frame the engine submits anyway is \
         {:.1} µs = {:.3}%; {}",
        u * 1e6,
        100.0 * u / p,
        p * 1e3,
        f * 1e6,
        (u - f) * 1e6,
        100.0 * (u - f) / p,
        gpu.describe()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
