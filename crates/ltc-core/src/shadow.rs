//! Area-light shadows by the ratio estimator (Heitz, Hill & McGuire, *Combining Analytic Direct
//! Illumination and Stochastic Shadows*, I3D 2018): the unshadowed LTC result of [`shade()`],
//! multiplied per lobe by a Monte Carlo estimate of the visible fraction of that lobe's light,
//!
//! `L_shadowed ≈ L_LTC · (Σ V(ωi)·g(ωi)/p(ωi)) / (Σ g(ωi)/p(ωi))`   (Heitz et al. 2018, eq. 3),
//!
//! where numerator and denominator share their samples ωi, `g` is the lobe's LTC density
//! restricted to the light above the surface's horizon, and `V ∈ {0, 1}` is the caller's
//! visibility (a shadow ray). Shared samples make the noise vanish where nothing is occluded:
//! there every term of the numerator equals its term of the denominator.
//!
//! ## Samples
//! `samples` directions, dealt round-robin to three strategies: the light itself
//! ([`PolygonSampler`]: uniform in solid angle, by area for tiny lights; first, so that a lone
//! sample always reaches the light), the specular LTC ([`Ltc::sample`]) and the diffuse LTC
//! (the cosine for Lambert) — to the first two only for a material without a diffuse lobe (a
//! metal: its samples all go where its reflection looks). They are combined by
//! the balance heuristic in its multi-sample form (Veach 1997, §9.2.2): each sample is weighted
//! by `1 / Σ_j n_j p_j(ω)`, the same weights for both lobes, so the sampler that suits a lobe
//! (the light for a rough surface under a small light, the specular LTC for a mirror) carries
//! it. Sample `i` draws its three uniform numbers from the counter-based hash
//! [`pcg4d`]`(seed low, seed high, i, stream)` whatever its strategy, so a sample's numbers depend
//! only on the seed and its index, and a WGSL shader (32-bit integers only) draws the same ones.
//! [`pixel_seed`] is the seed the renderers (the CPU fallback and the GPU pass) give each pixel
//! and light.
//!
//! ## Exact where nothing or everything is occluded
//! If no shadow ray is blocked the result *is* [`shade()`]'s, bit for bit (the ratio is not
//! computed); if every ray is blocked it is 0. A lobe whose samples all missed it (the
//! denominator is 0: no information) keeps its unshadowed value.
//!
//! ## Where it is biased, and how
//! * **Ratio of estimates.** `E[X/Y] ≠ E[X]/E[Y]`: in penumbrae the ratio is biased by
//!   `O(1/N)` for `N` samples (delta method: `(R·Var y − Cov(x, y)) / (N·E[y]²)` with `x = V·y`
//!   the per-sample terms). It is consistent: the bias and the noise go to 0 as `N` grows; both
//!   are 0 where the light is wholly visible or wholly hidden. The denoiser of the paper (applied
//!   to numerator and denominator separately) trades this for spatial bias.
//! * **LTC-weighted visibility.** The limit is `L_LTC · ∫V·D/∫D` with `D` the LTC, not the
//!   BRDF-weighted `∫V·f cos`: the shadowed result is exact for a lobe whose LTC is its BRDF (the
//!   Lambert diffuse, where the identity LTC is the cosine), and for the fitted GGX and Disney
//!   lobes it errs where the LTC and the BRDF weight the occluded part of the light differently
//!   (on top of the LTC's unshadowed fit error).
//! * A lobe whose denominator is 0 keeps its unshadowed value (the estimator returns 1 where it
//!   has no information); the probability of this falls exponentially with `N`.
//!
//! Shape lights ([`crate::shapes`]: disks, spheres, lines, tubes) take the same estimator with
//! the shape's own sampler for the light's share: [`shape_shadow_sums`], [`shade_shape_shadowed`].

