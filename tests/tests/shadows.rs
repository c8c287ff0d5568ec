//! Area-light shadows on the GPU (`RenderSettings::shadows`: ltc-wgsl's `shadow.wgsl` through
//! `shaders/bvh.wgsl`) against the CPU reference `cpu::render_shadowed`, which draws the same
//! numbers for the same seed, pixel and light: unoccluded pixels are the unshadowed render bit
//! for bit, a hidden light gives black, and a penumbra matches the CPU's sample for sample.

use glam::{Mat4, Vec3};
use ltc_core::{Polygon, PolygonLight};
use ltc_render::cpu::{CpuShadows, render, render_shadowed};
use ltc_render::{
    AreaLight, Camera, HdrImage, Mesh, PbrMaterial, RenderError, RenderSettings, Renderer, Scene, Shadows, Tonemap,
};

const W: u32 = 64;
const H: u32 = 48;

/// `bench::half_plane_scene` (roughness 0.5): a floor under a 1 × 1 light at y = 2, optionally
/// an occluder plane at y = 1 spanning x ∈ `occluder`; every pixel shows the floor.
fn scene(occluder: Option<(f32, f32)>) -> Scene {
    ltc_render::bench::half_plane_scene(occluder, 0.5)
}

/// Linear HDR output (f32 where the device renders it), no light polygons.
fn settings(renderer: &Renderer, shadows: Option<Shadows>) -> RenderSettings {
    let (hdr_format, _) = ltc_tests::linear_hdr(renderer);
    RenderSettings { tonemap: Tonemap::None, hdr_format, show_lights: false, shadows, ..RenderSettings::default() }
}

fn gpu_render(renderer: &Renderer, scene: &Scene, shadows: Option<Shadows>) -> HdrImage {
    let mut prepared = renderer.prepare(scene).unwrap();
    renderer.prepare_shadows(&mut prepared, scene).unwrap();
    let frame = renderer.render_offscreen(&prepared, W, H, &settings(renderer, shadows)).unwrap();
    assert_eq!(frame.stats.key.contains(ltc_render::PipelineKey::SHADOWS), shadows.is_some());
    frame.hdr
}

fn lum(c: &[f32; 4]) -> f32 {
    c[0] + c[1] + c[2]
}

#[test]
fn unoccluded_pixels_are_the_unshadowed_render_bit_for_bit() {
    let Some((gpu, _lock)) = ltc_tests::gpu("unoccluded_pixels_are_the_unshadowed_render_bit_for_bit") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    // An occluder beside the light, out of every shadow ray's way: every ray traverses the BVH
    // (its root box holds the occluder) and none is blocked.
    let s = scene(Some((2.0, 2.5)));
    let plain = gpu_render(&renderer, &s, None);
    let shadowed =
        gpu_render(&renderer, &s, Some(Shadows { samples_per_pixel: 8, denoise: 0, seed: 3, accumulate: 0 }));
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0), "every pixel is lit floor");
    assert_eq!(plain.rgba, shadowed.rgba);
}

/// A light 0.25 m over the floor with its own emissive panel in the BVH, coincident with it (as
/// glTF emissive primitives are): the panel must not shadow its light. (Rays from the shading
/// point offset off the floor, ~1.1e-4 here, once overshot the light, shortened by only 1e-4 of
/// the distance, 2.5e-5 here, into the panel: regression test.)
#[test]
fn a_lights_own_panel_does_not_shadow_it() {
    let Some((gpu, _lock)) = ltc_tests::gpu("a_lights_own_panel_does_not_shadow_it") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let mut s = Scene::new("panel");
    let floor = s.add_mesh(Mesh::floor(3.0));
    let m = s.add_material(PbrMaterial::new(Vec3::splat(0.8), 0.0, 0.5));
    s.add_instance(floor, m, Mat4::IDENTITY);
    let panel = s.add_mesh(Mesh::floor(0.5));
    s.add_instance(panel, m, Mat4::from_translation(Vec3::new(0.0, 0.25, 0.0)));
    s.add_rect_light(Vec3::new(0.0, 0.25, 0.0), Vec3::X * 0.5, Vec3::Z * 0.5, Vec3::splat(6.0), false).unwrap();
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 0.2, 0.0), Vec3::ZERO, -Vec3::Z, 1.6));
    let plain = gpu_render(&renderer, &s, None);
    let shadowed =
        gpu_render(&renderer, &s, Some(Shadows { samples_per_pixel: 8, denoise: 0, seed: 1, accumulate: 0 }));
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0), "every pixel is lit floor");
    assert_eq!(plain.rgba, shadowed.rgba);
    let st = settings(&renderer, None);
    let cpu_plain = render(&s, W, H, &st).unwrap();
    let cpu_shadowed =
        render_shadowed(&s, W, H, &st, &CpuShadows { samples: 8, seed: 1, frames: 1, denoise: 0 }).unwrap();
    assert_eq!(cpu_plain.rgba, cpu_shadowed.rgba, "the CPU reference too");
}

