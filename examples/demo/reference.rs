//! The reference views, computed on the CPU at a reduced resolution in a background thread:
//! per pixel, the primary ray's surface point is shaded twice, by ltc-core's [`shade()`] (the
//! Rust twin of the WGSL, with the demo's table) and by the Monte Carlo ground truth of
//! [`ltc_core::ground_truth`] (MIS of GGX and sampling of the light; a polygon's Lambert part
//! exactly, or by Monte Carlo too where shadows are on, a shape's always by Monte Carlo), which
//! is accumulated pass after pass. Both see the same points, so their difference is the LTC's
//! error alone, not rasterization's.
//!
//! Textured lights: the twin is ltc-core's `shade_textured` (prefiltered pyramid, one fetch per
//! lobe); the ground truth integrates the finest level of the same texture over the polygon, per
//! channel, with the Lambert part by Monte Carlo too.
//!
//! Shadows ([`Job::shadows`], the demo's "area-light shadows"): both views trace shadow rays
//! through the scene's BVH, from just off the surface on the side the eye sees (as ltc-render's
//! CPU renderer does). The ground truth weights each sample by the visibility of the light point
//! it reaches ([`integrate_polygon_visible`], [`shadowed_shape_integral`]); the twin is
//! [`shade()`] (`shade_shape` for a shape light) × the visible fractions of the ratio estimator
//! ([`ltc_core::shadow`], Heitz, Hill & McGuire 2018), as the GPU computes them, with its sums
//! averaged over the passes as the GPU's temporal accumulation averages still frames, so the twin
//! converges while the ground truth does. The estimator's limit is the LTC-weighted visible
//! fraction, exact for the Lambert diffuse and not for the GGX lobe: the error view then shows
//! that difference on top of the LTC's own. Every area light is shadowed in both views: polygon
//! lights (a textured one by the ratio of its untextured polygon, as ltc-render's CPU twin does;
//! the GPU shadows convex ones only) and shape lights (disks, spheres, lines, tubes: the
//! estimator's light samples drawn by the shape's own sampler, [`shape_shadow_sums`], as in
//! ltc-render's CPU renderer and the GPU). A point that sees no emitter to aim at (inside a sphere or tube, within a
//! line's radius) keeps the unshadowed value in both views. Point lights are in neither view.
//!
//! Materials are sampled like the GPU's (base colour, metallic-roughness and emissive
//! textures, bilinear, level 0) except normal maps, which the reference ignores.

use glam::{DVec3, Vec2, Vec3, Vec4};
use ltc_core::brdf::{Brdf, Ggx, Lambert, schlick_weight, view_dir};
use ltc_core::ground_truth::shapes::{shadowed_shape_integral, shape_integral};
use ltc_core::ground_truth::{Strategy, integrate_polygon_visible, lambert_form_factor};
use ltc_core::shade::{LocalPolygon, shading_frame};
use ltc_core::shadow::{SHADOW_RAY_SHRINK, ShadowSampling, ShadowSums, pixel_seed, shadow_sums, shape_shadow_sums};
use ltc_core::texture::{LightTexture, TextureFrame, polygon_mask, shade_textured};
use ltc_core::{LtcTable, Material, ShadeOptions, Shaded, ShadingPoint, Tables, shade};
use ltc_render::bvh::{Bvh, ray_triangle};
use ltc_render::tonemap::decode_srgb;
use ltc_render::{Camera, Scene, Texture};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Instant;

/// The prefiltered texture and frame of each light (`None` = untextured).
type LightTextures = Vec<Option<(LightTexture, TextureFrame)>>;

/// The worker's current job: generation, job, what its passes use, images.
type Current = (u64, Arc<Job>, Prepared, Images);

/// A row of a pass: per pixel the ground truth's estimate and the ratio estimator's sums per light.
type Row = Vec<(Vec3, Vec<ShadowSums>)>;

/// MIS samples per strategy, per light, per pixel, per pass.
pub const SAMPLES_PER_PASS: usize = 8;
/// Shadow rays of the LTC twin's ratio estimator per area light (polygon or shape), per pixel,
/// per pass (with [`Job::shadows`]).
pub const SHADOW_SAMPLES_PER_PASS: usize = 8;
/// Passes after which the accumulation stops.
pub const MAX_PASSES: u32 = 1024;

/// What to compute.
#[derive(Clone, Debug)]
pub struct Job {
    /// The scene (with the demo's lights and material edits).
    pub scene: Arc<Scene>,
    /// The view.
    pub camera: Camera,
    /// Resolution of the reference images.
    pub width: u32,
    /// Resolution of the reference images.
    pub height: u32,
    /// Horizon and edge modes of the LTC twin.
    pub options: ShadeOptions,
    /// The GGX table the LTC twin uses (the GPU's).
    pub table: Arc<LtcTable>,
    /// Visible light polygons.
    pub show_lights: bool,
    /// Background radiance.
    pub background: Vec3,
    /// Passes after which the accumulation stops (at most [`MAX_PASSES`]).
    pub max_passes: u32,
    /// Area-light shadows in both views (the module docs say how).
    pub shadows: bool,
}

/// The accumulated reference images (linear radiance, rows top to bottom).
#[derive(Clone, Debug, Default)]
pub struct Images {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Reflected radiance by the LTC twin (with shadows, reshaded after every pass from the
    /// ratio estimator's sums so far).
    pub ltc: Vec<Vec3>,
    /// Mean Monte Carlo reflected radiance.
    pub ground_truth: Vec<Vec3>,
    /// Per pixel, the sum over passes of the squared luminance of a pass's estimate.
    lum_sq: Vec<f64>,
    /// Emission, visible lights and background (identical in both views).
    pub emitted: Vec<Vec3>,
    /// Whether the pixel shows a lit surface (the error statistics count only these).
    pub surface: Vec<bool>,
    /// Passes accumulated.
    pub passes: u32,
    /// Time to trace and shade the LTC twin, ms.
    pub setup_ms: f64,
    /// Time of the last Monte Carlo pass, ms.
    pub pass_ms: f64,
}

impl Images {
    /// MIS samples per strategy per light per pixel so far.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.passes as usize * SAMPLES_PER_PASS
    }

    /// `ltc` or `ground_truth` plus the emitted light, as an HDR image.
    #[must_use]
    pub fn hdr(&self, ground_truth: bool) -> ltc_render::HdrImage {
        let src = if ground_truth { &self.ground_truth } else { &self.ltc };
        let rgba = src.iter().zip(&self.emitted).map(|(r, e)| (*r + *e).extend(1.0).to_array()).collect();
        ltc_render::HdrImage { width: self.width, height: self.height, rgba }
    }

