//! Hard-case families for the f32 LTC evaluation (issue 2): each family compares the runtime f32
//! path ([`Ltc::integrate`], and [`shade`]/[`integrate_light`] where the frame matters) with the
//! f64 reference [`LtcF64::integrate`] on the same inputs widened to f64, under its own bound.
//!
//! The bounds are stated with the first-order f32 condition number `S` of the input (see
//! `common::condition`): the error of the f32 path is at most `K · u · S`, `u = 2⁻²⁴`. `S` is the
//! (conditioning-weighted) perimeter of the clipped, transformed polygon on the unit sphere, so the
//! bound is relative for tiny lights and absolute (`≈ u · 2π`) for large ones. The model's
//! constants are upper bounds, not estimates (every family measures `error/(u·S) < 1`); `K = 4`
//! leaves room for the first-order terms it drops, never for a wrong answer: an f32 path that
//! loses even one significant bit more than the model allows fails.
//!
//! Run with `--nocapture` to see the measured maxima of every family.

mod common;

use common::*;
use glam::{DVec3, Mat3, Vec3};
use ltc_core::ground_truth::lambert_form_factor;
use ltc_core::shade::{LocalPolygon, integrate_light, shading_frame, specular_ltc};
use ltc_core::{
    EdgeMode, HorizonMode, Ltc, LtcTable, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, TableBrdf,
    Tables, shade,
};

/// The error model's constant (see the module docs): its terms are worst-case first-order bounds.
const K: f64 = 4.0;

// The default path (clip, the θ/sin θ polynomial: exact quality without atan2); the libm edge
// (`EdgeMode::Exact`) is checked against f64 integral by integral in `check_integrate`.
const EXACT: ShadeOptions = ShadeOptions { horizon: HorizonMode::Clip, edge: EdgeMode::Polynomial };

fn light(v: &[Vec3], two_sided: bool) -> PolygonLight {
    PolygonLight { polygon: Polygon::new(v), radiance: Vec3::ONE, two_sided }
}

/// Shading-path reference: the f32 value through [`integrate_light`] (clip at the surface's horizon,
/// transform, clip at the cosine's horizon) and the f64 twin of the same steps on the same local
/// vertices with the same facing rule.
fn shade_path(ltc: &Ltc, local: &LocalPolygon, two_sided: bool) -> (f64, f64) {
    let got = f64::from(integrate_light(ltc, local, two_sided, EXACT, None));
    (got, shade_reference(&ltc64(ltc), &to_f64(local.vertices()), local.facing, two_sided))
}

// ---------------------------------------------------------------------------------------------
// 1. Polygons straddling the horizon with 1..n vertices below it, n up to 16, convex and concave.

#[test]
fn horizon_straddling_convex_and_concave() {
    let family = horizon_family();
    // Every n in 3..=16 with every k in 1..n−1 below, for both shapes where they exist.
    assert!(family.len() > 14 * 4);
    for l in representative_ltcs() {
        let mut w = Worst::default();
        for (name, v) in &family {
            // K = 4: the clipped polygon has up to 24 edges; the crossing points' extra error is
            // in S (c_p), so no family-specific slack is needed.
            check_integrate(&mut w, &l, v, K, || name.clone());
        }
        w.report(&format!("horizon_straddling_convex_and_concave [{}]", l.name));
    }
}

