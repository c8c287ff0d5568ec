//! Every method on the accuracy corpus of `ltc-fit`: estimates, the two error measures of
//! `docs/ACCURACY.md`, and single-thread timings.

use crate::karis::representative_point;
use glam::{DVec3, Mat3, Vec3};
use ltc_core::brdf::{Ggx, view_dir};
use ltc_core::ground_truth::polygon_integral;
use ltc_core::shade::{LocalPolygon, integrate_light, specular_ltc};
use ltc_core::{EdgeMode, HorizonMode, LtcTable, Polygon, ShadeOptions};
use ltc_fit::corpus::Family;
use ltc_fit::report::{Evaluated, Truth};
use std::hint::black_box;
use std::time::Instant;

/// One corpus case, converted once to what the estimators take.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Its family.
    pub family: Family,
    /// Perceptual roughness.
    pub roughness: f32,
    /// View cosine.
    pub cos_theta: f32,
    /// The light in the local frame (identity frame, point at the origin), with its facing.
    pub local: LocalPolygon,
    /// The same vertices in f64 (for Monte Carlo).
    pub vertices: Vec<DVec3>,
    /// Ground truth.
    pub truth: Truth,
}

/// Flattens an [`Evaluated`] corpus (cases whose polygon is rejected by `Polygon::try_new` are
/// kept with a zero polygon: `ltc_fit::corpus::ltc_estimate` gives them 0, and so do we).
#[must_use]
pub fn prepare(ev: &Evaluated) -> Vec<Prepared> {
    let mut out = Vec::new();
    for (family, cases, truths) in &ev.cases {
        for (c, t) in cases.iter().zip(truths) {
            let verts: Vec<Vec3> = c.vertices.iter().map(|v| v.as_vec3()).collect();
            let local = match Polygon::try_new(&verts) {
                Ok(p) => LocalPolygon::new(&p, Vec3::ZERO, Mat3::IDENTITY),
                Err(_) => LocalPolygon { vertices: [Vec3::ZERO; 16], len: 3, facing: 0.0 },
            };
            out.push(Prepared {
                family: *family,
                roughness: c.roughness as f32,
                cos_theta: c.cos_theta as f32,
                local,
                vertices: c.vertices.clone(),
                truth: *t,
            });
        }
    }
    out
}

/// An estimator of `∫_P f_r cos dω` (GGX, F = 1).
#[derive(Clone, Copy, Debug)]
pub enum Method<'a> {
    /// LTC through a table, as `ltc_fit::corpus::ltc_estimate` (with a choice of edge integral).
    Ltc {
        /// The GGX table.
        table: &'a LtcTable,
        /// Horizon and edge options.
        options: ShadeOptions,
    },
    /// Karis's representative point ([`crate::karis`]).
    Karis,
    /// Monte Carlo, MIS, this many samples per strategy (`ltc_core::ground_truth::polygon_integral`).
    MonteCarlo(usize),
}

impl Method<'_> {
    /// The estimate for one case; `seed` only matters for Monte Carlo.
    #[inline]
    #[must_use]
    pub fn estimate(&self, c: &Prepared, seed: u64) -> f64 {
        match *self {
            Method::Ltc { table, options } => {
                let (ltc, s) = specular_ltc(table, c.roughness, c.cos_theta);
                f64::from(s.norm) * f64::from(integrate_light(&ltc, &c.local, false, options, Some(table)))
            }
            Method::Karis => {
                if c.local.facing <= 0.0 {
                    return 0.0;
                }
                f64::from(representative_point(c.local.vertices(), c.roughness, c.cos_theta))
            }
            Method::MonteCarlo(n) => {
                let brdf = Ggx::new((f64::from(c.roughness) * f64::from(c.roughness)).max(1e-4));
                polygon_integral(&brdf, view_dir(f64::from(c.cos_theta)), &c.vertices, n, seed).value
            }
        }
    }
}

/// Options for the LTC methods.
#[must_use]
pub fn ltc_options(horizon: HorizonMode, edge: EdgeMode) -> ShadeOptions {
    ShadeOptions { horizon, edge }
}

/// Per-case errors of a method: `(lobe, relative)`.
#[must_use]
pub fn errors(method: &Method<'_>, cases: &[Prepared]) -> Vec<(f64, f64)> {
    use rayon::prelude::*;
    cases
        .par_iter()
        .enumerate()
        .map(|(i, c)| {
            // Seeds disjoint from the ground truth's (`seed · 1_000_003 + i` with seed 1).
            let est = method.estimate(c, 0x5eed_0000_0000 + i as u64);
            let d = (est - c.truth.value).abs();
            (d / c.truth.albedo, d / c.truth.value.max(1e-4))
        })
        .collect()
}

/// Median, p90 and max.
#[must_use]
pub fn stats(v: &[f64]) -> (f64, f64, f64) {
    let mut v = v.to_vec();
    ltc_fit::corpus::stats(&mut v)
}

/// Nanoseconds per evaluation of `method` over `cases`, single thread: the fastest of several
/// passes over the whole corpus (the minimum is the least disturbed by other load), each pass at
/// least `min_pass_s` long.
#[must_use]
pub fn time_ns(method: &Method<'_>, cases: &[Prepared], min_pass_s: f64, passes: usize) -> f64 {
    let mut reps = 1usize;
    // Calibrate the repetitions per pass.
    loop {
        let t = Instant::now();
        run(method, cases, reps);
        let s = t.elapsed().as_secs_f64();
        if s >= min_pass_s || reps >= 1 << 20 {
            break;
        }
        reps = (reps * 2).max((reps as f64 * min_pass_s / s.max(1e-9)).ceil() as usize / 2);
    }
    let mut best = f64::INFINITY;
    for _ in 0..passes {
        let t = Instant::now();
        run(method, cases, reps);
        best = best.min(t.elapsed().as_secs_f64());
    }
    best * 1e9 / (reps * cases.len()) as f64
}