    /// Relative error of the LTC's luminance against the ground truth's, per pixel (`None`
    /// for pixels that are not lit surfaces or are darker than 1% of the mean), with
    /// statistics.
    #[must_use]
    pub fn relative_error(&self) -> (Vec<Option<f32>>, ErrorStats) {
        let lum = |c: Vec3| f64::from(c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
        let lit: Vec<f64> =
            self.ground_truth.iter().zip(&self.surface).filter(|(_, s)| **s).map(|(c, _)| lum(*c)).collect();
        let mean = if lit.is_empty() { 0.0 } else { lit.iter().sum::<f64>() / lit.len() as f64 };
        let floor = 0.01 * mean;
        let (mut sum, mut max, mut count, mut noise) = (0.0, 0.0f64, 0usize, 0.0);
        let p = f64::from(self.passes.max(1));
        let errors = (0..self.ground_truth.len())
            .map(|i| {
                let g = lum(self.ground_truth[i]);
                // `g > floor` is false for NaN too.
                if !self.surface[i] || g.partial_cmp(&floor) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                let e = (lum(self.ltc[i]) - g).abs() / g;
                sum += e;
                max = max.max(e);
                count += 1;
                if self.passes > 1 {
                    let var = (self.lum_sq[i] / p - g * g).max(0.0) / (p - 1.0);
                    noise += var.sqrt() / g;
                }
                Some(e as f32)
            })
            .collect();
        let n = count.max(1) as f64;
        let stats = ErrorStats {
            mean: sum / n,
            max,
            pixels: count,
            noise: if self.passes > 1 { Some(noise / n) } else { None },
        };
        (errors, stats)
    }
}

/// Relative-error statistics over the counted pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Mean relative error.
    pub mean: f64,
    /// Largest relative error.
    pub max: f64,
    /// Pixels counted.
    pub pixels: usize,
    /// Mean relative standard error of the ground truth (its noise), from 2 passes on.
    pub noise: Option<f64>,
}

/// A surface point as the reference sees it.
#[derive(Clone, Copy, Debug)]
struct Surface {
    point: ShadingPoint,
    material: Material,
    /// Emitted radiance of the surface (its emissive material).
    emission: Vec3,
    /// Where its shadow rays leave from: off the surface along the geometric normal, on the
    /// side the eye sees (the shading normal can point into a curved mesh), by a scene-scaled
    /// epsilon (ltc-render's CPU renderer's `shadow_origin`).
    shadow_origin: Vec3,
}

/// What a job's passes use.
struct Prepared {
    /// The surface each pixel shows (`None`: background or a light).
    surfaces: Vec<Option<Surface>>,
    textures: LightTextures,
    /// The scene's BVH (primary rays in [`setup`], shadow rays in the passes).
    bvh: Bvh,
    /// With shadows, per pixel and light, the unshadowed LTC twin the ratio scales (empty
    /// without shadows, and for pixels that show no surface).
    twin: Vec<Vec<Shaded>>,
    /// With shadows, per pixel and light, the ratio estimator's sums added over the passes:
    /// `passes ×` their [`ShadowSums::mean`], whose ratio is the same. Lights the twin gets
    /// nothing from keep the default (nothing blocked: unshadowed).
    sums: Vec<Vec<ShadowSums>>,
}

/// The GGX BRDF weighted by Schlick's `(1 − ωo·h)⁵`: its integral is the table's Fresnel
/// channel, so `spec = F0·∫f cos + (1 − F0)·∫f cos (1 − ωo·h)⁵` (Hill & Heitz 2016).
struct SchlickMoment<'a>(&'a Ggx);

impl Brdf for SchlickMoment<'_> {
    fn eval_cos(&self, wo: DVec3, wi: DVec3) -> f64 {
        let h = (wo + wi).normalize_or_zero();
        self.0.eval_cos(wo, wi) * schlick_weight(wo.dot(h))
    }
    fn sample(&self, wo: DVec3, u: glam::DVec2) -> DVec3 {
        self.0.sample(wo, u)
    }
    fn pdf(&self, wo: DVec3, wi: DVec3) -> f64 {
        self.0.pdf(wo, wi)
    }
    fn name(&self) -> &'static str {
        "ggx-schlick-moment"
    }
}

