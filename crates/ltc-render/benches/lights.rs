//! GPU frame time with timestamp queries at 512² (default) for 1, 4, 16, 64 quad lights vs the
//! same scene lit by as many point lights (the floor of what a light can cost):
//!
//! ```text
//! cargo bench -p ltc-render --bench lights -- [--size 512] [--frames 3]
//! ```
//!
//! Every light reaches every pixel (no ranges, all above the floor and facing it), so the
//! shading pass costs `pixels × lights`; the per-light cost is the slope between 1 and 64
//! lights. Prints a Markdown table (the one in docs/BENCHMARKS.md).

use ltc_core::{EdgeMode, HorizonMode};
use ltc_render::bench::{arg, light_grid_scene, shading_ms, timed_renderer};
use ltc_render::{LightLists, RenderSettings};

fn main() {
    let size = arg("--size", 512);
    let frames = arg("--frames", 3).max(1);
    let Some((gpu, renderer)) = timed_renderer() else { return };
    println!("adapter: {}, {size}×{size}, median of {frames} frames (GPU timestamps, shading pass)\n", gpu.describe());
    // Two LTC paths: the exact-quality default (clip + polynomial edges) and the cheapest one
    // (sphere approximation through the table + the fast edge fit); the point light is the floor.
    let variants = [
        ("default: clip + polynomial edges", HorizonMode::Clip, EdgeMode::Polynomial),
        ("cheap: sphere table + fast edges", HorizonMode::SphereTable, EdgeMode::Fast),
    ];
    for (name, horizon, edge) in variants {
        println!("LTC path {name}\n");
        println!("| lights | LTC quads (ms) | point lights (ms) | ratio |");
        println!("|---:|---:|---:|---:|");
        let settings = RenderSettings {
            gpu_timing: true,
            show_lights: false,
            light_lists: LightLists::PerDraw,
            horizon,
            edge,
            ..RenderSettings::default()
        };
        let mut results = Vec::new();
        for n in [1usize, 4, 16, 64] {
            let mut row = [0.0f64; 2];
            for (k, point) in [false, true].into_iter().enumerate() {
                row[k] = shading_ms(&renderer, &light_grid_scene(n, point), size, 1, frames, &settings)
                    .expect("bench frame")
                    .unwrap_or(f64::NAN);
            }
            println!("| {n} | {:.1} | {:.1} | {:.2} |", row[0], row[1], row[0] / row[1]);
            results.push((n, row));
        }
        let (n0, a) = results[0];
        let (n1, b) = results[results.len() - 1];
        let per_quad = (b[0] - a[0]) / (n1 - n0) as f64;
        let per_point = (b[1] - a[1]) / (n1 - n0) as f64;
        println!(
            "\nper light (slope {n0}→{n1}): LTC quad {per_quad:.2} ms, point {per_point:.2} ms, ratio {:.2} (goal ≤ 2.5)\n",
            per_quad / per_point
        );
    }
}
