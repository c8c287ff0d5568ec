//! The CPU fallback's shadowed render (`cpu::render_shadowed`, no GPU): without an occluder it
//! is `cpu::render` byte for byte; under a plane that hides the light the floor is black; under
//! a half-plane the far sides are black and unchanged, and the penumbra between is in between;
//! the denoiser keeps the exact cases and lowers the noise.

use glam::Vec3;
use ltc_render::cpu::{CpuShadows, render, render_shadowed};
use ltc_render::{HdrImage, PbrMaterial, RenderSettings, Scene};

const W: u32 = 48;
const H: u32 = 32;

/// `bench::half_plane_scene` (roughness 0.6), with the settings of an HDR render without the
/// light polygons.
fn scene(occluder: Option<(f32, f32)>) -> (Scene, RenderSettings) {
    let scene = ltc_render::bench::half_plane_scene(occluder, 0.6);
    let settings = RenderSettings {
        camera: scene.camera,
        show_lights: false,
        background: Vec3::ZERO,
        ..RenderSettings::default()
    };
    (scene, settings)
}

fn lum(im: &HdrImage, x: u32, y: u32) -> f32 {
    let c = im.rgba[(y * im.width + x) as usize];
    c[0] + c[1] + c[2]
}

#[test]
fn unoccluded_is_render_exactly() {
    let (s, st) = scene(None);
    let plain = render(&s, W, H, &st).unwrap();
    let shadowed = render_shadowed(&s, W, H, &st, &CpuShadows { samples: 8, seed: 3, frames: 1, denoise: 0 }).unwrap();
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0), "every pixel is lit floor");
    assert_eq!(plain.rgba, shadowed.rgba);
    // An occluder beside the light, out of every shadow ray's way, changes nothing either.
    let (s, st) = scene(Some((2.0, 2.5)));
    assert_eq!(render(&s, W, H, &st).unwrap().rgba, plain.rgba);
    assert_eq!(
        render_shadowed(&s, W, H, &st, &CpuShadows { samples: 8, seed: 3, frames: 1, denoise: 0 }).unwrap().rgba,
        plain.rgba
    );
}

#[test]
fn fully_occluded_is_black() {
    let (s, st) = scene(Some((-3.0, 3.0)));
    let plain = render(&s, W, H, &st).unwrap();
    let shadowed = render_shadowed(&s, W, H, &st, &CpuShadows::default()).unwrap();
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0));
    assert!(shadowed.rgba.iter().all(|c| c[..3] == [0.0; 3]), "the occluder hides the light from every pixel");
}

#[test]
fn half_occluded_has_umbra_penumbra_and_lit_side() {
    let (s, st) = scene(Some((-3.0, 0.0)));
    let plain = render(&s, W, H, &st).unwrap();
    let shadows = CpuShadows { samples: 32, seed: 1, frames: 1, denoise: 0 };
    let a = render_shadowed(&s, W, H, &st, &shadows).unwrap();
    let b = render_shadowed(&s, W, H, &st, &shadows).unwrap();
    assert_eq!(a.rgba, b.rgba, "deterministic");
    assert!(a.rgba.iter().all(|c| c.iter().all(|v| v.is_finite() && *v >= 0.0)));
    for (p, s) in plain.rgba.iter().zip(&a.rgba) {
        assert!((0..3).all(|k| s[k] <= p[k]), "{s:?} above {p:?}");
    }
    let y = H / 2;
    // The floor's x at the image's left and right edges is about ∓0.75: from x < −0.5 the
    // occluder (edge x = 0 at y = 1) hides the whole light (the light spans x ≤ 0.5 at y = 2:
    // the shadow of the edge reaches x = −0.5 on the floor), from x > 0.5 it hides none of it.
    assert_eq!(lum(&a, 0, y), 0.0, "umbra");
    assert_eq!(lum(&a, W - 1, y), lum(&plain, W - 1, y), "lit side unchanged");
    let mid = lum(&a, W / 2, y) / lum(&plain, W / 2, y);
    assert!(mid > 0.3 && mid < 0.7, "penumbra ratio under the edge {mid}");
    // `render` with `RenderSettings::shadows` is `render_shadowed` with its samples and seed
    // (the settings the GPU takes).
    let gpu_style = RenderSettings {
        shadows: Some(ltc_render::Shadows { samples_per_pixel: 32, denoise: 0, seed: 1, accumulate: 0 }),
        ..st
    };
    assert_eq!(render(&s, W, H, &gpu_style).unwrap().rgba, a.rgba);
    let zero = RenderSettings {
        shadows: Some(ltc_render::Shadows { samples_per_pixel: 0, denoise: 0, seed: 1, accumulate: 0 }),
        ..st
    };
    assert!(matches!(render(&s, W, H, &zero), Err(ltc_render::RenderError::Settings(_))));
}