#[test]
fn horizon_clipping_keeps_every_vertex_count_within_capacity() {
    for (name, v) in horizon_family() {
        for l in representative_ltcs() {
            let t: Vec<Vec3> = v.iter().map(|x| l.ltc.inv_m * *x).collect();
            let c = ltc_core::clip_to_horizon(&t);
            let c64 = ltc_core::polygon::clip_to_horizon_f64(&to_f64(&t));
            assert!(c.len() <= ltc_core::MAX_CLIPPED_VERTICES, "{name}");
            assert!(c.vertices().iter().all(|p| p.z >= 0.0), "{name}");
            // Same vertex count as the f64 clip: no vertex is classified differently.
            assert_eq!(c.len(), c64.len(), "{} / {name}", l.name);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Grazing view up to 89.9°, through shading_frame and shade.

#[test]
fn grazing_view_up_to_89_9_degrees() {
    let table = synthetic_table(32);
    let tables = Tables { ggx: &table, diffuse: None };
    let normal = Vec3::new(0.2, 0.1, 1.0).normalize();
    let (t1, t2) = plane_axes(normal);
    let position = Vec3::new(0.3, -0.2, 0.1);
    let mut w_same = Worst::default();
    let mut w_frame = Worst::default();
    for deg in [60.0_f32, 80.0, 85.0, 88.0, 89.0, 89.5, 89.9] {
        let theta = deg.to_radians();
        for az in [0.0_f32, 1.3, 3.0] {
            let view = (theta.cos() * normal + theta.sin() * (az.cos() * t1 + az.sin() * t2)).normalize();
            // Lights in front of, behind (mirror direction) and around the view, some straddling.
            for (li, (c, front_tilt, n)) in [
                (Vec3::new(0.0, 0.0, 2.0), 0.0_f32, 4usize),
                (-2.0 * view + 2.5 * normal, 0.3, 5),
                (2.0 * (2.0 * normal.dot(view) * normal - view) + 0.3 * normal, 0.5, 6),
                (1.5 * (az.cos() * t2 - az.sin() * t1) + 0.2 * normal, 1.0, 8),
            ]
            .into_iter()
            .enumerate()
            {
                let v: Vec<Vec3> =
                    facing_star(c, front_tilt, &[0.8, 0.6], n, 0.2).iter().map(|p| *p + position).collect();
                for r in [0.0_f32, 0.05, 0.3, 1.0] {
                    for two_sided in [false, true] {
                        let pl = light(&v, two_sided);
                        let point = ShadingPoint { position, normal, view };
                        let out = shade(&point, &pl, &Material { roughness: r, ..Material::default() }, tables, EXACT);
                        assert!(out.total().is_finite() && out.total().min_element() >= 0.0, "{deg}° {out:?}");
                        let (to_local, cos) = shading_frame(normal, view);
                        let (ltc, _) = specular_ltc(&table, r, cos);
                        let local = LocalPolygon::new(&pl.polygon, position, to_local);
                        let what = || format!("{deg}° az={az} light {li} r={r} two_sided={two_sided}");
                        // (a) The same local vertices in f64: K = 4, the model's constant.
                        let (got, want) = shade_path(&ltc, &local, two_sided);
                        let s = condition_shade(ltc.inv_m, local.vertices(), 0.0);
                        check(&mut w_same, got, want, s, K, what);
                        // (b) An independent f64 frame and f64 world → local transform: the f32
                        // local vertices then carry the frame's rounding too. `shading_frame`
                        // normalizes the projected view (≤ 3u), builds T2 by a cross product (≤ 3u)
                        // and the transform adds ≤ 3u more, relative to |v| (world coordinates here
                        // are O(1) and the relative vertex is not shorter than 0.1): e = 12.
                        let frame = frame_f64(normal, view);
                        let local64: Vec<DVec3> =
                            v.iter().map(|p| frame * (p.as_dvec3() - position.as_dvec3())).collect();
                        let want64 = shade_reference(&ltc64(&ltc), &local64, local.facing, two_sided);
                        let s = condition_shade(ltc.inv_m, local.vertices(), 12.0);
                        check(&mut w_frame, got, want64, s, K, what);
                    }
                }
            }
        }
    }
    w_same.report("grazing_view_up_to_89_9_degrees [same local vertices]");
    w_frame.report("grazing_view_up_to_89_9_degrees [independent f64 frame]");
}

// ---------------------------------------------------------------------------------------------
// 3. α from 1e-4 to 1: LTCs from a near-mirror lobe to a rough one.

#[test]
fn roughness_from_near_mirror_to_rough() {
    let mut w = Worst::default();
    let mut w_rel = Worst::default();
    for i in 0..=8 {
        let m = 10f32.powf(-4.0 + 0.5 * i as f32); // 1e-4 ..= 1
        for (m11, m22) in [(m, m), (m, (2.0 * m).min(1.0)), ((3.0 * m).min(1.0), m)] {
            for m13 in [0.0_f32, 0.5] {
                let l = NamedLtc { name: "iso", ltc: Ltc::try_isotropic(m11, m22, m13).unwrap() };
                // The lobe's axis: M ẑ. Polygons on it, at 0.5, 2 and 10 lobe widths beside it,
                // of sizes from a tenth of the lobe to 100 lobes, and one straddling the horizon.
                let axis = (l.ltc.m * Vec3::Z).normalize();
                let side = axis.cross(Vec3::Y).normalize();
                for offset in [0.0_f32, 0.5, 2.0, 10.0] {
                    for size in [0.1_f32, 1.0, 100.0] {
                        let c = (axis + offset * m11 * side).normalize();
                        let v = facing_star(c, 0.3, &[size * m11.clamp(1e-3, 0.5)], 5, 0.4);
                        let want = check_integrate(&mut w, &l, &v, K, || {
                            format!("m=({m11},{m22},{m13}) off={offset} size={size}")
                        });
                        let got = f64::from(l.ltc.integrate(&v, EdgeMode::Exact));
                        // Relative accuracy where the lobe sees the light (≥ 1e-3 of its mass):
                        // asserted through K·u·S above, reported here. The worst case is the
                        // sheared near-mirror lobe (m11 = 1e-4, m13 = 0.5): there M⁻¹v cancels to
                        // ~1e-4 of its terms at the lobe's axis, so S (and the error) is ~1e4×
                        // that of an unsheared lobe.
                        if want > 1e-3 {
                            w_rel.add(got, want, condition(l.ltc.inv_m, &v, 0.0), || {
                                format!("m=({m11},{m22},{m13}) off={offset} size={size}")
                            });
                        }
                    }
                }
                let straddle = facing_star(Vec3::new(0.8, 0.1, 0.05), 0.4, &[0.5], 6, 0.1);
                check_integrate(&mut w, &l, &straddle, K, || format!("m=({m11},{m22},{m13}) straddling"));
            }
        }
    }
    w.report("roughness_from_near_mirror_to_rough");
    w_rel.report("roughness_from_near_mirror_to_rough [values ≥ 1e-3]");
}

#[test]
fn near_mirror_table_through_shade_is_finite_and_matches() {
    // A table whose every cell is the near-mirror lobe m11 = m22 = 1e-4 (stored as the tables do:
    // M⁻¹ divided by its middle entry).
    let table = constant_table(packed_isotropic_inverse(1e-4, 1e-4, 0.0), 8);
    let mut w = Worst::default();
    for (ci, c) in
        [Vec3::new(0.0, 0.0, 1.0), Vec3::new(1e-4, 0.0, 1.0), Vec3::new(0.3, 0.2, 1.0)].into_iter().enumerate()
    {
        for size in [1e-5_f32, 1e-3, 0.5] {
            // Triangles: a quad of size 1e-5 at distance 1 is not planar to 1e-3 of its size once
            // its vertices are rounded to f32 (Polygon::try_new rejects it).
            let v = facing_star(c, 0.0, &[size], 3, 0.3);
            let pl = light(&v, false);
            let point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Z, view: Vec3::Z };
            let out = shade(
                &point,
                &pl,
                &Material { roughness: 0.01, ..Material::default() },
                Tables { ggx: &table, diffuse: None },
                EXACT,
            );
            assert!(out.total().is_finite(), "{out:?}");
            let (ltc, _) = specular_ltc(&table, 0.01, 1.0);
            let local = LocalPolygon::new(&pl.polygon, Vec3::ZERO, shading_frame(Vec3::Z, Vec3::Z).0);
            let (got, want) = shade_path(&ltc, &local, false);
            // K = 4 on the local vertices (the frame for N = ẑ is exact).
            check(&mut w, got, want, condition_shade(ltc.inv_m, local.vertices(), 0.0), K, || {
                format!("c{ci} size={size}")
            });
        }
    }
    w.report("near_mirror_table_through_shade_is_finite_and_matches");
}

// ---------------------------------------------------------------------------------------------
// 4. View = normal: the tangent is undefined; an isotropic LTC must not care which one is chosen.

#[test]
fn view_along_normal_is_independent_of_the_tangent() {
    let mut w = Worst::default();
    for (name, inv) in [
        ("identity", [1.0, 0.0, 0.0, 1.0]),
        ("glossy", packed_isotropic_inverse(0.05, 0.05, 0.0)),
        ("mid", packed_isotropic_inverse(0.4, 0.4, 0.0)),
    ] {
        let table = constant_table(inv, 4);
        let ltc = specular_ltc(&table, 0.5, 1.0).0;
        for normal in [Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.5, 0.8).normalize(), Vec3::X] {
            let (b1, b2) = ltc_core::numerics::orthonormal_basis_f64(normal.as_dvec3());
            let base_frame = glam::DMat3::from_cols(b1, b2, normal.as_dvec3()).transpose();
            let (e1, e2) = plane_axes(normal);
            let position = Vec3::new(0.1, 0.2, -0.3);
            // A concave star light above the point, partly below its horizon, facing it.
            let base: Vec<Vec3> = facing_star(Vec3::new(0.3, 0.2, 0.6), 0.4, &[0.8, 0.4, 0.6], 7, 0.3)
                .iter()
                .map(|p| p.x * e1 + p.y * e2 + p.z * normal)
                .collect();
            // The rotation-invariant reference: the unrotated light in one f64 frame.
            let local64: Vec<DVec3> = base.iter().map(|p| base_frame * p.as_dvec3()).collect();
            let want = shade_reference(&ltc64(&ltc), &local64, 1.0, false);
            for k in 0..12 {
                let rot = Mat3::from_axis_angle(normal, 0.55 * k as f32);
                let v: Vec<Vec3> = base.iter().map(|p| rot * *p + position).collect();
                // The view exactly along the normal (fallback tangent), 1e-7 rad off it (below the
                // 1e-12 threshold on |t|²: still the fallback) and 2e-6..1e-2 rad off it (the
                // projected view, computed with cancellation: before the fix in `shading_frame`,
                // T1 kept a component ~u/|t| along N there and the light was sheared by it).
                for tilt in [0.0_f32, 1e-7, 2e-6, 1e-5, 1e-4, 1e-2] {
                    let view = (normal + tilt * e1).normalize();
                    let point = ShadingPoint { position, normal, view };
                    let pl = light(&v, false);
                    let out = shade(
                        &point,
                        &pl,
                        &Material { roughness: 0.5, ..Material::default() },
                        Tables { ggx: &table, diffuse: None },
                        EXACT,
                    );
                    assert!(out.total().is_finite());
                    let (to_local, _) = shading_frame(normal, view);
                    let local = LocalPolygon::new(&pl.polygon, position, to_local);
                    let got = f64::from(integrate_light(&ltc, &local, false, EXACT, None));
                    // e = 16: the rotation of the world vertices (≤ 4u), the frame (≤ 6u, see the
                    // grazing family), the world → local transform (≤ 3u) and the subtraction of
                    // the position (|p| ≤ 0.4 against |v − p| ≥ 0.7: ≤ 3u).
                    let s = condition_shade(ltc.inv_m, local.vertices(), 16.0);
                    check(&mut w, got, want, s, K, || format!("{name} n={normal} k={k} tilt={tilt}"));
                }
            }
        }
    }
    w.report("view_along_normal_is_independent_of_the_tangent");
}

// ---------------------------------------------------------------------------------------------
// 5. A vertex at, or within 1e-7 of, the shading point.

#[test]
fn vertex_at_or_near_the_shading_point() {
    let mut w = Worst::default();
    for l in representative_ltcs() {
        for (oi, offset) in [
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, 1e-7),
            Vec3::new(0.0, 0.0, -1e-7),
            Vec3::new(1e-7, 0.0, 0.0),
            Vec3::new(-3e-8, 5e-8, 7e-8),
            Vec3::new(1e-8, -1e-8, 1e-9),
        ]
        .into_iter()
        .enumerate()
        {
            for (pi, rest) in [
                [Vec3::new(1.0, 0.0, 0.5), Vec3::new(0.0, 1.0, 0.5)],
                [Vec3::new(0.5, 0.5, 1.0), Vec3::new(-0.5, 0.5, 1.0)],
                [Vec3::new(1.0, 0.2, -0.3), Vec3::new(0.2, 1.0, 0.8)],
            ]
            .into_iter()
            .enumerate()
            {
                for v in [vec![offset, rest[0], rest[1]], vec![offset, rest[1], rest[0]]] {
                    // K = 4 on the raw integral: a zero vertex contributes no edges in both twins
                    // (the documented convention), the others are ordinary.
                    check_integrate(&mut w, &l, &v, K, || format!("offset {oi} poly {pi}"));
                    // Through shade: finite always; exactly at the point ⇒ on the light's plane ⇒ 0.
                    let point = ShadingPoint {
                        position: Vec3::ZERO,
                        normal: Vec3::Z,
                        view: Vec3::new(0.3, 0.0, 1.0).normalize(),
                    };
                    for two_sided in [false, true] {
                        let table = LtcTable::identity(TableBrdf::Ggx, 4);
                        let out = shade(
                            &point,
                            &light(&v, two_sided),
                            &Material::default(),
                            Tables { ggx: &table, diffuse: None },
                            EXACT,
                        );
                        assert!(out.total().is_finite() && out.total().min_element() >= 0.0);
                        if offset == Vec3::ZERO {
                            assert_eq!(out.total(), Vec3::ZERO, "vertex at the point: on the plane");
                        }
                        let local =
                            LocalPolygon::new(&Polygon::new(&v), Vec3::ZERO, shading_frame(point.normal, point.view).0);
                        let (got, want) = shade_path(&l.ltc, &local, two_sided);
                        // e = 4: the frame for this view is not exact (≤ 4u relative).
                        check(&mut w, got, want, condition_shade(l.ltc.inv_m, local.vertices(), 4.0), K, || {
                            format!(
                                "{} shade offset {oi} poly {pi} {:?} {} two={two_sided}",
                                l.name,
                                local.vertices(),
                                local.facing
                            )
                        });
                    }
                }
            }
        }
    }
    w.report("vertex_at_or_near_the_shading_point");
}

