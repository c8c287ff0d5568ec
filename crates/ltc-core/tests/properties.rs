//! Property tests (issue 2): the LTC integral against an independent Monte Carlo estimate, the
//! identity LTC against the exact form factor, the shading invariants over a fuzzed domain, the
//! typed errors of the `try_` API, and the diffuse closed form. Deterministic: fixed proptest seed,
//! no persistence files, seeded PCG32 for the Monte Carlo.

mod common;

use common::*;
use glam::{DMat3, DVec2, DVec3, Mat3, Vec3};
use ltc_core::ground_truth::{PolygonSampler, lambert_form_factor};
use ltc_core::rng::Pcg32;
use ltc_core::shade::{shading_frame, specular_ltc};
use ltc_core::{
    EdgeMode, HorizonMode, Ltc, LtcError, LtcF64, LtcTable, Material, Polygon, PolygonLight, ShadeOptions,
    ShadingPoint, TableBrdf, Tables, shade, try_shade,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::f32::consts::{PI, TAU};

fn config(cases: u32, seed: u64) -> Config {
    Config { cases, failure_persistence: None, rng_seed: RngSeed::Fixed(seed), ..Config::default() }
}

/// A star-shaped light (convex or concave) of `n` vertices around `center`, front towards the
/// origin tilted by `tilt`, radius `r`.
fn random_light(center: Vec3, tilt: f32, r: f32, n: usize, concave: bool, phase: f32) -> Vec<Vec3> {
    let radii: &[f32] = if concave { &[1.0, 0.5] } else { &[1.0] };
    let radii: Vec<f32> = radii.iter().map(|x| x * r).collect();
    facing_star(center, tilt, &radii, n, phase)
}

/// Stratified MIS estimate of `∫_P D dω` for the LTC `d` over the star-shaped polygon `v`
/// (vertices relative to the origin) with kernel point `center`. Two strategies, combined by the
/// balance heuristic with the polygon strategy's density `p_L = 1/Ω` (Veach 1997, §9.2):
/// * LTC sampling (`D` is normalized, so its pdf is `D` itself) on a jittered `k_ltc × k_ltc` grid,
///   contributing `D / (D + p_L)` for samples that hit `P`;
/// * uniform solid-angle sampling of `P` (`PolygonSampler`, Arvo's map), stratified by the fan of
///   triangles `(center, v_i, v_{i+1})` and a jittered `k_tri × k_tri` grid in each, contributing
///   `Ω_T · p_L · D / (D + p_L)` on average.
///
/// Both integrands are bounded by 1. A peaked lobe inside `P` is carried by the first (≈ 1 there,
/// no variance) and never seen as a spike by the second; the first jumps only at `P`'s edges (by
/// the weight there), which is what the large `k_ltc` is for: a jittered grid leaves only the
/// ~`k_ltc` cells on an edge random. (Plain polygon sampling of `D·Ω` and a power heuristic were
/// both tried and were noisier for peaked or elongated lobes.) The standard error comes from the
/// spread of `replicates` independent estimates, which is honest for stratified sampling. Nothing
/// here uses edge integrals or clipping.
fn monte_carlo(
    d: &LtcF64,
    center: DVec3,
    v: &[DVec3],
    k_ltc: usize,
    k_tri: usize,
    replicates: usize,
    seed: u64,
) -> (f64, f64) {
    let tris: Vec<PolygonSampler> = (0..v.len())
        .map(|i| {
            PolygonSampler::new(&[center, v[i], v[(i + 1) % v.len()]]).expect("fan triangles subtend a solid angle")
        })
        .collect();
    let omegas: Vec<f64> = tris.iter().map(PolygonSampler::solid_angle).collect();
    let omega: f64 = omegas.iter().sum();
    let p_l = 1.0 / omega;
    let mut rng = Pcg32::new(seed, 17);
    let mut estimates = Vec::with_capacity(replicates);
    for _ in 0..replicates {
        let mut sum = 0.0;
        let n = (k_ltc * k_ltc) as f64;
        for i in 0..k_ltc * k_ltc {
            let cell = DVec2::new((i % k_ltc) as f64, (i / k_ltc) as f64);
            let w = d.sample((cell + DVec2::new(rng.next_f64(), rng.next_f64())) / k_ltc as f64);
            if tris.iter().any(|t| t.contains(w)) {
                let p = d.eval(w);
                sum += p / (p + p_l) / n;
            }
        }
        let n = (k_tri * k_tri) as f64;
        for (t, omega_t) in tris.iter().zip(&omegas) {
            assert!(t.is_spherical(), "area sampling has a non-constant pdf; keep the triangles larger");
            let mut s = 0.0;
            for i in 0..k_tri * k_tri {
                let cell = DVec2::new((i % k_tri) as f64, (i / k_tri) as f64);
                let w = t.sample((cell + DVec2::new(rng.next_f64(), rng.next_f64())) / k_tri as f64, 0.5);
                let p = d.eval(w);
                s += p * p_l / (p + p_l);
            }
            sum += omega_t * s / n;
        }
        estimates.push(sum);
    }
    let r = replicates as f64;
    let mean = estimates.iter().sum::<f64>() / r;
    let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1.0);
    (mean, (var / r).sqrt())
}