#[test]
fn a_hidden_light_gives_black() {
    let Some((gpu, _lock)) = ltc_tests::gpu("a_hidden_light_gives_black") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let s = scene(Some((-3.0, 3.0)));
    let plain = gpu_render(&renderer, &s, None);
    let shadowed = gpu_render(&renderer, &s, Some(Shadows::default()));
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0));
    assert!(shadowed.rgba.iter().all(|c| c[..3] == [0.0; 3]), "the occluder hides the light from every pixel");
}

/// Visible fractions (shadowed / unshadowed luminance) of the GPU against the CPU reference,
/// pixel by pixel: (umbra, penumbra, lit pixels of the CPU's, pixels over 0.02, mean |Δ|).
fn against_cpu(renderer: &Renderer, s: &Scene, samples: u32, seed: u32) -> (usize, usize, usize, usize, f64) {
    against_cpu_with(renderer, s, Shadows { samples_per_pixel: samples, denoise: 0, seed, accumulate: 0 })
}

/// [`against_cpu`] with the GPU's `shadows` (a first frame: with `accumulate` > 1 the estimate
/// pass's sums, one frame of them, undenoised).
fn against_cpu_with(renderer: &Renderer, s: &Scene, shadows: Shadows) -> (usize, usize, usize, usize, f64) {
    let (samples, seed) = (shadows.samples_per_pixel, shadows.seed);
    let gpu_plain = gpu_render(renderer, s, None);
    let gpu_shadowed = gpu_render(renderer, s, Some(shadows));
    let st = settings(renderer, None);
    let cpu_plain = render(s, W, H, &st).unwrap();
    let cpu_shadowed =
        render_shadowed(s, W, H, &st, &CpuShadows { samples: samples as usize, seed, frames: 1, denoise: 0 }).unwrap();
    let ratio = |shadowed: &HdrImage, plain: &HdrImage, i: usize| lum(&shadowed.rgba[i]) / lum(&plain.rgba[i]);
    let (mut penumbra, mut umbra, mut lit, mut off, mut worst) = (0, 0, 0, 0, 0.0f32);
    let mut sum = 0.0f64;
    for i in 0..(W * H) as usize {
        let r_gpu = ratio(&gpu_shadowed, &gpu_plain, i);
        let r_cpu = ratio(&cpu_shadowed, &cpu_plain, i);
        assert!(r_gpu.is_finite() && (0.0..=1.0 + 1e-6).contains(&r_gpu), "pixel {i}: {r_gpu}");
        if r_cpu == 0.0 {
            umbra += 1;
        } else if r_cpu == 1.0 {
            lit += 1;
        } else {
            penumbra += 1;
        }
        let d = (r_gpu - r_cpu).abs();
        sum += f64::from(d);
        worst = worst.max(d);
        if d > 0.02 {
            off += 1;
        }
    }
    let mean = sum / f64::from(W * H);
    eprintln!(
        "{}{}: umbra {umbra}, penumbra {penumbra}, lit {lit} pixels; |GPU − CPU| visible fraction: mean {mean:.2e}, max {worst:.3}, {off} pixels over 0.02",
        s.name,
        if shadows.uses_estimate_pass() { " (estimate pass)" } else { "" }
    );
    (umbra, penumbra, lit, off, mean)
}