// ---------------------------------------------------------------------------------------------
// 6. The shading point on the light's plane.

#[test]
fn shading_point_on_the_light_plane() {
    let table = synthetic_table(16);
    let tables = Tables { ggx: &table, diffuse: None };
    let mut w = Worst::default();
    // Lights in tilted planes through the origin: the origin inside, on an edge, at a vertex and
    // outside the polygon.
    for front in [Vec3::Y, Vec3::new(0.3, -0.8, 0.5).normalize(), Vec3::new(0.0, 0.6, -0.8)] {
        let (e1, e2) = plane_axes(front);
        for (where_, center) in [("inside", Vec3::ZERO), ("edge", 0.5 * e1), ("outside", 2.0 * e1 + 0.3 * e2)] {
            let v: Vec<Vec3> = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
                .iter()
                .map(|&(x, y)| center + x * e1 + y * e2)
                .collect();
            for two_sided in [false, true] {
                for normal in [Vec3::Z, Vec3::new(0.2, 0.9, 0.3).normalize()] {
                    for horizon in [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable] {
                        for edge in [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast] {
                            let point = ShadingPoint { position: Vec3::ZERO, normal, view: normal };
                            let out = shade(
                                &point,
                                &light(&v, two_sided),
                                &Material::default(),
                                tables,
                                ShadeOptions { horizon, edge },
                            );
                            // No solid angle is subtended from the plane: exactly 0, one- or two-sided.
                            assert_eq!(out.total(), Vec3::ZERO, "{where_} {front} {horizon:?} {edge:?}");
                        }
                    }
                }
            }
            // The raw integral of a polygon coplanar with the point and not containing it is 0 in
            // exact arithmetic (every edge lies on one great circle, and the angles cancel); with
            // the point inside it is the half-space value. Both twins agree to K·u·S.
            for l in representative_ltcs() {
                check_integrate(&mut w, &l, &v, K, || format!("coplanar {where_} {front}"));
                if where_ == "outside" {
                    let got = l.ltc.integrate(&v, EdgeMode::Exact);
                    assert!(f64::from(got.abs()) <= K * U32 * condition(l.ltc.inv_m, &v, 0.0), "{got}");
                }
            }
            // Just off the plane (1e-6 of the light's size, far above the facing test's error bound):
            // finite, and the shading path agrees with the f64 reference.
            for d in [1e-6_f32, -1e-6] {
                let moved: Vec<Vec3> = v.iter().map(|p| *p - d * front).collect();
                for two_sided in [false, true] {
                    let pl = light(&moved, two_sided);
                    let local = LocalPolygon::new(&pl.polygon, Vec3::ZERO, shading_frame(Vec3::Z, Vec3::Z).0);
                    assert_ne!(local.facing, 0.0);
                    let ltc = Ltc::try_isotropic(0.3, 0.3, 0.0).unwrap();
                    let (got, want) = shade_path(&ltc, &local, two_sided);
                    // The frame for N = V = ẑ is exact; the vertices moved by 1e-6·front carry
                    // ≤ 1u each; e = 2.
                    check(&mut w, got, want, condition_shade(ltc.inv_m, local.vertices(), 2.0), K, || {
                        format!("off-plane {d} {where_}")
                    });
                }
            }
        }
    }
    w.report("shading_point_on_the_light_plane");
}