proptest! {
    #![proptest_config(config(64, 0x17c_0001))]

    /// The LTC integral (f64 reference and f32 runtime) equals the independent Monte Carlo
    /// estimate to 1e-3 relative.
    #[test]
    fn ltc_integral_matches_monte_carlo(
        log_m11 in -2.3_f32..0.0, log_m22 in -2.3_f32..0.0, m13 in -0.5_f32..0.5, m21 in -0.2_f32..0.2,
        off in 0.0_f32..0.8, az in 0.0_f32..TAU, dist in 1.0_f32..3.0, tilt in 0.0_f32..0.8,
        rel_r in 0.05_f32..0.8, n in 3usize..=8, concave in any::<bool>(), phase in 0.0_f32..TAU,
        seed in 0u64..1_000_000,
    ) {
        let (m11, m22) = (log_m11.exp(), log_m22.exp());
        let m = Mat3::from_cols(Vec3::new(m11, m21, 0.0), Vec3::new(0.0, m22, 0.0), Vec3::new(m13, 0.0, 1.0));
        let ltc = Ltc::try_from_matrix(m).unwrap();
        let d = ltc64(&ltc);
        // Around the lobe's axis M ẑ, `off` radians away from it.
        let axis = (m * Vec3::Z).normalize();
        let (e1, e2) = plane_axes(axis);
        let dir = (off.cos() * axis + off.sin() * (az.cos() * e1 + az.sin() * e2)).normalize();
        let v = random_light(dist * dir, tilt, rel_r * dist, n, concave, phase);
        let v64 = to_f64(&v);
        let exact = d.integrate(&v64);
        // Relative 1e-3 is asked where the lobe sees a fair part of the light (≥ 5% of its mass);
        // below that the estimator would need ~(0.05/value)× more samples for the same power.
        prop_assume!(exact > 0.05, "the lobe barely sees the light");
        // 16 replicates of 192² LTC samples and 32² samples per fan triangle. Measured over the
        // 64 cases: the standard error is ≤ 3.3e-4 of the value (median 6.3e-5), so 1e-3 is ≥ 3
        // standard errors in the worst case and ≥ 16 in the median one (the measured |MC − exact|
        // is ≤ 2.9e-4 of the value); the assertion keeps the test's power from degrading silently.
        let (mc, se) = monte_carlo(&d, (dist * dir).as_dvec3(), &v64, 192, 32, 16, seed);
        prop_assert!(se <= 5e-4 * exact, "the estimate is too noisy for the test: {mc} ± {se}");
        // max(1e-3·value, 5·stderr): 1e-3 is the requirement; 5 standard errors keep the false
        // failure rate of a correct integral below 1e-6 per case should a case be noisier.
        let tol = (1e-3 * exact).max(5.0 * se);
        prop_assert!((mc - exact).abs() <= tol, "f64: {exact} vs MC {mc} ± {se}");
        let f32v = f64::from(ltc.integrate(&v, EdgeMode::Exact));
        prop_assert!((mc - f32v).abs() <= tol, "f32: {f32v} vs MC {mc} ± {se}");
    }

    /// The identity LTC is the exact Lambert form factor.
    #[test]
    fn identity_ltc_is_the_exact_form_factor(
        theta in 0.0_f32..1.8, phi in 0.0_f32..TAU, dist in 0.5_f32..5.0, tilt in 0.0_f32..1.2,
        rel_r in 0.01_f32..0.9, n in 3usize..=16, concave in any::<bool>(), phase in 0.0_f32..TAU,
    ) {
        // Centres down to 13° below the horizon: many lights straddle it.
        let v = random_light(dist * dir(theta, phi), tilt, rel_r * dist, n, concave && n >= 6, phase);
        let ff = lambert_form_factor(&to_f64(&v));
        let got = f64::from(Ltc::IDENTITY.integrate(&v, EdgeMode::Exact));
        // 1e-6 absolute (values are in [0, 1]): K·u·S with K = 4 and S ≤ 4 for these shapes
        // (perimeter ≤ 2π on the sphere, crossings and vertices at c ≤ 2 each, /2π) is ≤ 1e-6.
        prop_assert!((got - ff).abs() <= 1e-6, "{got} vs {ff}");
        prop_assert!((got - ff).abs() <= 4.0 * U32 * condition(Mat3::IDENTITY, &v, 0.0), "{got} vs {ff}");
    }
}

