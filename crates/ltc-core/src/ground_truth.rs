//! An independent Monte Carlo ground truth of `∫_P f_r(ωi, ωo) cos θi dωi` over a polygon, and the
//! exact Lambert form factor.
//!
//! Nothing here uses LTCs or the tables: it is what they are measured against. The estimator
//! combines BRDF sampling with sampling of the polygon by the balance heuristic (Veach 1997, §9.2);
//! the polygon is triangulated (ear clipping) and sampled uniformly in solid angle, one spherical
//! triangle at a time (Arvo 1995, in pbrt-v4's formulation). For polygons subtending less than
//! [`MIN_SPHERICAL_SOLID_ANGLE`] (where spherical sampling loses precision) the polygon is sampled
//! uniformly by area instead, as pbrt-v4 does. All in f64, seeded. With shadow rays
//! ([`integrate_polygon_visible`], [`shadowed_polygon_integral`]) it is the ground truth of the
//! ratio estimator of [`crate::shadow`].

pub mod shapes;

use crate::brdf::Brdf;
use crate::edge::form_factor_vector_f64;
use crate::numerics::{angle_between_f64, safe_sqrt_f64};
use crate::polygon::clip_to_horizon_f64;
use crate::rng::Pcg32;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// Below this solid angle (sr) a polygon is sampled by area, not by solid angle (pbrt-v4's
/// `MinSphericalSampleArea`).
pub const MIN_SPHERICAL_SOLID_ANGLE: f64 = 3e-4;

/// A Monte Carlo estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The mean.
    pub value: f64,
    /// Its standard error (sample standard deviation / √n).
    pub std_error: f64,
    /// Number of samples (per strategy).
    pub samples: usize,
}

/// Which sampling strategies the estimator uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// BRDF importance sampling only.
    Brdf,
    /// Polygon (light) sampling only.
    Light,
    /// Both, combined by the balance heuristic (one sample of each per iteration).
    Mis,
}

/// Exact Lambert form factor `∫_P max(cos θ, 0)/π dω` of a polygon (relative to the point, in the
/// local frame, either winding): f64 horizon clipping and exact edge integrals.
#[must_use]
pub fn lambert_form_factor(vertices: &[DVec3]) -> f64 {
    form_factor_vector_f64(&clip_to_horizon_f64(vertices)).z.abs()
}

/// The unit normal (of the vertices' winding, from the area vector about their centroid) and
/// the plane offset `normal · centroid` of a polygon of at least 3 vertices; `None` if degenerate.
fn polygon_plane(vertices: &[DVec3]) -> Option<(DVec3, f64)> {
    let n = vertices.len();
    if n < 3 {
        return None;
    }
    let c = vertices.iter().copied().sum::<DVec3>() / n as f64;
    let mut area_vec = DVec3::ZERO;
    for i in 0..n {
        area_vec += (vertices[i] - c).cross(vertices[(i + 1) % n] - c);
    }
    let normal = area_vec.normalize_or_zero();
    (normal != DVec3::ZERO).then(|| (normal, normal.dot(c)))
}

/// A polygon prepared for sampling from the origin.
#[derive(Clone, Debug)]
pub struct PolygonSampler {
    /// Triangles (vertices relative to the origin).
    tris: Vec<[DVec3; 3]>,
    /// Per triangle: solid angle (spherical mode) or area (area mode).
    weights: Vec<f64>,
    total: f64,
    normal: DVec3,
    plane_d: f64,
    spherical: bool,
}

impl PolygonSampler {
    /// Prepares a planar simple polygon (vertices relative to the shading point). Returns `None`
    /// for a polygon that subtends no solid angle (the point lies on its plane) or is degenerate.
    #[must_use]
    pub fn new(vertices: &[DVec3]) -> Option<Self> {
        let (normal, plane_d) = polygon_plane(vertices)?;
        Self::build(triangulate(vertices, normal), normal, plane_d)
    }

    /// [`PolygonSampler::new`] with the triangles given (vertex indices, e.g.
    /// [`polygon_triangles`] of the polygon in another frame: the same split wherever the polygon
    /// is seen from, as a GPU twin that uploads it once samples). `None` as for `new`, or for an
    /// index out of range.
    #[must_use]
    pub fn with_triangles(vertices: &[DVec3], triangles: &[[usize; 3]]) -> Option<Self> {
        let n = vertices.len();
        if triangles.is_empty() || triangles.iter().flatten().any(|&i| i >= n) {
            return None;
        }
        let (normal, plane_d) = polygon_plane(vertices)?;
        let tris = triangles.iter().map(|&[a, b, c]| [vertices[a], vertices[b], vertices[c]]).collect();
        Self::build(tris, normal, plane_d)
    }