fn seed(pixel: usize, light: usize, pass: u32) -> u64 {
    // SplitMix64 finalizer of the three indices.
    let mut z = (pixel as u64) ^ ((light as u64) << 40) ^ (u64::from(pass) << 48);
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One Monte Carlo pass at one point: the specular ground truth plus the Lambert part (exact
/// without shadows). With `shadows` (the scene's BVH) every area light's samples, polygon or
/// shape, are weighted by the visibility of the light point they reach.
fn ground_truth_pass(
    s: &Surface,
    scene: &Scene,
    textures: &LightTextures,
    shadows: Option<&Bvh>,
    pixel: usize,
    pass: u32,
) -> Vec3 {
    let (to_local, cos_theta) = shading_frame(s.point.normal, s.point.view);
    let to_world = to_local.transpose();
    let wo = view_dir(f64::from(cos_theta));
    let ggx = Ggx::from_roughness(f64::from(s.material.roughness.clamp(0.0, 1.0)));
    let f0 = s.material.f0();
    let shrink = 1.0 - f64::from(SHADOW_RAY_SHRINK);
    let mut out = Vec3::ZERO;
    for (li, l) in scene.lights.iter().enumerate() {
        if let Some(shape) = l.shape_light() {
            // Disks, spheres, lines and tubes: ltc-core's shape ground truth (MIS of GGX and
            // the shape's own sampling), the Lambert part by Monte Carlo too.
            let k = seed(pixel, li, pass);
            let (norm, fres, diffuse) = match shadows {
                None => {
                    let local = ltc_core::shapes::LocalShape::new(&shape.shape, s.point.position, to_local).to_f64();
                    let gt = |brdf: &dyn Brdf| {
                        shape_integral(brdf, wo, &local, shape.two_sided, SAMPLES_PER_PASS, k).value as f32
                    };
                    (gt(&ggx), gt(&SchlickMoment(&ggx)), gt(&Lambert))
                }
                Some(bvh) => {
                    // As for polygons, the three integrals share one seed: the same light samples
                    // (and GGX and its Schlick moment the same BRDF samples). The cache is keyed on
                    // the segment's end, `o + d·t_max` (`o` the shading point, `d` world-space):
                    // with the origin fixed that is all a trace depends on, so a hit answers
                    // exactly what tracing would, whichever integral asks.
                    let mut traced: Vec<(Vec3, bool)> = Vec::new();
                    let mut visible = |o: Vec3, d: Vec3, t_max: f32| {
                        let end = o + d * t_max;
                        if let Some(&(_, seen)) = traced.iter().find(|(e, _)| *e == end) {
                            return seen;
                        }
                        let seen = bvh.segment_visible(s.shadow_origin, end);
                        traced.push((end, seen));
                        seen
                    };
                    // Where nothing blocks, `shape_integral`'s value, bit for bit (same frame,
                    // same samples).
                    let mut gt = |brdf: &dyn Brdf| {
                        shadowed_shape_integral(brdf, &s.point, &shape, SAMPLES_PER_PASS, k, &mut visible).value as f32
                    };
                    (gt(&ggx), gt(&SchlickMoment(&ggx)), gt(&Lambert))
                }
            };
            let spec = f0 * norm + (Vec3::ONE - f0) * fres;
            out += l.light.radiance * (spec + s.material.diffuse_color() * diffuse);
            continue;
        }
        let local = LocalPolygon::new(&l.light.polygon, s.point.position, to_local);
        if local.facing == 0.0 || (!l.light.two_sided && local.facing < 0.0) {
            continue;
        }
        let v: Vec<DVec3> = local.vertices().iter().map(|v| v.as_dvec3()).collect();
        let k = seed(pixel, li, pass);
        // The integrals below share one seed, so they draw the same light samples (and GGX and
        // its Schlick moment the same BRDF samples): each direction's shadow ray is traced once.
        let mut traced: Vec<(DVec3, bool)> = Vec::new();
        // `visible(ωi, t)`: the light point at distance `t` along the local direction `ωi` is
        // seen. The segment is aimed from the offset origin at the point the ray from the
        // shading point ends at (shortened by SHADOW_RAY_SHRINK), as ltc-render's CPU renderer's.
        let mut visible = |w: DVec3, t: f64| {
            let Some(bvh) = shadows else { return true };
            if let Some(&(_, seen)) = traced.iter().find(|(d, _)| *d == w) {
                return seen;
            }
            let end = s.point.position + to_world * (w * (t * shrink)).as_vec3();
            let seen = bvh.segment_visible(s.shadow_origin, end);
            traced.push((w, seen));
            seen
        };
        // Without shadows (`visible` always true) this is `integrate_polygon`, bit for bit.
        let mut mc = |brdf: &dyn Brdf, radiance: &dyn Fn(DVec3) -> f64| {
            integrate_polygon_visible(brdf, wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, radiance, &mut visible).value
        };
        if let Some(Some((tex, frame))) = textures.get(li) {
            // Radiance at the polygon point `x` (local frame, relative to the shading point).
            let at = |x: DVec3, c: usize| {
                let w = s.point.position + to_world * x.as_vec3();
                f64::from(tex.sample(frame.uv(w), 0.0)[c])
            };
            let mut rgb = Vec3::ZERO;
            for c in 0..3 {
                let radiance = |x: DVec3| at(x, c);
                let n = mc(&ggx, &radiance);
                let f = mc(&SchlickMoment(&ggx), &radiance);
                let d = mc(&Lambert, &radiance);
                rgb[c] = (f64::from(f0[c]) * n
                    + f64::from(1.0 - f0[c]) * f
                    + f64::from(s.material.diffuse_color()[c]) * d) as f32;
            }
            out += l.light.radiance * rgb;
            continue;
        }
        let one = |_: DVec3| 1.0;
        let norm = mc(&ggx, &one) as f32;
        let fres = mc(&SchlickMoment(&ggx), &one) as f32;
        // Exact when nothing can be occluded; a shadowed form factor has no closed form here.
        let diffuse = if shadows.is_some() { mc(&Lambert, &one) as f32 } else { lambert_form_factor(&v) as f32 };
        let spec = f0 * norm + (Vec3::ONE - f0) * fres;
        out += l.light.radiance * (spec + s.material.diffuse_color() * diffuse);
    }
    out
}

/// The background worker: give it [`Job`]s, read [`Images`].
pub struct Reference {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
    /// The generation being asked for: a pass of an older one stops early.
    generation: AtomicU64,
}

#[derive(Default)]
struct State {
    job: Option<(u64, Arc<Job>)>,
    output: Option<(u64, Arc<Images>)>,
    running: bool,
    quit: bool,
}

impl Reference {
    /// Starts the worker with `threads` rayon threads; `notify` is called after every pass
    /// (to request a repaint).
    #[must_use]
    pub fn new(threads: usize, notify: Box<dyn Fn() + Send + Sync>) -> Self {
        let shared = Arc::new(Shared {
            state: Mutex::new(State::default()),
            wake: Condvar::new(),
            generation: AtomicU64::new(0),
        });
        let worker = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("ltc-demo reference".into())
            .spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build();
                match pool {
                    Ok(pool) => pool.install(|| run(&worker, &*notify)),
                    Err(_) => run(&worker, &*notify),
                }
            })
            .ok();
        Self { shared, thread }
    }

    /// Replaces the job (accumulation restarts).
    pub fn submit(&self, job: Job) {
        let mut st = self.shared.state.lock().unwrap_or_else(PoisonError::into_inner);
        let generation = self.shared.generation.fetch_add(1, Ordering::SeqCst) + 1;
        st.job = Some((generation, Arc::new(job)));
        st.output = None;
        st.running = true;
        self.shared.wake.notify_all();
    }

    /// Pauses (drops the job; the last images stay readable until the next submit).
    pub fn pause(&self) {
        let mut st = self.shared.state.lock().unwrap_or_else(PoisonError::into_inner);
        if st.job.take().is_some() {
            self.shared.generation.fetch_add(1, Ordering::SeqCst);
        }
        st.running = false;
    }

    /// The latest images of the current job.
    #[must_use]
    pub fn images(&self) -> Option<Arc<Images>> {
        let st = self.shared.state.lock().unwrap_or_else(PoisonError::into_inner);
        st.output.as_ref().map(|(_, i)| Arc::clone(i))
    }

    /// Whether a job is still accumulating.
    #[must_use]
    pub fn is_running(&self) -> bool {
        self.shared.state.lock().map(|s| s.running).unwrap_or(false)
    }
}