/// The tables the fuzz draws from: the synthetic fit-like one and the embedded defaults.
fn fuzz_tables() -> Vec<(&'static str, LtcTable)> {
    vec![
        ("synthetic", synthetic_table(16)),
        ("default-ggx", ltc_core::defaults::ggx().clone()),
        ("identity", LtcTable::identity(TableBrdf::Ggx, 8)),
    ]
}

fn unit(theta: f32, phi: f32) -> Vec3 {
    dir(theta, phi)
}

proptest! {
    #![proptest_config(config(256, 0x17c_0002))]

    /// `shade` is finite, ≥ 0 and ≤ radiance × (the lobe's Fresnel-weighted norm) everywhere:
    /// random lights (anywhere, either side, straddling, up to 16 vertices), normals, views (also
    /// below the horizon and along the normal), roughness, metallic, one/two-sided, every horizon
    /// and edge mode, Lambert or the Disney table for the diffuse lobe.
    #[test]
    fn shade_is_finite_nonnegative_and_bounded(
        nt in 0.0_f32..PI, np in 0.0_f32..TAU, vt in 0.0_f32..PI, vp in 0.0_f32..TAU, view_is_normal in 0u8..4,
        lc in prop::array::uniform3(-3.0_f32..3.0), tilt in 0.0_f32..PI, r in 0.01_f32..2.0,
        n in 3usize..=16, concave in any::<bool>(), phase in 0.0_f32..TAU,
        roughness in 0.0_f32..=1.0, metallic in 0.0_f32..=1.0, base in prop::array::uniform3(0.0_f32..=1.0),
        two_sided in any::<bool>(), horizon in 0u8..3, edge_i in 0usize..3, table_i in 0usize..3, disney in any::<bool>(),
        radiance in 0.0_f32..100.0,
    ) {
        let tables = fuzz_tables();
        let normal = unit(nt, np);
        let view = if view_is_normal == 0 { normal } else { unit(vt, vp) };
        let position = Vec3::new(0.1, -0.2, 0.3);
        let center = Vec3::from(lc);
        prop_assume!(center.length() > 1e-2);
        let v: Vec<Vec3> = random_light(center, tilt, r, n, concave && n >= 6, phase).iter().map(|p| *p + position).collect();
        let Ok(polygon) = Polygon::try_new(&v) else { return Ok(()) };
        let light = PolygonLight { polygon, radiance: Vec3::splat(radiance), two_sided };
        let material = Material { base_color: Vec3::from(base), metallic, roughness, dielectric_f0: 0.04 };
        let horizon = [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable][horizon as usize];
        let edge = [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast][edge_i];
        let fast = edge == EdgeMode::Fast;
        let ggx = &tables[table_i].1;
        let disney_table = ltc_core::defaults::disney_diffuse();
        let t = Tables { ggx, diffuse: disney.then_some(disney_table) };
        let point = ShadingPoint { position, normal, view };
        let out = shade(&point, &light, &material, t, ShadeOptions { horizon, edge });
        prop_assert!(out.specular.is_finite() && out.diffuse.is_finite(), "{out:?}");
        prop_assert!(out.specular.min_element() >= 0.0 && out.diffuse.min_element() >= 0.0, "{out:?}");
        // Upper bounds: each LTC integral is ≤ 1 (a normalized distribution over part of the
        // sphere), up to the approximations' own errors: the fast fit (≤ 6e-3 of the edge terms,
        // whose magnitudes sum to ≤ ~1 for a planar light) and the sphere table's interpolation
        // (≤ 2.5e-2, table::tests::sphere_channel_matches_analytic).
        let slack = 1.0 + 1e-5 + if fast { 1e-2 } else { 0.0 } + if horizon == HorizonMode::SphereTable { 2.5e-2 } else { 0.0 };
        let (_, cos) = shading_frame(normal, view);
        let (_, s) = specular_ltc(ggx, roughness, cos);
        let f0 = material.f0();
        let spec_weight = f0 * s.norm + (Vec3::ONE - f0) * s.fresnel;
        let diffuse_norm = if disney { specular_ltc(disney_table, roughness, cos).1.norm } else { 1.0 };
        for k in 0..3 {
            prop_assert!(out.specular[k] <= radiance * spec_weight[k] * slack, "{out:?} vs {spec_weight}");
            prop_assert!(out.diffuse[k] <= radiance * material.diffuse_color()[k] * diffuse_norm * slack, "{out:?}");
        }
    }

    /// `shade` with an identity table is the diffuse closed form: radiance × albedo × the exact
    /// Lambert form factor (and, the specular lobe being the identity too with norm 1 and no
    /// Fresnel term, radiance × F0 × the same form factor).
    #[test]
    fn identity_table_shade_is_the_diffuse_closed_form(
        nt in 0.0_f32..PI, np in 0.0_f32..TAU, vt in 0.0_f32..1.5, vp in 0.0_f32..TAU,
        theta in 0.0_f32..1.7, phi in 0.0_f32..TAU, dist in 0.5_f32..4.0, tilt in 0.0_f32..1.2,
        rel_r in 0.02_f32..0.9, n in 3usize..=16, concave in any::<bool>(), phase in 0.0_f32..TAU,
        base in prop::array::uniform3(0.0_f32..=1.0), metallic in 0.0_f32..=1.0, radiance in 0.1_f32..50.0,
    ) {
        let table = LtcTable::identity(TableBrdf::Ggx, 8);
        let normal = unit(nt, np);
        let (b1, b2) = plane_axes(normal);
        let view = (vt.cos() * normal + vt.sin() * (vp.cos() * b1 + vp.sin() * b2)).normalize();
        let position = Vec3::new(-0.3, 0.2, 0.5);
        // A front-facing light around the direction (θ, φ) of the normal's frame (θ up to 97°:
        // some straddle the horizon).
        let local = random_light(dist * dir(theta, phi), tilt, rel_r * dist, n, concave && n >= 6, phase);
        let v: Vec<Vec3> = local.iter().map(|p| p.x * b1 + p.y * b2 + p.z * normal + position).collect();
        let Ok(polygon) = Polygon::try_new(&v) else { return Ok(()) };
        let light = PolygonLight { polygon, radiance: Vec3::splat(radiance), two_sided: false };
        let material = Material { base_color: Vec3::from(base), metallic, roughness: 0.5, dielectric_f0: 0.04 };
        let point = ShadingPoint { position, normal, view };
        let out = shade(&point, &light, &material, Tables { ggx: &table, diffuse: None }, ShadeOptions::default());
        // The reference: any f64 frame with N = z (Lambert is isotropic about N).
        let (t1, t2) = ltc_core::numerics::orthonormal_basis_f64(normal.as_dvec3());
        let frame = DMat3::from_cols(t1, t2, normal.as_dvec3()).transpose();
        let local64: Vec<DVec3> = v.iter().map(|p| frame * (p.as_dvec3() - position.as_dvec3())).collect();
        let ff = lambert_form_factor(&local64);
        // The f32 form factor is within K·u·S ≤ 2e-6 of the exact one (world → local transform
        // and subtraction of the position included, e = 16 as in hard_cases' view family, S ≤ ~8
        // here); the products with radiance and albedo add a few ulps relative.
        for (got, weight) in [(out.diffuse, material.diffuse_color()), (out.specular, material.f0())] {
            for k in 0..3 {
                let want = f64::from(radiance) * f64::from(weight[k]) * ff;
                let tol = f64::from(radiance) * f64::from(weight[k]) * 2e-6 + 8.0 * U32 * want;
                prop_assert!((f64::from(got[k]) - want).abs() <= tol, "{got} vs {want} (ff {ff})");
            }
        }
    }
}

