//! Monte Carlo ground truth of the disk, sphere, line and tube lights of [`crate::shapes`]:
//! `∫ f_r(ωi, ωo) cos θi dωi` over the directions that see the emitter, in f64, seeded.
//!
//! As for polygons ([`super::integrate_polygon`]), BRDF sampling and sampling of the light are
//! combined by the balance heuristic, one sample of each per iteration: disks and ellipses are
//! sampled uniformly by area, spheres uniformly in solid angle (the cone they subtend), tubes
//! (capsules) uniformly by area over the parts the point sees (the side's facing arc and each end
//! sphere's facing cap: `CapsuleSampler`), lines as the side of their cylinder (no caps), the
//! same way. A point inside a sphere or
//! tube, or within a line's radius, sees emitter everywhere: its ground truth is the directional
//! albedo. Nothing here uses LTCs.

use super::{Estimate, directional_albedo};
use crate::brdf::Brdf;
use crate::ltc::concentric_disk;
use crate::numerics::orthonormal_basis_f64;
use crate::rng::Pcg32;
use crate::shapes::LocalShapeF64;
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};

/// A light seen from the origin (local frame), as the MIS estimators here and in renderers, and
/// `shadow`'s ratio estimator, sample it: the shapes' samplers ([`shape_sampler`]) and
/// [`super::PolygonSampler`].
pub trait DirectionSampler {
    /// A unit direction towards the light from three uniform numbers, or `None` for a sample
    /// that landed on a part of the emitter the origin does not see.
    fn sample(&self, u: DVec2, pick: f64) -> Option<DVec3>;
    /// Solid-angle density of [`DirectionSampler::sample`] at the unit direction `w` (0 if `w`
    /// misses the light).
    fn pdf(&self, w: DVec3) -> f64;
    /// Distance from the origin to the emitter along the unit direction `w` (the first surface
    /// point the density counts), `None` if `w` misses it.
    fn distance(&self, w: DVec3) -> Option<f64>;
}

/// The sampler of a shape seen from the origin (local frame) as [`shape_integral`] uses it, or
/// `None` where the origin sees no emitter to sample: a disk edge-on or seen from behind
/// (one-sided), a point inside a sphere or tube or within a line's radius (it sees emitter
/// everywhere: nothing to aim at), a degenerate disk.
#[must_use]
pub fn shape_sampler(shape: &LocalShapeF64, two_sided: bool) -> Option<Box<dyn DirectionSampler>> {
    match *shape {
        LocalShapeF64::Disk { center, u, v, .. } => {
            let s = DiskSampler::new(center, u, v)?;
            let side = -s.normal.dot(center);
            (side != 0.0 && (two_sided || side > 0.0)).then(|| Box::new(s) as Box<dyn DirectionSampler>)
        }
        LocalShapeF64::Sphere { center, radius } => {
            (center.length() > radius).then(|| Box::new(ConeSampler::new(center, radius)) as Box<dyn DirectionSampler>)
        }
        LocalShapeF64::Line { a, b, radius } | LocalShapeF64::Tube { a, b, radius } => {
            let d = b - a;
            let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
            let caps = matches!(shape, LocalShapeF64::Tube { .. });
            let s = ((a + t * d).length() > radius).then(|| CapsuleSampler::new(a, b, radius, caps))?;
            s.sees_any().then(|| Box::new(s) as Box<dyn DirectionSampler>)
        }
    }
}

/// The balance-heuristic estimator of [`super::integrate_polygon`] (same order of random
/// numbers: two for the BRDF, three for the light) over any [`DirectionSampler`].
fn integrate_mis(brdf: &dyn Brdf, wo: DVec3, light: &dyn DirectionSampler, samples: usize, seed: u64) -> Estimate {
    integrate_mis_visible(brdf, wo, light, samples, seed, &mut |_, _| true)
}