fn run(method: &Method<'_>, cases: &[Prepared], reps: usize) {
    let mut acc = 0.0;
    for r in 0..reps {
        for (i, c) in cases.iter().enumerate() {
            acc += method.estimate(black_box(c), (r * cases.len() + i) as u64);
        }
    }
    black_box(acc);
}

/// The f16 rounding of a table (as an `Rgba16Float` texture holds it).
#[must_use]
pub fn round_f16(t: &LtcTable) -> LtcTable {
    let r = |p: &[[f32; 4]]| p.iter().map(|c| c.map(|v| half::f16::from_f32(v).to_f32())).collect::<Vec<_>>();
    LtcTable::try_new(t.brdf(), t.size(), r(t.inv_plane()), r(t.mag_plane())).expect("f16 values are finite")
}

/// The Monte Carlo sample count whose error equals `target`, by log–log interpolation between the
/// measured `(samples, error)` points (or extrapolation with error ∝ N^(-1/2) beyond them), and
/// whether it was extrapolated.
#[must_use]
pub fn matching_samples(points: &[(usize, f64)], target: f64) -> (f64, bool) {
    for w in points.windows(2) {
        let ((n0, e0), (n1, e1)) = (w[0], w[1]);
        if e0 >= target && target >= e1 {
            let f = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            let ln = (n0 as f64).ln() + f * ((n1 as f64).ln() - (n0 as f64).ln());
            return (ln.exp(), false);
        }
    }
    match (points.first(), points.last()) {
        (Some(&(n, e)), _) if target > e => ((n as f64) * (e / target).powi(2), true),
        (_, Some(&(n, e))) => ((n as f64) * (e / target).powi(2), true),
        _ => (f64::NAN, true),
    }
}

/// Log–log interpolation of `(x, y)` points at `x` (extrapolating linearly in log–log).
#[must_use]
pub fn interpolate_loglog(points: &[(f64, f64)], x: f64) -> f64 {
    let n = points.len();
    assert!(n >= 2, "need two points");
    let k = points.windows(2).position(|w| x <= w[1].0).unwrap_or(n - 2);
    let ((x0, y0), (x1, y1)) = (points[k], points[k + 1]);
    let f = (x.ln() - x0.ln()) / (x1.ln() - x0.ln());
    (y0.ln() + f * (y1.ln() - y0.ln())).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The LTC method's estimate against an independent path: ltc-core's public `shade` on the
    /// same light (radiance 1, white metal so specular = norm·∫D), which shades through its own
    /// per-class kernels, frame and packed M⁻¹ rather than `integrate_light`.
    #[test]
    fn ltc_method_matches_shade() {
        use ltc_core::{Material, PolygonLight, ShadingPoint, Tables, shade};
        let ev = Evaluated::new(4, 256, 1);
        let cases = prepare(&ev);
        let table = ltc_core::defaults::ggx();
        let m = Method::Ltc { table, options: ShadeOptions::default() };
        let (mut compared, mut lit) = (0, 0);
        for c in &cases {
            let verts: Vec<Vec3> = c.vertices.iter().map(|v| v.as_vec3()).collect();
            let Ok(polygon) = Polygon::try_new(&verts) else { continue };
            let light = PolygonLight { polygon, radiance: Vec3::ONE, two_sided: false };
            let sin = (1.0 - c.cos_theta * c.cos_theta).max(0.0).sqrt();
            let point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Z, view: Vec3::new(sin, 0.0, c.cos_theta) };
            let white_metal =
                Material { base_color: Vec3::ONE, metallic: 1.0, roughness: c.roughness, ..Material::default() };
            let tables = Tables { ggx: table, diffuse: None };
            let s = f64::from(shade(&point, &light, &white_metal, tables, ShadeOptions::default()).specular.x);
            let e = m.estimate(c, 0);
            // Same f32 algorithm in another order of operations: ~1e-5 relative, plus a few ulp
            // of the largest edge term where the sum cancels.
            assert!((s - e).abs() <= 1e-4 * e.abs() + 1e-6, "{:?}: shade {s} vs LTC method {e}", c.family);
            compared += 1;
            lit += usize::from(e > 1e-3);
        }
        // A comparison of zeros would pass: most corpus lights reflect visibly.
        assert!(compared >= cases.len() * 9 / 10 && lit >= compared / 2, "{compared} compared, {lit} lit");
    }

    #[test]
    fn matching_interpolates_and_extrapolates() {
        let pts = [(1, 0.1), (4, 0.05), (16, 0.025)];
        let (n, ex) = matching_samples(&pts, 0.05);
        assert!((n - 4.0).abs() < 1e-9 && !ex);
        let (n, ex) = matching_samples(&pts, 0.0125);
        assert!((n - 64.0).abs() < 1e-6 && ex);
        assert!((interpolate_loglog(&[(1.0, 1.0), (100.0, 100.0)], 10.0) - 10.0).abs() < 1e-9);
    }
}