// ---------------------------------------------------------------------------------------------
// 7. A light covering almost the whole hemisphere, and one subtending 1e-8 sr.

#[test]
fn light_covering_almost_the_whole_hemisphere() {
    let mut w = Worst::default();
    let mut w_ff = Worst::default();
    for l in representative_ltcs() {
        for (name, v) in huge_family() {
            let want = check_integrate(&mut w, &l, &v, K, || name.clone());
            assert!(want > 0.5, "{} {name}: {want}", l.name);
            if l.name == "identity" {
                // The exact form factor is 1 − O((h/L)²) here; f32 vs the closed form: K·u·S with
                // S ≈ 2 (perimeter 2π / 2π, both endpoints' c ≈ 2) — ≈ 1e-6 relative.
                let ff = lambert_form_factor(&to_f64(&v));
                let got = f64::from(l.ltc.integrate(&v, EdgeMode::Exact));
                check(&mut w_ff, got, ff, condition(l.ltc.inv_m, &v, 0.0), K, || name.clone());
                assert!((got - ff).abs() <= 1e-6 * ff, "{name}: {got} vs {ff}");
            }
        }
    }
    w.report("light_covering_almost_the_whole_hemisphere [f32 vs f64]");
    w_ff.report("light_covering_almost_the_whole_hemisphere [identity vs lambert_form_factor]");
}

