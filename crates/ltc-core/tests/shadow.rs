//! The ratio estimator of `ltc_core::shadow` (Heitz, Hill & McGuire 2018) against `shade` (no
//! occluder: exactly equal), against 0 (everything occluded), against the shadowed ground truth
//! and an exact clipped-polygon form factor (a half-plane occluder), its convergence, and its
//! hard cases.

use glam::{DVec3, Vec3};
use ltc_core::brdf::{Ggx, Lambert};
use ltc_core::ground_truth::{lambert_form_factor, shadowed_polygon_integral};
use ltc_core::shade::shading_frame;
use ltc_core::{
    LtcError, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, ShadowSampling, ShadowSums, Tables, shade,
    shade_shadowed, shadow_ratio, shadow_sums,
};

fn tables() -> Tables<'static> {
    Tables { ggx: ltc_core::defaults::ggx(), diffuse: None }
}

/// A 1 × 1 light at height 1 facing down (−Y).
fn light() -> PolygonLight {
    PolygonLight {
        polygon: Polygon::rectangle(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)),
        radiance: Vec3::new(4.0, 3.0, 2.0),
        two_sided: false,
    }
}

fn floor_point(x: f32, view: Vec3) -> ShadingPoint {
    ShadingPoint { position: Vec3::new(x, 0.0, 0.0), normal: Vec3::Y, view: view.normalize() }
}

/// The occluder: the half-plane `y = 0.5, x < 0` (its edge runs along z). `true` = visible.
fn half_plane(o: Vec3, d: Vec3, t_max: f32) -> bool {
    if d.y.abs() < 1e-12 {
        return true;
    }
    let t = (0.5 - o.y) / d.y;
    !(t > 0.0 && t < t_max && (o + d * t).x < 0.0)
}

/// The exact visible part of the light from `p` behind [`half_plane`]: the light clipped by the
/// plane through `p` and the occluder's edge (Sutherland–Hodgman, f64), relative to `p`.
fn visible_part(p: Vec3, light: &PolygonLight) -> Vec<DVec3> {
    let p = p.as_dvec3();
    // The plane through p and the edge line {x = 0, y = 0.5}: its normal is (edge dir) × (p → edge).
    let n = DVec3::Z.cross(DVec3::new(0.0, 0.5, p.z) - p);
    // The visible side is the one of a light point at large +x.
    let side = |x: DVec3| n.dot(x - p);
    let s = side(DVec3::new(10.0, 1.0, 0.0)).signum();
    let v: Vec<DVec3> = light.polygon.vertices().iter().map(|x| x.as_dvec3()).collect();
    let mut out = Vec::new();
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let (da, db) = (s * side(a), s * side(b));
        if da >= 0.0 {
            out.push(a - p);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)) - p);
        }
    }
    out
}

/// The exact shadowed Lambert integral at a floor point, in the local frame of the point.
fn exact_lambert(point: &ShadingPoint, light: &PolygonLight) -> f64 {
    let (to_local, _) = shading_frame(point.normal, point.view);
    let v: Vec<DVec3> = visible_part(point.position, light).iter().map(|x| (to_local.as_dmat3()) * *x).collect();
    if v.len() < 3 { 0.0 } else { lambert_form_factor(&v) }
}

fn sampling(samples: usize, seed: u64) -> ShadowSampling {
    ShadowSampling { samples, seed }
}

/// A battery of unoccluded configurations: `shade_shadowed` with a visibility that says
/// "visible" returns `shade`'s result bit for bit, while it did cast rays (so the test is not
/// passed by an early return on every case), for both diffuse models and every horizon mode.
#[test]
fn unoccluded_is_exactly_shade() {
    let disney = ltc_core::defaults::disney_diffuse();
    let mut rng = ltc_core::rng::Pcg32::new(11, 3);
    let mut cast = 0;
    for k in 0..200u64 {
        let x = rng.next_f32() * 3.0 - 1.5;
        let view = Vec3::new(rng.next_f32() * 2.0 - 1.0, rng.next_f32() + 0.01, rng.next_f32() - 0.5);
        let point = floor_point(x, view);
        let material = Material {
            base_color: Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()),
            metallic: rng.next_f32(),
            roughness: rng.next_f32(),
            dielectric_f0: 0.04,
        };
        let tables =
            if k % 2 == 0 { tables() } else { Tables { ggx: ltc_core::defaults::ggx(), diffuse: Some(disney) } };
        let options = ShadeOptions {
            horizon: [Default::default(), ltc_core::HorizonMode::Sphere][(k % 2) as usize],
            ..Default::default()
        };
        let want = shade(&point, &light(), &material, tables, options);
        // An occluder far away (below the floor) that no ray meets: the same code path as a
        // real scene, not a constant closure.
        let below = |o: Vec3, d: Vec3, t: f32| half_plane(o - Vec3::Y * 10.0, d, t);
        let got = shade_shadowed(&point, &light(), &material, tables, options, sampling(16, k), below).unwrap();
        assert_eq!(got, want, "case {k}");
        let r = shadow_ratio(&point, &light(), &material, tables, sampling(16, k), |_, _, _| true).unwrap();
        assert_eq!((r.specular, r.diffuse, r.blocked), (1.0, 1.0, 0));
        cast += r.rays;
    }
    assert!(cast > 200 * 4, "{cast} rays");
}

