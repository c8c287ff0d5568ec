//! Integrated-picture tests on the GPU (lavapipe in CI): the renderer against ltc-core's `shade`
//! pixel by pixel, against the Monte Carlo ground truth, against the CPU fallback, and golden
//! images of the shipped scene. All use `Renderer::render` (through `render_offscreen`), the
//! same call the example and an engine make.
//!
//! Re-bless the goldens: `LTC_BLESS=1 cargo test -p ltc-tests --test render golden`.

use glam::{DVec3, Vec2, Vec3};
use ltc_core::brdf::Ggx;
use ltc_core::ground_truth::{lambert_form_factor, polygon_integral};
use ltc_core::shade::shading_frame;
use ltc_core::{Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, shade};
use ltc_render::{
    AreaLight, Camera, DebugView, Mesh, PbrMaterial, RenderSettings, Renderer, Scene, Tonemap, read_png, write_png,
};

const N: u32 = 64;

/// A 10 m floor at y = 0 and three lights: a quad facing down, a two-sided triangle, and a quad
/// standing through the floor (straddling every floor point's horizon).
fn analytic_scene(material: PbrMaterial) -> Scene {
    let mut s = Scene::new("analytic plane");
    let floor = Mesh::floor(5.0);
    let m = s.add_mesh(floor);
    let mat = s.add_material(material);
    s.add_instance(m, mat, glam::Mat4::IDENTITY);
    s.add_rect_light(Vec3::new(-0.4, 1.2, -0.3), Vec3::Z * 0.5, Vec3::X * 0.7, Vec3::new(4.0, 3.5, 3.0), false)
        .unwrap();
    s.add_polygon_light(
        &[Vec3::new(0.8, 0.4, 0.6), Vec3::new(1.6, 0.5, 0.2), Vec3::new(1.1, 1.3, 0.0)],
        Vec3::new(1.0, 2.0, 6.0),
        true,
    )
    .unwrap();
    // Vertical, facing +z (towards the camera side), reaching 0.3 below the floor.
    s.add_rect_light(Vec3::new(0.3, 0.2, -1.2), Vec3::X * 0.4, Vec3::Y * 0.5, Vec3::new(5.0, 1.0, 1.0), false).unwrap();
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 2.5, 3.0), Vec3::new(0.0, 0.0, -0.3), Vec3::Y, 0.9));
    s
}

/// Linear output in the most precise HDR format `renderer` has, with that format's relative
/// rounding (`ltc_tests::linear_hdr`: 0 for f32 in practice, 2⁻¹¹ for f16 on GL).
fn linear_settings(renderer: &Renderer, debug_view: DebugView) -> (RenderSettings, f32) {
    let (hdr_format, rounding) = ltc_tests::linear_hdr(renderer);
    let settings = RenderSettings {
        tonemap: Tonemap::None,
        hdr_format,
        show_lights: false,
        debug_view,
        ..RenderSettings::default()
    };
    (settings, rounding)
}

/// The floor point seen through pixel (x, y), if any.
fn floor_point(cam: &Camera, x: u32, y: u32) -> Option<ShadingPoint> {
    let (o, d) = cam.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), N, N);
    if d.y >= -1e-3 {
        return None;
    }
    let t = -o.y / d.y;
    let p = o + d * t;
    (p.x.abs() < 4.9 && p.z.abs() < 4.9).then_some(ShadingPoint {
        position: Vec3::new(p.x, 0.0, p.z),
        normal: Vec3::Y,
        view: -d,
    })
}

#[test]
fn analytic_plane_matches_ltc_core_shade() {
    let Some((gpu, _lock)) = ltc_tests::gpu("analytic_plane_matches_ltc_core_shade") else { return };
    let material = PbrMaterial {
        base_color: glam::Vec4::new(0.7, 0.5, 0.3, 1.0),
        metallic: 0.3,
        roughness: 0.45,
        ..Default::default()
    };
    let scene = analytic_scene(material.clone());
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let (settings, rounding) = linear_settings(&renderer, DebugView::Full);
    let frame = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
    let cam = scene.camera.unwrap();
    let tables = Tables { ggx: ltc_core::defaults::ggx(), diffuse: None };
    // Rasterized positions differ from the ray-plane intersection by f32 rounding (~1e-6 m); the
    // radiance gradient turns that into ≲1e-5 relative; the GPU's atan2 adds ≲6e-5·S
    // (conformance.rs). Bound: 2e-4 relative + 2e-4 absolute (radiance ≤ 6), plus the HDR
    // target's rounding.
    let c = floor_against_cpu(
        &frame,
        &cam,
        |v| (2e-4 + rounding) * v + 2e-4,
        |p| {
            scene
                .lights
                .iter()
                .map(|l| shade(p, &l.light, &material.core(), tables, ShadeOptions::default()).total())
                .sum()
        },
    );
    eprintln!("analytic plane: {c}");
    assert!(c.pixels > N * N / 2, "the floor should fill most of the image ({} pixels)", c.pixels);
    assert!(c.fails.is_empty(), "{}", c.fails.join("\n"));
}