/// The same seed gives the CPU and the GPU the same sample numbers for each pixel and light, so
/// their visible fractions agree pixel by pixel, penumbra included — where two independent
/// estimates at 16 samples would differ by ~0.1 (their noise). What may differ: the shading
/// positions (rasterized vs ray-traced, ~1e-6 m), the light sampler (f32 vs f64) and so the
/// rays' directions by ~1e-6, which flips a ray only where it grazes the occluder's edge. Under a
/// quad light and under a convex hexagon (the sampler's fan of four triangles), and over a metal
/// floor, whose samples are dealt to the light and the specular lobe only
/// (`ltc_shadow_strategies`), in the shading pass and in the estimate pass (which reads the
/// strategies from the G-buffer).
#[test]
fn a_penumbra_matches_the_cpu_reference_sample_for_sample() {
    let Some((gpu, _lock)) = ltc_tests::gpu("a_penumbra_matches_the_cpu_reference_sample_for_sample") else {
        return;
    };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let quad = scene(Some((-3.0, 0.0)));
    let mut hexagon = scene(Some((-3.0, 0.0)));
    hexagon.name = "hexagon".into();
    hexagon.lights.clear();
    let polygon = Polygon::regular(Vec3::new(0.0, 2.0, 0.0), Vec3::X, Vec3::Z, 0.6, 6);
    hexagon.add_light(AreaLight::new(PolygonLight { polygon, radiance: Vec3::splat(6.0), two_sided: false }));
    let mut metal = scene(Some((-3.0, 0.0)));
    metal.name = "metal".into();
    metal.materials[0] = PbrMaterial::new(Vec3::splat(0.8), 1.0, 0.5);
    let forward = Shadows { samples_per_pixel: 16, denoise: 0, seed: 5, accumulate: 0 };
    let estimate_pass = Shadows { accumulate: 2, ..forward };
    for (s, shadows) in [(&quad, forward), (&hexagon, forward), (&metal, forward), (&metal, estimate_pass)] {
        let (umbra, penumbra, lit, off, mean) = against_cpu_with(&renderer, s, shadows);
        // The scene has all three regions (the half-plane's shadow edge crosses the image).
        assert!(umbra > 100 && penumbra > 300 && lit > 100, "{}: {umbra} {penumbra} {lit}", s.name);
        // One flipped ray of 16 moves a fraction by ~1/16 (its weight's share): allow a few such
        // pixels along the occluder's edge, 1% of the image; independent seeds would put most
        // of the penumbra over 0.02.
        assert!(off as f64 <= 0.01 * f64::from(W * H), "{}: {off} pixels differ by more than 0.02", s.name);
        assert!(mean < 2e-3, "{}: mean difference {mean}", s.name);
    }
}

/// A concave (L-shaped) polygon light: the GPU samples the CPU sampler's own triangles (its ear
/// clipping, uploaded with the BVH: `gpu::pack_bvh`), so its visible fractions match the CPU
/// reference's pixel by pixel as a convex light's do (same tolerance as above).
#[test]
fn a_concave_light_matches_the_cpu_reference() {
    let Some((gpu, _lock)) = ltc_tests::gpu("a_concave_light_matches_the_cpu_reference") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let mut s = scene(Some((-3.0, 0.0)));
    s.name = "L-shaped light".into();
    s.lights.clear();
    // Counter-clockwise in (x, z): the normal x × z = −y faces the floor.
    let l = [(-0.6, -0.6), (0.6, -0.6), (0.6, 0.0), (0.0, 0.0), (0.0, 0.6), (-0.6, 0.6)];
    let v: Vec<Vec3> = l.iter().map(|&(x, z)| Vec3::new(x, 2.0, z)).collect();
    s.add_polygon_light(&v, Vec3::splat(6.0), false).unwrap();
    assert!(!s.lights[0].light.polygon.is_convex());
    assert_eq!(ltc_core::ground_truth::polygon_triangles(&v).len(), 4);
    let (umbra, penumbra, lit, off, mean) = against_cpu(&renderer, &s, 16, 5);
    assert!(umbra > 100 && penumbra > 300 && lit > 100, "{umbra} {penumbra} {lit}");
    assert!(off as f64 <= 0.01 * f64::from(W * H), "{off} pixels differ by more than 0.02");
    assert!(mean < 2e-3, "mean difference {mean}");
}