#[test]
fn fully_occluded_is_zero() {
    for x in [-0.3, 0.0, 0.4] {
        let point = floor_point(x, Vec3::new(0.3, 1.0, 0.2));
        let m = Material::default();
        let unshadowed = shade(&point, &light(), &m, tables(), ShadeOptions::default());
        assert!(unshadowed.total().min_element() > 0.1, "{unshadowed:?}");
        let got =
            shade_shadowed(&point, &light(), &m, tables(), ShadeOptions::default(), sampling(8, 1), |_, _, _| false)
                .unwrap();
        assert_eq!(got.total(), Vec3::ZERO);
    }
}

/// The diffuse lobe behind the half-plane: the identity LTC is Lambert, so the ratio estimator
/// converges to the exact shadowed form factor (up to its O(1/N) ratio bias); it and the MC
/// ground truth agree with the exact value within 4σ.
///
/// Bound: 4σ with σ the standard error of each estimate (for the ratio estimator, the spread of
/// 32 independent seeds of N = 256 samples each, divided by √32), plus the ratio bias, which the
/// delta method bounds by ~R(1−R)/N_eff ≈ 1e-3 relative for N = 256: below σ, so not added.
#[test]
fn half_occluded_lambert_matches_ground_truth() {
    let m = Material { base_color: Vec3::ONE, metallic: 0.0, roughness: 0.6, dielectric_f0: 0.04 };
    for (x, view) in
        [(0.0, Vec3::new(0.0, 1.0, 0.0)), (-0.25, Vec3::new(0.5, 1.0, 0.3)), (0.3, Vec3::new(-1.0, 0.4, 0.0))]
    {
        let point = floor_point(x, view);
        let exact = exact_lambert(&point, &light());
        let unshadowed = shade(&point, &light(), &m, tables(), ShadeOptions::default()).diffuse.x / light().radiance.x;
        let gt = shadowed_polygon_integral(&Lambert, &point, &light(), 200_000, 7, half_plane);
        let runs: Vec<f64> = (0..32)
            .map(|s| {
                let d = shade_shadowed(
                    &point,
                    &light(),
                    &m,
                    tables(),
                    ShadeOptions::default(),
                    sampling(256, s),
                    half_plane,
                )
                .unwrap()
                .diffuse
                .x;
                f64::from(d / light().radiance.x)
            })
            .collect();
        let mean = runs.iter().sum::<f64>() / 32.0;
        let sd = (runs.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 31.0).sqrt();
        let se = sd / 32f64.sqrt();
        println!(
            "x={x}: exact {exact:.5}, unshadowed {unshadowed:.5}, GT {:.5} ± {:.5} ({:.2}σ), ratio est. {mean:.5} ± {se:.5} ({:.2}σ)",
            gt.value,
            gt.std_error,
            (gt.value - exact) / gt.std_error,
            (mean - exact) / se
        );
        assert!(exact > 0.02 && exact < 0.9 * f64::from(unshadowed), "the point must be in the penumbra: {exact}");
        assert!((gt.value - exact).abs() < 4.0 * gt.std_error, "GT {gt:?} vs exact {exact}");
        // f32 shading (the LTC form factor) has ~1e-6 relative error: far below σ.
        assert!((mean - exact).abs() < 4.0 * se + 1e-5, "ratio estimator {mean} ± {se} vs exact {exact}");
    }
}