/// The GPU's floor pixels of `frame` against `cpu` at the same points.
struct FloorComparison {
    pixels: u32,
    /// Pixels whose CPU value exceeds 1e-2.
    lit: u32,
    worst_abs: f32,
    /// Largest |Δ| / value over the lit pixels, and where: (x, y, GPU, CPU).
    worst_rel: f32,
    worst_at: (u32, u32, Vec3, Vec3),
    /// The first ten pixels beyond `tol`.
    fails: Vec<String>,
}

impl std::fmt::Display for FloorComparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} pixels ({} lit), max |Δ| {:.3e}, max relative {:.3e} (values > 1e-2) at {:?}",
            self.pixels, self.lit, self.worst_abs, self.worst_rel, self.worst_at
        )
    }
}

/// Compares every floor pixel of `frame` (seen by `cam`) with `cpu` at its ray-plane point;
/// `tol(value)` is the allowed |Δ| for a CPU value.
fn floor_against_cpu(
    frame: &ltc_render::Offscreen,
    cam: &Camera,
    tol: impl Fn(f32) -> f32,
    cpu: impl Fn(&ShadingPoint) -> Vec3,
) -> FloorComparison {
    let mut c = FloorComparison {
        pixels: 0,
        lit: 0,
        worst_abs: 0.0,
        worst_rel: 0.0,
        worst_at: (0, 0, Vec3::ZERO, Vec3::ZERO),
        fails: Vec::new(),
    };
    for y in 0..N {
        for x in 0..N {
            let Some(p) = floor_point(cam, x, y) else { continue };
            let want = cpu(&p);
            let g = frame.hdr.rgb(x, y);
            let d = (g - want).abs().max_element();
            c.worst_abs = c.worst_abs.max(d);
            if want.max_element() > 1e-2 {
                if d / want.max_element() > c.worst_rel {
                    c.worst_rel = d / want.max_element();
                    c.worst_at = (x, y, g, want);
                }
                c.lit += 1;
            }
            c.pixels += 1;
            if (d > tol(want.max_element()) || d.is_nan()) && c.fails.len() < 10 {
                c.fails.push(format!("pixel ({x}, {y}) at {:?}: gpu {g} vs cpu {want}", p.position));
            }
        }
    }
    c
}

/// The floor lit by disk, ellipse, sphere, line and tube lights (ltc-core's shapes), some in hard
/// places: a disk through the floor (straddling every point's horizon), a sphere sunk into the
/// floor (points inside it see the whole hemisphere), a sphere nearly touching it.
fn shapes_scene(material: PbrMaterial) -> Scene {
    use ltc_core::{Disk, Line, Shape, ShapeLight, Sphere, Tube};
    let mut s = Scene::new("shapes");
    let m = s.add_mesh(Mesh::floor(5.0));
    let mat = s.add_material(material);
    s.add_instance(m, mat, glam::Mat4::IDENTITY);
    let shapes = [
        (Shape::Disk(Disk::circle(Vec3::new(0.6, 1.0, 0.2), Vec3::NEG_Y, 0.35)), Vec3::new(3.0, 2.5, 2.0), false),
        (
            Shape::Disk(Disk::new(Vec3::new(-0.8, 0.15, -0.6), Vec3::new(0.5, 0.0, 0.1), Vec3::new(0.0, 0.4, 0.25))),
            Vec3::new(1.0, 2.0, 4.0),
            true,
        ),
        (Shape::Sphere(Sphere::new(Vec3::new(0.9, 0.25, -0.5), 0.2)), Vec3::new(4.0, 1.5, 0.5), false),
        (Shape::Sphere(Sphere::new(Vec3::new(-1.5, 0.05, 0.6), 0.3)), Vec3::new(0.5, 3.0, 1.0), false),
        (Shape::Tube(Tube::new(Vec3::new(-1.2, 0.6, -1.5), Vec3::new(0.8, 0.9, -1.2), 0.05)), Vec3::splat(3.0), false),
        (
            Shape::Line(Line::new(Vec3::new(1.3, 0.3, 0.8), Vec3::new(1.8, 0.5, -0.4), 0.02)),
            Vec3::new(6.0, 6.0, 2.0),
            false,
        ),
    ];
    for (shape, radiance, two_sided) in shapes {
        s.add_light(ltc_render::AreaLight::from_shape(ShapeLight { shape, radiance, two_sided }));
    }
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 2.5, 3.0), Vec3::new(0.0, 0.0, -0.3), Vec3::Y, 0.9));
    s
}

