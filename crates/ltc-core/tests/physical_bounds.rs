//! Issue 12, "never lie": shading stays within what the integral can be, and does not drop a light
//! that is clearly in front.
//!
//! * A huge light just above the point is not "on its plane" (it went black below
//!   `h ≈ 6.7e-7 × half-size`).
//! * The LTC integral of a normalized distribution is at most 1, in every horizon mode × edge
//!   mode, over a seeded sweep of hard configurations (fast edges gave up to 1.48).

mod common;
use common::{log_uniform, random_unit};
use glam::{DVec3, Vec3};
use ltc_core::ground_truth::lambert_form_factor;
use ltc_core::rng::Pcg32;
use ltc_core::shade::shading_frame;
use ltc_core::{
    EdgeMode, HorizonMode, LtcTable, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, TableBrdf, Tables,
    shade,
};

const HORIZONS: [HorizonMode; 3] = [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable];
const EDGES: [EdgeMode; 3] = [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast];

/// Lambert (the identity table) with base colour 1: `diffuse = L · ∫ cos/π`, the form factor.
fn lambert_material() -> Material {
    Material { base_color: Vec3::ONE, metallic: 0.0, roughness: 0.5, dielectric_f0: 0.04 }
}

/// A square light of half-size `half` centred `h` above the origin along `up`, facing down to it.
fn square_above(up: Vec3, half: f32, h: f32, offset: Vec3) -> PolygonLight {
    let (e1, e2) = ltc_core::numerics::orthonormal_basis(up);
    // e2 × e1 = −up: the front faces the point.
    PolygonLight {
        polygon: Polygon::rectangle(up * h + offset, e2 * half, e1 * half),
        radiance: Vec3::ONE,
        two_sided: false,
    }
}

/// The exact form factor, in f64, of the light's f32 vertices seen from `p` with normal `n`.
fn exact_form_factor(light: &PolygonLight, p: Vec3, n: Vec3) -> f64 {
    let n = n.as_dvec3().normalize();
    let (t1, t2) = ltc_core::numerics::orthonormal_basis_f64(n);
    let local: Vec<DVec3> = light
        .polygon
        .vertices()
        .iter()
        .map(|v| {
            let r = v.as_dvec3() - p.as_dvec3();
            DVec3::new(r.dot(t1), r.dot(t2), r.dot(n))
        })
        .collect();
    lambert_form_factor(&local)
}