#[test]
fn light_subtending_1e_8_sr() {
    let mut w = Worst::default();
    let mut w_ff = Worst::default();
    for l in representative_ltcs() {
        for (name, v) in tiny_family(1e-8) {
            let sampler = ltc_core::ground_truth::PolygonSampler::new(&to_f64(&v)).unwrap();
            assert!((sampler.solid_angle() / 1e-8 - 1.0).abs() < 0.05, "{name}: {}", sampler.solid_angle());
            // K·u·S with S ≈ the light's perimeter on the sphere (≈ 4e-4): an error relative to
            // the light's size, not to 1, which is what makes tiny lights resolvable in f32.
            let want = check_integrate(&mut w, &l, &v, K, || name.clone());
            if l.name == "identity" {
                let ff = lambert_form_factor(&to_f64(&v));
                assert!((want - ff).abs() <= 1e-12 * ff, "the f64 reference is the closed form");
                let got = f64::from(l.ltc.integrate(&v, EdgeMode::Exact));
                w_ff.add(got, ff, condition(l.ltc.inv_m, &v, 0.0), || name.clone());
                // Relative: normalizing the vertices moves each by ≤ u on the sphere, which moves
                // the cosine-weighted solid angle Ω cos θ / π by ≲ u · perimeter / π; the perimeter
                // of a 1e-8 sr square is 4e-4, so relative ≲ 6e-8 · 4e-4 / (1e-8 · cos 75° ) ≈ 9e-3
                // at the largest polar angle here (75°), far less at the zenith.
                assert!((got - ff).abs() <= 1e-2 * ff, "{name}: {got} vs {ff}");
            }
        }
    }
    w.report("light_subtending_1e_8_sr [f32 vs f64]");
    w_ff.report("light_subtending_1e_8_sr [identity vs lambert_form_factor]");
}