    fn build(tris: Vec<[DVec3; 3]>, normal: DVec3, plane_d: f64) -> Option<Self> {
        let mut solid: Vec<f64> = tris.iter().map(triangle_solid_angle).collect();
        let total_solid: f64 = solid.iter().sum();
        if !(total_solid > 0.0) || plane_d == 0.0 {
            return None;
        }
        let spherical = total_solid >= MIN_SPHERICAL_SOLID_ANGLE;
        if !spherical {
            solid = tris.iter().map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()).collect();
        }
        let total = solid.iter().sum();
        Some(Self { tris, weights: solid, total, normal, plane_d, spherical })
    }

    /// Total solid angle of the polygon (sr).
    #[must_use]
    pub fn solid_angle(&self) -> f64 {
        self.tris.iter().map(triangle_solid_angle).sum()
    }

    /// Whether the direction `w` (unit) hits the polygon.
    #[must_use]
    pub fn contains(&self, w: DVec3) -> bool {
        self.tris.iter().any(|t| inside_triangle(t, w))
    }

    /// Solid-angle density of [`PolygonSampler::sample`] at `w` (0 if `w` misses).
    #[must_use]
    pub fn pdf(&self, w: DVec3) -> f64 {
        if !self.contains(w) {
            return 0.0;
        }
        if self.spherical {
            1.0 / self.total
        } else {
            let cos_l = self.normal.dot(w);
            let t = self.plane_d / cos_l;
            t * t / (self.total * cos_l.abs())
        }
    }

    /// A direction towards the polygon.
    #[must_use]
    pub fn sample(&self, u: DVec2, pick: f64) -> DVec3 {
        let mut target = pick * self.total;
        let mut idx = self.tris.len() - 1;
        for (i, w) in self.weights.iter().enumerate() {
            if target < *w {
                idx = i;
                break;
            }
            target -= w;
        }
        let [a, b, c] = self.tris[idx];
        if self.spherical {
            sample_spherical_triangle(a.normalize(), b.normalize(), c.normalize(), u)
        } else {
            let su = u.x.sqrt();
            let p = (1.0 - su) * a + su * (1.0 - u.y) * b + su * u.y * c;
            p.normalize()
        }
    }

    /// Whether the polygon is sampled by solid angle (else by area).
    #[must_use]
    pub fn is_spherical(&self) -> bool {
        self.spherical
    }

    /// The plane's unit normal (Newell, from the winding) and the point's signed distance term:
    /// the plane is `normal · x = plane_d`.
    #[must_use]
    pub fn plane(&self) -> (DVec3, f64) {
        (self.normal, self.plane_d)
    }
}

impl shapes::DirectionSampler for PolygonSampler {
    fn sample(&self, u: DVec2, pick: f64) -> Option<DVec3> {
        Some(PolygonSampler::sample(self, u, pick))
    }
    fn pdf(&self, w: DVec3) -> f64 {
        PolygonSampler::pdf(self, w)
    }
    fn distance(&self, w: DVec3) -> Option<f64> {
        let dist = self.plane_d / self.normal.dot(w);
        (dist > 0.0 && dist.is_finite() && self.contains(w)).then_some(dist)
    }
}