/// [`integrate_mis`] with a visibility `visible(w, t)` of the emitter's point at distance `t`
/// along the local direction `w` (a zero sample where it is hidden).
fn integrate_mis_visible(
    brdf: &dyn Brdf,
    wo: DVec3,
    light: &dyn DirectionSampler,
    samples: usize,
    seed: u64,
    visible: &mut dyn FnMut(DVec3, f64) -> bool,
) -> Estimate {
    let mut seen = |w: DVec3| light.distance(w).is_some_and(|t| visible(w, t));
    let mut rng = Pcg32::new(seed, 0x5eed);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let mut c = 0.0;
        let wi = brdf.sample(wo, DVec2::new(rng.next_f64(), rng.next_f64()));
        let pb = brdf.pdf(wo, wi);
        if pb > 0.0 && wi.z > 0.0 {
            let pl = light.pdf(wi);
            if pl > 0.0 && seen(wi) {
                c += brdf.eval_cos(wo, wi) / (pb + pl);
            }
        }
        let u = DVec2::new(rng.next_f64(), rng.next_f64());
        let pick = rng.next_f64();
        if let Some(wi) = light.sample(u, pick) {
            let pl = light.pdf(wi);
            if pl > 0.0 && wi.z > 0.0 && seen(wi) {
                c += brdf.eval_cos(wo, wi) / (brdf.pdf(wo, wi) + pl);
            }
        }
        sum += c;
        sum2 += c * c;
    }
    let n = samples.max(1) as f64;
    let mean = sum / n;
    Estimate { value: mean, std_error: ((sum2 / n - mean * mean).max(0.0) / n).sqrt(), samples }
}

/// An ellipse `c + x·u + y·v`, `x² + y² ≤ 1`, sampled uniformly by area.
struct DiskSampler {
    c: DVec3,
    u: DVec3,
    v: DVec3,
    normal: DVec3,
    /// Dual basis: `(p − c)·du = x`, `(p − c)·dv = y` for in-plane `p`.
    du: DVec3,
    dv: DVec3,
    area: f64,
}

impl DiskSampler {
    fn new(c: DVec3, u: DVec3, v: DVec3) -> Option<Self> {
        let n = u.cross(v);
        let len = n.length();
        if !(len > 0.0) {
            return None;
        }
        let normal = n / len;
        let du = v.cross(normal) / u.dot(v.cross(normal));
        let dv = normal.cross(u) / v.dot(normal.cross(u));
        Some(Self { c, u, v, normal, du, dv, area: PI * len })
    }
}

impl DirectionSampler for DiskSampler {
    fn sample(&self, u: DVec2, _: f64) -> Option<DVec3> {
        let d = concentric_disk(u);
        (self.c + d.x * self.u + d.y * self.v).try_normalize()
    }
    fn pdf(&self, w: DVec3) -> f64 {
        match self.distance(w) {
            Some(t) => t * t / (self.area * self.normal.dot(w).abs()),
            None => 0.0,
        }
    }
    fn distance(&self, w: DVec3) -> Option<f64> {
        let t = self.normal.dot(self.c) / self.normal.dot(w);
        if !(t > 0.0) || !t.is_finite() {
            return None;
        }
        let rel = t * w - self.c;
        let (x, y) = (rel.dot(self.du), rel.dot(self.dv));
        (x * x + y * y <= 1.0).then_some(t)
    }
}

/// A sphere seen from outside, sampled uniformly in the cone it subtends.
struct ConeSampler {
    axis: DVec3,
    t1: DVec3,
    t2: DVec3,
    cos_max: f64,
    /// `1 − cos σ`, from `sin²σ / (1 + cos σ)` (exact for tiny spheres).
    one_minus_cos: f64,
    /// The sphere (the rays' distances).
    c: DVec3,
    r: f64,
}

impl ConeSampler {
    fn new(c: DVec3, r: f64) -> Self {
        let d = c.length();
        let axis = c / d;
        let sin2 = (r / d).powi(2);
        let cos_max = ((d - r) * (d + r)).max(0.0).sqrt() / d;
        let (t1, t2) = orthonormal_basis_f64(axis);
        Self { axis, t1, t2, cos_max, one_minus_cos: sin2 / (1.0 + cos_max), c, r }
    }
}