/// Disk, sphere and tube lights (shadow.wgsl's `ltc_shape_shadow_estimate`, the shapes' own
/// samplers in f32) against the CPU reference (`ltc_core::shadow::shape_shadow_sums`, f64), pixel
/// by pixel with the same seed, behind the half-plane: the same tolerance as for polygons (a ray
/// flipped where it grazes the occluder's edge; here also where f32 and f64 disagree on whether a
/// direction grazing a sphere's or tube's silhouette hits it). In the shading pass and in the
/// estimate pass (a first accumulated frame), which compiles the shapes' estimator in only for
/// scenes with shape lights.
#[test]
fn shape_light_penumbrae_match_the_cpu_reference() {
    let Some((gpu, _lock)) = ltc_tests::gpu("shape_light_penumbrae_match_the_cpu_reference") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    use ltc_core::shapes::{Disk, Shape, ShapeLight, Sphere, Tube};
    let c = Vec3::new(0.0, 2.0, 0.0);
    for (name, shape) in [
        ("disk", Shape::Disk(Disk::try_circle(c, -Vec3::Y, 0.6).unwrap())),
        ("sphere", Shape::Sphere(Sphere::try_new(c, 0.5).unwrap())),
        ("tube", Shape::Tube(Tube::try_new(c - Vec3::Z * 0.8, c + Vec3::Z * 0.8, 0.25).unwrap())),
    ] {
        let mut s = scene(Some((-3.0, 0.0)));
        s.name = name.into();
        s.lights.clear();
        s.add_light(AreaLight::from_shape(ShapeLight { shape, radiance: Vec3::splat(6.0), two_sided: false }));
        for accumulate in [0, 2] {
            let shadows = Shadows { samples_per_pixel: 16, denoise: 0, seed: 5, accumulate };
            let (umbra, penumbra, lit, off, mean) = against_cpu_with(&renderer, &s, shadows);
            assert!(umbra > 100 && penumbra > 300 && lit > 100, "{name}: {umbra} {penumbra} {lit}");
            assert!(off as f64 <= 0.01 * f64::from(W * H), "{name}: {off} pixels differ by more than 0.02");
            assert!(mean < 2e-3, "{name}: mean difference {mean}");
        }
    }
}

/// `DebugView::ShadowRatio` (shadowed over unshadowed reflected light) on the GPU and on the CPU
/// fallback, which take the same `RenderSettings::shadows`: 0 in the umbra, 1 on the lit side,
/// the same fractions in between (the same samples).
#[test]
fn the_shadow_ratio_view_is_the_cpus() {
    let Some((gpu, _lock)) = ltc_tests::gpu("the_shadow_ratio_view_is_the_cpus") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let s = scene(Some((-3.0, 0.0)));
    let shadows = Some(Shadows { samples_per_pixel: 16, denoise: 0, seed: 2, accumulate: 0 });
    let st = RenderSettings { debug_view: ltc_render::DebugView::ShadowRatio, ..settings(&renderer, shadows) };
    let mut prepared = renderer.prepare(&s).unwrap();
    renderer.prepare_shadows(&mut prepared, &s).unwrap();
    let g = renderer.render_offscreen(&prepared, W, H, &st).unwrap().hdr;
    let c = render(&s, W, H, &st).unwrap();
    let (mut zero, mut one, mut off) = (0, 0, 0);
    for (a, b) in g.rgba.iter().zip(&c.rgba) {
        assert!((0.0..=1.0 + 1e-6).contains(&a[0]) && a[0] == a[1] && a[1] == a[2], "{a:?}");
        zero += usize::from(b[0] == 0.0 && a[0] == 0.0);
        one += usize::from(b[0] == 1.0 && a[0] == 1.0);
        // As in the penumbra test: a flipped ray moves a fraction by ~1/16.
        off += usize::from((a[0] - b[0]).abs() > 0.02);
    }
    eprintln!("shadow-ratio view: {zero} pixels 0 on both, {one} pixels 1 on both, {off} differ by more than 0.02");
    assert!(zero > 100 && one > 100, "{zero} {one}");
    assert!(off as f64 <= 0.01 * f64::from(W * H), "{off}");
}