/// The GPU twin of ltc-core's shapes (`shapes.wgsl`) against `shade_shape`, pixel by pixel, in
/// every horizon mode.
#[test]
fn shape_lights_match_ltc_core_shade_shape() {
    let Some((gpu, _lock)) = ltc_tests::gpu("shape_lights_match_ltc_core_shade_shape") else { return };
    let material = PbrMaterial {
        base_color: glam::Vec4::new(0.7, 0.5, 0.3, 1.0),
        metallic: 0.3,
        roughness: 0.3,
        ..Default::default()
    };
    let scene = shapes_scene(material.clone());
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let cam = scene.camera.unwrap();
    let tables = Tables { ggx: ltc_core::defaults::ggx(), diffuse: None };
    for horizon in [ltc_core::HorizonMode::Clip, ltc_core::HorizonMode::Sphere, ltc_core::HorizonMode::SphereTable] {
        let (settings, rounding) = linear_settings(&renderer, DebugView::Full);
        let settings = RenderSettings { horizon, ..settings };
        let frame = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
        assert!(frame.stats.key.contains(ltc_render::PipelineKey::SHAPES), "{:?}", frame.stats.key);
        let options = ShadeOptions { horizon, ..ShadeOptions::default() };
        // As for polygons (analytic_plane_matches_ltc_core_shade), rasterized positions are
        // ~1e-6 m off the ray-plane point and the GPU's acos/atan2/sin/cos a few ulps off libm's
        // (cone root, cap arcs); near the rim of the sphere sunk into the floor the integral's
        // gradient is unbounded (it goes as the square root of the distance to the rim), which is
        // where the largest difference is measured: 7.0e-4 relative on lavapipe (Vulkan).
        // Bound: 2e-3 relative + 1e-3 absolute, plus the HDR target's rounding.
        let c = floor_against_cpu(
            &frame,
            &cam,
            |v| (2e-3 + rounding) * v + 1e-3,
            |p| {
                scene
                    .lights
                    .iter()
                    .filter_map(ltc_render::AreaLight::shape_light)
                    .map(|l| ltc_core::shade_shape(p, &l, &material.core(), tables, options).total())
                    .sum()
            },
        );
        eprintln!("shape lights ({horizon:?}): {c}");
        assert!(c.lit > N * N / 4, "the shape lights should light most of the floor ({} pixels)", c.lit);
        assert!(c.fails.is_empty(), "{horizon:?}: {}", c.fails.join("\n"));
    }
}