use crate::error::LtcError;
use crate::ground_truth::shapes::{DirectionSampler, shape_sampler};
use crate::ground_truth::{PolygonSampler, polygon_triangles};
use crate::ltc::Ltc;
use crate::rng::{pcg4d, unit_f32};
use crate::shade::{
    LocalPolygon, Material, PolygonLight, ShadeOptions, Shaded, ShadingPoint, Tables, shade, shading_frame,
    specular_ltc, validate_inputs,
};
use crate::shapes::{LocalShape, ShapeLight};
use glam::{DVec3, Vec2, Vec3};

/// A shadow ray towards a light point at distance `d` is tested up to `d·(1 − SHADOW_RAY_SHRINK)`:
/// geometry that coincides with the light (its emissive mesh) must not shadow it. 1e-4 relative
/// is ~800 f32 ulps, far above the rounding of the hit distance.
pub const SHADOW_RAY_SHRINK: f32 = 1e-4;

/// The fourth word of the ratio estimator's [`pcg4d`] input (the seed and the sample index are the
/// others). Twin: `LTC_SHADOW_STREAM` in `shadow.wgsl`.
pub const SHADOW_STREAM: u32 = 0x5ad0_1a71;

/// The seed of pixel `pixel` (`y·width + x`) and light `light` for a frame seeded `seed`: the
/// pixel in the low word, `seed + light·φ` (φ = 0x9e3779b9, the golden ratio in 32 bits) in the
/// high one; [`pcg4d`] mixes them. Twin: `ltc_shadow_pixel_seed` in `shadow.wgsl`.
#[must_use]
pub fn pixel_seed(seed: u32, pixel: u32, light: u32) -> u64 {
    let hi = seed.wrapping_add(light.wrapping_mul(0x9e37_79b9));
    (u64::from(hi) << 32) | u64::from(pixel)
}

/// Sample `i`'s three uniform numbers in `[0, 1)` for `seed`. Twin: `ltc_shadow_numbers`.
#[must_use]
pub fn sample_numbers(seed: u64, i: u32) -> [f32; 3] {
    let h = pcg4d([seed as u32, (seed >> 32) as u32, i, SHADOW_STREAM]);
    [unit_f32(h[0]), unit_f32(h[1]), unit_f32(h[2])]
}

/// How the ratio estimator samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShadowSampling {
    /// Shadow rays (samples) per light per point; at least 1.
    pub samples: usize,
    /// Seed of the samples ([`sample_numbers`]; [`pixel_seed`] for a pixel of a frame).
    pub seed: u64,
}

/// What [`shadow_ratio`] found: the visible fraction of each lobe and the rays it cast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowRatio {
    /// Visible fraction of the specular lobe's light, in [0, 1].
    pub specular: f32,
    /// Visible fraction of the diffuse lobe's light, in [0, 1].
    pub diffuse: f32,
    /// Shadow rays cast (samples that reach the light with a non-zero weight).
    pub rays: usize,
    /// Shadow rays that were blocked.
    pub blocked: usize,
}

impl ShadowRatio {
    /// Nothing occluded (no ray blocked, or no ray needed).
    pub const VISIBLE: Self = Self { specular: 1.0, diffuse: 1.0, rays: 0, blocked: 0 };

    /// `unshadowed` with each lobe scaled by its ratio; `unshadowed` itself, bit for bit, when no
    /// ray was blocked.
    #[must_use]
    pub fn apply(&self, unshadowed: Shaded) -> Shaded {
        if self.blocked == 0 {
            return unshadowed;
        }
        Shaded { specular: unshadowed.specular * self.specular, diffuse: unshadowed.diffuse * self.diffuse }
    }
}

/// The ratio estimator's sums for one light at one point ([`shadow_sums`]): per lobe (specular,
/// diffuse) the numerator `Σ V·g/p` and the denominator `Σ g/p` divided by the samples, each an
/// unbiased estimate of the lobe's visible and whole LTC integral over the light. This is what a
/// denoiser filters and what still frames average, numerator and denominator apart
/// ([`ShadowSums::mean`]); [`ShadowSums::ratio`] is the estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowSums {
    /// `Σ V·g/p / N` of the specular and the diffuse lobe.
    pub numerator: [f64; 2],
    /// `Σ g/p / N` of the specular and the diffuse lobe.
    pub denominator: [f64; 2],
    /// Shadow rays cast.
    pub rays: usize,
    /// Shadow rays that were blocked.
    pub blocked: usize,
}