// ---- `cpu::render_monte_carlo`: the plain Monte Carlo competitor and the ground truth ----

use glam::{DVec3, Vec2};
use ltc_core::brdf::{Ggx, schlick_fresnel, view_dir};
use ltc_core::ground_truth::{Strategy, integrate_polygon, lambert_form_factor};
use ltc_core::shade::shading_frame;
use ltc_render::DebugView;
use ltc_render::cpu::{CpuMonteCarlo, MonteCarloImage, render_monte_carlo};

/// The light's radiance and extent in [`scene`].
const RADIANCE: f64 = 6.0;
const LIGHT_Y: f32 = 2.0;

/// The floor point seen by pixel `(x, y)` of a `w × h` image, with its view direction.
fn floor_point(settings: &RenderSettings, x: u32, y: u32, w: u32, h: u32) -> (Vec3, Vec3) {
    let (o, d) = settings.camera.unwrap().ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), w, h);
    (o + d * (-o.y / d.y), -d)
}

/// The light of [`scene`] (x, z ∈ [−0.5, 0.5] at y = 2) clipped to `x ≥ x_min`, relative to
/// `p`, in the shading frame of the floor (normal +Y) for the view `v`.
fn light_in_frame(p: Vec3, v: Vec3, x_min: f32) -> Vec<DVec3> {
    let x0 = x_min.clamp(-0.5, 0.5);
    let poly = [
        Vec3::new(x0, LIGHT_Y, -0.5),
        Vec3::new(0.5, LIGHT_Y, -0.5),
        Vec3::new(0.5, LIGHT_Y, 0.5),
        Vec3::new(x0, LIGHT_Y, 0.5),
    ];
    let (to_local, _) = shading_frame(Vec3::Y, v);
    poly.iter().map(|x| (to_local * (*x - p)).as_dvec3()).collect()
}

/// How `mc` differs from `reference` in units of its standard error, over the pixels with a
/// non-zero one: per channel the z-score of the image mean's difference `Σ(a − b)/√Σσ²`, and the
/// RMS of the per-pixel `(a − b)/σ`. A pixel without variance must equal the reference, or be a
/// sliver of light that no sample hit: below 1% of the brightest reference pixel (a visible
/// fraction f of the light is missed by all ~340 light samples with probability (1 − f)³⁴⁰,
/// which is not small for f ≲ 1%).
fn z_scores(mc: &MonteCarloImage, reference: &[[f64; 3]]) -> ([f64; 3], f64) {
    let r_max = reference.iter().map(|c| c[0]).fold(0.0, f64::max);
    let (mut sum, mut var, mut z2, mut n) = ([0.0f64; 3], [0.0f64; 3], 0.0, 0);
    for ((m, s), r) in mc.image.rgba.iter().zip(&mc.std_error.rgba).zip(reference) {
        for k in 0..3 {
            let d = f64::from(m[k]) - r[k];
            if s[k] == 0.0 {
                assert!(d.abs() <= 1e-6 * r[k] || r[k] < 0.01 * r_max, "no variance but {} vs {}", m[k], r[k]);
                continue;
            }
            sum[k] += d;
            var[k] += f64::from(s[k]).powi(2);
            z2 += (d / f64::from(s[k])).powi(2);
            n += 1;
        }
    }
    (std::array::from_fn(|k| sum[k] / var[k].sqrt()), (z2 / f64::from(n)).sqrt())
}

/// The bounds of [`z_scores`]: the image mean's z is one (near-)Gaussian draw, |z| < 4 has
/// probability 1 − 6e-5. The per-pixel RMS z of a calibrated standard error is 1 ± O(1/√pixels);
/// the sample variance of a strategy that hits the light only a few times is itself noisy (a
/// draw with no hit has variance 0 for a term that is not), which inflates the RMS: measured
/// 1.02–1.05 at 1024 samples over 3 seeds. 0.8 and 1.3 catch a standard error off by 25%.
fn assert_calibrated(what: &str, z: [f64; 3], rms: f64) {
    println!("{what}: image-mean z {z:.3?}, per-pixel RMS z {rms:.3}");
    assert!(z.iter().all(|z| z.abs() < 4.0), "{what}: {z:?}");
    assert!(rms > 0.8 && rms < 1.3, "{what}: RMS z {rms}");
}