// ---------------------------------------------------------------------------------------------
// 8. Collinear and duplicate vertices give the same result as the cleaned polygon.

#[test]
fn collinear_and_duplicate_vertices() {
    let mut w = Worst::default();
    let clean_polys = [
        facing_star(Vec3::new(0.2, 0.1, 1.0), 0.2, &[0.7], 5, 0.1),
        facing_star(Vec3::new(1.0, 0.0, 0.1), 0.5, &[0.9, 0.4], 8, 0.3), // concave, straddling
        facing_star(Vec3::new(0.0, 0.8, 0.0), 0.0, &[0.6], 4, 0.7),      // straddling
    ];
    for l in representative_ltcs() {
        for (pi, clean) in clean_polys.iter().enumerate() {
            let n = clean.len();
            let mut variants: Vec<(&str, Vec<Vec3>)> = Vec::new();
            // Midpoints (collinear in exact arithmetic, off by ≤ 1 ulp in f32).
            variants.push((
                "midpoints",
                (0..n).flat_map(|i| [clean[i], 0.5 * (clean[i] + clean[(i + 1) % n])]).take(16).collect(),
            ));
            // Each vertex twice in a row, the first vertex repeated at the end, a triple.
            variants.push(("doubled", (0..n).flat_map(|i| [clean[i], clean[i]]).take(16).collect()));
            let mut closed = clean.clone();
            closed.push(clean[0]);
            variants.push(("closed", closed));
            let mut triple = clean.clone();
            triple.insert(1, clean[1]);
            triple.insert(1, clean[1]);
            variants.push(("triple", triple));
            // A collinear vertex exactly on the horizon, where an edge crosses it.
            if let Some(i) = (0..n).find(|&i| (clean[i].z > 0.0) != (clean[(i + 1) % n].z > 0.0)) {
                let (a, b) = (clean[i], clean[(i + 1) % n]);
                let t = a.z / (a.z - b.z);
                let mut p = a + t * (b - a);
                p.z = 0.0;
                let mut on = clean.clone();
                on.insert(i + 1, p);
                variants.push(("on-horizon", on));
            }
            let want = l.f64().integrate(&to_f64(clean));
            let got_clean = f64::from(l.ltc.integrate(clean, EdgeMode::Exact));
            for (name, v) in &variants {
                if v.len() == 2 * n && v.len() > 16 {
                    continue;
                }
                assert!(Polygon::try_new(v).is_ok(), "{name} is a valid polygon");
                let got = f64::from(l.ltc.integrate(v, EdgeMode::Exact));
                // Against the clean polygon's f64 value: the inserted vertices are off the edges
                // by ≤ 1 ulp (e = 1), and their extra edges add to S.
                let s = condition(l.ltc.inv_m, v, 1.0) + condition(l.ltc.inv_m, clean, 0.0);
                check(&mut w, got, want, s, K, || format!("{} poly {pi} {name}", l.name));
                check(&mut w, got, got_clean, s, 2.0 * K, || format!("{} poly {pi} {name} vs f32 clean", l.name));
            }
        }
    }
    w.report("collinear_and_duplicate_vertices");
}