/// Solid angle of the planar triangle `t` seen from the origin (Van Oosterom & Strackee 1983),
/// accurate for tiny triangles.
#[must_use]
pub fn triangle_solid_angle(t: &[DVec3; 3]) -> f64 {
    let [a, b, c] = t.map(DVec3::normalize);
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

fn inside_triangle(t: &[DVec3; 3], w: DVec3) -> bool {
    let [a, b, c] = *t;
    let s = a.dot(b.cross(c));
    if s == 0.0 {
        return false;
    }
    let s1 = w.dot(a.cross(b)) * s;
    let s2 = w.dot(b.cross(c)) * s;
    let s3 = w.dot(c.cross(a)) * s;
    // w = αa + βb + γc has α = w·(b×c)/s etc.: the three signs are the barycentric signs, so
    // they alone select the cone spanned by a, b, c (not its mirror image).
    s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0
}

/// Uniform sample of the spherical triangle with unit vertices `a, b, c` (Arvo 1995, as in
/// pbrt-v4 `SampleSphericalTriangle`).
#[must_use]
pub fn sample_spherical_triangle(a: DVec3, b: DVec3, c: DVec3, u: DVec2) -> DVec3 {
    let n_ab = a.cross(b).normalize_or_zero();
    let n_bc = b.cross(c).normalize_or_zero();
    let n_ca = c.cross(a).normalize_or_zero();
    if n_ab == DVec3::ZERO || n_bc == DVec3::ZERO || n_ca == DVec3::ZERO {
        return a;
    }
    let alpha = angle_between_f64(n_ab, -n_ca);
    let beta = angle_between_f64(n_bc, -n_ab);
    let gamma = angle_between_f64(n_ca, -n_bc);
    let a_pi = alpha + beta + gamma;
    let ap_pi = PI + u.x * (a_pi - PI);
    let (sin_alpha, cos_alpha) = alpha.sin_cos();
    let (sin_ap, cos_ap) = ap_pi.sin_cos();
    let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
    let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
    let k1 = cos_phi + cos_alpha;
    let k2 = sin_phi - sin_alpha * a.dot(b);
    let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha) / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha))
        .clamp(-1.0, 1.0);
    let sin_bp = safe_sqrt_f64(1.0 - cos_bp * cos_bp);
    let cp = cos_bp * a + sin_bp * (c - c.dot(a) * a).normalize_or_zero();
    let cos_theta = 1.0 - u.y * (1.0 - cp.dot(b));
    let sin_theta = safe_sqrt_f64(1.0 - cos_theta * cos_theta);
    (cos_theta * b + sin_theta * (cp - cp.dot(b) * b).normalize_or_zero()).normalize()
}

/// Ear-clipping triangulation of a planar simple polygon with unit normal `normal`.
fn triangulate_indices(v: &[DVec3], normal: DVec3) -> Vec<[usize; 3]> {
    let (tx, ty) = crate::numerics::orthonormal_basis_f64(normal);
    let p: Vec<DVec2> = v.iter().map(|x| DVec2::new(x.dot(tx), x.dot(ty))).collect();
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut idx: Vec<usize> = (0..v.len()).collect();
    let mut out = Vec::with_capacity(v.len());
    // (tx, ty, normal) is right-handed, so the CCW-about-normal winding has positive 2D area.
    while idx.len() > 3 {
        let m = idx.len();
        let mut cut = None;
        for k in 0..m {
            let (i0, i1, i2) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let c = cross(p[i0], p[i1], p[i2]);
            if c < 0.0 {
                continue; // reflex vertex
            }
            let ear = idx.iter().all(|&j| {
                if j == i0 || j == i1 || j == i2 {
                    return true;
                }
                let q = p[j];
                // A vertex on the ear's boundary blocks it too (a reflex vertex on the diagonal
                // would otherwise leave a pinched remainder that overlaps); copies of the ear's
                // own corners do not.
                if q == p[i0] || q == p[i1] || q == p[i2] {
                    return true;
                }
                !(cross(p[i0], p[i1], q) >= 0.0 && cross(p[i1], p[i2], q) >= 0.0 && cross(p[i2], p[i0], q) >= 0.0)
            });
            if ear {
                cut = Some(k);
                break;
            }
        }
        // A simple polygon always has an ear; fall back to a fan for rounding-level failures.
        let k = cut.unwrap_or(1);
        let (i0, i1, i2) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
        if cross(p[i0], p[i1], p[i2]).abs() > 0.0 {
            out.push([i0, i1, i2]);
        }
        idx.remove(k);
    }
    if cross(p[idx[0]], p[idx[1]], p[idx[2]]).abs() > 0.0 {
        out.push([idx[0], idx[1], idx[2]]);
    }
    out
}

/// [`triangulate_indices`]'s triangles as vertices.
fn triangulate(v: &[DVec3], normal: DVec3) -> Vec<[DVec3; 3]> {
    triangulate_indices(v, normal).into_iter().map(|[a, b, c]| [v[a], v[b], v[c]]).collect()
}