/// The specular lobe behind the half-plane, twice:
/// * against its own limit, the LTC-weighted visible fraction `∫_vis D / ∫_light D`, computed
///   exactly by integrating the LTC over the exactly clipped visible polygon: within 4σ (σ from
///   16 seeds of N = 512);
/// * against the GGX ground truth with shadow rays, which weights visibility by the BRDF: the
///   bound is, relative to the unshadowed ground truth, the unshadowed LTC's own fit error at the
///   point plus 0.02 for the LTC-vs-BRDF weighting of the occluded part, plus 4σ. (Measured,
///   printed.)
#[test]
fn half_occluded_specular_tracks_ground_truth() {
    let m = Material { base_color: Vec3::ONE, metallic: 1.0, roughness: 0.5, dielectric_f0: 0.04 };
    for (x, view) in
        [(-0.1, Vec3::new(0.6, 1.0, 0.0)), (0.2, Vec3::new(-0.4, 1.0, 0.2)), (0.05, Vec3::new(0.0, 1.0, 1.0))]
    {
        let point = floor_point(x, view);
        let (_, cos) = shading_frame(point.normal, point.view);
        let exact_ratio = exact_specular_ratio(&point, m.roughness);
        let ggx = Ggx::from_roughness(0.5);
        // Metal with base colour 1: F0 = 1, so the specular is ∫ f cos exactly.
        let gt = shadowed_polygon_integral(&ggx, &point, &light(), 100_000, 3, half_plane);
        let gt_un = shadowed_polygon_integral(&ggx, &point, &light(), 100_000, 4, |_, _, _| true);
        let un =
            f64::from(shade(&point, &light(), &m, tables(), ShadeOptions::default()).specular.x / light().radiance.x);
        let (mut vals, mut ratios) = (Vec::new(), Vec::new());
        for s in 0..16 {
            let r = shadow_ratio(&point, &light(), &m, tables(), sampling(512, s), half_plane).unwrap();
            let v =
                shade_shadowed(&point, &light(), &m, tables(), ShadeOptions::default(), sampling(512, s), half_plane)
                    .unwrap();
            vals.push(f64::from(v.specular.x / light().radiance.x));
            ratios.push(f64::from(r.specular));
        }
        let stats = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            (mean, sd / (v.len() as f64).sqrt())
        };
        let (mean, se) = stats(&vals);
        let (r_mean, r_se) = stats(&ratios);
        let fit = (un - gt_un.value).abs() / gt_un.value;
        let err = (mean - gt.value).abs() / gt_un.value;
        println!(
            "x={x} cosθ={cos:.3}: LTC ratio exact {exact_ratio:.4}, estimated {r_mean:.4} ± {r_se:.4} ({:.2}σ); \
             GT {:.5} ± {:.5} of {:.5}, ratio est. {mean:.5} ± {se:.5}: error {err:.4} of the unshadowed (its LTC fit error {fit:.4})",
            (r_mean - exact_ratio) / r_se,
            gt.value,
            gt.std_error,
            gt_un.value
        );
        assert!(exact_ratio > 0.05 && exact_ratio < 0.95, "penumbra: {exact_ratio}");
        assert!((r_mean - exact_ratio).abs() < 4.0 * r_se, "ratio {r_mean} ± {r_se} vs exact {exact_ratio}");
        let sigma = (gt.std_error.powi(2) + se * se).sqrt() / gt_un.value;
        assert!(err < fit + 0.02 + 4.0 * sigma, "error {err} vs fit {fit} + 0.02 + 4σ ({sigma})");
    }
}

/// The exact limit of the specular lobe's visible fraction behind [`half_plane`]: `∫_vis D / ∫_light
/// D` for the point's LTC at `roughness`, both parts clipped at the horizon (f64).
fn exact_specular_ratio(point: &ShadingPoint, roughness: f32) -> f64 {
    let (to_local, cos) = shading_frame(point.normal, point.view);
    let (ltc, _) = ltc_core::shade::specular_ltc(tables().ggx, roughness, cos);
    let ltc = ltc_core::LtcF64::from_inverse(ltc.inv_m.as_dmat3()).unwrap();
    let local = |v: &[DVec3]| -> Vec<DVec3> { v.iter().map(|x| to_local.as_dmat3() * *x).collect() };
    let whole: Vec<DVec3> = light().polygon.vertices().iter().map(|v| (*v - point.position).as_dvec3()).collect();
    let clip = |v: Vec<DVec3>| ltc_core::polygon::clip_to_horizon_f64(&v);
    ltc.integrate(&clip(local(&visible_part(point.position, &light())))) / ltc.integrate(&clip(local(&whole)))
}