#[test]
fn huge_light_just_above_the_point_is_lit() {
    let table = LtcTable::identity(TableBrdf::Ggx, 8);
    let tables = Tables { ggx: &table, diffuse: None };
    let mut worst = 0.0_f64;
    let mut count = 0;
    // The three (half-size, h) pairs, then a sweep of h/half from 1e-9 to 1e-5, lights
    // axis-aligned and tilted, the point under the light's middle and near an edge.
    let mut pairs = vec![(10.0_f32, 1e-6_f32), (1e3, 1e-4), (1e5, 1e-2)];
    for half in [1.0_f32, 10.0, 1e3, 1e5] {
        for k in 0..=8 {
            pairs.push((half, half * 10f32.powf(-9.0 + 0.5 * k as f32)));
        }
    }
    let ups = [Vec3::Y, Vec3::Z, -Vec3::X, Vec3::new(0.3, 0.9, -0.2).normalize(), Vec3::new(-0.6, 0.0, 0.8)];
    for (half, h) in pairs {
        for up in ups {
            let axis_aligned = up.abs().max_element() == 1.0;
            // A tilted plane's f32 normal is only known to ~u per component, so the side of a
            // point closer than ~u·distance is not resolvable; only ask for it well above that.
            if !axis_aligned && h < 1e-5 * half {
                continue;
            }
            for offset in [Vec3::ZERO, Vec3::new(0.3, 0.0, -0.2) * half] {
                let light = square_above(up, half, h, offset - offset.dot(up) * up);
                // The normal along `up` (the light covers most of the hemisphere), or tilted by
                // 27° so that the light straddles the horizon. The latter clips the light along a
                // line passing `h` from the point: an edge whose ends are antipodal to within
                // `h/half` rad, whose f32 great circle is only known to `u·half/h` (see
                // `hard_cases.rs`, condition numbers); it is asked for where that is below 1e-5.
                let tilted = (up + 0.5 * ltc_core::numerics::orthonormal_basis(up).0).normalize();
                let normals: &[Vec3] = if h >= 1e-2 * half { &[up, tilted] } else { &[up] };
                for &normal in normals {
                    let point = ShadingPoint { position: Vec3::ZERO, normal, view: normal };
                    let want = exact_form_factor(&light, point.position, normal);
                    assert!(want > 0.5, "{want}");
                    for horizon in HORIZONS {
                        for edge in EDGES {
                            let got =
                                shade(&point, &light, &lambert_material(), tables, ShadeOptions { horizon, edge })
                                    .diffuse
                                    .x;
                            let err = (f64::from(got) - want).abs();
                            // Clipping is exact up to rounding (all three edges; the measured
                            // worst is printed); the sphere modes' own error (the form factor of
                            // a sphere standing in for a square, the table's bilinear channel)
                            // is not what this test is about: what it catches is 0 for a light
                            // that covers most of the hemisphere.
                            let tol = if horizon == HorizonMode::Clip { 1e-4 } else { 0.1 };
                            assert!(
                                err <= tol,
                                "half {half} h {h} up {up} offset {offset} normal {normal} {horizon:?} {edge:?}: \
                                 {got} vs exact {want}"
                            );
                            if horizon == HorizonMode::Clip {
                                worst = worst.max(err);
                            }
                            count += 1;
                        }
                    }
                }
            }
        }
    }
    eprintln!("huge light just above: {count} cases, worst |clip − exact| = {worst:e}");
}

/// One hard configuration: a convex light (triangle, rectangle or trapezoid) of half-size
/// 1e-3 … 1e5, the point within 1e-7 … 10 half-sizes of its plane, under it or near an edge or
/// beyond it, a normal from facing the light to edge-on, a view from the normal to grazing.
fn hard_case(r: &mut Pcg32) -> (ShadingPoint, PolygonLight, f32) {
    let front = random_unit(r);
    let (e1, e2) = ltc_core::numerics::orthonormal_basis(front);
    let half = log_uniform(r, -3.0, 5.0);
    let h = half * log_uniform(r, -7.0, 1.0);
    // The point at the origin, the light's plane `h` in front of it along −front... i.e. the
    // light's centre at `h·(−front)` plus an offset along the plane up to 1.5 half-sizes.
    let along = (r.next_f32() * 3.0 - 1.5) * half * e1 + (r.next_f32() * 3.0 - 1.5) * half * e2;
    let centre = -front * h + along;
    let taper = r.next_f32() * 0.9;
    let verts: Vec<Vec3> = match r.next_u32() % 3 {
        0 => vec![centre - e1 * half - e2 * half, centre + e1 * half - e2 * half, centre + e2 * half],
        1 => vec![
            centre - e1 * half - e2 * half,
            centre + e1 * half - e2 * half,
            centre + e1 * half + e2 * half,
            centre - e1 * half + e2 * half,
        ],
        _ => vec![
            centre - e1 * half - e2 * half,
            centre + e1 * half - e2 * half,
            centre + e1 * (half * (1.0 - taper)) + e2 * half,
            centre - e1 * (half * (1.0 - taper)) + e2 * half,
        ],
    };
    // CCW about `front`: the light faces +front, towards the point at the origin.
    let polygon = Polygon::new(&verts);
    // Normals: towards the light (−front) tilted by up to 90° (edge-on), or anything.
    let normal = if r.next_u32().is_multiple_of(4) {
        random_unit(r)
    } else {
        let tilt = std::f32::consts::FRAC_PI_2 * r.next_f32().powf(0.5);
        let phi = std::f32::consts::TAU * r.next_f32();
        (-front * tilt.cos() + (e1 * phi.cos() + e2 * phi.sin()) * tilt.sin()).normalize()
    };
    let (t, _) = ltc_core::numerics::orthonormal_basis(normal);
    // Views from the normal to 1e-6 rad above the horizon.
    let grazing = if r.next_u32().is_multiple_of(2) { log_uniform(r, -6.0, 0.0) } else { r.next_f32() };
    let elev = grazing * std::f32::consts::FRAC_PI_2;
    let view = (normal * elev.sin() + t * elev.cos()).normalize();
    let roughness = match r.next_u32() % 4 {
        0 => 0.0,
        1 => 1.0,
        _ => r.next_f32(),
    };
    let two_sided = r.next_u32().is_multiple_of(4);
    (
        ShadingPoint { position: Vec3::ZERO, normal, view },
        PolygonLight { polygon, radiance: Vec3::ONE, two_sided },
        roughness,
    )
}