#[test]
fn monte_carlo_lambert_is_the_exact_form_factor_unoccluded_and_half_occluded() {
    // Lambert's LTC is the identity, i.e. the cosine: `render`'s diffuse lobe is the exact form
    // factor, and so is the closed form of the visible part of the light behind the half-plane
    // (its edge x = 0 at y = 1 hides, from a floor point at x = p, the light's x < −p). The
    // Monte Carlo estimate of the same integrals differs from them by its noise only.
    let mc = CpuMonteCarlo { samples: 1024, seed: 5, visibility: true };
    for occluder in [None, Some((-3.0, 0.0))] {
        let (s, st) = scene(occluder);
        let st = RenderSettings { debug_view: DebugView::Diffuse, ..st };
        let image = render_monte_carlo(&s, W, H, &st, &mc).unwrap();
        let albedo = 0.8 * RADIANCE;
        let exact: Vec<[f64; 3]> = (0..W * H)
            .map(|i| {
                let (p, v) = floor_point(&st, i % W, i / W, W, H);
                let x_min = if occluder.is_some() { -p.x } else { -1.0 };
                [albedo * lambert_form_factor(&light_in_frame(p, v, x_min)); 3]
            })
            .collect();
        if occluder.is_none() {
            // `render` is the same closed form (in f32).
            let ltc = render(&s, W, H, &st).unwrap();
            for (a, b) in ltc.rgba.iter().zip(&exact) {
                assert!((f64::from(a[0]) - b[0]).abs() < 1e-4 * b[0], "{a:?} {b:?}");
            }
        } else {
            assert!(exact.iter().any(|c| c[0] == 0.0) && exact.iter().any(|c| c[0] > 0.3), "umbra and lit floor");
        }
        let (z, rms) = z_scores(&image, &exact);
        assert_calibrated(if occluder.is_none() { "unoccluded" } else { "half-occluded" }, z, rms);
    }
}

#[test]
fn monte_carlo_glossy_dielectric_matches_the_ground_truth() {
    // A black dielectric (F0 = 0.04, no diffuse colour: the two-strategy path) is GGX × Schlick
    // only; its independent ground truth is ltc-core's MIS estimator with the Fresnel factor as
    // the "radiance" of each light point.
    let (mut s, st) = scene(None);
    s.materials[0] = PbrMaterial::new(Vec3::ZERO, 0.0, 0.3);
    let (w, h) = (16, 12);
    let image = render_monte_carlo(&s, w, h, &st, &CpuMonteCarlo { samples: 1024, seed: 9, visibility: true }).unwrap();
    let (mut truth, mut truth_var) = (Vec::new(), 0.0);
    for i in 0..w * h {
        let (p, v) = floor_point(&st, i % w, i / w, w, h);
        let (_, cos) = shading_frame(Vec3::Y, v);
        let wo = view_dir(f64::from(cos));
        let local = light_in_frame(p, v, -1.0);
        let fresnel = |x: DVec3| schlick_fresnel(0.04, wo.dot((wo + x.normalize()).normalize()));
        let e = integrate_polygon(&Ggx::from_roughness(0.3), wo, &local, 65_536, u64::from(i), Strategy::Mis, &fresnel);
        truth.push([RADIANCE * e.value; 3]);
        truth_var += (RADIANCE * e.std_error).powi(2);
    }
    // The ground truth's own noise is ~1/8 of the renderer's (64× the samples): small against σ.
    let mc_var: f64 = image.std_error.rgba.iter().map(|c| f64::from(c[0]).powi(2)).sum();
    assert!(truth_var < 0.05 * mc_var, "{truth_var} vs {mc_var}");
    let (z, rms) = z_scores(&image, &truth);
    assert_calibrated("glossy dielectric", z, rms);
}

