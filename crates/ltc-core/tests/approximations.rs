//! Family 10 of the hard cases (issue 2): the fast edge fit ([`EdgeMode::Fast`]) and the
//! horizon-clipped sphere approximation ([`HorizonMode::Sphere`], [`HorizonMode::SphereTable`]) on
//! the same polygon families as `hard_cases.rs`, measured against exact clipping with exact edges.
//! Run with `--nocapture` to see the measured maxima.

mod common;

use common::*;
use glam::{Mat3, Vec3};
use ltc_core::shade::{LocalPolygon, integrate_light};
use ltc_core::{EdgeMode, HorizonMode, Ltc, LtcTable, Polygon, ShadeOptions, TableBrdf};

/// Largest relative error of the fit of θ/sin θ over the whole range (sin θ from the cross
/// product since issue 12), measured by `edge::tests::fast_edge_fit_relative_error` (1.7e-6),
/// rounded up. It was 5.2e-3 for θ ≤ π − 1e-2 and unbounded beyond with √(1 − x²).
const FIT_REL: f64 = 3e-6;

/// Every family's polygons, in the local frame, with a label.
fn families() -> Vec<(String, Vec<Vec3>)> {
    let mut all = horizon_family();
    all.extend(tiny_family(1e-8).into_iter().map(|(n, v)| (format!("tiny {n}"), v)));
    all.extend(huge_family().into_iter().map(|(n, v)| (format!("huge {n}"), v)));
    for (i, c) in
        [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.6, 0.2, 0.3), Vec3::new(-0.4, 0.5, 0.05)].into_iter().enumerate()
    {
        for size in [1e-3_f32, 0.1, 0.6] {
            all.push((format!("mid {i} size={size}"), facing_star(c, 0.3, &[size, 0.7 * size], 6, 0.2)));
        }
    }
    all
}

fn ltcs() -> Vec<NamedLtc> {
    let mut l = representative_ltcs();
    // The α sweep's extremes and a sheared near-mirror lobe.
    l.push(NamedLtc { name: "iso-1e-3", ltc: Ltc::try_isotropic(1e-3, 1e-3, 0.0).unwrap() });
    l.push(NamedLtc { name: "sheared-1e-3", ltc: Ltc::try_isotropic(1e-3, 2e-3, 0.5).unwrap() });
    l
}

#[test]
fn fast_edge_fit_against_exact_edges() {
    let (mut worst_abs, mut worst_ratio, mut worst_at) = (0.0_f64, 0.0_f64, String::new());
    let (mut antipodal, mut antipodal_worst) = (0, 0.0_f64);
    let mut cases = 0;
    for l in ltcs() {
        for (name, v) in families() {
            let exact = f64::from(l.ltc.integrate(&v, EdgeMode::Exact));
            let fast = f64::from(l.ltc.integrate(&v, EdgeMode::Fast));
            assert!(fast.is_finite(), "{} {name}", l.name);
            let (mass, max_theta) = edge_mass(l.ltc.inv_m, &v);
            let s = condition(l.ltc.inv_m, &v, 0.0);
            let err = (fast - exact).abs();
            cases += 1;
            if max_theta > std::f64::consts::PI - 1e-2 {
                // Near-antipodal edges are held to the same bound now; counted and reported.
                antipodal += 1;
                antipodal_worst = antipodal_worst.max(err);
            }
            // Each edge term is off by ≤ FIT_REL of itself, so the sum is off by ≤ FIT_REL × the
            // sum of the terms' magnitudes (`mass`), plus the rounding of both f32 evaluations
            // (K = 4 each, see hard_cases.rs).
            let bound = FIT_REL * mass + 8.0 * U32 * s;
            assert!(err <= bound, "{} {name}: fast {fast:e} exact {exact:e} err {err:e} > {bound:e}", l.name);
            worst_abs = worst_abs.max(err);
            if mass > 0.0 && err / mass > worst_ratio {
                worst_ratio = err / mass;
                worst_at = format!("{} {name}", l.name);
            }
        }
    }
    eprintln!(
        "fast_edge_fit_against_exact_edges: {cases} cases, max abs error {worst_abs:.3e}, max error/mass {worst_ratio:.3e} ({worst_at}), {antipodal} with a near-antipodal edge (max abs error there {antipodal_worst:.3e})"
    );
}