/// The largest `I` over the sweep, per (horizon, edge) mode: the diffuse integral with the
/// identity table (Lambert, `diffuse = L·base·I`) and the specular one with the default GGX table
/// (`specular = L·(F0·norm + (1 − F0)·fresnel)·I`).
fn max_integrals(cases: usize) -> Vec<(HorizonMode, EdgeMode, f64, f64)> {
    let identity = LtcTable::identity(TableBrdf::Ggx, 8);
    let ggx = ltc_core::defaults::ggx();
    let mut r = Pcg32::new(12, 1);
    let hard: Vec<_> = (0..cases).map(|_| hard_case(&mut r)).collect();
    let mut out = Vec::new();
    for horizon in HORIZONS {
        for edge in EDGES {
            let options = ShadeOptions { horizon, edge };
            let (mut worst_d, mut worst_s) = (0.0_f64, 0.0_f64);
            for (point, light, roughness) in &hard {
                let m = Material { base_color: Vec3::ONE, metallic: 0.0, roughness: *roughness, dielectric_f0: 0.5 };
                let d = shade(point, light, &m, Tables { ggx: &identity, diffuse: None }, options).diffuse.x;
                let s = shade(point, light, &m, Tables { ggx, diffuse: None }, options).specular.x;
                let cos = shading_frame(point.normal, point.view).1;
                let t = ggx.sample(*roughness, cos);
                let w = 0.5 * t.norm + 0.5 * t.fresnel;
                assert!(d.is_finite() && s.is_finite() && d >= 0.0 && s >= 0.0, "{point:?} {light:?} {options:?}");
                worst_d = worst_d.max(f64::from(d));
                worst_s = worst_s.max(f64::from(s / w));
            }
            out.push((horizon, edge, worst_d, worst_s));
        }
    }
    out
}

/// How far above 1 rounding may take an integral: every light of [`hard_case`] is convex, so
/// after the two clips it has at most 6 edges, each contributing `|θ n̂_z|/(2π) ≤ 1/2`; each
/// carries the relative error of its `θ/sin θ` (≤ 3e-6 for the fast fit, ≤ 2.6e-7 for the
/// polynomial, see `edge.rs`) plus ~10u from its products and normalizations, so the sum is at
/// most `1 + 6·½·(3e-6 + 10u) ≈ 1 + 1.1e-5`. The sphere modes evaluate a formula that is ≤ 1 (the
/// table's by interpolating values ≤ 1 and multiplying by `|F| ≤ 1`) to a few ulps.
pub const ROUNDING: f64 = 2e-5;

#[test]
fn integrals_never_exceed_one() {
    // Before issue 12's fixes (100 000 cases, seed 12): Clip × Fast 1.291 (diffuse) / 1.224
    // (specular), SphereTable × Fast 1.042 / 1.407; every other mode ≤ 1 + 5e-7.
    for (horizon, edge, d, s) in max_integrals(100_000) {
        eprintln!("{horizon:?} × {edge:?}: max diffuse I = {d:.7}, max specular I = {s:.7}");
        assert!(d <= 1.0 + ROUNDING && s <= 1.0 + ROUNDING, "{horizon:?} × {edge:?}: {d} {s}");
    }
}