/// A metal has no diffuse lobe, so its samples are dealt to the light and the specular LTC only
/// (none to the cosine): behind the half-plane, a glossy metal's specular visible fraction is
/// closer to its exact limit than the same lobe's on a material with a diffuse lobe (metallic
/// 0.99: the same LTC, which depends on the roughness and the view only; the same seeds), whose
/// samples also go to the cosine. Mean squared error over 256 seeds, pooled over four penumbra
/// points and 3 and 4 samples (the metal's are dealt light, specular, light, specular; the
/// other material's light, specular, cosine, light). Each case's RMS of 256 runs has ~5%
/// relative noise, the pooled ratio less (the two materials share their seeds); measured 0.87×
/// the mixed material's RMS, the test asks for 0.92×. Printed per case: where the lobe hardly
/// reaches the light (the grazing view, x = 0.05) the metal's specular samples add little.
#[test]
fn metals_deal_no_samples_to_a_diffuse_lobe() {
    let metal = Material { base_color: Vec3::splat(0.9), metallic: 1.0, roughness: 0.25, dielectric_f0: 0.04 };
    let mixed = Material { metallic: 0.99, ..metal };
    let (mut mse_metal, mut mse_mixed) = (0.0, 0.0);
    let cases = [(0.2, Vec3::new(0.6, 1.0, 0.0)), (0.0, Vec3::Y), (0.1, Vec3::Y), (0.05, Vec3::new(0.0, 1.0, 1.0))];
    for (x, view) in cases {
        let point = floor_point(x, view);
        let exact = exact_specular_ratio(&point, metal.roughness);
        assert!(exact > 0.05 && exact < 0.95, "penumbra: {exact}");
        for n in [3, 4] {
            let mse = |m: &Material| {
                (0..256)
                    .map(|s| {
                        let r = shadow_ratio(&point, &light(), m, tables(), sampling(n, 1000 + s), half_plane).unwrap();
                        (f64::from(r.specular) - exact).powi(2)
                    })
                    .sum::<f64>()
                    / 256.0
            };
            let (a, b) = (mse(&metal), mse(&mixed));
            println!(
                "x={x} N={n}: specular visible fraction {exact:.4}, RMS error metal {:.4}, metallic 0.99 {:.4}",
                a.sqrt(),
                b.sqrt()
            );
            mse_metal += a;
            mse_mixed += b;
        }
    }
    let ratio = (mse_metal / mse_mixed).sqrt();
    println!("pooled RMS: metal {ratio:.3}× the mixed material's");
    assert!(ratio < 0.92, "{ratio}");
}

/// RMS error against the exact value over 24 seeds falls as 1/√N: ×16 samples → ÷4 error; the
/// test asks for ÷2.5 (the RMS of 24 runs has itself ~15% relative noise).
#[test]
fn converges_with_samples() {
    let m = Material::default();
    let point = floor_point(-0.1, Vec3::new(0.3, 1.0, 0.1));
    let exact = exact_lambert(&point, &light());
    let scale = f64::from(light().radiance.x * m.diffuse_color().x);
    let rms = |n: usize| {
        let s2: f64 = (0..24)
            .map(|s| {
                let d = shade_shadowed(
                    &point,
                    &light(),
                    &m,
                    tables(),
                    ShadeOptions::default(),
                    sampling(n, 100 + s),
                    half_plane,
                )
                .unwrap()
                .diffuse
                .x;
                (f64::from(d) / scale - exact).powi(2)
            })
            .sum();
        (s2 / 24.0).sqrt() / exact
    };
    let (e16, e256, e4096) = (rms(16), rms(256), rms(4096));
    println!("relative RMS error: N=16 {e16:.4}, N=256 {e256:.4}, N=4096 {e4096:.4}");
    assert!(e256 < e16 / 2.5 && e4096 < e256 / 2.5, "{e16} {e256} {e4096}");
}