#[test]
fn monte_carlo_fully_occluded_is_black_and_is_deterministic() {
    let mc = CpuMonteCarlo { samples: 8, seed: 2, visibility: true };
    let (s, st) = scene(Some((-3.0, 3.0)));
    let hidden = render_monte_carlo(&s, W, H, &st, &mc).unwrap();
    assert!(hidden.image.rgba.iter().all(|c| c[..3] == [0.0; 3]), "the occluder hides the light from every pixel");
    assert!(hidden.std_error.rgba.iter().all(|c| c[..3] == [0.0; 3]));
    // Without shadow rays the occluder (out of the primary rays' way) changes nothing: the same
    // samples as without it, bit for bit.
    let seen = render_monte_carlo(&s, W, H, &st, &CpuMonteCarlo { visibility: false, ..mc }).unwrap();
    let (s0, _) = scene(None);
    let free = render_monte_carlo(&s0, W, H, &st, &mc).unwrap();
    assert_eq!(seen, free);
    assert!(free.image.rgba.iter().all(|c| c[0] > 0.0));
    // Same image on one thread as on the pool; another seed, another image.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    assert_eq!(one.install(|| render_monte_carlo(&s0, W, H, &st, &mc).unwrap()), free);
    assert_ne!(render_monte_carlo(&s0, W, H, &st, &CpuMonteCarlo { seed: 3, ..mc }).unwrap().image, free.image);
    let err = render_monte_carlo(&s0, W, H, &st, &CpuMonteCarlo { samples: 0, ..mc }).unwrap_err();
    assert!(matches!(err, ltc_render::RenderError::Settings(_)), "{err}");
}

