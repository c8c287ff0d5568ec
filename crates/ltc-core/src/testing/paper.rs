//! The paper's algorithm as a baseline for benchmarks (not for shading: it is what ltc improves
//! on). Written from Heitz, Dupuy, Hill & Neubelt 2016, §5 and its quad shader's structure, and
//! Heitz & Hill 2017 for the fitted edge integral: one table lookup, `M⁻¹` composed with the
//! world → local rotation, the quad transformed, **one** clip in the cosine's space (the
//! 16-configuration case switch of a convex quad, at most 5 vertices), the fitted `θ/sin θ`,
//! Schlick through the table's norm and Fresnel moment; diffuse = the same with `M⁻¹ = I`.
//!
//! Differences from ltc's `shade` are deliberate and are what the benchmarks weigh: no clip at
//! the surface's horizon (the LTC's below-horizon leak is collected), the fitted edge with the
//! shaders' `sin θ = √(1 − x²)` (relative error up to 5e-3, unbounded near antipodal edges; ltc's
//! [`EdgeMode::Fast`](crate::EdgeMode::Fast) takes `sin θ` from the cross product), no facing test beyond the sign of the sum,
//! quads only, a frame that is undefined for a view along the normal.

use crate::edge::INV_TWO_PI;
use crate::shade::{Material, PolygonLight, Shaded, ShadingPoint};
use crate::table::LtcTable;
use glam::{Mat3, Vec3};

/// Crossing of the edge `a — b` with the plane `z = 0`, unnormalized (the integral normalizes)
/// but with a positive scale: `(a.z·b − b.z·a) / (a.z − b.z)` without the divide.
#[inline(always)]
fn cross_z(a: Vec3, b: Vec3) -> Vec3 {
    let p = a.z * b - b.z * a;
    if a.z > b.z { p } else { -p }
}

/// Clips a convex quad at `z > 0` by its configuration of vertices above the plane: writes the
/// clipped polygon (0, 3, 4 or 5 vertices) into `l` and returns its length.
#[inline(always)]
fn clip_quad_to_horizon(l: &mut [Vec3; 5]) -> usize {
    let [v0, v1, v2, v3, _] = *l;
    let config =
        u32::from(v0.z > 0.0) | u32::from(v1.z > 0.0) << 1 | u32::from(v2.z > 0.0) << 2 | u32::from(v3.z > 0.0) << 3;
    let (x01, x12, x23, x30) = (|| cross_z(v0, v1), || cross_z(v1, v2), || cross_z(v2, v3), || cross_z(v3, v0));
    let (out, n): ([Vec3; 5], usize) = match config {
        1 => ([v0, x01(), x30(), Vec3::ZERO, Vec3::ZERO], 3),
        2 => ([x01(), v1, x12(), Vec3::ZERO, Vec3::ZERO], 3),
        3 => ([v0, v1, x12(), x30(), Vec3::ZERO], 4),
        4 => ([x12(), v2, x23(), Vec3::ZERO, Vec3::ZERO], 3),
        6 => ([x01(), v1, v2, x23(), Vec3::ZERO], 4),
        7 => ([v0, v1, v2, x23(), x30()], 5),
        8 => ([x23(), v3, x30(), Vec3::ZERO, Vec3::ZERO], 3),
        9 => ([v0, x01(), x23(), v3, Vec3::ZERO], 4),
        11 => ([v0, v1, x12(), x23(), v3], 5),
        12 => ([x12(), v2, v3, x30(), Vec3::ZERO], 4),
        13 => ([v0, x01(), x12(), v2, v3], 5),
        14 => ([x01(), v1, v2, v3, x30()], 5),
        15 => return 4,
        // 0: wholly below; 5 and 10: impossible for a convex quad.
        _ => return 0,
    };
    *l = out;
    n
}

/// `z` of the fitted edge integral (Heitz & Hill 2017): `(v1 × v2).z · θ/sin θ` with the cubic
/// rational fit of `θ/sin θ` (`ltc_core::edge::edge_vector_fast`'s coefficients).
#[inline(always)]
fn integrate_edge(v1: Vec3, v2: Vec3) -> f32 {
    let x = v1.dot(v2);
    let y = x.abs();
    let a = 0.854_398_5 + (0.496_515_5 + 0.014_520_6 * y) * y;
    let b = 3.417_594 + (4.161_672_4 + y) * y;
    let v = std::f32::consts::TAU * a / b;
    let k = if x > 0.0 { v } else { std::f32::consts::PI / (1.0 - x * x).max(1e-7).sqrt() - v };
    v1.cross(v2).z * k
}