/// The triangles [`PolygonSampler`] splits a planar simple polygon into (ear clipping, in the
/// order it cuts them, as vertex indices), from the polygon's vertices in any frame: a renderer
/// uploads them once per light so that its GPU sampler draws from the triangles the CPU's
/// draws from (`shadow.wgsl`). Empty for a degenerate polygon. (The sampler triangulates the
/// polygon as seen from each point, in its local frame: the same triangles up to rounding where
/// an ear test is a near tie.)
#[must_use]
pub fn polygon_triangles(vertices: &[glam::Vec3]) -> Vec<[usize; 3]> {
    let v: Vec<DVec3> = vertices.iter().map(|x| x.as_dvec3()).collect();
    polygon_plane(&v).map_or_else(Vec::new, |(normal, _)| triangulate_indices(&v, normal))
}

/// Monte Carlo estimate of `∫_P L(x) f_r(ωi, wo) cos θi dωi` over a polygon (vertices relative to
/// the shading point, local frame with `z` = normal; either winding), where `radiance(x)` gives the
/// emitted radiance at the point `x` of the polygon hit in direction `ωi` (constant 1 for the
/// plain integral). `samples` iterations, one sample per strategy used.
#[must_use]
pub fn integrate_polygon(
    brdf: &dyn Brdf,
    wo: DVec3,
    vertices: &[DVec3],
    samples: usize,
    seed: u64,
    strategy: Strategy,
    radiance: &dyn Fn(DVec3) -> f64,
) -> Estimate {
    integrate_polygon_visible(brdf, wo, vertices, samples, seed, strategy, radiance, &mut |_, _| true)
}

/// [`integrate_polygon`] with shadow rays: `visible(ωi, t)` says whether the polygon point at
/// distance `t` in the direction `ωi` (local frame, unit) is seen from the shading point. Asked
/// only for samples that contribute; the random numbers drawn are those of
/// [`integrate_polygon`], which this is with `visible` always true (bit for bit).
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn integrate_polygon_visible(
    brdf: &dyn Brdf,
    wo: DVec3,
    vertices: &[DVec3],
    samples: usize,
    seed: u64,
    strategy: Strategy,
    radiance: &dyn Fn(DVec3) -> f64,
    visible: &mut dyn FnMut(DVec3, f64) -> bool,
) -> Estimate {
    let Some(poly) = PolygonSampler::new(vertices) else {
        return Estimate { value: 0.0, std_error: 0.0, samples };
    };
    let (normal, d) = poly.plane();
    let hit_point = |w: DVec3| w * (d / normal.dot(w));
    let mut rng = Pcg32::new(seed, 0x5eed);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let mut c = 0.0;
        if strategy != Strategy::Light {
            let wi = brdf.sample(wo, DVec2::new(rng.next_f64(), rng.next_f64()));
            let pb = brdf.pdf(wo, wi);
            if pb > 0.0 && wi.z > 0.0 && poly.contains(wi) {
                let x = hit_point(wi);
                let f = brdf.eval_cos(wo, wi) * radiance(x);
                if f != 0.0 && visible(wi, x.length()) {
                    c += match strategy {
                        Strategy::Brdf => f / pb,
                        _ => f / (pb + poly.pdf(wi)),
                    };
                }
            }
        }
        if strategy != Strategy::Brdf {
            let wi = poly.sample(DVec2::new(rng.next_f64(), rng.next_f64()), rng.next_f64());
            let pl = poly.pdf(wi);
            if pl > 0.0 && wi.z > 0.0 {
                let x = hit_point(wi);
                let f = brdf.eval_cos(wo, wi) * radiance(x);
                if f != 0.0 && visible(wi, x.length()) {
                    c += match strategy {
                        Strategy::Light => f / pl,
                        _ => f / (brdf.pdf(wo, wi) + pl),
                    };
                }
            }
        }
        sum += c;
        sum2 += c * c;
    }
    let n = samples.max(1) as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean).max(0.0);
    Estimate { value: mean, std_error: (var / n).sqrt(), samples }
}