/// One of the 3 components replaced by a non-finite value.
fn poison(v: Vec3, which: usize, bad: f32) -> Vec3 {
    let mut a = v.to_array();
    a[which % 3] = bad;
    Vec3::from(a)
}

proptest! {
    #![proptest_config(config(128, 0x17c_0003))]

    /// Non-finite input never yields NaN: the `try_` API answers with [`LtcError::NonFinite`].
    #[test]
    fn non_finite_input_gets_a_typed_error(
        target in 0usize..12, which in 0usize..9, bad_i in 0usize..3,
        vals in prop::array::uniform9(-2.0_f32..2.0),
    ) {
        let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][bad_i];
        let base_poly = [Vec3::new(-0.5, 1.0, -0.5), Vec3::new(0.5, 1.0, -0.5), Vec3::new(0.5, 1.0, 0.5), Vec3::new(-0.5, 1.0, 0.5)];
        let table = synthetic_table(8);
        let tables = Tables { ggx: &table, diffuse: None };
        let mut point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Y, view: Vec3::new(0.2, 1.0, 0.1) };
        let mut material = Material::default();
        let mut poly = base_poly;
        let mut radiance = Vec3::ONE;
        let mut m = Mat3::from_cols_array(&vals) + Mat3::from_diagonal(Vec3::splat(5.0)); // invertible
        match target {
            0 => poly[which % 4] = poison(poly[which % 4], which, bad),
            1 => point.position = poison(point.position, which, bad),
            2 => point.normal = poison(point.normal, which, bad),
            3 => point.view = poison(point.view, which, bad),
            4 => radiance = poison(radiance, which, bad),
            5 => material.base_color = poison(material.base_color, which, bad),
            6 => material.metallic = bad,
            7 => material.roughness = bad,
            8 => material.dielectric_f0 = bad,
            _ => {
                let mut a = m.to_cols_array();
                a[which] = bad;
                m = Mat3::from_cols_array(&a);
            }
        }
        let polygon = Polygon::try_new(&poly);
        let ltc = Ltc::try_from_matrix(m);
        let ltc_inv = Ltc::try_from_inverse(m);
        if target == 0 {
            prop_assert!(matches!(polygon, Err(LtcError::NonFinite { .. })), "{polygon:?}");
            return Ok(());
        }
        prop_assert!(polygon.is_ok());
        if target >= 9 {
            prop_assert!(matches!(ltc, Err(LtcError::NonFinite { .. })), "{ltc:?}");
            prop_assert!(matches!(ltc_inv, Err(LtcError::NonFinite { .. })), "{ltc_inv:?}");
            return Ok(());
        }
        prop_assert!(ltc.is_ok() && ltc_inv.is_ok());
        let light = PolygonLight { polygon: polygon.unwrap(), radiance, two_sided: false };
        let r = try_shade(&point, &light, &material, tables, ShadeOptions::default());
        prop_assert!(matches!(r, Err(LtcError::NonFinite { .. })), "target {target}: {r:?}");
    }
}

#[test]
fn finite_input_through_try_shade_is_finite() {
    // The counterpart: the same scene without poison is Ok and finite.
    let table = synthetic_table(8);
    let poly = Polygon::new(&[
        Vec3::new(-0.5, 1.0, -0.5),
        Vec3::new(0.5, 1.0, -0.5),
        Vec3::new(0.5, 1.0, 0.5),
        Vec3::new(-0.5, 1.0, 0.5),
    ]);
    let point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Y, view: Vec3::new(0.2, 1.0, 0.1) };
    let light = PolygonLight { polygon: poly, radiance: Vec3::ONE, two_sided: false };
    let out =
        try_shade(&point, &light, &Material::default(), Tables { ggx: &table, diffuse: None }, ShadeOptions::default())
            .unwrap();
    assert!(out.total().is_finite() && out.total().min_element() > 0.0, "{out:?}");
}