impl Drop for Reference {
    fn drop(&mut self) {
        if let Ok(mut st) = self.shared.state.lock() {
            st.quit = true;
            st.job = None;
        }
        self.shared.generation.fetch_add(1, Ordering::SeqCst);
        self.shared.wake.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(shared: &Shared, notify: &(dyn Fn() + Send + Sync)) {
    let mut current: Option<Current> = None;
    loop {
        let job = {
            let mut st = shared.state.lock().unwrap_or_else(PoisonError::into_inner);
            loop {
                if st.quit {
                    return;
                }
                match &st.job {
                    Some((g, job)) if current.as_ref().is_none_or(|c| c.0 != *g) => break Some((*g, Arc::clone(job))),
                    Some(_) if current.as_ref().is_some_and(|c| c.3.passes < c.1.max_passes.min(MAX_PASSES)) => {
                        break None;
                    }
                    _ => {
                        st.running = false;
                        st = shared.wake.wait(st).unwrap_or_else(PoisonError::into_inner);
                    }
                }
            }
        };
        if let Some((g, job)) = job {
            let t = Instant::now();
            let (prep, mut images) = setup(&job);
            images.setup_ms = t.elapsed().as_secs_f64() * 1e3;
            if shared.generation.load(Ordering::SeqCst) != g {
                continue;
            }
            publish(shared, g, &images);
            current = Some((g, job, prep, images));
            notify();
            continue;
        }
        let Some((g, job, prep, images)) = current.as_mut() else { continue };
        let g = *g;
        let t = Instant::now();
        // A newer job: give up this pass.
        if !accumulate_pass(job, prep, images, &|| shared.generation.load(Ordering::Relaxed) != g) {
            continue;
        }
        images.pass_ms = t.elapsed().as_secs_f64() * 1e3;
        publish(shared, g, images);
        notify();
    }
}

/// One pass over every pixel: its ground-truth estimate joins the mean and, with shadows, its
/// ratio-estimator sums join theirs and the LTC twin is reshaded from them. Gives up (returns
/// `false`, nothing changed) where `cancelled()` says so before a row.
fn accumulate_pass(job: &Job, prep: &mut Prepared, images: &mut Images, cancelled: &(dyn Fn() -> bool + Sync)) -> bool {
    let pass = images.passes;
    let w = images.width as usize;
    let tables = Tables { ggx: &job.table, diffuse: None };
    let shadows = job.shadows.then_some(&prep.bvh);
    let Prepared { surfaces, textures, twin, .. } = &*prep;
    let rows: Option<Vec<Row>> = (0..images.height as usize)
        .into_par_iter()
        .map(|y| {
            if cancelled() {
                return None;
            }
            Some(
                (0..w)
                    .map(|x| {
                        let i = y * w + x;
                        let Some(s) = &surfaces[i] else { return (Vec3::ZERO, Vec::new()) };
                        let gt = ground_truth_pass(s, &job.scene, textures, shadows, i, pass);
                        let sums = shadows.map_or_else(Vec::new, |bvh| {
                            twin_shadow_sums(s, &job.scene, bvh, &twin[i], tables, i, pass)
                        });
                        (gt, sums)
                    })
                    .collect(),
            )
        })
        .collect();
    let Some(rows) = rows else { return false };
    let p = pass as f32;
    for (i, (c, sums)) in rows.into_iter().flatten().enumerate() {
        images.ground_truth[i] = (images.ground_truth[i] * p + c) / (p + 1.0);
        let l = f64::from(c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
        images.lum_sq[i] += l * l;
        if sums.is_empty() {
            continue;
        }
        let acc = &mut prep.sums[i];
        for (a, s) in acc.iter_mut().zip(&sums) {
            for k in 0..2 {
                a.numerator[k] += s.numerator[k];
                a.denominator[k] += s.denominator[k];
            }
            a.rays += s.rays;
            a.blocked += s.blocked;
        }
        // `setup`'s sum, bit for bit, while no ray of the pixel has been blocked.
        images.ltc[i] = acc.iter().zip(&prep.twin[i]).map(|(a, t)| a.ratio().apply(*t).total()).sum();
    }
    images.passes += 1;
    true
}

/// One pass's ratio-estimator sums at one surface point for every light of the scene (`twin`:
/// their unshadowed LTC twins): [`SHADOW_SAMPLES_PER_PASS`] shadow rays per light (a shape light
/// through [`shape_shadow_sums`]), seeded per pixel, light and pass as the GPU seeds frame `pass`
/// of its accumulation ([`pixel_seed`]). Lights the twin gets nothing from get the default
/// (nothing blocked).
fn twin_shadow_sums(
    s: &Surface,
    scene: &Scene,
    bvh: &Bvh,
    twin: &[Shaded],
    tables: Tables<'_>,
    pixel: usize,
    pass: u32,
) -> Vec<ShadowSums> {
    // Aimed from the offset origin at the light point the estimator's ray (from `o`, the shading
    // point) ends at, as ltc-render's CPU twin's: offsetting the origin must not carry the ray
    // past the light into its own emissive geometry.
    let visible = |o: Vec3, d: Vec3, t_max: f32| bvh.segment_visible(s.shadow_origin, o + d * t_max);
    scene
        .lights
        .iter()
        .zip(twin)
        .enumerate()
        .map(|(li, (l, t))| {
            if *t == Shaded::default() {
                return ShadowSums::default();
            }
            let seed = pixel_seed(pass, pixel as u32, li as u32);
            let sampling = ShadowSampling { samples: SHADOW_SAMPLES_PER_PASS, seed };
            // A shape light through its own sampler; a textured light by the ratio of its
            // untextured polygon (both as ltc-render's CPU twin). Inputs that `shade` (or
            // `shade_shape`) accepted pass validation; an error leaves the light unshadowed.
            match l.shape_light() {
                Some(shape) => shape_shadow_sums(&s.point, &shape, &s.material, tables, sampling, visible),
                None => shadow_sums(&s.point, &l.light, &s.material, tables, sampling, visible),
            }
            .unwrap_or_default()
        })
        .collect()
}

fn publish(shared: &Shared, generation: u64, images: &Images) {
    let mut st = shared.state.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((g, job)) = &st.job
        && *g == generation
    {
        st.running = images.passes < job.max_passes.min(MAX_PASSES);
        st.output = Some((generation, Arc::new(images.clone())));
    }
}

/// The prefiltered texture of every textured light, masked by its polygon (as the GPU's).
fn light_textures(scene: &Scene) -> LightTextures {
    scene
        .lights
        .iter()
        .map(|l| {
            let t = l.texture.as_ref()?;
            let im = scene.light_images.get(t.image)?;
            let (w, h) = (im.width as usize, im.height as usize);
            let mask = polygon_mask(&l.light.polygon, &t.frame, w, h);
            LightTexture::prefilter(w, h, &im.texels, Some(&mask)).ok().map(|p| (p, t.frame))
        })
        .collect()
}

/// Traces the primary rays and shades the LTC twin (unshadowed: with shadows the passes scale it).
fn setup(job: &Job) -> (Prepared, Images) {
    let scene = &job.scene;
    let bvh = Bvh::new(scene);
    let textures = light_textures(scene);
    let (w, h) = (job.width, job.height);
    let tables = Tables { ggx: &job.table, diffuse: None };
    // Per pixel: the surface, the twin per light (kept with shadows only), the emission.
    let px: Vec<(Option<Surface>, Vec<Shaded>, Vec3)> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let (o, d) = job.camera.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), w, h);
            match trace(scene, &bvh, &textures, o, d, job.show_lights) {
                Traced::Background => (None, Vec::new(), job.background),
                Traced::Light(c) => (None, Vec::new(), c),
                Traced::Surface(s) => {
                    let twin = scene
                        .lights
                        .iter()
                        .zip(&textures)
                        .map(|(l, t)| match (t, l.shape_light()) {
                            (_, Some(shape)) => {
                                ltc_core::shapes::shade_shape(&s.point, &shape, &s.material, tables, job.options)
                            }
                            (Some((tex, frame)), None) => {
                                shade_textured(&s.point, &l.light, frame, tex, &s.material, tables, job.options)
                            }
                            (None, None) => shade(&s.point, &l.light, &s.material, tables, job.options),
                        })
                        .collect();
                    (Some(s), twin, s.emission)
                }
            }
        })
        .collect();
    let n = px.len();
    let images = Images {
        width: w,
        height: h,
        ltc: px.iter().map(|p| p.1.iter().map(Shaded::total).sum()).collect(),
        ground_truth: vec![Vec3::ZERO; n],
        lum_sq: vec![0.0; n],
        emitted: px.iter().map(|p| p.2).collect(),
        surface: px.iter().map(|p| p.0.is_some()).collect(),
        passes: 0,
        setup_ms: 0.0,
        pass_ms: 0.0,
    };
    let (surfaces, twin): (Vec<_>, Vec<_>) =
        px.into_iter().map(|(s, t, _)| (s, if job.shadows { t } else { Vec::new() })).unzip();
    let sums = twin.iter().map(|t| vec![ShadowSums::default(); t.len()]).collect();
    (Prepared { surfaces, textures, bvh, twin, sums }, images)
}