/// The shadowed ground truth of one polygon light at one world-space point:
/// `∫_P V(ωi) f_r(ωi, ωo) cos θi dωi` by [`integrate_polygon_visible`] (MIS, unit radiance), with
/// the same visibility closure as [`crate::shadow::shadow_ratio`]: `visible(origin, direction,
/// t_max)` in world space, `t_max` the distance to the light shortened by
/// [`crate::shadow::SHADOW_RAY_SHRINK`]. 0 behind a one-sided light or on its plane (the facing
/// rule of [`crate::shade()`]); the view cosine is clamped as the shading frame clamps it.
#[must_use]
pub fn shadowed_polygon_integral(
    brdf: &dyn Brdf,
    point: &crate::ShadingPoint,
    light: &crate::PolygonLight,
    samples: usize,
    seed: u64,
    mut visible: impl FnMut(glam::Vec3, glam::Vec3, f32) -> bool,
) -> Estimate {
    let (to_local, cos_theta) = crate::shade::shading_frame(point.normal, point.view);
    let local = crate::shade::LocalPolygon::new(&light.polygon, point.position, to_local);
    if local.facing == 0.0 || (!light.two_sided && local.facing < 0.0) {
        return Estimate { value: 0.0, std_error: 0.0, samples };
    }
    let v: Vec<DVec3> = local.vertices().iter().map(|x| x.as_dvec3()).collect();
    let wo = crate::brdf::view_dir(f64::from(cos_theta));
    let to_world = to_local.transpose().as_dmat3();
    let shrink = 1.0 - f64::from(crate::shadow::SHADOW_RAY_SHRINK);
    let mut vis = |w: DVec3, t: f64| visible(point.position, (to_world * w).normalize().as_vec3(), (t * shrink) as f32);
    integrate_polygon_visible(brdf, wo, &v, samples, seed, Strategy::Mis, &|_| 1.0, &mut vis)
}

/// [`integrate_polygon`] with constant unit radiance and MIS: the ground truth of the LTC shading.
#[must_use]
pub fn polygon_integral(brdf: &dyn Brdf, wo: DVec3, vertices: &[DVec3], samples: usize, seed: u64) -> Estimate {
    integrate_polygon(brdf, wo, vertices, samples, seed, Strategy::Mis, &|_| 1.0)
}