#[test]
fn specular_within_the_fit_error_of_monte_carlo() {
    let Some((gpu, _lock)) = ltc_tests::gpu("specular_within_the_fit_error_of_monte_carlo") else { return };
    // F0 = 1 (white metal): the specular is radiance × norm × ∫D, the quantity the fit and
    // docs/ACCURACY.md measure (no Fresnel approximation on top).
    let roughness = 0.4;
    let material = PbrMaterial { base_color: glam::Vec4::ONE, metallic: 1.0, roughness, ..Default::default() };
    let scene = analytic_scene(material);
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let (settings, rounding) = linear_settings(&renderer, DebugView::Specular);
    let frame = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
    let cam = scene.camera.unwrap();
    let ggx = Ggx::from_roughness(f64::from(roughness));
    let (mut sum_err, mut sum_scale, mut worst, mut px) = (0.0, 0.0, 0.0f64, 0);
    let mut fails = Vec::new();
    for y in (2..N).step_by(7) {
        for x in (2..N).step_by(7) {
            let Some(p) = floor_point(&cam, x, y) else { continue };
            let (to_local, cos) = shading_frame(p.normal, p.view);
            let wo = DVec3::new(f64::from((1.0 - cos * cos).max(0.0).sqrt()), 0.0, f64::from(cos));
            let albedo = f64::from(ltc_core::defaults::ggx().sample(roughness, cos).norm);
            let (mut mc, mut var, mut scale) = (0.0, 0.0, 0.0);
            for (k, l) in scene.lights.iter().enumerate() {
                let local = ltc_core::shade::LocalPolygon::new(&l.light.polygon, p.position, to_local);
                let two = l.light.two_sided;
                if local.facing == 0.0 || (!two && local.facing < 0.0) {
                    continue;
                }
                let v: Vec<DVec3> = local.vertices().iter().map(|q| q.as_dvec3()).collect();
                let e = polygon_integral(&ggx, wo, &v, 20_000, (y * N + x) as u64 * 8 + k as u64);
                let r = f64::from(l.light.radiance.max_element());
                mc += r * e.value;
                var += (r * e.std_error).powi(2);
                scale += r * albedo;
            }
            let g = f64::from(frame.hdr.rgb(x, y).max_element());
            let err = (g - mc).abs();
            // Bound: 4σ of the estimate + 5% of the lobe (radiance × directional albedo): the
            // table's worst "lobe error" in docs/ACCURACY.md is 4.6% (grazing, exact clipping).
            let bound = 4.0 * var.sqrt() + 0.05 * scale + f64::from(rounding) * g;
            worst = worst.max(err / scale.max(1e-12));
            sum_err += err;
            sum_scale += scale;
            px += 1;
            if err > bound {
                fails
                    .push(format!("pixel ({x}, {y}): LTC {g:.5} vs MC {mc:.5} ± {:.5} (bound {bound:.5})", var.sqrt()));
            }
        }
    }
    let mean = sum_err / sum_scale;
    eprintln!("LTC vs Monte Carlo ({px} pixels): mean lobe error {:.3}%, max {:.3}%", mean * 100.0, worst * 100.0);
    // Image level: the mean lobe error is ~ACCURACY.md's p90 (0.46%) or better; 1% bound.
    assert!(mean < 0.01, "mean lobe error {mean}");
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn diffuse_matches_the_exact_lambert_form_factor() {
    let Some((gpu, _lock)) = ltc_tests::gpu("diffuse_matches_the_exact_lambert_form_factor") else { return };
    let material = PbrMaterial {
        base_color: glam::Vec4::new(0.8, 0.8, 0.8, 1.0),
        metallic: 0.0,
        roughness: 0.7,
        ..Default::default()
    };
    let scene = analytic_scene(material);
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let (settings, rounding) = linear_settings(&renderer, DebugView::Diffuse);
    let frame = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
    let cam = scene.camera.unwrap();
    let mut worst = 0.0f64;
    for y in (0..N).step_by(3) {
        for x in (0..N).step_by(3) {
            let Some(p) = floor_point(&cam, x, y) else { continue };
            let (to_local, _) = shading_frame(p.normal, p.view);
            let mut exact = 0.0;
            for l in &scene.lights {
                let local = ltc_core::shade::LocalPolygon::new(&l.light.polygon, p.position, to_local);
                if local.facing == 0.0 || (!l.light.two_sided && local.facing < 0.0) {
                    continue;
                }
                let v: Vec<DVec3> = local.vertices().iter().map(|q| q.as_dvec3()).collect();
                exact += f64::from(l.light.radiance.x) * 0.8 * lambert_form_factor(&v);
            }
            let g = f64::from(frame.hdr.rgb(x, y).x);
            let e = (g - exact).abs() / exact.max(1e-2);
            worst = worst.max(e);
        }
    }
    eprintln!("diffuse vs exact f64 form factor: max relative error {worst:.3e}");
    // Lambert is the identity LTC: exact up to f32 and the GPU's atan2 (conformance.rs), plus
    // the HDR target's rounding.
    assert!(worst < 1e-3 + f64::from(rounding), "{worst}");
}

#[test]
fn cpu_fallback_matches_gpu() {
    let Some((gpu, _lock)) = ltc_tests::gpu("cpu_fallback_matches_gpu") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let settings = RenderSettings { hdr_format: ltc_tests::linear_hdr(&renderer).0, ..RenderSettings::default() };
    let (w, h) = (96, 54);
    // The showcase has a textured light, prefiltered on the GPU and on the CPU alike. The screen's
    // own surface is drawn flat here: its 128² emissive texture minified to ~20 px aliases
    // differently with (GPU) and without (CPU) mipmaps, which is not what this test is about;
    // the light's texture (`light_images`) stays and lights the floor in both renders.
    for file in ["default.gltf", "classic.gltf", "shapes.gltf"] {
        let mut scene = shipped_scene(file);
        for m in &mut scene.materials {
            m.emissive_texture = None;
        }
        let prepared = renderer.prepare(&scene).unwrap();
        let g = renderer.render_offscreen(&prepared, w, h, &settings).unwrap();
        let c = ltc_render::cpu::render(&scene, w, h, &settings)
            .expect("cpu render")
            .to_ldr(settings.tonemap, settings.exposure_ev);
        let (d, _) = ltc_tests::diff_images(&g.ldr, &c, 8);
        let (lg, lc) = (ltc_tests::mean_level(&g.ldr), ltc_tests::mean_level(&c));
        eprintln!("CPU fallback vs GPU ({file} {w}×{h}): {d:?}, mean levels {lg:.1} / {lc:.1}");
        // Both scenes are lit (mean ≈ 20 levels): two black or blank renders cannot pass.
        assert!(lg > 5.0 && lc > 5.0 && lg < 250.0, "{file}: mean levels {lg} / {lc}");
        // Same shading; differences are texture filtering (no mipmaps on the CPU), edge pixels
        // (rasterization vs ray casting) and 8-bit rounding.
        assert!(d.over_fraction < 0.03 && d.mean < 1.5, "{file}: {d:?}");
    }
}

fn shipped_scene(file: &str) -> Scene {
    Scene::load_gltf(&ltc_tests::workspace_root().join("assets/scenes").join(file)).unwrap()
}

/// Renders `scene_file` at 192×108 and compares it with `tests/goldens/<name>.png`.
fn golden(name: &str, scene_file: &str, settings: RenderSettings) {
    golden_with(name, scene_file, ltc_render::GltfOptions::default(), settings);
}

/// [`golden`] with the scene loaded with `options`.
fn golden_with(name: &str, scene_file: &str, options: ltc_render::GltfOptions, settings: RenderSettings) {
    let Some((gpu, _lock)) = ltc_tests::gpu(name) else { return };
    let path = ltc_tests::workspace_root().join("assets/scenes").join(scene_file);
    let scene = Scene::load_gltf_with(&path, options).unwrap();
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let frame = renderer.render_offscreen(&prepared, 192, 108, &settings).unwrap();
    let path = ltc_tests::golden_path(name);
    if ltc_tests::blessing() {
        write_png(&path, &frame.ldr).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let expected = read_png(&path).unwrap_or_else(|e| panic!("{e} (bless with LTC_BLESS=1)"));
    let (d, vis) = ltc_tests::diff_images(&frame.ldr, &expected, 3);
    eprintln!("golden {name}: {d:?}");
    // Tolerance: ≤ 0.5% of pixels off by more than 3 levels and a mean under 0.5 levels —
    // room for another driver's rounding, none for a changed picture.
    if !(d.over_fraction <= 0.005 && d.mean <= 0.5) {
        let actual = path.with_file_name(format!("{name}-actual.png"));
        let diff = path.with_file_name(format!("{name}-diff.png"));
        write_png(&actual, &frame.ldr).unwrap();
        write_png(&diff, &vis).unwrap();
        panic!("golden {name} differs: {d:?}; wrote {} and {}", actual.display(), diff.display());
    }
}

/// The showcase (the main job's scene; textured, two-sided, straddling, convex-quad and general
/// lights in one frame).
#[test]
fn golden_default_scene() {
    golden("default", "default.gltf", RenderSettings::default());
}

/// The showcase's room lit by a true disk, a sphere and a tube light (the shape path).
#[test]
fn golden_shapes_scene() {
    golden("shapes", "shapes.gltf", RenderSettings::default());
}

/// The first default scene, kept with its goldens (unchanged pictures since it was the default:
/// its disk light read as the octagon it was then, `GltfOptions::disks_as_polygons`).
#[test]
fn golden_classic_scene() {
    let octagon = ltc_render::GltfOptions::disks_as_polygons(ltc_render::gltf_scene::DISK_SEGMENTS);
    golden_with("classic", "classic.gltf", octagon, RenderSettings::default());
}

#[test]
fn golden_classic_scene_sphere_horizon() {
    let octagon = ltc_render::GltfOptions::disks_as_polygons(ltc_render::gltf_scene::DISK_SEGMENTS);
    golden_with(
        "classic-sphere",
        "classic.gltf",
        octagon,
        RenderSettings { horizon: ltc_core::HorizonMode::SphereTable, ..RenderSettings::default() },
    );
}

/// The classic scene as it loads by default: its disk light a true disk. Differs from the
/// octagon's golden only around the disk and what it lights.
#[test]
fn golden_classic_scene_true_disk() {
    golden("classic-true-disk", "classic.gltf", RenderSettings::default());
}

#[test]
fn many_lights_use_gpu_tiles_and_match_per_draw_lists() {
    let Some((gpu, _lock)) = ltc_tests::gpu("many_lights_use_gpu_tiles_and_match_per_draw_lists") else { return };
    let material = PbrMaterial {
        base_color: glam::Vec4::new(0.7, 0.7, 0.7, 1.0),
        metallic: 0.0,
        roughness: 0.5,
        ..Default::default()
    };
    let mut scene = analytic_scene(material);
    scene.lights.clear();
    // 64 small lights in a grid with ranges, so tiles cull most of them.
    for i in 0..64 {
        let (gx, gz) = ((i % 8) as f32 - 3.5, (i / 8) as f32 - 3.5);
        let c = Vec3::new(gx * 0.6, 0.3, gz * 0.6 - 0.5);
        let light = PolygonLight {
            // X × Z = −Y: facing the floor (the first version faced up and rendered black).
            polygon: Polygon::rectangle(c, Vec3::X * 0.08, Vec3::Z * 0.08),
            radiance: Vec3::new(1.0 + (i % 3) as f32, 2.0, 1.0 + (i % 5) as f32),
            two_sided: false,
        };
        scene.add_light(AreaLight { range: Some(1.0), ..AreaLight::new(light) });
    }
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let (base, _) = linear_settings(&renderer, DebugView::Full);
    let tiled = renderer.render_offscreen(&prepared, N, N, &base).unwrap();
    assert!(tiled.stats.key.contains(ltc_render::PipelineKey::TILED), "{:?}", tiled.stats.key);
    let flat = renderer
        .render_offscreen(&prepared, N, N, &RenderSettings { light_lists: ltc_render::LightLists::PerDraw, ..base })
        .unwrap();
    let mut worst = 0.0f32;
    for (a, b) in tiled.hdr.rgba.iter().zip(&flat.hdr.rgba) {
        for k in 0..3 {
            worst = worst.max((a[k] - b[k]).abs() / b[k].abs().max(1e-2));
        }
    }
    let lit = flat.hdr.rgba.iter().filter(|p| p[0].max(p[1]).max(p[2]) > 1e-3).count();
    eprintln!("64 lights: tiled vs per-draw lists, max relative difference {worst:.3e}, {lit} lit pixels");
    // Two black images would agree: most of the floor is lit by some of the 64 lights.
    assert!(lit > (N * N / 4) as usize, "{lit} lit pixels");
    // Same lights in the same order reach each pixel (the tile pass only drops lights that
    // give exactly 0): equal up to f32 summation of zero terms.
    assert!(worst < 1e-5, "{worst}");
}

/// What used to panic inside wgpu is a typed error, and the renderer keeps working after it:
/// a target beyond the device's limits (checked before anything is created), a target view wgpu
/// rejects (captured by the error scopes), a malformed scene on the CPU path.
#[test]
fn gpu_errors_are_typed_not_panics() {
    use ltc_render::RenderError;
    let Some((gpu, _lock)) = ltc_tests::gpu("gpu_errors_are_typed_not_panics") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let scene = analytic_scene(PbrMaterial::default());
    let prepared = renderer.prepare(&scene).unwrap();
    let settings = RenderSettings::default();
    // 100000² (the new user's --width 100000 --height 100000).
    match renderer.render_offscreen(&prepared, 100_000, 100_000, &settings) {
        Err(e @ RenderError::Limit { .. }) => assert!(e.to_string().contains("max_texture_dimension_2d"), "{e}"),
        other => panic!("expected a limit error, got {:?}", other.map(|_| ())),
    }
    // A view of a texture that cannot be rendered to (no RENDER_ATTACHMENT usage): wgpu's
    // validation error, captured.
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("not a render target"),
        size: wgpu::Extent3d { width: 8, height: 8, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    match renderer.render(&prepared, &view, &settings) {
        Err(e @ RenderError::Wgpu { .. }) => assert!(e.to_string().contains("recording the frame"), "{e}"),
        other => panic!("expected a captured wgpu error, got {:?}", other.map(|_| ())),
    }
    // The renderer still renders, and what it renders is lit.
    let ok = renderer.render_offscreen(&prepared, 32, 32, &settings).expect("a normal frame after the errors");
    assert!(ltc_tests::mean_level(&ok.ldr) > 1.0, "mean level {}", ltc_tests::mean_level(&ok.ldr));
    // The CPU path validates like prepare.
    let mut bad = scene.clone();
    bad.meshes[0].indices.push(9999);
    assert!(matches!(renderer.prepare(&bad), Err(RenderError::Scene(_))));
    assert!(matches!(ltc_render::cpu::render(&bad, 8, 8, &settings), Err(RenderError::Scene(_))));
    assert!(matches!(ltc_render::cpu::render(&scene, 100_000, 100_000, &settings), Err(RenderError::Limit { .. })));
}

/// A WebGL2-class device (wgpu's WebGL2 limits: no storage buffers, no compute, 16 KiB uniform
/// bindings) renders through uniform arrays: the analytic scene plus an octagon (general path)
/// and a point light gives the full device's image (the same arithmetic: 1e-5 relative, the f32
/// rounding of a differently scheduled sum); more lights than its array holds and textured
/// lights are typed errors.
fn webgl2_class_device_renders_with_uniform_arrays(gpu: &ltc_render::GpuContext) {
    use ltc_render::RenderError;
    use ltc_render::shaders::LightStorage;
    let (device, queue) = ltc_tests::device_with(wgpu::Limits::downlevel_webgl2_defaults());
    let webgl = Renderer::new(&device, &queue).expect("a renderer on a WebGL2-class device");
    assert_eq!(webgl.light_storage(), LightStorage::Uniform { lights: 51, indices: 4096, points: 256 });
    let material = PbrMaterial { base_color: glam::Vec4::ONE, roughness: 0.35, metallic: 0.3, ..Default::default() };
    let mut scene = analytic_scene(material);
    let octagon = ltc_render::scene::disk_polygon(Vec3::new(-1.2, 0.9, 0.4), Vec3::new(0.3, -1.0, 0.1), 0.3, 8);
    scene.add_polygon_light(&octagon, Vec3::new(2.0, 4.0, 1.0), false).unwrap();
    scene.add_point_light(Vec3::new(0.5, 1.0, 0.8), Vec3::splat(0.6));
    let full = Renderer::new(&gpu.device, &gpu.queue).unwrap();
    let (settings, _) = linear_settings(&full, DebugView::Full);
    let frame = webgl.render_offscreen(&webgl.prepare(&scene).unwrap(), N, N, &settings).unwrap();
    assert!(frame.stats.key.contains(ltc_render::PipelineKey::GENERAL_LIGHTS), "{:?}", frame.stats.key);
    let reference = full.render_offscreen(&full.prepare(&scene).unwrap(), N, N, &settings).unwrap();
    let mut worst = 0.0f32;
    let mut lit = 0;
    for (a, b) in frame.hdr.rgba.iter().zip(&reference.hdr.rgba) {
        lit += usize::from(b[0] > 1e-3);
        for k in 0..3 {
            worst = worst.max((a[k] - b[k]).abs() / b[k].abs().max(1e-2));
        }
    }
    eprintln!(
        "WebGL2-class device (uniform arrays) vs full device: max relative difference {worst:.3e}, {lit} lit pixels"
    );
    assert!(lit > (N * N / 4) as usize && worst < 1e-5, "{worst}, {lit} lit");
    // 60 lights do not fit its 51-light array: a typed limit error before anything is uploaded.
    let mut many = scene.clone();
    for i in 0..60 {
        let c = Vec3::new((i % 8) as f32 * 0.6 - 2.1, 0.3, (i / 8) as f32 * 0.6 - 2.6);
        many.add_rect_light(c, Vec3::X * 0.08, Vec3::Z * 0.08, Vec3::ONE, false).unwrap();
    }
    match webgl.prepare(&many) {
        Err(e @ RenderError::Limit { .. }) => assert!(e.to_string().contains("area lights"), "{e}"),
        other => panic!("60 lights on a 51-light device: {:?}", other.map(|_| ())),
    }
    // Textured lights need storage buffers and a compute prefilter.
    assert!(matches!(webgl.prepare(&shipped_scene("textured.gltf")), Err(RenderError::Unsupported { .. })));
}

/// Downlevel devices get what they can run: without compute shaders the per-draw light lists
/// serve a 64-light scene (no tile pass) and match the tiled image of a full device; a
/// WebGL2-class device (no storage buffers) renders through uniform arrays
/// (`webgl2_class_device_renders_with_uniform_arrays`).
#[test]
fn downlevel_devices_render_or_are_refused_with_typed_errors() {
    use ltc_render::RenderError;
    let Some((gpu, _lock)) = ltc_tests::gpu("downlevel_devices_render_or_are_refused_with_typed_errors") else {
        return;
    };
    webgl2_class_device_renders_with_uniform_arrays(gpu);
    let no_compute = wgpu::Limits {
        max_compute_workgroup_storage_size: 0,
        max_compute_invocations_per_workgroup: 0,
        max_compute_workgroup_size_x: 0,
        max_compute_workgroup_size_y: 0,
        max_compute_workgroup_size_z: 0,
        max_compute_workgroups_per_dimension: 0,
        ..wgpu::Limits::default()
    };
    let (device, queue) = ltc_tests::device_with(no_compute);
    let renderer = Renderer::new(&device, &queue).expect("a renderer without compute shaders");
    let material = PbrMaterial { base_color: glam::Vec4::ONE, roughness: 0.5, ..Default::default() };
    let mut scene = analytic_scene(material);
    scene.lights.clear();
    for i in 0..64 {
        let c = Vec3::new((i % 8) as f32 * 0.6 - 2.1, 0.3, (i / 8) as f32 * 0.6 - 2.6);
        let polygon = Polygon::rectangle(c, Vec3::X * 0.08, Vec3::Z * 0.08);
        scene.add_light(AreaLight {
            range: Some(1.0),
            ..AreaLight::new(PolygonLight { polygon, radiance: Vec3::ONE * 2.0, two_sided: false })
        });
    }
    let (settings, _) = linear_settings(&renderer, DebugView::Full);
    let frame = renderer.render_offscreen(&renderer.prepare(&scene).unwrap(), N, N, &settings).unwrap();
    assert!(!frame.stats.key.contains(ltc_render::PipelineKey::TILED), "{:?}", frame.stats.key);
    let tiled_request = RenderSettings { light_lists: ltc_render::LightLists::Tiled, ..settings };
    let prepared = renderer.prepare(&scene).unwrap();
    assert!(matches!(renderer.render_offscreen(&prepared, N, N, &tiled_request), Err(RenderError::Unsupported { .. })));
    // The full device's tiled image of the same scene.
    let full = Renderer::new(&gpu.device, &gpu.queue).unwrap();
    let reference = full.render_offscreen(&full.prepare(&scene).unwrap(), N, N, &settings).unwrap();
    assert!(reference.stats.key.contains(ltc_render::PipelineKey::TILED));
    let mut worst = 0.0f32;
    let mut lit = 0;
    for (a, b) in frame.hdr.rgba.iter().zip(&reference.hdr.rgba) {
        lit += usize::from(b[0] > 1e-3);
        for k in 0..3 {
            worst = worst.max((a[k] - b[k]).abs() / b[k].abs().max(1e-2));
        }
    }
    eprintln!("no-compute device vs tiled: max relative difference {worst:.3e}, {lit} lit pixels");
    assert!(lit > (N * N / 4) as usize && worst < 1e-5, "{worst}, {lit} lit");
}

/// `Renderer::update` (lights and instance transforms moved in place) renders exactly what a
/// fresh `prepare` of the moved scene renders, on the showcase (textured, two-sided, quad and
/// general lights); so does a scene with a light removed (the lighting layer takes any number of
/// lights); a scene with another instance count is refused with a typed error.
#[test]
fn update_moves_lights_and_instances_like_prepare() {
    let Some((gpu, _lock)) = ltc_tests::gpu("update_moves_lights_and_instances_like_prepare") else { return };
    let scene = shipped_scene("default.gltf");
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let mut prepared = renderer.prepare(&scene).unwrap();
    let mut moved = scene.clone();
    let offset = Vec3::new(0.35, 0.1, 0.25);
    for l in &mut moved.lights {
        let v: Vec<Vec3> = l.light.polygon.vertices().iter().map(|p| *p + offset).collect();
        l.light.polygon = ltc_core::Polygon::new(&v);
        if let Some(t) = &mut l.texture {
            t.frame.origin += offset;
        }
    }
    moved.instances[2].transform =
        glam::Mat4::from_translation(Vec3::new(0.0, 0.3, 0.0)) * moved.instances[2].transform;
    let settings = RenderSettings { hdr_format: ltc_tests::linear_hdr(&renderer).0, ..RenderSettings::default() };
    let (w, h) = (160, 90);
    let before = renderer.render_offscreen(&prepared, w, h, &settings).unwrap();
    renderer.update(&mut prepared, &moved).expect("update");
    let updated = renderer.render_offscreen(&prepared, w, h, &settings).unwrap();
    let fresh = renderer.render_offscreen(&renderer.prepare(&moved).unwrap(), w, h, &settings).unwrap();
    let changed = before.hdr.rgba.iter().zip(&updated.hdr.rgba).filter(|(a, b)| a != b).count();
    assert!(changed > (w * h / 10) as usize, "the update changed only {changed} pixels");
    let differ = updated.hdr.rgba.iter().zip(&fresh.hdr.rgba).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "update and prepare differ in {differ} pixels");
    let mut fewer = moved.clone();
    fewer.lights.remove(0);
    renderer.update(&mut prepared, &fewer).expect("update with a light less");
    let updated = renderer.render_offscreen(&prepared, w, h, &settings).unwrap();
    let fresh = renderer.render_offscreen(&renderer.prepare(&fewer).unwrap(), w, h, &settings).unwrap();
    let differ = updated.hdr.rgba.iter().zip(&fresh.hdr.rgba).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "update and prepare differ in {differ} pixels with a light less");
    let mut other = moved.clone();
    other.instances.pop();
    assert!(matches!(renderer.update(&mut prepared, &other), Err(ltc_render::RenderError::Settings(_))));
}