enum Traced {
    Background,
    Light(Vec3),
    Surface(Surface),
}

fn trace(scene: &Scene, bvh: &Bvh, textures: &LightTextures, o: Vec3, d: Vec3, show_lights: bool) -> Traced {
    let hit = bvh.intersect(o, d);
    let mut t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
    let mut light = None;
    if show_lights {
        for (l, tex) in scene.lights.iter().zip(textures).filter(|(l, _)| l.visible) {
            // Spheres, lines and tubes face the eye (as the GPU draws them).
            let facing = l.shape.as_ref().and_then(|s| ltc_render::scene::facing_outline(s, o));
            let v = facing.as_deref().unwrap_or(l.light.polygon.vertices());
            for k in 1..v.len() - 1 {
                if let Some((t, _)) = ray_triangle(o, d, [v[0], v[k], v[k + 1]])
                    && t < t_hit
                {
                    t_hit = t;
                    let front = l.light.polygon.normal().dot(d) < 0.0;
                    // A textured light shows its finest level (as the GPU's).
                    let radiance = match tex {
                        Some((p, frame)) => l.light.radiance * p.sample(frame.uv(o + d * t), 0.0),
                        None => l.light.radiance,
                    };
                    light = Some(if front || l.light.two_sided { radiance } else { Vec3::ZERO });
                }
            }
        }
    }
    if let Some(c) = light {
        return Traced::Light(c);
    }
    let Some(hit) = hit else { return Traced::Background };
    let tri = &bvh.triangles()[hit.triangle];
    let mat = &scene.materials[tri.material];
    let w = Vec3::new(1.0 - hit.barycentrics.x - hit.barycentrics.y, hit.barycentrics.x, hit.barycentrics.y);
    let mut n = (tri.n[0] * w.x + tri.n[1] * w.y + tri.n[2] * w.z).normalize_or_zero();
    let geo = tri.geometric_normal();
    if geo.dot(d) >= 0.0 {
        if !mat.double_sided {
            return Traced::Background; // culled back face
        }
        n = -n;
    }
    let uv = tri.uv[0] * w.x + tri.uv[1] * w.y + tri.uv[2] * w.z;
    let tex = |i: Option<usize>, srgb: bool| {
        i.and_then(|i| scene.textures.get(i)).map_or(Vec4::ONE, |t| sample_texture(t, uv, srgb))
    };
    let base = mat.base_color * tex(mat.base_color_texture, true);
    let mr = tex(mat.metallic_roughness_texture, false);
    let material = Material {
        base_color: base.truncate(),
        metallic: (mat.metallic * mr.z).clamp(0.0, 1.0),
        roughness: (mat.roughness * mr.y).clamp(0.0, 1.0),
        dielectric_f0: mat.dielectric_f0,
    };
    let emission = mat.emissive * tex(mat.emissive_texture, true).truncate();
    let p = o + d * hit.t;
    let side = if geo.dot(d) < 0.0 { 1.0 } else { -1.0 };
    let shadow_origin = p + geo.normalize_or_zero() * side * (1e-4 * (1.0 + p.abs().max_element()));
    let point = ShadingPoint { position: p, normal: n, view: -d };
    Traced::Surface(Surface { point, material, emission, shadow_origin })
}

fn sample_texture(tex: &Texture, uv: Vec2, srgb: bool) -> Vec4 {
    let x = uv.x * tex.width as f32 - 0.5;
    let y = uv.y * tex.height as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |xi: f32, yi: f32| {
        let xi = (xi as i64).rem_euclid(i64::from(tex.width)) as usize;
        let yi = (yi as i64).rem_euclid(i64::from(tex.height)) as usize;
        let o = (yi * tex.width as usize + xi) * 4;
        let c = &tex.rgba8[o..o + 4];
        let f = |k: usize| {
            let v = f32::from(c[k]) / 255.0;
            if srgb && k < 3 { decode_srgb(v) } else { v }
        };
        Vec4::new(f(0), f(1), f(2), f(3))
    };
    let top = at(x0, y0).lerp(at(x0 + 1.0, y0), fx);
    let bottom = at(x0, y0 + 1.0).lerp(at(x0 + 1.0, y0 + 1.0), fx);
    top.lerp(bottom, fy)
}

