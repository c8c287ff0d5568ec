//! Issue 12, "never lie": shading stays within what the integral can be, and does not drop a light
//! that is clearly in front.
//!
//! * A huge light just above the point is not "on its plane" (it went black below
//!   `h ≈ 6.7e-7 × half-size`).

use glam::{DVec3, Vec3};
use ltc_core::ground_truth::lambert_form_factor;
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
                            // The approximations' own error (fast edges 5e-3, the sphere's
                            // form factor of a polygon that is not a disk, the table's
                            // bilinear sphere channel) is not what this test is about; what
                            // it catches is 0 for a light that covers most of the hemisphere.
                            let tol = match (horizon, edge) {
                                (HorizonMode::Clip, EdgeMode::Fast) => 1e-2,
                                (HorizonMode::Clip, _) => 1e-4,
                                _ => 0.1,
                            };
                            assert!(
                                err <= tol,
                                "half {half} h {h} up {up} offset {offset} normal {normal} {horizon:?} {edge:?}: \
                                 {got} vs exact {want}"
                            );
                            if horizon == HorizonMode::Clip && edge != EdgeMode::Fast {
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