#[test]
fn sphere_approximation_against_exact_clipping() {
    let identity64 = LtcTable::identity(TableBrdf::Ggx, 64);
    let synthetic = synthetic_table(64);
    let clip = ShadeOptions { horizon: HorizonMode::Clip, edge: EdgeMode::Exact };
    let sphere = ShadeOptions { horizon: HorizonMode::Sphere, edge: EdgeMode::Exact };
    let table = ShadeOptions { horizon: HorizonMode::SphereTable, edge: EdgeMode::Exact };
    let (mut worst, mut worst_at) = (0.0_f64, String::new());
    let (mut worst_above, mut worst_table, mut worst_table_small) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut cases = 0;
    let mut above_cases = 0;
    for l in ltcs() {
        for (name, v) in families() {
            let Ok(poly) = Polygon::try_new(&v) else { continue };
            for two_sided in [false, true] {
                let local = LocalPolygon::new(&poly, Vec3::ZERO, Mat3::IDENTITY);
                let exact = f64::from(integrate_light(&l.ltc, &local, two_sided, clip, None));
                let approx = f64::from(integrate_light(&l.ltc, &local, two_sided, sphere, None));
                assert!(approx.is_finite() && (0.0..=1.0 + 1e-6).contains(&approx), "{} {name}: {approx}", l.name);
                let err = (approx - exact).abs();
                cases += 1;
                if err > worst {
                    worst = err;
                    worst_at = format!("{} {name} two_sided={two_sided}", l.name);
                }
                // Where the sphere is exact: the light wholly above the surface's horizon, M⁻¹P
                // wholly above the cosine's, and the equivalent sphere (|F| = sin²σ, elevation
                // cos θ = F_z/|F|) wholly above too (cos θ ≥ sin σ): then both are F_z.
                let f = local.facing * l.ltc.form_factor_vector(local.vertices(), EdgeMode::Exact);
                let all_above = v.iter().all(|p| p.z > 0.0) && v.iter().all(|p| (l.ltc.inv_m * *p).z > 0.0);
                let len = f64::from(f.length());
                if local.facing != 0.0
                    && (two_sided || local.facing > 0.0)
                    && all_above
                    && f64::from(f.z) / len >= len.sqrt()
                {
                    above_cases += 1;
                    // Two f32 evaluations of F_z, each within K·u·S (K = 4, see hard_cases.rs).
                    let bound = 8.0 * U32 * condition(l.ltc.inv_m, &v, 0.0);
                    assert!(err <= bound, "{} {name}: sphere {approx:e} clip {exact:e}", l.name);
                    worst_above = worst_above.max(err);
                }
                // The table's sphere channel against the analytic sphere: bilinear interpolation of
                // the channel, ≤ 2.5e-2 overall and ≤ 5e-4 for |F| ≤ 0.9
                // (table::tests::sphere_channel_matches_analytic); the channel holds
                // sphere/|F|, multiplied back by |F| ≤ 1.
                for t in [&identity64, &synthetic] {
                    let tab = f64::from(integrate_light(&l.ltc, &local, two_sided, table, Some(t)));
                    let e = (tab - approx).abs();
                    assert!(tab.is_finite() && e <= 2.5e-2, "{} {name}: table {tab:e} analytic {approx:e}", l.name);
                    worst_table = worst_table.max(e);
                    if len <= 0.9 {
                        assert!(e <= 5e-4, "{} {name}: table {tab:e} analytic {approx:e}", l.name);
                        worst_table_small = worst_table_small.max(e);
                    }
                }
            }
        }
    }
    eprintln!(
        "sphere_approximation_against_exact_clipping: {cases} cases, analytic sphere vs clip: max abs error {worst:.3e} ({worst_at})"
    );
    eprintln!("  where the sphere is exact ({above_cases} cases): max abs error {worst_above:.3e}");
    eprintln!("  sphere table vs analytic: max abs error {worst_table:.3e}, {worst_table_small:.3e} for |F| ≤ 0.9");
    // No closed-form bound: the sphere matches the polygon's vector form factor, which fixes the
    // clipped integral only when nothing is clipped. Where it is not exact the error is the
    // approximation's, bounded by this envelope of the families (see the report).
    assert!(worst <= SPHERE_ENVELOPE, "{worst} at {worst_at}");
}

/// The envelope of the sphere approximation's error on these families: measured 6.8e-3 (a 15-gon
/// with 9 vertices below the horizon under the skewed-general LTC), rounded up to 1e-2.
const SPHERE_ENVELOPE: f64 = 1e-2;