/// A direction uniform in the cone of half-angle `σ` about the unit `axis` (`t1`, `t2` completing
/// an orthonormal basis) from two uniform numbers: `1 − cos θ = u.x·(1 − cos σ)`, `φ = 2π·u.y`.
/// Unit up to rounding. What the sphere's cone and a capsule's caps share. Twin:
/// `ltc_cone_direction` (shadow.wgsl).
fn cone_direction(axis: DVec3, t1: DVec3, t2: DVec3, one_minus_cos: f64, u: DVec2) -> DVec3 {
    let omc = u.x * one_minus_cos;
    let sin = (omc * (2.0 - omc)).max(0.0).sqrt();
    let phi = TAU * u.y;
    (1.0 - omc) * axis + sin * (phi.cos() * t1 + phi.sin() * t2)
}

impl DirectionSampler for ConeSampler {
    fn sample(&self, u: DVec2, _: f64) -> Option<DVec3> {
        Some(cone_direction(self.axis, self.t1, self.t2, self.one_minus_cos, u).normalize())
    }
    fn pdf(&self, w: DVec3) -> f64 {
        // |w × axis|² ≤ sin²σ on the near side: accurate where cos θ ≈ 1 cannot resolve σ.
        let inside = w.dot(self.axis) > 0.0 && w.cross(self.axis).length_squared() <= 1.0 - self.cos_max.powi(2);
        if inside { 1.0 / (TAU * self.one_minus_cos) } else { 0.0 }
    }
    fn distance(&self, w: DVec3) -> Option<f64> {
        if self.pdf(w) == 0.0 {
            return None;
        }
        // The near root of |t·w − c|² = r²; within the cone a grazing direction can round to a
        // negative discriminant: the tangent point's distance then.
        let b = w.dot(self.c);
        let disc = (b * b - (self.c.length_squared() - self.r * self.r)).max(0.0);
        let q = b + disc.sqrt();
        Some(if q > 0.0 { (self.c.length_squared() - self.r * self.r) / q } else { b })
    }
}

/// A capsule (cylinder of radius `r` around `a — b` and two half-spheres) or, with `caps =
/// false`, the cylinder's side alone (a line light: rays that enter through an open end count
/// nothing), sampled uniformly by area over the parts the origin can see, so that no sample is
/// spent on the far side:
///
/// * the side: from the origin, at distance `δ` from the axis, the points of each circle whose
///   normals lie within `α = acos(r/δ)` of the direction towards the origin (the same arc at
///   every height, since the normals are perpendicular to the axis): area `2α·r·len`, none if
///   `δ ≤ r`;
/// * each end's sphere: the cap it turns towards the origin, normals within `β = acos(r/|c|)` of
///   the direction from the centre `c` to the origin, area `2πr²(1 − cos β)`; the cap's half
///   inside the cylinder is not the capsule's surface, so a sample there is spent (the only
///   waste: at most the caps' share, about half of it seen from the side; a cap that lies wholly
///   in that half is not sampled).
///
/// A point drawn is uniform over these areas (total [`Self::area`]), so the solid-angle density
/// of a direction is `t² / (area · |n·w|)` at its first hit (a visible point, which lies in them).
struct CapsuleSampler {
    a: DVec3,
    b: DVec3,
    axis: DVec3,
    len: f64,
    r: f64,
    /// The side's arc: its middle normal (towards the origin), the normal a quarter turn on
    /// (`axis × m`) and its half-angle `α`.
    m: DVec3,
    m2: DVec3,
    alpha: f64,
    /// The visible side's area, `2α·r·len`.
    side: f64,
    /// The caps' `1 − cos β` (0 without caps), at `a` and at `b`.
    cap_omc: [f64; 2],
    /// Everything sampled: the side and the two visible caps, whole.
    area: f64,
    caps: bool,
}