/// The LTC integral of the quad for `M⁻¹` (`minv`) in the world → local frame of `(n, v)`.
#[inline(always)]
fn evaluate(n: Vec3, v: Vec3, p: Vec3, minv: Mat3, quad: &[Vec3], two_sided: bool) -> f32 {
    let t1 = (v - n * v.dot(n)).normalize();
    let t2 = n.cross(t1);
    let m = minv * Mat3::from_cols(t1, t2, n).transpose();
    let mut l = [m * (quad[0] - p), m * (quad[1] - p), m * (quad[2] - p), m * (quad[3] - p), Vec3::ZERO];
    let count = clip_quad_to_horizon(&mut l);
    if count == 0 {
        return 0.0;
    }
    for x in &mut l[..count] {
        *x = x.normalize();
    }
    let mut sum = 0.0;
    for i in 0..count {
        sum += integrate_edge(l[i], l[if i + 1 == count { 0 } else { i + 1 }]);
    }
    // ltc's winding (CCW seen from the front) makes a lit quad's sum negative.
    let sum = -INV_TWO_PI * sum;
    if two_sided { sum.abs() } else { sum.max(0.0) }
}

/// Shades one quad light (its first four vertices) at one point with the paper's algorithm:
/// GGX through `table` (Schlick via norm/Fresnel) + Lambert.
#[must_use]
pub fn shade_quad(point: &ShadingPoint, light: &PolygonLight, material: &Material, table: &LtcTable) -> Shaded {
    let (n, v) = (point.normal, point.view);
    let s = table.sample(material.roughness, n.dot(v));
    let minv = crate::Ltc::inverse_from_packed(s.inv);
    let quad = light.polygon.vertices();
    let spec = evaluate(n, v, point.position, minv, quad, light.two_sided);
    let diff = evaluate(n, v, point.position, Mat3::IDENTITY, quad, light.two_sided);
    let f0 = material.f0();
    Shaded {
        specular: light.radiance * (f0 * s.norm + (Vec3::ONE - f0) * s.fresnel) * spec,
        diffuse: light.radiance * material.diffuse_color() * diff,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::scene;
    use crate::{ShadeOptions, Tables, shade};

    #[test]
    fn agrees_with_shade_above_the_horizon() {
        // On the floor scene the light is above every horizon, so the only differences are the
        // fitted edge (≤ 5e-3 relative per edge) and the LTC mass below the horizon that ltc's
        // surface clip removes; the paper's answer must still be close to ltc's.
        let table = crate::defaults::ggx();
        let light = scene::quad_light();
        let (pts, mats) = (scene::floor_points(3), scene::materials(3));
        let mut worst = 0.0_f32;
        for (p, m) in pts.iter().zip(&mats) {
            let a = shade_quad(p, &light, m, table).total();
            let b = shade(p, &light, m, Tables { ggx: table, diffuse: None }, ShadeOptions::default()).total();
            worst = worst.max((a - b).abs().max_element() / b.max_element().max(1e-3));
        }
        assert!(worst < 0.05, "{worst}");
    }

    #[test]
    fn case_switch_matches_sutherland_hodgman() {
        // Every configuration of a convex quad against the general clipper: same form factor.
        let mut r = crate::rng::Pcg32::new(9, 0);
        for _ in 0..2000 {
            let c = Vec3::new(r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5, 2.0 * r.next_f64() as f32 - 1.0);
            let (hx, hy) = (
                Vec3::new(0.5, 0.0, 0.6 * r.next_f64() as f32 - 0.3),
                Vec3::new(0.0, 0.5, 0.6 * r.next_f64() as f32 - 0.3),
            );
            let q = [c - hx - hy, c + hx - hy, c + hx + hy, c - hx + hy];
            let mut l = [q[0], q[1], q[2], q[3], Vec3::ZERO];
            let n = clip_quad_to_horizon(&mut l);
            let a = crate::edge::form_factor_vector(&l[..n], crate::EdgeMode::Exact).z;
            let b = crate::edge::form_factor_vector(crate::clip_to_horizon(&q).vertices(), crate::EdgeMode::Exact).z;
            assert!((a - b).abs() < 1e-5, "{a} vs {b} for {q:?}");
        }
    }
}