impl ShadowSums {
    /// The visible fractions: [`ShadowRatio::VISIBLE`] (with the rays) when no ray was blocked,
    /// else `numerator / denominator` per lobe, 1 for a lobe with no information (denominator 0).
    #[must_use]
    pub fn ratio(&self) -> ShadowRatio {
        let rays = self.rays;
        if self.blocked == 0 {
            return ShadowRatio { rays, ..ShadowRatio::VISIBLE };
        }
        // In [0, 1] by construction (num ≤ den term by term); the clamp guards the f32 cast.
        let (num, den) = (self.numerator, self.denominator);
        let r = |k: usize| if den[k] > 0.0 { ((num[k] / den[k]) as f32).clamp(0.0, 1.0) } else { 1.0 };
        ShadowRatio { specular: r(0), diffuse: r(1), rays, blocked: self.blocked }
    }

    /// The mean of independent estimates (e.g. still frames drawn with different seeds):
    /// numerators and denominators averaged apart, rays and blocked rays added. Estimates with
    /// equal sample counts are weighted alike; the mean of none is the default (nothing blocked).
    #[must_use]
    pub fn mean(estimates: &[Self]) -> Self {
        let mut out = Self::default();
        for e in estimates {
            for k in 0..2 {
                out.numerator[k] += e.numerator[k];
                out.denominator[k] += e.denominator[k];
            }
            out.rays += e.rays;
            out.blocked += e.blocked;
        }
        let n = estimates.len().max(1) as f64;
        for k in 0..2 {
            out.numerator[k] /= n;
            out.denominator[k] /= n;
        }
        out
    }
}