/// Still frames averaged numerator and denominator apart ([`ShadowSums::mean`], what the GPU's
/// temporal accumulation does), against the exact shadowed Lambert integral behind the
/// half-plane: 64 frames of 4 samples are ≥ 4× closer than one frame of 4 (independent frames:
/// the noise falls as 1/√64 = 1/8, the ratio's O(1/N) bias as the total sample count) and within
/// 1.5× of one estimate with all 256 samples (the frames' MIS weights are those of 4 samples, not
/// 256: a little more variance, no more bias). Relative RMS over 24 trials; printed. Also:
/// `shadow_ratio` is `shadow_sums(..).ratio()`, and the mean of one estimate is itself.
#[test]
fn averaged_frames_converge_like_their_samples() {
    let m = Material::default();
    let point = floor_point(-0.1, Vec3::new(0.3, 1.0, 0.1));
    let exact = exact_lambert(&point, &light());
    let unshadowed = shade(&point, &light(), &m, tables(), ShadeOptions::default());
    let scale = f64::from(light().radiance.x * m.diffuse_color().x);
    let est = |n: usize, seed: u64| shadow_sums(&point, &light(), &m, tables(), sampling(n, seed), half_plane).unwrap();
    let one = est(4, 3);
    assert_eq!(ShadowSums::mean(&[one]), one);
    assert_eq!(shadow_ratio(&point, &light(), &m, tables(), sampling(4, 3), half_plane).unwrap(), one.ratio());
    let error = |s: ShadowSums| f64::from(s.ratio().apply(unshadowed).diffuse.x) / scale - exact;
    let rms = |frames: u64, n: usize| {
        let s2: f64 = (0..24u64)
            .map(|t| {
                let f: Vec<ShadowSums> = (0..frames).map(|k| est(n, 10_000 * t + k)).collect();
                error(ShadowSums::mean(&f)).powi(2)
            })
            .sum();
        (s2 / 24.0).sqrt() / exact
    };
    let (single, averaged, all) = (rms(1, 4), rms(64, 4), rms(1, 256));
    println!("relative RMS error: 1 × 4 samples {single:.4}, 64 × 4 averaged {averaged:.4}, 1 × 256 {all:.4}");
    assert!(averaged < single / 4.0, "{averaged} vs {single}");
    assert!(averaged < 1.5 * all, "{averaged} vs {all}");
}

/// Hard cases, each half occluded: never NaN, never negative, never above the unshadowed value.
#[test]
fn hard_cases_stay_finite_and_bounded() {
    let mut cases = vec![
        // The point on the light's plane (facing 0), and just off it.
        (ShadingPoint { position: Vec3::new(0.0, 1.0, 0.0), normal: Vec3::Y, view: Vec3::Y }, light()),
        (ShadingPoint { position: Vec3::new(2.0, 1.0 - 1e-6, 0.0), normal: -Vec3::Y, view: -Vec3::Y }, light()),
        // Grazing views.
        (floor_point(0.1, Vec3::new(1.0, 1e-4, 0.0)), light()),
        (floor_point(-0.2, Vec3::new(-1.0, 1e-7, 0.3)), light()),
    ];
    // A light touching the horizon: a vertical quad standing on the floor, and one crossing it.
    for y0 in [0.0, -0.3] {
        let l = PolygonLight {
            polygon: Polygon::new(&[
                Vec3::new(0.8, y0, -0.5),
                Vec3::new(0.8, y0 + 1.0, -0.5),
                Vec3::new(0.8, y0 + 1.0, 0.5),
                Vec3::new(0.8, y0, 0.5),
            ]),
            radiance: Vec3::ONE,
            two_sided: true,
        };
        cases.push((floor_point(0.0, Vec3::new(0.2, 1.0, 0.0)), l));
        cases.push((floor_point(0.79, Vec3::new(1.0, 0.01, 0.0)), l));
    }
    // Tiny and huge lights.
    for h in [1e-4, 1e3] {
        let l = PolygonLight {
            polygon: Polygon::rectangle(Vec3::new(0.0, 1.0, 0.0), Vec3::new(h, 0.0, 0.0), Vec3::new(0.0, 0.0, h)),
            radiance: Vec3::ONE,
            two_sided: false,
        };
        cases.push((floor_point(0.01, Vec3::new(0.3, 1.0, 0.0)), l));
    }
    for (k, (point, l)) in cases.iter().enumerate() {
        for m in [Material::default(), Material { roughness: 0.0, metallic: 1.0, ..Material::default() }] {
            let un = shade(point, l, &m, tables(), ShadeOptions::default());
            for n in [1, 2, 3, 64] {
                let s =
                    shade_shadowed(point, l, &m, tables(), ShadeOptions::default(), sampling(n, k as u64), half_plane)
                        .unwrap();
                for (got, max) in [(s.specular, un.specular), (s.diffuse, un.diffuse)] {
                    assert!(got.is_finite() && got.min_element() >= 0.0, "case {k}, n={n}: {s:?}");
                    assert!(got.cmple(max).all(), "case {k}, n={n}: {got} above {max}");
                }
            }
        }
    }
}