impl CapsuleSampler {
    fn new(a: DVec3, b: DVec3, r: f64, caps: bool) -> Self {
        let len = (b - a).length();
        let axis = (b - a) / len;
        // From the axis's nearest point to the origin.
        let towards = -(a - a.dot(axis) * axis);
        let delta = towards.length();
        let (m, alpha) =
            if delta > r { (towards / delta, (r / delta).acos()) } else { (orthonormal_basis_f64(axis).0, 0.0) };
        let m2 = axis.cross(m);
        let side = 2.0 * alpha * r * len;
        // 1 − cos β = 1 − r/|c|, as (|c| − r)/|c| (the origin is outside both end spheres); none
        // where the facing cap lies wholly in the half inside the cylinder (its middle at least
        // 90° + β from the end's outward axis: cos γ ≤ −sin β), which the origin then cannot see.
        let omc = |c: DVec3, outward: DVec3| {
            let d = c.length();
            let (cos_b, cos_g) = (r / d, -c.dot(outward) / d);
            let hidden = cos_g <= -(1.0 - cos_b * cos_b).max(0.0).sqrt();
            if caps && !hidden { ((d - r) / d).max(0.0) } else { 0.0 }
        };
        let cap_omc = [omc(a, -axis), omc(b, axis)];
        let area = side + TAU * r * r * (cap_omc[0] + cap_omc[1]);
        Self { a, b, axis, len, r, m, m2, alpha, side, cap_omc, area, caps }
    }

    /// Whether the origin sees some of it.
    fn sees_any(&self) -> bool {
        self.area > 0.0
    }

    /// The first hit of the ray `t·w`, `t > 0`, with the surface: `(t, outward normal)`.
    fn hit(&self, w: DVec3) -> Option<(f64, DVec3)> {
        let mut best: Option<(f64, DVec3)> = None;
        let mut keep = |t: f64, n: DVec3| {
            if t > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, n));
            }
        };
        // Cylinder: |q − (q·â)â|² = r² with q = t·w − a.
        let wp = w - w.dot(self.axis) * self.axis;
        let ap = -self.a + self.a.dot(self.axis) * self.axis;
        let (qa, qb, qc) = (wp.length_squared(), 2.0 * wp.dot(ap), ap.length_squared() - self.r * self.r);
        if let Some((t0, _)) = quadratic(qa, qb, qc) {
            let h = (t0 * w - self.a).dot(self.axis);
            if (0.0..=self.len).contains(&h) {
                keep(t0, (t0 * wp + ap) / self.r);
            }
        }
        for (centre, sign) in [(self.a, -1.0), (self.b, 1.0)].into_iter().filter(|_| self.caps) {
            if let Some((t0, _)) = quadratic(1.0, -2.0 * w.dot(centre), centre.length_squared() - self.r * self.r) {
                let n = (t0 * w - centre) / self.r;
                if sign * n.dot(self.axis) >= 0.0 {
                    keep(t0, n);
                }
            }
        }
        best
    }
}

/// Roots `t0 ≤ t1` of `a t² + b t + c` (stable form), if real.
fn quadratic(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) || a == 0.0 {
        return None;
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (x, y) = (q / a, c / q);
    Some((x.min(y), x.max(y)))
}

impl DirectionSampler for CapsuleSampler {
    fn sample(&self, u: DVec2, pick: f64) -> Option<DVec3> {
        let caps = TAU * self.r * self.r;
        let (p, n) = if pick * self.area < self.side {
            let phi = self.alpha * (2.0 * u.y - 1.0);
            let n = phi.cos() * self.m + phi.sin() * self.m2;
            (self.a + u.x * self.len * self.axis + self.r * n, n)
        } else {
            // The visible cap of the end sphere picked by area, uniform in 1 − cos θ about the
            // direction from its centre to the origin.
            let (centre, omc, sign) = if pick * self.area < self.side + caps * self.cap_omc[0] {
                (self.a, self.cap_omc[0], -1.0)
            } else {
                (self.b, self.cap_omc[1], 1.0)
            };
            let to = -centre.normalize();
            let (t1, t2) = orthonormal_basis_f64(to);
            let n = cone_direction(to, t1, t2, omc, u);
            if sign * n.dot(self.axis) < 0.0 {
                return None; // the half inside the cylinder
            }
            (centre + self.r * n, n)
        };
        // Convex: a surface point is seen from the origin iff it faces it (here by
        // construction, up to rounding at the arcs' ends).
        if n.dot(-p) > 0.0 { p.try_normalize() } else { None }
    }
    fn pdf(&self, w: DVec3) -> f64 {
        match self.hit(w) {
            Some((t, n)) => t * t / (self.area * n.dot(w).abs()),
            None => 0.0,
        }
    }
    fn distance(&self, w: DVec3) -> Option<f64> {
        self.hit(w).map(|(t, _)| t)
    }
}