/// Denoised shadows (`Shadows::denoise`): the numerator and denominator sums filtered apart.
/// Where no ray is blocked anywhere near, the image is the unshadowed one bit for bit; a hidden
/// light stays black; and at 4 rays the visible fraction is closer to the converged one (the
/// CPU reference at 1024 rays) than the undenoised estimate's, pixel by pixel on average.
#[test]
fn denoising_keeps_the_exact_cases_and_lowers_the_noise() {
    let Some((gpu, _lock)) = ltc_tests::gpu("denoising_keeps_the_exact_cases_and_lowers_the_noise") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let denoised = |spp: u32| Some(Shadows { samples_per_pixel: spp, denoise: 3, seed: 4, accumulate: 0 });
    let free = scene(Some((2.0, 2.5)));
    assert_eq!(gpu_render(&renderer, &free, None).rgba, gpu_render(&renderer, &free, denoised(4)).rgba);
    let hidden = scene(Some((-3.0, 3.0)));
    assert!(gpu_render(&renderer, &hidden, denoised(4)).rgba.iter().all(|c| c[..3] == [0.0; 3]));

    let s = scene(Some((-3.0, 0.0)));
    let st = settings(&renderer, None);
    let plain = render(&s, W, H, &st).unwrap();
    let reference =
        render_shadowed(&s, W, H, &st, &CpuShadows { samples: 1024, seed: 9, frames: 1, denoise: 0 }).unwrap();
    let noisy = gpu_render(&renderer, &s, Some(Shadows { samples_per_pixel: 4, denoise: 0, seed: 4, accumulate: 0 }));
    let smooth = gpu_render(&renderer, &s, denoised(4));
    let (mut e_noisy, mut e_smooth, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..(W * H) as usize {
        let u = lum(&plain.rgba[i]);
        let r = lum(&reference.rgba[i]) / u;
        if r > 0.999 {
            continue; // the lit side: both exact
        }
        n += 1;
        e_noisy += f64::from((lum(&noisy.rgba[i]) / u - r).abs());
        e_smooth += f64::from((lum(&smooth.rgba[i]) / u - r).abs());
        assert!(smooth.rgba[i].iter().all(|c| c.is_finite() && *c >= 0.0), "{:?}", smooth.rgba[i]);
    }
    let (e_noisy, e_smooth) = (e_noisy / n as f64, e_smooth / n as f64);
    eprintln!(
        "visible fraction vs 1024 rays over {n} shadowed pixels: 4 rays {e_noisy:.4}, 4 rays denoised {e_smooth:.4}"
    );
    assert!(n > 1000, "{n}");
    // Bound: 2× lower. At 4 rays a penumbra pixel's fraction f has σ ≈ √(f(1 − f)/4), ~0.2 on
    // average over the penumbra (the mean |error| measured here: 0.175). The first à-trous
    // iteration's visible-fraction scale at 4 rays (`gpu::denoise_sigma`: 0.71) lets nearly
    // every tap of this flat floor through, and that iteration alone lowers the noise by
    // 1/DENOISE_NOISE_DECAY ≈ 3.7×; the later ones, whose scales shrink with the noise they
    // expect, stop where the penumbra's slope between taps 2 and 4 pixels apart exceeds them
    // (they keep its shape), so they add less. Measured: 0.054, 3.3× lower (the CPU twin's
    // samples and kernel give the same: `the_denoiser_matches_its_cpu_twin`); without the
    // visible-fraction stopping it was 6.3×, at the cost of blurring contact shadows (docs/ACCURACY.md).
    assert!(e_smooth < 0.5 * e_noisy, "denoised {e_smooth} vs {e_noisy}");
}

/// The denoiser against its CPU twin (`CpuShadows::denoise`: cpu.rs's `atrous`, the same
/// kernel, edge-stopping weights and taps in f32, over sums the CPU draws with the same seeds),
/// in the shadow-ratio view of the half-plane scene at 4 rays and 3 iterations. What may differ:
/// the sums themselves (a ray flipped where it grazes the occluder's edge, as in the
/// single-frame test; the filter then spreads a flip's ~1/4 over its neighbours, diluted by their
/// weights), the guide (the GPU's G-buffer holds the normal in f16 — exact for the floor's (0, 1,
/// 0) — and the depth in f32). The same tolerance as the undenoised test: at most 1% of the
/// pixels over 0.02. The GPU's denoised image against the CPU's undenoised one puts most of the
/// penumbra over it, so the comparison can fail.
#[test]
fn the_denoiser_matches_its_cpu_twin() {
    let Some((gpu, _lock)) = ltc_tests::gpu("the_denoiser_matches_its_cpu_twin") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let s = scene(Some((-3.0, 0.0)));
    let shadows = Shadows { samples_per_pixel: 4, denoise: 3, seed: 4, accumulate: 0 };
    let st = RenderSettings { debug_view: ltc_render::DebugView::ShadowRatio, ..settings(&renderer, Some(shadows)) };
    let mut prepared = renderer.prepare(&s).unwrap();
    renderer.prepare_shadows(&mut prepared, &s).unwrap();
    let g = renderer.render_offscreen(&prepared, W, H, &st).unwrap().hdr;
    let c = render(&s, W, H, &st).unwrap();
    let undenoised = RenderSettings { shadows: Some(Shadows { denoise: 0, ..shadows }), ..st };
    let c0 = render(&s, W, H, &undenoised).unwrap();
    let compare = |a: &HdrImage, b: &HdrImage| {
        let d: Vec<f32> = a.rgba.iter().zip(&b.rgba).map(|(a, b)| (a[0] - b[0]).abs()).collect();
        (d.iter().filter(|x| **x > 0.02).count(), d.iter().map(|x| f64::from(*x)).sum::<f64>() / d.len() as f64)
    };
    let (off, mean) = compare(&g, &c);
    let (unlike, unlike_mean) = compare(&g, &c0);
    let penumbra = c.rgba.iter().filter(|p| p[0] > 0.0 && p[0] < 1.0).count();
    eprintln!(
        "denoised visible fraction, GPU vs CPU twin: {off} pixels over 0.02, mean {mean:.2e} ({penumbra} penumbra pixels); vs the CPU undenoised: {unlike} pixels, mean {unlike_mean:.2e}"
    );
    assert!(penumbra > 300, "{penumbra}");
    let tolerance = (0.01 * f64::from(W * H)) as usize;
    assert!(off <= tolerance && mean < 2e-3, "{off} pixels, mean {mean}");
    assert!(unlike > 10 * tolerance, "the comparison must be able to fail: {unlike}");
}

/// Temporal accumulation (`Shadows::accumulate`) on the GPU against its CPU twin
/// (`CpuShadows::frames`: frame k drawn with seed + k, the frames' sums averaged apart by
/// `ShadowSums::mean` in f64, where the GPU keeps a running mean in f32), in the shadow-ratio
/// view after 1 and after 8 still frames of 2 rays. The same tolerance as the single-frame test:
/// a ray flipped where it grazes the occluder's edge moves a fraction by about its share of the
/// 16 samples. The GPU's 8-frame image against the CPU's single frame puts most of the penumbra
/// over that tolerance, so the comparison can fail. And the bookkeeping: frames counted up to 8,
/// then the converged image reused bit for bit, denoised too (and filtered again when the
/// iteration count changes, as a fresh run would filter it); the camera moving, `Renderer::update` and
/// `reset_shadow_history` each start a new run; unoccluded pixels stay the unshadowed image bit
/// for bit through an accumulation, denoised too.
#[test]
fn still_frames_accumulate_as_the_cpu_twin_averages_them() {
    let Some((gpu, _lock)) = ltc_tests::gpu("still_frames_accumulate_as_the_cpu_twin_averages_them") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let s = scene(Some((-3.0, 0.0)));
    let shadows = Shadows { samples_per_pixel: 2, denoise: 0, seed: 7, accumulate: 8 };
    let st = RenderSettings { debug_view: ltc_render::DebugView::ShadowRatio, ..settings(&renderer, Some(shadows)) };
    let mut prepared = renderer.prepare(&s).unwrap();
    renderer.prepare_shadows(&mut prepared, &s).unwrap();
    let off =
        |a: &HdrImage, b: &HdrImage| a.rgba.iter().zip(&b.rgba).filter(|(a, b)| (a[0] - b[0]).abs() > 0.02).count();
    let cpu = |frames: u32| {
        let one = RenderSettings { shadows: Some(Shadows { accumulate: frames, ..shadows }), ..st };
        render(&s, W, H, &one).unwrap()
    };
    let (cpu_1, cpu_8) = (cpu(1), cpu(8));
    let mut frames = Vec::new();
    for k in 1..=8 {
        let f = renderer.render_offscreen(&prepared, W, H, &st).unwrap();
        assert_eq!(f.stats.shadow_frames, k);
        assert!(f.stats.key.contains(ltc_render::PipelineKey::SHADOWS_DENOISED), "the estimate pass runs");
        frames.push(f.hdr);
    }
    let tolerance = (0.01 * f64::from(W * H)) as usize;
    let (first, last) = (off(&frames[0], &cpu_1), off(&frames[7], &cpu_8));
    let unlike = off(&frames[7], &cpu_1);
    eprintln!(
        "accumulation vs CPU twin, pixels over 0.02: frame 1 {first}, frame 8 {last}; frame 8 vs the CPU's 1 frame {unlike}"
    );
    assert!(first <= tolerance && last <= tolerance, "{first} {last}");
    assert!(unlike > 10 * tolerance, "the comparison must be able to fail: {unlike}");
    let converged = renderer.render_offscreen(&prepared, W, H, &st).unwrap();
    assert_eq!(converged.stats.shadow_frames, 8);
    assert_eq!(converged.hdr.rgba, frames[7].rgba, "the converged sums are reused");

    let cam = prepared.camera();
    let nudged = Camera { world_from_camera: Mat4::from_translation(Vec3::X * 0.01) * cam.world_from_camera, ..cam };
    let moved = RenderSettings { camera: Some(nudged), ..st };
    assert_eq!(renderer.render_offscreen(&prepared, W, H, &moved).unwrap().stats.shadow_frames, 1);
    assert_eq!(renderer.render_offscreen(&prepared, W, H, &moved).unwrap().stats.shadow_frames, 2);
    renderer.reset_shadow_history();
    assert_eq!(renderer.render_offscreen(&prepared, W, H, &moved).unwrap().stats.shadow_frames, 1);
    renderer.update(&mut prepared, &s).unwrap();
    assert_eq!(renderer.render_offscreen(&prepared, W, H, &moved).unwrap().stats.shadow_frames, 1);

    // Denoised: once converged neither the estimate nor the denoiser runs again, and a new
    // iteration count re-filters the converged sums, as a fresh run would.
    let denoised = |denoise: u32| RenderSettings { shadows: Some(Shadows { denoise, accumulate: 3, ..shadows }), ..st };
    let run = |settings: &RenderSettings, n: u32| {
        let mut prepared = renderer.prepare(&s).unwrap();
        renderer.prepare_shadows(&mut prepared, &s).unwrap();
        let images: Vec<HdrImage> =
            (0..n).map(|_| renderer.render_offscreen(&prepared, W, H, settings).unwrap().hdr).collect();
        (prepared, images)
    };
    let (prepared, two) = run(&denoised(2), 4);
    assert_eq!(two[3].rgba, two[2].rgba, "converged and denoised: reused");
    assert_ne!(two[2].rgba, two[1].rgba, "the frames before it differ");
    let refiltered = renderer.render_offscreen(&prepared, W, H, &denoised(1)).unwrap();
    assert_eq!(refiltered.stats.shadow_frames, 3);
    let (_, fresh) = run(&denoised(1), 3);
    assert_eq!(refiltered.hdr.rgba, fresh[2].rgba, "the converged sums filtered again");

    let free = scene(Some((2.0, 2.5)));
    let mut prepared = renderer.prepare(&free).unwrap();
    renderer.prepare_shadows(&mut prepared, &free).unwrap();
    let plain = renderer.render_offscreen(&prepared, W, H, &settings(&renderer, None)).unwrap().hdr;
    let denoised = settings(&renderer, Some(Shadows { denoise: 2, accumulate: 4, ..shadows }));
    for k in 1..=5 {
        let f = renderer.render_offscreen(&prepared, W, H, &denoised).unwrap();
        assert_eq!(f.stats.shadow_frames, k.min(4));
        assert_eq!(f.hdr.rgba, plain.rgba, "frame {k}");
    }
}

/// Point lights cast hard shadows, exact (one shadow ray each, the same on the GPU and the CPU):
/// every pixel is the unshadowed render's value or black, the shadow's edge where the half-plane
/// occluder puts it (floor x = −0.3 for a light at (0.3, 2, 0) over an edge at x = 0, y = 1), and
/// the GPU's black pixels are the CPU's but for pixels whose ray grazes the occluder's edge
/// (rasterized against ray-traced positions, ~1e-6 m apart: at most one pixel per row).
/// Undenoised and through the estimate pass (denoised: the point light is not part of it).
#[test]
fn point_lights_cast_exact_hard_shadows() {
    let Some((gpu, _lock)) = ltc_tests::gpu("point_lights_cast_exact_hard_shadows") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let mut s = scene(Some((-3.0, 0.0)));
    s.lights.clear();
    s.add_point_light(Vec3::new(0.3, 2.0, 0.0), Vec3::splat(8.0));
    let plain = gpu_render(&renderer, &s, None);
    let st = settings(&renderer, None);
    let cpu_plain = render(&s, W, H, &st).unwrap();
    let cpu = render_shadowed(&s, W, H, &st, &CpuShadows { samples: 1, seed: 0, frames: 1, denoise: 0 }).unwrap();
    for denoise in [0, 2] {
        let shadowed =
            gpu_render(&renderer, &s, Some(Shadows { samples_per_pixel: 1, denoise, seed: 0, accumulate: 0 }));
        let (mut black, mut lit, mut differ) = (0, 0, 0);
        for i in 0..(W * H) as usize {
            let (g, c) = (shadowed.rgba[i], cpu.rgba[i]);
            assert!(g == plain.rgba[i] || g[..3] == [0.0; 3], "GPU pixel {i}: {g:?} vs {:?}", plain.rgba[i]);
            assert!(c == cpu_plain.rgba[i] || c[..3] == [0.0; 3], "CPU pixel {i}: {c:?}");
            let (g_black, c_black) = (g[..3] == [0.0; 3], c[..3] == [0.0; 3]);
            black += usize::from(g_black);
            lit += usize::from(!g_black);
            differ += usize::from(g_black != c_black);
            // The edge: left of x = −0.3 is in shadow. The camera looks down −Y with −Z up from
            // (0, 0.8, 0): column x of W spans floor x ∈ ±0.8·tan(0.6)·W/H.
            let x = ((i as u32 % W) as f32 + 0.5) / W as f32 * 2.0 - 1.0;
            let floor_x = x * 0.8 * 0.6f32.tan() * W as f32 / H as f32;
            if (floor_x + 0.3).abs() > 0.05 {
                assert_eq!(g_black, floor_x < -0.3, "pixel {i} at floor x {floor_x}");
            }
        }
        eprintln!("point light, {denoise} à-trous iterations: {black} black, {lit} lit, {differ} differ from the CPU");
        assert!(black > 300 && lit > 300, "{black} {lit}");
        assert!(differ <= H as usize, "{differ}");
    }
}

/// Denoised shadows' sums (pixels × (shadowed lights + 1) × 16 bytes) beyond the device's
/// storage binding size are a typed `Limit`, checked before anything is made; the same frame
/// undenoised still renders on that device.
#[test]
fn denoised_sums_beyond_the_device_limits_are_a_typed_error() {
    let Some((gpu, _lock)) = ltc_tests::gpu("denoised_sums_beyond_the_device_limits_are_a_typed_error") else {
        return;
    };
    // The shared device's limits but 64 KiB storage bindings: the half-plane scene's sums at
    // 64 × 48 (2 × 3072 × 16 = 96 KiB) do not fit.
    let limits = wgpu::Limits { max_storage_buffer_binding_size: 64 << 10, ..gpu.device.limits() };
    let (device, queue) = ltc_tests::device_with(limits);
    let renderer = Renderer::new(&device, &queue).expect("renderer");
    let s = scene(Some((-3.0, 0.0)));
    let mut prepared = renderer.prepare(&s).unwrap();
    renderer.prepare_shadows(&mut prepared, &s).unwrap();
    let st = settings(&renderer, Some(Shadows { samples_per_pixel: 4, denoise: 1, seed: 0, accumulate: 0 }));
    let e = renderer.render_offscreen(&prepared, W, H, &st).unwrap_err();
    assert!(matches!(e, RenderError::Limit { .. }), "{e}");
    let undenoised = RenderSettings { shadows: Some(Shadows { denoise: 0, ..st.shadows.unwrap() }), ..st };
    renderer.render_offscreen(&prepared, W, H, &undenoised).expect("the undenoised frame");
}

#[test]
fn shadows_without_their_bvh_or_samples_are_typed_errors() {
    let Some((gpu, _lock)) = ltc_tests::gpu("shadows_without_their_bvh_or_samples_are_typed_errors") else { return };
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let s = scene(Some((-3.0, 0.0)));
    let mut prepared = renderer.prepare(&s).unwrap();
    let st = settings(&renderer, Some(Shadows::default()));
    let e = renderer.render_offscreen(&prepared, W, H, &st).unwrap_err();
    assert!(matches!(e, RenderError::Settings(_)), "{e}");
    assert!(!prepared.has_shadows());
    renderer.prepare_shadows(&mut prepared, &s).unwrap();
    assert!(prepared.has_shadows());
    let zero = settings(&renderer, Some(Shadows { samples_per_pixel: 0, denoise: 0, seed: 0, accumulate: 0 }));
    let e = renderer.render_offscreen(&prepared, W, H, &zero).unwrap_err();
    assert!(matches!(e, RenderError::Settings(_)), "{e}");
    // Moving the occluder away through Renderer::update rebuilds the BVH: the floor is lit again.
    let moved = scene(Some((2.0, 2.5)));
    renderer.update(&mut prepared, &moved).unwrap();
    let after = renderer.render_offscreen(&prepared, W, H, &st).unwrap().hdr;
    let plain = renderer.render_offscreen(&prepared, W, H, &settings(&renderer, None)).unwrap().hdr;
    assert_eq!(after.rgba, plain.rgba);
}