#[test]
fn bad_input_is_a_typed_error_and_seeds_repeat() {
    let point = floor_point(0.0, Vec3::Y);
    let m = Material::default();
    let o = ShadeOptions::default();
    let err = shade_shadowed(&point, &light(), &m, tables(), o, sampling(0, 1), half_plane).unwrap_err();
    assert!(matches!(err, LtcError::OutOfRange { what: "shadow samples", .. }), "{err}");
    let nan = ShadingPoint { position: Vec3::new(f32::NAN, 0.0, 0.0), ..point };
    assert!(matches!(
        shadow_ratio(&nan, &light(), &m, tables(), sampling(4, 1), half_plane),
        Err(LtcError::NonFinite { .. })
    ));
    let a = shade_shadowed(&point, &light(), &m, tables(), o, sampling(32, 5), half_plane).unwrap();
    let b = shade_shadowed(&point, &light(), &m, tables(), o, sampling(32, 5), half_plane).unwrap();
    let c = shade_shadowed(&point, &light(), &m, tables(), o, sampling(32, 6), half_plane).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c, "a penumbra's estimate depends on the seed");
}

/// A disk (facing down), a sphere, a line and a tube light centred 1 m over the floor point's
/// neighbourhood, all clear of the half-plane occluder's plane (y = 0.5).
fn shape_lights() -> Vec<(&'static str, ltc_core::shapes::ShapeLight)> {
    use ltc_core::shapes::{Disk, Line, Shape, ShapeLight, Sphere, Tube};
    let c = Vec3::new(0.0, 1.2, 0.0);
    let light = |shape| ShapeLight { shape, radiance: Vec3::new(4.0, 3.0, 2.0), two_sided: false };
    vec![
        ("disk", light(Shape::Disk(Disk::try_circle(c, -Vec3::Y, 0.5).unwrap()))),
        ("sphere", light(Shape::Sphere(Sphere::try_new(c, 0.4).unwrap()))),
        ("line", light(Shape::Line(Line::try_new(c - Vec3::X * 0.6, c + Vec3::X * 0.6, 0.02).unwrap()))),
        ("tube", light(Shape::Tube(Tube::try_new(c - Vec3::X * 0.6, c + Vec3::X * 0.6, 0.15).unwrap()))),
    ]
}