/// Monte Carlo estimate of `∫ f_r cos θi dωi` over the directions in which the origin sees the
/// shape (local frame, `z` = normal; unit radiance). `two_sided` is the disk's. `samples`
/// iterations of one sample per strategy (for a line: `samples` stratified samples).
#[must_use]
pub fn shape_integral(
    brdf: &dyn Brdf,
    wo: DVec3,
    shape: &LocalShapeF64,
    two_sided: bool,
    samples: usize,
    seed: u64,
) -> Estimate {
    let inside = match *shape {
        LocalShapeF64::Disk { .. } => false,
        LocalShapeF64::Sphere { center, radius } => center.length() <= radius,
        LocalShapeF64::Line { a, b, radius } | LocalShapeF64::Tube { a, b, radius } => {
            let d = b - a;
            let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
            (a + t * d).length() <= radius
        }
    };
    if inside {
        return directional_albedo(brdf, wo, samples, seed);
    }
    match shape_sampler(shape, two_sided) {
        Some(s) => integrate_mis(brdf, wo, s.as_ref(), samples, seed),
        None => Estimate { value: 0.0, std_error: 0.0, samples },
    }
}

/// [`shape_integral`] behind occluders: `visible(origin, direction, t_max)` answers a shadow ray
/// in world space from the shading point towards the emitter's first surface point along each
/// sample's direction, `t_max` its distance shortened by [`crate::shadow::SHADOW_RAY_SHRINK`]
/// (as for [`super::shadowed_polygon_integral`]). The ground truth of
/// [`crate::shadow::shape_shadow_sums`]. A point inside a sphere or tube, or within a line's
/// radius, gets the unshadowed directional albedo (it sees emitter everywhere; nothing to aim
/// at).
pub fn shadowed_shape_integral(
    brdf: &dyn Brdf,
    point: &crate::ShadingPoint,
    light: &crate::shapes::ShapeLight,
    samples: usize,
    seed: u64,
    mut visible: impl FnMut(glam::Vec3, glam::Vec3, f32) -> bool,
) -> Estimate {
    let (to_local, cos_theta) = crate::shade::shading_frame(point.normal, point.view);
    let local = crate::shapes::LocalShape::new(&light.shape, point.position, to_local).to_f64();
    let wo = crate::brdf::view_dir(f64::from(cos_theta));
    let Some(sampler) = shape_sampler(&local, light.two_sided) else {
        return shape_integral(brdf, wo, &local, light.two_sided, samples, seed);
    };
    let to_world = to_local.transpose().as_dmat3();
    let shrink = 1.0 - f64::from(crate::shadow::SHADOW_RAY_SHRINK);
    let mut vis = |w: DVec3, t: f64| visible(point.position, (to_world * w).normalize().as_vec3(), (t * shrink) as f32);
    integrate_mis_visible(brdf, wo, sampler.as_ref(), samples, seed, &mut vis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::{Ggx, Lambert, view_dir};

    /// Both strategies alone and combined agree (each sampler's pdf matches its sampling).
    #[test]
    fn samplers_agree_with_brdf_sampling() {
        let b = Ggx::new(0.4);
        let wo = view_dir(0.7);
        let disk =
            DiskSampler::new(DVec3::new(0.2, 0.1, 1.0), DVec3::new(0.5, 0.0, 0.1), DVec3::new(0.1, 0.3, 0.0)).unwrap();
        let cone = ConeSampler::new(DVec3::new(0.3, -0.2, 1.0), 0.4);
        let caps = CapsuleSampler::new(DVec3::new(-0.5, 0.2, 0.8), DVec3::new(0.6, -0.1, 1.1), 0.2, true);
        let side = CapsuleSampler::new(DVec3::new(-0.5, 0.2, 0.8), DVec3::new(0.6, -0.1, 1.1), 0.05, false);
        for (i, s) in [&disk as &dyn DirectionSampler, &cone, &caps, &side].into_iter().enumerate() {
            let n = 200_000;
            let mis = integrate_mis(&b, wo, s, n, 10 + i as u64);
            // Light sampling alone: mean of f/p_l.
            let mut r = Pcg32::new(20 + i as u64, 1);
            let (mut sum, mut sum2) = (0.0, 0.0);
            for _ in 0..n {
                let u = DVec2::new(r.next_f64(), r.next_f64());
                let pick = r.next_f64();
                let c = match s.sample(u, pick) {
                    Some(w) if w.z > 0.0 && s.pdf(w) > 0.0 => b.eval_cos(wo, w) / s.pdf(w),
                    _ => 0.0,
                };
                sum += c;
                sum2 += c * c;
            }
            let m = sum / n as f64;
            let se = ((sum2 / n as f64 - m * m) / n as f64).sqrt();
            let sd = (se * se + mis.std_error.powi(2)).sqrt();
            // Two estimators of one number: 5 standard deviations of their difference.
            assert!((m - mis.value).abs() < 5.0 * sd, "sampler {i}: {m} ± {se} vs {mis:?}");
        }
    }

    /// The capsule sampler spends no sample on the far side: a line's every sample lands on a
    /// point the origin sees, a tube's all but those on a facing cap's part inside the cylinder
    /// (at most the caps' share of the sampled area; measured 28% of the samples for the tube
    /// seen from its side here, 39% caps' share). Sampling the whole surface, as it once did,
    /// spent about half of them (the far side of the cylinder and of each end).
    #[test]
    fn capsule_samples_land_where_the_origin_sees() {
        let (a, b) = (DVec3::new(-0.5, 0.2, 0.8), DVec3::new(0.6, -0.1, 1.1));
        for (caps, r, origin_shift) in
            [(false, 0.05, DVec3::ZERO), (true, 0.2, DVec3::ZERO), (true, 0.2, DVec3::new(-2.0, 0.6, 0.2))]
        {
            // The capsule seen from the origin moved by −origin_shift (the last: nearly end-on).
            let s = CapsuleSampler::new(a + origin_shift, b + origin_shift, r, caps);
            let mut rng = Pcg32::new(3, 1);
            let n = 20_000;
            let mut missed = 0;
            for _ in 0..n {
                let u = DVec2::new(rng.next_f64(), rng.next_f64());
                match s.sample(u, rng.next_f64()) {
                    // Every direction drawn hits the capsule first on the point drawn: its pdf.
                    Some(w) => assert!(s.pdf(w) > 0.0, "{w}"),
                    None => missed += 1,
                }
            }
            let caps_share = (s.area - s.side) / s.area;
            let missed = f64::from(missed) / f64::from(n);
            eprintln!("caps {caps}, shift {origin_shift}: {missed} of the samples missed, caps' share {caps_share}");
            // Only cap samples can miss (on a cap's part inside the cylinder): at most the caps'
            // share, with 4σ of room.
            let bound = caps_share + 4.0 * (0.25 / f64::from(n)).sqrt();
            assert!(missed <= bound, "caps {caps}: {missed} of the samples missed (caps' share {caps_share})");
            if !caps {
                assert_eq!(missed, 0.0, "a line's side arc is all visible");
            }
        }
    }

    #[test]
    fn lambert_sphere_above_the_horizon_is_sin2_cos() {
        let (c, r) = (DVec3::new(0.6, 0.2, 1.5), 0.5);
        let sin2 = r * r / c.length_squared();
        let exact = sin2 * c.z / c.length();
        let e =
            shape_integral(&Lambert, view_dir(0.8), &LocalShapeF64::Sphere { center: c, radius: r }, false, 100_000, 3);
        assert!((e.value - exact).abs() < 5.0 * e.std_error + 1e-12, "{e:?} vs {exact}");
    }
}