/// The CPU denoiser (`CpuShadows::denoise`, the twin of the GPU's à-trous filter): where nothing
/// occludes, the sums stay equal and the image is `render`'s bit for bit; a hidden light stays
/// black; and at 4 rays the denoised visible fraction is closer to the 1024-ray estimate than
/// the undenoised one (mean over the shadowed pixels; the filter averages ~29² pixels' sums
/// after 3 iterations, so its noise is far lower, and its blur across the penumbra — smooth
/// here, no contact shadow — costs less than the noise it removes: measured, printed).
#[test]
fn the_denoiser_keeps_the_exact_cases_and_lowers_the_noise() {
    let denoised = CpuShadows { samples: 4, seed: 2, frames: 1, denoise: 3 };
    let (s, st) = scene(Some((2.0, 2.5)));
    assert_eq!(render_shadowed(&s, W, H, &st, &denoised).unwrap().rgba, render(&s, W, H, &st).unwrap().rgba);
    let (s, st) = scene(Some((-3.0, 3.0)));
    assert!(render_shadowed(&s, W, H, &st, &denoised).unwrap().rgba.iter().all(|c| c[..3] == [0.0; 3]));
    let (s, st) = scene(Some((-3.0, 0.0)));
    let plain = render(&s, W, H, &st).unwrap();
    let reference = render_shadowed(&s, W, H, &st, &CpuShadows { samples: 1024, seed: 9, ..denoised }).unwrap();
    let noisy = render_shadowed(&s, W, H, &st, &CpuShadows { denoise: 0, ..denoised }).unwrap();
    let smooth = render_shadowed(&s, W, H, &st, &denoised).unwrap();
    let (mut e_noisy, mut e_smooth, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 0..H {
        for x in 0..W {
            let u = lum(&plain, x, y);
            let r = lum(&reference, x, y) / u;
            if r > 0.999 {
                continue;
            }
            n += 1;
            e_noisy += f64::from((lum(&noisy, x, y) / u - r).abs());
            e_smooth += f64::from((lum(&smooth, x, y) / u - r).abs());
        }
    }
    let (e_noisy, e_smooth) = (e_noisy / n as f64, e_smooth / n as f64);
    println!("visible fraction vs 1024 rays over {n} shadowed pixels: 4 rays {e_noisy:.4}, denoised {e_smooth:.4}");
    assert!(n > 500, "{n}");
    assert!(e_smooth < 0.5 * e_noisy, "{e_smooth} vs {e_noisy}");
}

/// Shape lights (a disk, a sphere, a tube over the floor; `ltc_core::shadow::shape_shadow_sums`
/// through the same BVH): unoccluded they are `render`'s bit for bit, behind a plane that hides
/// them black, behind the half-plane darker on the occluded side than on the open one (64
/// samples: see the comment below).
#[test]
fn shape_lights_cast_shadows_too() {
    use ltc_core::shapes::{Disk, Shape, ShapeLight, Sphere, Tube};
    let c = Vec3::new(0.0, 2.0, 0.0);
    let shapes = [
        Shape::Disk(Disk::try_circle(c, -Vec3::Y, 0.5).unwrap()),
        Shape::Sphere(Sphere::try_new(c, 0.4).unwrap()),
        Shape::Tube(Tube::try_new(c - Vec3::Z * 0.6, c + Vec3::Z * 0.6, 0.15).unwrap()),
    ];
    // 64 samples: a tube's light samples land on its far side (a zero sample) half the time, so
    // at 16 some 1.5% of the pixels (2^-6) had no ray reach it and kept their unshadowed value.
    let shadows = CpuShadows { samples: 64, seed: 4, frames: 1, denoise: 0 };
    for shape in shapes {
        let with = |occluder| {
            let (mut s, st) = scene(occluder);
            s.lights.clear();
            let light = ShapeLight { shape, radiance: Vec3::splat(6.0), two_sided: false };
            s.add_light(ltc_render::AreaLight::from_shape(light));
            (s, st)
        };
        let (s, st) = with(Some((2.0, 2.5)));
        let plain = render(&s, W, H, &st).unwrap();
        assert!(plain.rgba.iter().all(|c| c[0] > 0.0), "{shape:?}: every pixel is lit floor");
        assert_eq!(render_shadowed(&s, W, H, &st, &shadows).unwrap().rgba, plain.rgba, "{shape:?}");
        let (s, st) = with(Some((-3.0, 3.0)));
        let hidden = render_shadowed(&s, W, H, &st, &shadows).unwrap();
        assert!(hidden.rgba.iter().all(|c| c[..3] == [0.0; 3]), "{shape:?}: hidden");
        let (s, st) = with(Some((-3.0, 0.0)));
        let half = render_shadowed(&s, W, H, &st, &shadows).unwrap();
        let (left, right) =
            (lum(&half, 2, H / 2) / lum(&plain, 2, H / 2), lum(&half, W - 3, H / 2) / lum(&plain, W - 3, H / 2));
        println!("{shape:?}: visible fraction left {left:.3}, right {right:.3}");
        assert!(left < 0.5 && right > 0.9, "{shape:?}: {left} {right}");
    }
}

/// `render_monte_carlo` of a sphere light (its own cone sampler, `shape_sampler`) on the Lambert
/// floor, against the closed form `albedo · L · sin²σ · cos θ` of a sphere wholly above the
/// horizon: calibrated within its noise (the `z_scores` bounds); and black behind the plane that
/// hides it, with shadow rays.
#[test]
fn monte_carlo_sphere_light_is_the_closed_form_and_hidden_is_black() {
    use ltc_core::shapes::{Shape, ShapeLight, Sphere};
    let c = Vec3::new(0.0, 2.0, 0.0);
    let radius = 0.4;
    let with = |occluder| {
        let (mut s, st) = scene(occluder);
        s.lights.clear();
        let light = ShapeLight {
            shape: Shape::Sphere(Sphere::try_new(c, radius).unwrap()),
            radiance: Vec3::splat(6.0),
            two_sided: false,
        };
        s.add_light(ltc_render::AreaLight::from_shape(light));
        (s, RenderSettings { debug_view: DebugView::Diffuse, ..st })
    };
    let mc = CpuMonteCarlo { samples: 1024, seed: 5, visibility: true };
    let (s, st) = with(None);
    let image = render_monte_carlo(&s, W, H, &st, &mc).unwrap();
    let exact: Vec<[f64; 3]> = (0..W * H)
        .map(|i| {
            let (p, _) = floor_point(&st, i % W, i / W, W, H);
            let d = (c - p).as_dvec3();
            let sin2 = (f64::from(radius) / d.length()).powi(2);
            [0.8 * RADIANCE * sin2 * d.y / d.length(); 3]
        })
        .collect();
    let (z, rms) = z_scores(&image, &exact);
    assert_calibrated("sphere light", z, rms);
    let (s, st) = with(Some((-3.0, 3.0)));
    let hidden = render_monte_carlo(&s, W, H, &st, &mc).unwrap();
    assert!(hidden.image.rgba.iter().all(|c| c[..3] == [0.0; 3]), "hidden sphere");
}