/// The ratio estimator's sums for one polygon light at one point (arguments as
/// [`shadow_ratio`]'s, which is `shadow_sums(..)?.ratio()`).
///
/// # Errors
/// As [`shadow_ratio`].
pub fn shadow_sums(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> Result<ShadowSums, LtcError> {
    check_samples(sampling)?;
    let p = validate_inputs(point, light.radiance, material)?;
    Ok(sums(&p, light, material, tables, sampling, visible))
}

/// The ratio estimator's visible fractions for one polygon light at one point.
///
/// `visible(origin, direction, t_max)` answers one shadow ray in world space: `true` if nothing
/// blocks `origin + t·direction` for `0 < t < t_max` (`direction` unit, `origin` the shading
/// point: offsetting it off the surface, against self-intersection, is the caller's). `t_max` is
/// the distance to the light shortened by [`SHADOW_RAY_SHRINK`].
///
/// # Errors
/// [`LtcError::OutOfRange`] for zero samples; otherwise [`crate::try_shade`]'s errors for the
/// point, the radiance and the material.
pub fn shadow_ratio(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> Result<ShadowRatio, LtcError> {
    shadow_sums(point, light, material, tables, sampling, visible).map(|s| s.ratio())
}

/// The shadowed shading of one polygon light at one point: [`shade()`] × [`shadow_ratio`] per lobe.
/// With nothing occluded it returns [`shade()`]'s result bit for bit; with everything occluded, 0.
/// Never NaN, never negative (on inputs that pass validation).
///
/// # Errors
/// As [`shadow_ratio`].
pub fn shade_shadowed(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> Result<Shaded, LtcError> {
    check_samples(sampling)?;
    let p = validate_inputs(point, light.radiance, material)?;
    let unshadowed = shade(&p, light, material, tables, options);
    if unshadowed == Shaded::default() {
        return Ok(unshadowed); // nothing to shadow: no rays
    }
    Ok(sums(&p, light, material, tables, sampling, visible).ratio().apply(unshadowed))
}

fn check_samples(sampling: ShadowSampling) -> Result<(), LtcError> {
    if sampling.samples == 0 {
        return Err(LtcError::OutOfRange { what: "shadow samples", value: 0.0, range: "[1, ∞)" });
    }
    Ok(())
}

/// The sampling strategies ([`strategies`] deals a material's samples to them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Strategy {
    Specular,
    Diffuse,
    Light,
}

/// The strategies samples are dealt to, in turn, for `material`. The light first: a lone sample
/// (1 ray per pixel) then always reaches the light and carries its visibility, where a lobe's
/// sample may miss it and leave the pixel unshadowed. Then the specular LTC, and the diffuse LTC
/// only where the material has a diffuse lobe: a metal's diffuse colour is 0, so its diffuse
/// visible fraction weighs nothing, and samples drawn from the cosine would only dilute the
/// specular lobe's (for a glossy metal the light's and the cosine's samples mostly land where
/// its lobe is ~0). Twin: `ltc_shadow_strategies` (WGSL).
#[must_use]
fn strategies(material: &Material) -> &'static [Strategy] {
    if material.diffuse_color() == Vec3::ZERO {
        &[Strategy::Light, Strategy::Specular]
    } else {
        &[Strategy::Light, Strategy::Specular, Strategy::Diffuse]
    }
}

/// The body of [`shadow_sums`] on validated inputs.
fn sums(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> ShadowSums {
    let (to_local, cos_theta) = shading_frame(point.normal, point.view);
    let local = LocalPolygon::new(&light.polygon, point.position, to_local);
    if local.facing == 0.0 || (!light.two_sided && local.facing < 0.0) {
        return ShadowSums::default(); // shade() gives 0: nothing to shadow
    }
    let v64: Vec<DVec3> = local.vertices().iter().map(|v| v.as_dvec3()).collect();
    // The light's own triangles, split in world space: the same wherever it is seen from, as
    // the GPU twin's, which it uploads once per light (convex lights: the fan they give).
    let triangles = polygon_triangles(light.polygon.vertices());
    let Some(sampler) = PolygonSampler::with_triangles(&v64, &triangles) else {
        return ShadowSums::default(); // no solid angle: nothing to sample
    };
    estimate(point, to_local, cos_theta, &sampler, material, tables, sampling, visible)
}

/// The ratio estimator's sums at `point` (local frame `to_local`, view cosine `cos_theta`) for
/// a light the point sees, sampled by `emitter` (local directions, the point at the origin).
#[allow(clippy::too_many_arguments)]
fn estimate(
    point: &ShadingPoint,
    to_local: glam::Mat3,
    cos_theta: f32,
    emitter: &dyn DirectionSampler,
    material: &Material,
    tables: Tables<'_>,
    sampling: ShadowSampling,
    mut visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> ShadowSums {
    let roughness = material.roughness.clamp(0.0, 1.0);
    // The lobes as `shade` uses them (the same table lookups, the same identity fallback).
    let spec = specular_ltc(tables.ggx, roughness, cos_theta).0;
    let diff = tables.diffuse.map_or(Ltc::IDENTITY, |t| specular_ltc(t, roughness, cos_theta).0);
    let dealt = strategies(material);
    let n = sampling.samples;
    // Samples dealt to each strategy (light, specular, diffuse): ⌈(n − j)/k⌉ for the j-th of the
    // k dealt, 0 for one not dealt.
    let counts: [f64; 3] =
        std::array::from_fn(|j| if j < dealt.len() { n.saturating_sub(j).div_ceil(dealt.len()) as f64 } else { 0.0 });
    let to_world = to_local.transpose();
    let (mut num, mut den) = ([0.0f64; 2], [0.0f64; 2]);
    let (mut rays, mut blocked) = (0, 0);
    for i in 0..n {
        let [u0, u1, u2] = sample_numbers(sampling.seed, i as u32);
        let u = Vec2::new(u0, u1);
        let pick = f64::from(u2);
        let w = match dealt[i % dealt.len()] {
            Strategy::Specular => spec.sample(u).as_dvec3(),
            Strategy::Diffuse => diff.sample(u).as_dvec3(),
            Strategy::Light => emitter.sample(u.as_dvec2(), pick).unwrap_or(DVec3::ZERO),
        }
        .normalize_or_zero();
        // Only directions above the surface's horizon that reach the light count (the lobes'
        // integrands are clipped there, as `shade` clips the polygon).
        let light_pdf = if w.z > 0.0 { emitter.pdf(w) } else { 0.0 };
        if !(light_pdf > 0.0) {
            continue;
        }
        let wf = w.as_vec3();
        let d_spec = f64::from(spec.eval(wf));
        let d_diff = f64::from(diff.eval(wf));
        let pdf = counts[1] * d_spec + counts[2] * d_diff + counts[0] * light_pdf;
        if !(pdf > 0.0) || !pdf.is_finite() {
            continue;
        }
        let g = [d_spec / pdf, d_diff / pdf];
        if !(g[0] + g[1] > 0.0) || !g.iter().all(|x| x.is_finite()) {
            continue;
        }
        let Some(dist) = emitter.distance(w).filter(|d| *d > 0.0 && d.is_finite()) else { continue };
        let dir = (to_world * wf).normalize_or_zero();
        let t_max = (dist as f32) * (1.0 - SHADOW_RAY_SHRINK);
        rays += 1;
        let seen = visible(point.position, dir, t_max);
        for k in 0..2 {
            den[k] += g[k];
            if seen {
                num[k] += g[k];
            }
        }
        if !seen {
            blocked += 1;
        }
    }
    let n = n as f64;
    ShadowSums { numerator: num.map(|x| x / n), denominator: den.map(|x| x / n), rays, blocked }
}

/// The ratio estimator's sums for a disk, sphere, line or tube light at one point (arguments as
/// [`shadow_sums`]'s): the same strategies and weights, the light's share drawn by the shape's
/// own sampler (`ground_truth::shapes`: disks and ellipses by area, spheres in the cone they
/// subtend, lines and tubes by area over their surface), each ray aimed at the first surface
/// point along its direction. A point that sees no emitter to aim at — a disk edge-on or from
/// behind (one-sided), a point inside a sphere or tube or within a line's radius — gets no
/// rays (nothing blocked: the unshadowed value stays). Lines and tubes are sampled over their
/// whole surface, so about half of the light's samples land on the far side and count nothing:
/// with `N` samples the chance that no ray reaches the light at all (the pixel then keeps its
/// unshadowed value, as for any estimate without information) is about `2^(−N/3)` where the
/// lobes miss it too — 1.5% of the pixels under a thin tube at `N` = 16, measured.
///
/// # Errors
/// As [`shadow_sums`].
pub fn shape_shadow_sums(
    point: &ShadingPoint,
    light: &ShapeLight,
    material: &Material,
    tables: Tables<'_>,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> Result<ShadowSums, LtcError> {
    check_samples(sampling)?;
    let p = validate_inputs(point, light.radiance, material)?;
    let (to_local, cos_theta) = shading_frame(p.normal, p.view);
    let local = LocalShape::new(&light.shape, p.position, to_local).to_f64();
    let Some(emitter) = shape_sampler(&local, light.two_sided) else { return Ok(ShadowSums::default()) };
    Ok(estimate(&p, to_local, cos_theta, emitter.as_ref(), material, tables, sampling, visible))
}

/// The shadowed shading of a shape light at one point: [`crate::shapes::shade_shape`] ×
/// [`shape_shadow_sums`]'s ratio per lobe (bit for bit `shade_shape` where nothing is blocked,
/// 0 where everything is).
///
/// # Errors
/// As [`shadow_sums`].
pub fn shade_shape_shadowed(
    point: &ShadingPoint,
    light: &ShapeLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
    sampling: ShadowSampling,
    visible: impl FnMut(Vec3, Vec3, f32) -> bool,
) -> Result<Shaded, LtcError> {
    check_samples(sampling)?;
    let p = validate_inputs(point, light.radiance, material)?;
    let unshadowed = crate::shapes::shade_shape(&p, light, material, tables, options);
    if unshadowed == Shaded::default() {
        return Ok(unshadowed);
    }
    Ok(shape_shadow_sums(&p, light, material, tables, sampling, visible)?.ratio().apply(unshadowed))
}