// ---------------------------------------------------------------------------------------------
// 9. A polygon facing away: one-sided → 0; two-sided = the flipped polygon's value.

#[test]
fn polygon_facing_away() {
    let table = synthetic_table(16);
    let mut w = Worst::default();
    let normal = Vec3::new(0.1, 0.2, 1.0).normalize();
    for (vi, view) in
        [normal, Vec3::new(0.7, 0.0, 0.7).normalize(), Vec3::new(-0.2, 0.9, 0.1).normalize()].into_iter().enumerate()
    {
        for (name, front) in horizon_family().into_iter().step_by(7) {
            let away: Vec<Vec3> = front.iter().rev().copied().collect();
            for r in [0.05_f32, 0.5, 1.0] {
                let point = ShadingPoint { position: Vec3::ZERO, normal, view };
                let m = Material { roughness: r, ..Material::default() };
                let tables = Tables { ggx: &table, diffuse: None };
                for options in [EXACT, ShadeOptions { horizon: HorizonMode::Sphere, edge: EdgeMode::Fast }] {
                    // Reversing the winding makes the polygon face away from the point, unless the
                    // point is on its plane (then both give 0).
                    let one = shade(&point, &light(&away, false), &m, tables, options);
                    assert_eq!(one.total(), Vec3::ZERO, "{name}: one-sided light facing away");
                }
                let two = shade(&point, &light(&away, true), &m, tables, EXACT);
                let flipped = shade(&point, &light(&front, false), &m, tables, EXACT);
                assert!(two.total().is_finite());
                // Same LTC, same f32 vertices in the opposite order: the two evaluations differ only
                // by rounding, each within K·u·S of the same exact value.
                let (to_local, cos) = shading_frame(normal, view);
                let ltc = specular_ltc(&table, r, cos).0;
                let local = LocalPolygon::new(&Polygon::new(&front), Vec3::ZERO, to_local);
                let s = condition_shade(ltc.inv_m, local.vertices(), 0.0);
                let s_spec = f64::from(specular_ltc(&table, r, cos).1.norm);
                for (a, b) in [(two.specular, flipped.specular), (two.diffuse, flipped.diffuse)] {
                    for k in 0..3 {
                        // Weights ≤ 1 multiply both sides; + a few ulps of the product itself.
                        let bound = 2.0
                            * K
                            * U32
                            * s.max(condition_shade(Mat3::IDENTITY, local.vertices(), 0.0))
                            * s_spec.max(1.0)
                            + 4.0 * U32 * f64::from(b[k]);
                        w.add(f64::from(a[k]), f64::from(b[k]), s, || format!("{name} view {vi} r={r}"));
                        assert!((a[k] - b[k]).abs() as f64 <= bound, "{name} view {vi} r={r}: {a} vs {b}");
                    }
                }
            }
        }
    }
    w.report("polygon_facing_away [two-sided vs flipped]");
}
