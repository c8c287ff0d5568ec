//! The benchmark scene and measurement shared by `cargo bench -p ltc-render --bench lights` and
//! `ltc-report --gpu`: a floor lit by `n` quad lights (or `n` point lights, the floor of what a
//! light can cost), every light reaching every pixel, timed with GPU timestamp queries.

use crate::{AreaLight, Camera, GpuContext, Mesh, PbrMaterial, RenderError, RenderSettings, Renderer, Scene};
use glam::{Mat4, Vec3};
use ltc_core::{Polygon, PolygonLight};

/// A floor lit by a grid of `lights` 0.4 m quads 1.5 m above it (or point lights at their
/// centres), total radiance constant, all facing the floor.
#[must_use]
pub fn light_grid_scene(lights: usize, point: bool) -> Scene {
    let mut s = Scene::new("bench");
    let floor = Mesh::floor(4.0);
    let m = s.add_mesh(floor);
    let mat = s.add_material(PbrMaterial::new(Vec3::splat(0.7), 0.5, 0.4));
    s.add_instance(m, mat, Mat4::IDENTITY);
    let side = (lights as f32).sqrt().ceil() as usize;
    for i in 0..lights {
        let (gx, gz) = ((i % side) as f32, (i / side) as f32);
        let c = Vec3::new((gx - side as f32 / 2.0) * 0.8, 1.5, (gz - side as f32 / 2.0) * 0.8);
        let radiance = Vec3::splat(4.0 / lights as f32);
        if point {
            s.add_point_light(c, radiance * 0.16);
        } else {
            let polygon = Polygon::rectangle(c, Vec3::X * 0.2, Vec3::Z * 0.2);
            s.add_light(AreaLight::new(PolygonLight { polygon, radiance, two_sided: false }));
        }
    }
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO, Vec3::Y, 0.9));
    s
}

/// Median GPU time (ms) of the shading pass over `frames` frames of `scene` at `size`², after
/// `warmup` (at least 1) frames: the first compiles the pipelines, more fill a shadow
/// accumulation ([`crate::Shadows::accumulate`]) so that converged frames are timed. `None`
/// without timestamp queries. With [`RenderSettings::shadows`] the scene's BVH is uploaded
/// first, and the estimate pass's shadow passes (G-buffer, estimates, à-trous), when they run,
/// count with the shading pass.
///
/// # Errors
/// Preparing or rendering the scene failed.
pub fn shading_ms(
    renderer: &Renderer,
    scene: &Scene,
    size: u32,
    warmup: u32,
    frames: u32,
    settings: &RenderSettings,
) -> Result<Option<f64>, RenderError> {
    let mut prepared = renderer.prepare(scene)?;
    if settings.shadows.is_some() {
        renderer.prepare_shadows(&mut prepared, scene)?;
    }
    let settings = RenderSettings { gpu_timing: true, ..*settings };
    let mut t = Vec::new();
    let warmup = warmup.max(1);
    for i in 0..warmup + frames.max(1) {
        let f = renderer.render_offscreen(&prepared, size, size, &settings)?;
        if i >= warmup {
            match f.stats.gpu {
                Some(g) => t.push(g.shading_ms + g.shadow_ms.unwrap_or(0.0)),
                None => return Ok(None),
            }
        }
    }
    t.sort_by(f64::total_cmp);
    Ok(Some(t[t.len() / 2]))
}

/// The value after `--name` in the process's arguments, or `default` (the frame benches' flags).
#[must_use]
pub fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// A headless device and a renderer on it that has GPU timestamps, or `None` after a
/// `SKIPPED: why` line on stderr (no adapter, no renderer, no timestamp queries): the frame
/// benches' start.
#[must_use]
pub fn timed_renderer() -> Option<(GpuContext, Renderer)> {
    let gpu = GpuContext::new_headless().map_err(|e| eprintln!("SKIPPED: {e}")).ok()?;
    let renderer = Renderer::new(&gpu.device, &gpu.queue).map_err(|e| eprintln!("SKIPPED: {e}")).ok()?;
    if !renderer.has_gpu_timing() {
        eprintln!("SKIPPED: the adapter has no timestamp queries");
        return None;
    }
    Some((gpu, renderer))
}

/// The shadow tests' scene: a floor lit by a 1 × 1 light at y = 2 facing it (radiance 6), a
/// rough dielectric (both lobes), optionally an occluder plane at y = 1 spanning x ∈ `occluder`
/// (the light spans x ∈ [−0.5, 0.5]); the eye at y = 0.8, below the occluder, looks straight
/// down, so every pixel shows the floor. Used by ltc-render's CPU shadow tests and the GPU ones.
#[must_use]
pub fn half_plane_scene(occluder: Option<(f32, f32)>, roughness: f32) -> Scene {
    let mut scene = Scene::new("shadows");
    let floor = scene.add_mesh(Mesh::floor(3.0));
    let m = scene.add_material(PbrMaterial::new(Vec3::splat(0.8), 0.0, roughness));
    scene.add_instance(floor, m, Mat4::IDENTITY);
    if let Some((x0, x1)) = occluder {
        let quad = scene.add_mesh(Mesh::floor(0.5));
        let t = Mat4::from_translation(Vec3::new(0.5 * (x0 + x1), 1.0, 0.0))
            * Mat4::from_scale(Vec3::new(x1 - x0, 1.0, 8.0));
        scene.add_instance(quad, m, t);
    }
    let light = Polygon::rectangle(Vec3::new(0.0, 2.0, 0.0), Vec3::X * 0.5, Vec3::Z * 0.5);
    scene.add_light(AreaLight::new(PolygonLight { polygon: light, radiance: Vec3::splat(6.0), two_sided: false }));
    scene.camera = Some(Camera::look_at(Vec3::new(0.0, 0.8, 0.0), Vec3::ZERO, -Vec3::Z, 1.2));
    scene
}