/// Shape lights take the ratio estimator with their own samplers (`shape_shadow_sums`): with
/// nothing in the way `shade_shape_shadowed` is `shade_shape` bit for bit, having cast rays; with
/// everything blocked it is 0; and behind the half-plane the diffuse visible fraction — exact in
/// the limit for Lambert, whose LTC is the cosine itself — matches the shadowed over the
/// unshadowed Lambert ground truth (`ground_truth::shapes::shadowed_shape_integral`, MIS of the
/// cosine and the shape's sampler with the same shadow rays) within 4σ of both (σ: 32 seeds of
/// N = 256 for the estimator, the ground truths' own standard errors), at points in the
/// penumbra of each shape. Printed.
#[test]
fn shape_lights_are_shadowed_by_their_own_samplers() {
    use ltc_core::ground_truth::shapes::shadowed_shape_integral;
    use ltc_core::shapes::shade_shape;
    let m = Material { base_color: Vec3::ONE, metallic: 0.0, roughness: 0.6, dielectric_f0: 0.04 };
    for (name, light) in shape_lights() {
        let point = floor_point(-0.1, Vec3::new(0.3, 1.0, 0.1));
        let plain = shade_shape(&point, &light, &m, tables(), ShadeOptions::default());
        assert!(plain.diffuse.x > 0.0, "{name}: lit");
        let sampling = sampling(64, 5);
        let free = ltc_core::shade_shape_shadowed(
            &point,
            &light,
            &m,
            tables(),
            ShadeOptions::default(),
            sampling,
            |_, _, _| true,
        )
        .unwrap();
        assert_eq!(free, plain, "{name}");
        let sums = ltc_core::shape_shadow_sums(&point, &light, &m, tables(), sampling, |_, _, _| true).unwrap();
        // The light's share of the 64 samples (22) reaches it — about half of it for lines and
        // tubes, sampled over their whole surface, the far side a zero sample —, the lobes' may
        // miss it.
        assert!(sums.rays >= 8 && sums.blocked == 0, "{name}: {sums:?}");
        let hidden = ltc_core::shade_shape_shadowed(
            &point,
            &light,
            &m,
            tables(),
            ShadeOptions::default(),
            sampling,
            |_, _, _| false,
        )
        .unwrap();
        assert_eq!(hidden, ltc_core::Shaded::default(), "{name}");

        let gt = shadowed_shape_integral(&Lambert, &point, &light, 200_000, 7, half_plane);
        let gt_free = shadowed_shape_integral(&Lambert, &point, &light, 200_000, 8, |_, _, _| true);
        let truth = gt.value / gt_free.value;
        let truth_se = truth * ((gt.std_error / gt.value).powi(2) + (gt_free.std_error / gt_free.value).powi(2)).sqrt();
        let runs: Vec<f64> = (0..32)
            .map(|s| {
                let r = ltc_core::shape_shadow_sums(
                    &point,
                    &light,
                    &m,
                    tables(),
                    self::sampling(256, 1000 + s),
                    half_plane,
                )
                .unwrap()
                .ratio();
                f64::from(r.diffuse)
            })
            .collect();
        let mean = runs.iter().sum::<f64>() / 32.0;
        let se = (runs.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 31.0).sqrt() / 32f64.sqrt();
        println!(
            "{name}: Lambert visible fraction, ground truth {truth:.4} ± {truth_se:.4}, ratio estimator {mean:.4} ± {se:.4}"
        );
        assert!(truth > 0.1 && truth < 0.9, "{name}: the point must be in the penumbra: {truth}");
        assert!((mean - truth).abs() < 4.0 * (se * se + truth_se * truth_se).sqrt(), "{name}: {mean} vs {truth}");
    }
}

/// Shape lights' hard cases: a point inside a sphere or a tube, a disk seen edge-on or from
/// behind, a tube seen end-on. No NaN, nothing negative, nothing above the unshadowed value;
/// where the point sees no emitter to aim at, no rays and the unshadowed value.
#[test]
fn shape_light_hard_cases_stay_finite_and_bounded() {
    use ltc_core::shapes::{Disk, Shape, ShapeLight, Sphere, Tube, shade_shape};
    let m = Material::default();
    let light = |shape| ShapeLight { shape, radiance: Vec3::splat(3.0), two_sided: false };
    let up = Vec3::new(0.2, 1.0, 0.1);
    let cases = [
        ("inside a sphere", light(Shape::Sphere(Sphere::try_new(Vec3::ZERO, 0.5).unwrap())), true),
        ("inside a tube", light(Shape::Tube(Tube::try_new(-Vec3::X, Vec3::X, 0.3).unwrap())), true),
        ("disk edge-on", light(Shape::Disk(Disk::try_circle(Vec3::new(1.0, 0.0, 0.0), Vec3::Z, 0.5).unwrap())), true),
        (
            "disk from behind",
            light(Shape::Disk(Disk::try_circle(Vec3::new(0.0, 1.0, 0.0), Vec3::Y, 0.5).unwrap())),
            true,
        ),
        (
            "tube end-on",
            light(Shape::Tube(Tube::try_new(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 3.0, 0.0), 0.2).unwrap())),
            false,
        ),
    ];
    for (name, light, no_rays) in cases {
        let point = floor_point(0.0, up);
        let plain = shade_shape(&point, &light, &m, tables(), ShadeOptions::default());
        let sums = ltc_core::shape_shadow_sums(&point, &light, &m, tables(), sampling(64, 3), half_plane).unwrap();
        let s = sums.ratio().apply(plain);
        println!("{name}: {sums:?}");
        for (a, b) in [(s.specular, plain.specular), (s.diffuse, plain.diffuse)] {
            assert!(a.is_finite() && a.min_element() >= 0.0 && (a - b).max_element() <= 0.0, "{name}: {a} vs {b}");
        }
        if no_rays {
            assert_eq!((sums.rays, s), (0, plain), "{name}");
        } else {
            assert!(sums.rays > 0, "{name}");
        }
    }
}
