//! GPU frame time of area-light shadows (`RenderSettings::shadows`, the ratio estimator through
//! the scene's BVH) on the shipped default scene, at 0, 1, 4 and 16 shadow rays per pixel per
//! shadowed light, at 4 rays denoised (3 à-trous iterations: the G-buffer, estimate and
//! denoiser passes count with the shading pass), and for temporal accumulation
//! (`Shadows::accumulate`) at 4 rays and 3 iterations: a frame that joins the running mean (an
//! accumulation that never fills) and a converged frame (after 16 frames: only the denoiser and
//! the shading pass run); then the shapes scene (disk, sphere, tube lights: their own samplers)
//! at 0, 1, 4 rays and 4 rays denoised:
//!
//! ```text
//! LP_NUM_THREADS=1 cargo bench -p ltc-render --bench shadows -- [--size 256] [--frames 3]
//! ```
//!
//! The variants run interleaved, round after round (median per variant), so that a machine's
//! drift hits them alike. The last column is the time above the unshadowed frame divided by
//! pixels × samples × the scene's shadowed lights (more than the rays cast: a pixel that a light
//! does not reach casts none for it, but on a GPU that runs a group's lanes in lockstep it waits
//! for the others). Prints a Markdown table (the one in docs/BENCHMARKS.md).

use ltc_render::bench::{arg, shading_ms, timed_renderer};
use ltc_render::{RenderSettings, Scene, Shadows};
use std::path::Path;

/// (rays per pixel per light, à-trous iterations, frames accumulated at most, warm-up frames)
type Variant = (u32, u32, u32, u32);

fn main() {
    let size = arg("--size", 256);
    let frames = arg("--frames", 3).max(1);
    let Some((gpu, renderer)) = timed_renderer() else { return };
    println!(
        "adapter: {}, {size}×{size}, median of {frames} interleaved rounds (GPU timestamps, shading pass)\n",
        gpu.describe()
    );
    let all =
        [(0, 0, 0, 1), (1, 0, 0, 1), (4, 0, 0, 1), (16, 0, 0, 1), (4, 3, 0, 1), (4, 3, u32::MAX, 1), (4, 3, 16, 16)];
    table(&renderer, "default.gltf", size, frames, &all);
    // The shape lights (disk, sphere, tube) of the shapes scene: their own samplers.
    table(&renderer, "shapes.gltf", size, frames, &[(0, 0, 0, 1), (1, 0, 0, 1), (4, 0, 0, 1), (4, 3, 0, 1)]);
}

/// One Markdown table: `variants` of `assets/scenes/<name>`, interleaved round after round.
fn table(renderer: &ltc_render::Renderer, name: &str, size: u32, frames: u32, variants: &[Variant]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes").join(name);
    let scene = match Scene::load_gltf(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("SKIPPED: {}: {e}", path.display());
            return;
        }
    };
    // The lights the ratio estimator shadows: every area light (point lights take one exact ray).
    let shadowed = scene.lights.len();
    let shapes = scene.lights.iter().filter(|l| l.shape.is_some()).count();
    let triangles = ltc_render::bvh::Bvh::new(&scene).triangles().len();
    println!(
        "assets/scenes/{name}: {} lights ({shapes} shapes), {shadowed} shadowed, {} point lights, {triangles} triangles in the BVH\n",
        scene.lights.len(),
        scene.point_lights.len()
    );
    let settings = |(spp, denoise, accumulate, _): Variant| RenderSettings {
        show_lights: false,
        shadows: (spp > 0).then_some(Shadows { samples_per_pixel: spp, denoise, seed: 0, accumulate }),
        ..RenderSettings::default()
    };
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); variants.len()];
    for _ in 0..frames {
        for (k, &v) in variants.iter().enumerate() {
            match shading_ms(renderer, &scene, size, v.3, 1, &settings(v)) {
                Ok(Some(t)) => times[k].push(t),
                Ok(None) => {
                    eprintln!("SKIPPED: no GPU timing");
                    return;
                }
                Err(e) => {
                    eprintln!("FAILED: {e}");
                    std::process::exit(1);
                }
            }
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let t: Vec<f64> = times.iter_mut().map(median).collect();
    println!(
        "| shadow rays per pixel per light | denoiser iterations | accumulation | shading + shadow passes (ms) | × unshadowed | per pixel × ray × light (ns) |"
    );
    println!("|---:|---:|---|---:|---:|---:|");
    let pixels = f64::from(size) * f64::from(size);
    for (k, &(spp, denoise, accumulate, _)) in variants.iter().enumerate() {
        let accumulation = match accumulate {
            0 | 1 => "—".to_owned(),
            u32::MAX => "a frame joining the mean".to_owned(),
            n => format!("converged ({n} frames)"),
        };
        let per_ray = if spp == 0 || shadowed == 0 || (accumulate > 1 && accumulate < u32::MAX) {
            "—".to_owned()
        } else {
            format!("{:.0}", (t[k] - t[0]) * 1e6 / (pixels * f64::from(spp) * shadowed as f64))
        };
        println!("| {spp} | {denoise} | {accumulation} | {:.1} | {:.2} | {per_ray} |", t[k], t[k] / t[0]);
    }
    println!();
}