/// False colour for `x ∈ [0, 1]` (dark blue → blue → green → yellow → red).
#[must_use]
pub fn false_color(x: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] =
        [[0.05, 0.05, 0.35], [0.1, 0.4, 0.95], [0.2, 0.85, 0.3], [0.98, 0.85, 0.1], [0.85, 0.1, 0.05]];
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 1.0 } * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    let c: [f32; 3] = std::array::from_fn(|k| STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k]));
    c.map(|v| (v * 255.0 + 0.5) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_render::PbrMaterial;

    /// A floor and a light: the ground truth converges to the LTC within a few percent, and
    /// the worker's output stays finite.
    #[test]
    fn ground_truth_agrees_with_ltc_on_a_lit_floor() {
        let mut scene = Scene::new("floor");
        let mesh = ltc_render::Mesh {
            positions: vec![
                Vec3::new(-2.0, 0.0, -2.0),
                Vec3::new(-2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, -2.0),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![Vec2::ZERO; 4],
            tangents: None,
            indices: vec![0, 1, 2, 0, 2, 3],
        };
        let m = scene.add_mesh(mesh);
        let mat = scene.add_material(PbrMaterial::new(Vec3::splat(0.7), 0.0, 0.5));
        scene.add_instance(m, mat, glam::Mat4::IDENTITY);
        scene.add_rect_light(Vec3::new(0.0, 1.0, 0.0), Vec3::X * 0.4, Vec3::Z * 0.4, Vec3::splat(5.0), false).unwrap();
        let job = Job {
            scene: Arc::new(scene),
            camera: Camera::look_at(Vec3::new(0.0, 1.5, 2.5), Vec3::ZERO, Vec3::Y, 0.9),
            width: 16,
            height: 12,
            options: ShadeOptions::default(),
            table: Arc::new(ltc_core::defaults::ggx().clone()),
            show_lights: true,
            background: Vec3::ZERO,
            max_passes: MAX_PASSES,
            shadows: false,
        };
        let (mut prep, mut images) = setup(&job);
        for _ in 0..16 {
            assert!(accumulate_pass(&job, &mut prep, &mut images, &|| false));
        }
        let (errors, stats) = images.relative_error();
        assert!(stats.pixels > 50, "{stats:?}");
        assert!(errors.iter().flatten().all(|e| e.is_finite()));
        assert!(stats.mean < 0.05, "{stats:?}");
    }

    /// A constant texture of 1 changes neither the LTC twin nor (within its noise) the ground
    /// truth: the texture plumbing (frames, masks, per-channel integrals) is neutral.
    #[test]
    fn constant_light_texture_is_neutral() {
        let mut scene = Scene::new("floor");
        let mesh = ltc_render::Mesh {
            positions: vec![
                Vec3::new(-2.0, 0.0, -2.0),
                Vec3::new(-2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, -2.0),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![Vec2::ZERO; 4],
            tangents: None,
            indices: vec![0, 1, 2, 0, 2, 3],
        };
        let m = scene.add_mesh(mesh);
        let mat = scene.add_material(PbrMaterial::new(Vec3::splat(0.7), 0.0, 0.4));
        scene.add_instance(m, mat, glam::Mat4::IDENTITY);
        scene.add_rect_light(Vec3::new(0.0, 1.0, 0.0), Vec3::X * 0.4, Vec3::Z * 0.3, Vec3::splat(5.0), false).unwrap();
        let mut textured = scene.clone();
        let image = textured.add_light_image(ltc_render::scene::LightImage {
            width: 8,
            height: 8,
            texels: vec![Vec3::ONE; 64],
            name: "one".into(),
        });
        textured.lights[0] = textured.lights[0].clone().with_texture(image);
        let job = |scene: Scene| Job {
            scene: Arc::new(scene),
            camera: Camera::look_at(Vec3::new(0.0, 1.5, 2.5), Vec3::ZERO, Vec3::Y, 0.9),
            width: 12,
            height: 9,
            options: ShadeOptions::default(),
            table: Arc::new(ltc_core::defaults::ggx().clone()),
            show_lights: true,
            background: Vec3::ZERO,
            max_passes: MAX_PASSES,
            shadows: false,
        };
        let (plain, textured) = (job(scene), job(textured));
        let (Prepared { surfaces: sp, textures: tp, .. }, ip) = setup(&plain);
        let (Prepared { surfaces: st, textures: tt, .. }, it) = setup(&textured);
        assert!(tp[0].is_none() && tt[0].is_some());
        for (a, b) in ip.ltc.iter().zip(&it.ltc) {
            assert!((*a - *b).abs().max_element() <= 1e-3 * a.max_element().max(1e-3), "{a} vs {b}");
        }
        let (mut ga, mut gb) = (0.0, 0.0);
        for (i, (a, b)) in sp.iter().zip(&st).enumerate() {
            if let (Some(a), Some(b)) = (a, b) {
                ga += ground_truth_pass(a, &plain.scene, &tp, None, i, 0).x;
                gb += ground_truth_pass(b, &textured.scene, &tt, None, i, 0).x;
            }
        }
        // Same seeds, same samples; only the Lambert part differs (exact vs Monte Carlo).
        assert!((ga - gb).abs() < 0.03 * ga, "{ga} vs {gb}");
    }

    /// `bench::half_plane_scene` (ltc-render's shadow tests' scene: a floor under a 1 × 1 light
    /// at y = 2, x, z ∈ [−0.5, 0.5], the eye below y = 1 looking down) at roughness 1, with an
    /// occluder plane at y = 1 over `occluder`, as a reference job of `W × H` pixels.
    fn half_plane_job(occluder: Option<(f32, f32)>, shadows: bool) -> Job {
        let scene = ltc_render::bench::half_plane_scene(occluder, 1.0);
        Job {
            camera: scene.camera.expect("the bench scene has a camera"),
            scene: Arc::new(scene),
            width: 32,
            height: 24,
            options: ShadeOptions::default(),
            table: Arc::new(ltc_core::defaults::ggx().clone()),
            show_lights: false,
            background: Vec3::ZERO,
            max_passes: MAX_PASSES,
            shadows,
        }
    }

    /// `passes` passes of `job`, as the worker runs them.
    fn accumulate(job: &Job, passes: u32) -> (Prepared, Images) {
        let (mut prep, mut images) = setup(job);
        for _ in 0..passes {
            assert!(accumulate_pass(job, &mut prep, &mut images, &|| false));
        }
        (prep, images)
    }

    /// Shadows in the reference views, under an occluder at y = 1 over x ≤ 0: the floor point at
    /// x sees the light (x_l ∈ [−0.5, 0.5]) through y = 1 at (x + x_l)/2, so from x < −0.5 the
    /// occluder hides all of it (umbra), from x > 0.5 none of it, and from x = 0 about half. The
    /// lit side is the unshadowed job's, the umbra black in both views, the penumbra darker, and
    /// the shadowed twin agrees with the shadowed ground truth band by band; with shadows off the
    /// occluder changes nothing.
    #[test]
    fn shadows_darken_both_reference_views_under_a_half_plane() {
        const PASSES: u32 = 256;
        let occluder = Some((-3.0, 0.0));
        let (prep, shadowed) = accumulate(&half_plane_job(occluder, true), PASSES);
        let (_, open) = accumulate(&half_plane_job(occluder, false), PASSES);
        assert!(shadowed.surface.iter().all(|s| *s), "every pixel shows the floor");
        let lum = |c: Vec3| f64::from(c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
        let p = f64::from(PASSES);
        // The variance of the shadowed ground truth's mean luminance at pixel i.
        let var = |i: usize| (shadowed.lum_sq[i] / p - lum(shadowed.ground_truth[i]).powi(2)).max(0.0) / (p - 1.0);
        // Per 0.1-wide band of the penumbra x ∈ [−0.55, 0.55] (2 columns): sums of the twin, the
        // ground truth and its variance, the unshadowed twin's specular part, and the unshadowed
        // twin's absolute error.
        #[derive(Clone, Copy, Default, Debug)]
        struct Band {
            t: f64,
            g: f64,
            var: f64,
            spec: f64,
            fit: f64,
        }
        let mut bands = [Band::default(); 11];
        let (mut lit, mut umbra, mut lit_g, mut lit_g0, mut lit_var, mut worst_z) = (0, 0, 0.0, 0.0, 0.0, 0.0f64);
        let mut darkest = 0.0f64;
        for i in 0..shadowed.ltc.len() {
            let x = prep.surfaces[i].as_ref().map_or(f32::NAN, |s| s.point.position.x);
            let (t, g) = (lum(shadowed.ltc[i]), lum(shadowed.ground_truth[i]));
            let (t0, g0) = (lum(open.ltc[i]), lum(open.ground_truth[i]));
            if x > 0.55 {
                // (a) Nothing is occluded: the twin is `shade()`'s, bit for bit.
                lit += 1;
                assert_eq!(shadowed.ltc[i], open.ltc[i], "lit twin at x = {x}");
                (lit_g, lit_g0, lit_var) = (lit_g + g, lit_g0 + g0, lit_var + var(i));
                worst_z = worst_z.max((g - g0).abs() / var(i).sqrt());
            } else if x < -0.55 {
                // (b) Every shadow ray is blocked: exactly black in both views.
                umbra += 1;
                assert_eq!((shadowed.ltc[i], shadowed.ground_truth[i]), (Vec3::ZERO, Vec3::ZERO), "umbra at x = {x}");
                assert!(g0 > 0.0);
            } else {
                if x < -0.2 {
                    // (b) Over 70% of the light is hidden from here.
                    darkest = darkest.max(g / g0);
                }
                let b = &mut bands[(((x + 0.55) / 0.1) as usize).min(10)];
                b.t += t;
                b.g += g;
                b.var += var(i);
                b.spec += lum(prep.twin[i][0].specular);
                b.fit += (t0 - g0).abs();
            }
        }
        assert!(lit >= 64 && umbra >= 64, "{lit} lit, {umbra} umbra pixels");
        // (a) The lit side's ground truth differs from the unshadowed one only by the Lambert
        // part's Monte Carlo error (the GGX parts draw the same samples and see nothing
        // occluded, so they agree bit for bit; the unshadowed Lambert part is exact). That part
        // carries ~99% of the light here, so the ground truth's own σ is its σ: 4σ over the side.
        let lit_err = (lit_g - lit_g0).abs() / lit_g0;
        let lit_sigma = lit_var.sqrt() / lit_g0;
        println!("lit side: {lit} px, |Δ| {lit_err:.2e} (σ {lit_sigma:.2e}), worst pixel {worst_z:.1}σ");
        assert!(lit_err <= 4.0 * lit_sigma, "lit side {lit_err} vs σ {lit_sigma}");
        assert!(worst_z <= 5.0, "a lit pixel {worst_z}σ off");
        // (b) Clearly darker where most of the light is hidden (~0.3 of it seen at x = −0.2).
        println!("penumbra x < −0.2: at most {darkest:.3} of the unshadowed ground truth");
        assert!(darkest < 0.5, "{darkest}");
        // (c) The ratio estimator's limit is `shade()` × the LTC-weighted visible fraction of
        // each lobe. For the Lambert diffuse (the identity LTC is the cosine) that is exact; the
        // specular lobe's fraction may differ from the BRDF-weighted one, by at most its
        // unshadowed value (both fractions lie in [0, 1]: ~1.3% of the light at roughness 1).
        // On top: the LTC's unshadowed error (at most the unshadowed twin's absolute error per
        // pixel), the noise (4σ of the ground truth's, ×√2 for the twin's, taken alike), and the
        // ratio's O(1/N) bias for N = 2048 rays, below the noise.
        // Near the umbra the specular's possible share exceeds the value itself (band 0's bound
        // was 193%: checked, but it says nothing), so the bound must be informative — under
        // 10% — over the rest of the penumbra: at least 8 of the 11 bands (measured: bands 3–10).
        let mut informative = 0;
        for (k, b) in bands.iter().enumerate() {
            let err = (b.t - b.g).abs() / b.g;
            let bound = (b.spec + b.fit + 4.0 * std::f64::consts::SQRT_2 * b.var.sqrt()) / b.g;
            println!("band {k}: twin {:.4} ground truth {:.4}: |Δ| {err:.2e} ≤ {bound:.2e}", b.t, b.g);
            assert!(b.g > 0.0 && err <= bound, "band {k}: {b:?}: {err} > {bound}");
            informative += usize::from(bound < 0.1);
        }
        assert!(informative >= 8, "only {informative} bands with a bound under 10%");
        // (d) Without shadows the occluder changes nothing (both views stay unshadowed, the
        // Lambert part exact) and no shadow state is kept; with shadows and no occluder the twin
        // is unchanged, bit for bit.
        let (prep, off) = accumulate(&half_plane_job(occluder, false), 4);
        let (_, none) = accumulate(&half_plane_job(None, false), 4);
        let (_, none_on) = accumulate(&half_plane_job(None, true), 4);
        assert!(prep.twin.iter().all(Vec::is_empty) && prep.sums.iter().all(Vec::is_empty));
        assert_eq!((&off.ltc, &off.ground_truth), (&none.ltc, &none.ground_truth));
        assert_eq!(none_on.ltc, none.ltc);
    }

    /// [`half_plane_job`] with its quad light replaced by a sphere light of radius 0.4 at the
    /// quad's centre (y = 2, the same radiance).
    fn half_plane_sphere_job(occluder: Option<(f32, f32)>, shadows: bool) -> Job {
        let mut job = half_plane_job(occluder, shadows);
        let mut scene = (*job.scene).clone();
        scene.lights.clear();
        let sphere = ltc_core::shapes::Sphere::try_new(Vec3::new(0.0, 2.0, 0.0), 0.4).expect("a valid sphere");
        let shape = ltc_core::shapes::Shape::Sphere(sphere);
        scene.add_light(ltc_render::AreaLight::from_shape(ltc_core::shapes::ShapeLight {
            shape,
            radiance: Vec3::splat(6.0),
            two_sided: false,
        }));
        job.scene = Arc::new(scene);
        job
    }

    /// Shape-light shadows in the reference views: the sphere of [`half_plane_sphere_job`] under
    /// the occluder at y = 1 over x ≤ 0. The floor point at x sees the sphere (centre (0, 2, 0),
    /// radius 0.4, angular radius ≈ 0.2 rad) through a spot on y = 1 whose x-extent is about
    /// x/2 ± 0.22 (x/2 − 0.006 … at x = 0.45, whatever z), so from x < −0.45 the occluder hides it
    /// all (umbra), from x > 0.45 none of it. With a margin: lit side x > 0.5, umbra x < −0.5,
    /// the penumbra between. The lit side is the unshadowed job's in both views, bit for bit, the
    /// umbra black in both, the penumbra darker, and the shadowed twin (`shade_shape` × the ratio
    /// of `shape_shadow_sums`) agrees with the shadowed ground truth (`shadowed_shape_integral`)
    /// band by band; with shadows off the occluder changes nothing.
    #[test]
    fn shadows_darken_both_reference_views_under_a_half_plane_for_a_sphere_light() {
        const PASSES: u32 = 256;
        let occluder = Some((-3.0, 0.0));
        let (prep, shadowed) = accumulate(&half_plane_sphere_job(occluder, true), PASSES);
        let (_, open) = accumulate(&half_plane_sphere_job(occluder, false), PASSES);
        assert!(prep.twin.iter().all(|t| t.len() == 1), "one light, the sphere");
        assert!(shadowed.surface.iter().all(|s| *s), "every pixel shows the floor");
        let lum = |c: Vec3| f64::from(c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
        let p = f64::from(PASSES);
        // The variance of a ground truth's mean luminance at pixel i.
        let var = |im: &Images, i: usize| (im.lum_sq[i] / p - lum(im.ground_truth[i]).powi(2)).max(0.0) / (p - 1.0);
        // Per 0.1-wide band of the penumbra x ∈ [−0.5, 0.5] (2 to 3 columns): sums of the twin,
        // the ground truth, its variance and the unshadowed one's, the unshadowed twin's specular
        // part, and the unshadowed twin's absolute difference from the unshadowed ground truth.
        #[derive(Clone, Copy, Default, Debug)]
        struct Band {
            t: f64,
            g: f64,
            var: f64,
            var0: f64,
            spec: f64,
            fit: f64,
        }
        let mut bands = [Band::default(); 10];
        let (mut lit, mut umbra, mut darkest) = (0, 0, 0.0f64);
        for i in 0..shadowed.ltc.len() {
            let x = prep.surfaces[i].as_ref().map_or(f32::NAN, |s| s.point.position.x);
            let (t, g) = (lum(shadowed.ltc[i]), lum(shadowed.ground_truth[i]));
            let (t0, g0) = (lum(open.ltc[i]), lum(open.ground_truth[i]));
            if x > 0.5 {
                // (a) Nothing is occluded: the twin is `shade_shape`'s and the ground truth
                // `shape_integral`'s (same frame, same samples, every one seen), bit for bit.
                lit += 1;
                assert_eq!(shadowed.ltc[i], open.ltc[i], "lit twin at x = {x}");
                assert_eq!(shadowed.ground_truth[i], open.ground_truth[i], "lit ground truth at x = {x}");
            } else if x < -0.5 {
                // (b) Every shadow ray is blocked: exactly black in both views.
                umbra += 1;
                assert_eq!((shadowed.ltc[i], shadowed.ground_truth[i]), (Vec3::ZERO, Vec3::ZERO), "umbra at x = {x}");
                assert!(g0 > 0.0);
            } else {
                if x < -0.2 {
                    // (b) Most of the sphere is hidden from here.
                    darkest = darkest.max(g / g0);
                }
                let b = &mut bands[(((x + 0.5) / 0.1) as usize).min(9)];
                b.t += t;
                b.g += g;
                b.var += var(&shadowed, i);
                b.var0 += var(&open, i);
                b.spec += lum(prep.twin[i][0].specular);
                b.fit += (t0 - g0).abs();
            }
        }
        assert!(lit >= 64 && umbra >= 64, "{lit} lit, {umbra} umbra pixels");
        // (b) Clearly darker where most of the light is hidden (at x = −0.2 the spot spans
        // x ≈ −0.32 … 0.12, a small part of it past the occluder's edge).
        println!("sphere: {lit} lit, {umbra} umbra px; penumbra x < −0.2: at most {darkest:.3} of the unshadowed");
        assert!(darkest < 0.5, "{darkest}");
        // (c) As for the quad: the ratio estimator's limit is `shade_shape` × each lobe's
        // LTC-weighted visible fraction, exact for the Lambert diffuse (the identity LTC is the
        // cosine); the specular lobe's fraction may differ from the BRDF-weighted one by at most
        // its unshadowed value (both fractions in [0, 1]). On top: the LTC's unshadowed error,
        // at most the unshadowed twin's difference from the unshadowed ground truth plus that
        // ground truth's noise (its Lambert part is Monte Carlo for shapes, unlike a polygon's
        // exact one); the noise, 4σ of the shadowed ground truth's ×√2 for the twin's (taken
        // alike) and of the unshadowed one's; and the ratio's O(1/N) bias for N = 2048 rays,
        // below the noise.
        // As for the quad, the bound says nothing near the umbra (band 0: 11 400%); it must be
        // under 10% in at least 7 of the 10 bands (measured: bands 3–9).
        let mut informative = 0;
        for (k, b) in bands.iter().enumerate() {
            let err = (b.t - b.g).abs() / b.g;
            let bound = (b.spec + b.fit + 4.0 * (2.0 * b.var + b.var0).sqrt()) / b.g;
            println!(
                "sphere band {k}: twin {:.4} ground truth {:.4} (specular {:.4}, fit {:.4}): |Δ| {err:.2e} ≤ {bound:.2e}",
                b.t, b.g, b.spec, b.fit
            );
            assert!(b.g > 0.0 && err <= bound, "band {k}: {b:?}: {err} > {bound}");
            informative += usize::from(bound < 0.1);
        }
        assert!(informative >= 7, "only {informative} sphere bands with a bound under 10%");
        // (d) Without shadows the occluder changes nothing and no shadow state is kept; with
        // shadows and no occluder both views are unchanged, bit for bit.
        let (prep, off) = accumulate(&half_plane_sphere_job(occluder, false), 4);
        let (_, none) = accumulate(&half_plane_sphere_job(None, false), 4);
        let (_, none_on) = accumulate(&half_plane_sphere_job(None, true), 4);
        assert!(prep.twin.iter().all(Vec::is_empty) && prep.sums.iter().all(Vec::is_empty));
        assert_eq!((&off.ltc, &off.ground_truth), (&none.ltc, &none.ground_truth));
        assert_eq!((&none_on.ltc, &none_on.ground_truth), (&none.ltc, &none.ground_truth));
    }

    #[test]
    fn false_color_ends() {
        assert_eq!(false_color(0.0), [13, 13, 89]);
        assert_eq!(false_color(1.0), [217, 26, 13]);
        assert_eq!(false_color(f32::NAN), [217, 26, 13]);
    }
}