/// Directional albedo `∫_H f_r cos θi dωi` by BRDF importance sampling.
#[must_use]
pub fn directional_albedo(brdf: &dyn Brdf, wo: DVec3, samples: usize, seed: u64) -> Estimate {
    let mut rng = Pcg32::new(seed, 0xa1bed0);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let wi = brdf.sample(wo, DVec2::new(rng.next_f64(), rng.next_f64()));
        let p = brdf.pdf(wo, wi);
        let c = if p > 0.0 { brdf.eval_cos(wo, wi) / p } else { 0.0 };
        sum += c;
        sum2 += c * c;
    }
    let n = samples.max(1) as f64;
    let mean = sum / n;
    Estimate { value: mean, std_error: ((sum2 / n - mean * mean).max(0.0) / n).sqrt(), samples }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::{Ggx, Lambert, view_dir};

    fn quad(x0: f64, x1: f64, y0: f64, y1: f64, z: f64) -> Vec<DVec3> {
        // Front faces the origin (CCW seen from below).
        vec![DVec3::new(x0, y0, z), DVec3::new(x0, y1, z), DVec3::new(x1, y1, z), DVec3::new(x1, y0, z)]
    }

    #[test]
    fn spherical_sampling_stays_inside_and_is_uniform() {
        let t = [DVec3::new(0.1, 0.0, 1.0), DVec3::new(1.0, 0.2, 0.8), DVec3::new(0.3, 1.0, 0.5)];
        let s = PolygonSampler::new(&t).unwrap();
        assert!(s.is_spherical());
        let mut r = Pcg32::new(9, 9);
        // Uniformity: the fraction of samples in a sub-triangle equals its share of solid angle.
        let m = [t[0], (t[0] + t[1]) * 0.5, (t[0] + t[2]) * 0.5];
        let share = triangle_solid_angle(&m) / s.solid_angle();
        let n = 200_000;
        let mut hits = 0;
        for _ in 0..n {
            let w = s.sample(DVec2::new(r.next_f64(), r.next_f64()), r.next_f64());
            assert!(s.contains(w), "{w}");
            if inside_triangle(&m, w) {
                hits += 1;
            }
        }
        let frac = hits as f64 / n as f64;
        let se = (share * (1.0 - share) / n as f64).sqrt();
        assert!((frac - share).abs() < 5.0 * se, "{frac} vs {share}");
    }

    #[test]
    fn lambert_mc_equals_closed_form() {
        for (i, poly) in [quad(-0.5, 0.7, -0.3, 0.9, 1.0), quad(-2.0, 2.0, 0.1, 0.5, 0.3)].iter().enumerate() {
            let exact = lambert_form_factor(poly);
            let e = polygon_integral(&Lambert, view_dir(0.6), poly, 100_000, i as u64);
            assert!((e.value - exact).abs() < 5.0 * e.std_error + 1e-12, "{e:?} vs {exact}");
        }
    }

    #[test]
    fn strategies_agree_within_their_errors() {
        let poly = quad(-0.6, 0.4, -0.5, 0.5, 1.0);
        for (alpha, c) in [(0.3, 0.8), (0.1, 0.3), (0.8, 0.95)] {
            let b = Ggx::new(alpha);
            let wo = view_dir(c);
            let eb = integrate_polygon(&b, wo, &poly, 200_000, 1, Strategy::Brdf, &|_| 1.0);
            let el = integrate_polygon(&b, wo, &poly, 200_000, 2, Strategy::Light, &|_| 1.0);
            let em = integrate_polygon(&b, wo, &poly, 200_000, 3, Strategy::Mis, &|_| 1.0);
            for (x, y) in [(eb, el), (eb, em), (el, em)] {
                let sd = (x.std_error.powi(2) + y.std_error.powi(2)).sqrt();
                assert!((x.value - y.value).abs() < 5.0 * sd, "α={alpha}: {x:?} vs {y:?}");
            }
            assert!(em.std_error <= eb.std_error.max(el.std_error) * 1.05);
        }
    }

    #[test]
    fn hemisphere_light_gives_directional_albedo() {
        // A quad at z = 1 spanning ±1e4 covers the hemisphere but a 1e-4 rad band at the horizon.
        let poly = quad(-1e4, 1e4, -1e4, 1e4, 1.0);
        for (alpha, c) in [(0.2, 0.9), (0.6, 0.4)] {
            let b = Ggx::new(alpha);
            let wo = view_dir(c);
            let a = directional_albedo(&b, wo, 200_000, 7);
            let e = polygon_integral(&b, wo, &poly, 200_000, 8);
            let sd = (a.std_error.powi(2) + e.std_error.powi(2)).sqrt();
            // The missing band holds < 1e-4 of the lobe for these view angles.
            assert!((a.value - e.value).abs() < 5.0 * sd + 1e-4, "{a:?} vs {e:?}");
        }
    }

    #[test]
    fn visibility_hook_is_neutral_when_visible_and_zero_when_blocked() {
        let poly = quad(-0.6, 0.4, -0.5, 0.5, 1.0);
        let (b, wo) = (Ggx::new(0.3), view_dir(0.7));
        for strategy in [Strategy::Brdf, Strategy::Light, Strategy::Mis] {
            let plain = integrate_polygon(&b, wo, &poly, 2000, 5, strategy, &|_| 1.0);
            let mut asked = 0;
            let seen = integrate_polygon_visible(&b, wo, &poly, 2000, 5, strategy, &|_| 1.0, &mut |w, t| {
                // The distance is to the polygon's plane z = 1 along w.
                assert!((t * w.z - 1.0).abs() < 1e-9, "{w} {t}");
                asked += 1;
                true
            });
            assert_eq!(plain, seen);
            assert!(asked > 200, "{asked}");
            let hidden = integrate_polygon_visible(&b, wo, &poly, 2000, 5, strategy, &|_| 1.0, &mut |_, _| false);
            assert!(plain.value > 0.05 && hidden.value == 0.0, "{plain:?} {hidden:?}");
        }
    }

    #[test]
    fn tiny_light_uses_area_sampling() {
        let poly = quad(-1e-5, 1e-5, -1e-5, 1e-5, 1.0);
        let s = PolygonSampler::new(&poly).unwrap();
        assert!(!s.is_spherical());
        let exact = lambert_form_factor(&poly);
        let e = polygon_integral(&Lambert, view_dir(1.0), &poly, 10_000, 1);
        assert!((e.value - exact).abs() < 1e-6 * exact, "{e:?} vs {exact}");
    }

    #[test]
    fn concave_polygon_triangulates() {
        // An L shape (area 3) in the plane z = 1.
        let l = vec![
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 2.0, 1.0),
            DVec3::new(1.0, 2.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(2.0, 1.0, 1.0),
            DVec3::new(2.0, 0.0, 1.0),
        ];
        let exact = lambert_form_factor(&l);
        let e = polygon_integral(&Lambert, view_dir(1.0), &l, 100_000, 4);
        assert!((e.value - exact).abs() < 5.0 * e.std_error, "{e:?} vs {exact}");
        let s = PolygonSampler::new(&l).unwrap();
        assert_eq!(s.tris.len(), 4);
    }
}
