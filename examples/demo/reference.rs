//! The reference views, computed on the CPU at a reduced resolution in a background thread:
//! per pixel, the primary ray's surface point is shaded twice, by ltc-core's [`shade()`] (the
//! Rust twin of the WGSL, with the demo's table) and by the Monte Carlo ground truth of
//! [`ltc_core::ground_truth`] (MIS of GGX and polygon sampling; the Lambert part exactly), which
//! is accumulated pass after pass. Both see the same points, so their difference is the LTC's
//! error alone, not rasterization's.
//!
//! Textured lights: the twin is ltc-core's `shade_textured` (prefiltered pyramid, one fetch per
//! lobe); the ground truth integrates the finest level of the same texture over the polygon, per
//! channel, with the Lambert part by Monte Carlo too.
//!
//! Materials are sampled like the GPU's (base colour, metallic-roughness and emissive
//! textures, bilinear, level 0) except normal maps, which the reference ignores.

use glam::{DVec3, Vec2, Vec3, Vec4};
use ltc_core::brdf::{Brdf, Ggx, Lambert, schlick_weight, view_dir};
use ltc_core::ground_truth::{Strategy, integrate_polygon, lambert_form_factor};
use ltc_core::shade::{LocalPolygon, shading_frame};
use ltc_core::texture::{LightTexture, TextureFrame, polygon_mask, shade_textured};
use ltc_core::{LtcTable, Material, ShadeOptions, ShadingPoint, Tables, shade};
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

/// The worker's current job: generation, job, traced surfaces and light textures, images.
type Current = (u64, Arc<Job>, (Vec<Option<Surface>>, LightTextures), Images);

/// MIS samples per strategy, per light, per pixel, per pass.
pub const SAMPLES_PER_PASS: usize = 8;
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
}

/// The accumulated reference images (linear radiance, rows top to bottom).
#[derive(Clone, Debug, Default)]
pub struct Images {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Reflected radiance by the LTC twin.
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

/// One Monte Carlo pass at one point: the specular ground truth plus the exact Lambert part.
fn ground_truth_pass(s: &Surface, scene: &Scene, textures: &LightTextures, pixel: usize, pass: u32) -> Vec3 {
    let (to_local, cos_theta) = shading_frame(s.point.normal, s.point.view);
    let wo = view_dir(f64::from(cos_theta));
    let ggx = Ggx::from_roughness(f64::from(s.material.roughness.clamp(0.0, 1.0)));
    let f0 = s.material.f0();
    let mut out = Vec3::ZERO;
    for (li, l) in scene.lights.iter().enumerate() {
        if let Some(shape) = l.shape_light() {
            // Disks, spheres, lines and tubes: ltc-core's shape ground truth (MIS of GGX and
            // the shape's own sampling), the Lambert part by Monte Carlo too.
            let local = ltc_core::shapes::LocalShape::new(&shape.shape, s.point.position, to_local).to_f64();
            let k = seed(pixel, li, pass);
            let gt = |brdf: &dyn ltc_core::brdf::Brdf| {
                ltc_core::ground_truth::shapes::shape_integral(brdf, wo, &local, shape.two_sided, SAMPLES_PER_PASS, k)
                    .value as f32
            };
            let spec = f0 * gt(&ggx) + (Vec3::ONE - f0) * gt(&SchlickMoment(&ggx));
            out += l.light.radiance * (spec + s.material.diffuse_color() * gt(&Lambert));
            continue;
        }
        let local = LocalPolygon::new(&l.light.polygon, s.point.position, to_local);
        if local.facing == 0.0 || (!l.light.two_sided && local.facing < 0.0) {
            continue;
        }
        let v: Vec<DVec3> = local.vertices().iter().map(|v| v.as_dvec3()).collect();
        let k = seed(pixel, li, pass);
        if let Some(Some((tex, frame))) = textures.get(li) {
            // Radiance at the polygon point `x` (local frame, relative to the shading point).
            let to_world = to_local.transpose();
            let at = |x: DVec3, c: usize| {
                let w = s.point.position + to_world * x.as_vec3();
                f64::from(tex.sample(frame.uv(w), 0.0)[c])
            };
            let mut rgb = Vec3::ZERO;
            for c in 0..3 {
                let radiance = |x: DVec3| at(x, c);
                let n = integrate_polygon(&ggx, wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, &radiance).value;
                let f = integrate_polygon(&SchlickMoment(&ggx), wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, &radiance)
                    .value;
                let d = integrate_polygon(&Lambert, wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, &radiance).value;
                rgb[c] = (f64::from(f0[c]) * n
                    + f64::from(1.0 - f0[c]) * f
                    + f64::from(s.material.diffuse_color()[c]) * d) as f32;
            }
            out += l.light.radiance * rgb;
            continue;
        }
        let one = |_: DVec3| 1.0;
        let norm = integrate_polygon(&ggx, wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, &one).value as f32;
        let fres =
            integrate_polygon(&SchlickMoment(&ggx), wo, &v, SAMPLES_PER_PASS, k, Strategy::Mis, &one).value as f32;
        let diffuse = lambert_form_factor(&v) as f32;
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
            let (surfaces, mut images) = setup(&job);
            images.setup_ms = t.elapsed().as_secs_f64() * 1e3;
            if shared.generation.load(Ordering::SeqCst) != g {
                continue;
            }
            publish(shared, g, &images);
            current = Some((g, job, surfaces, images));
            notify();
            continue;
        }
        let Some((g, job, (surfaces, textures), images)) = current.as_mut() else { continue };
        let t = Instant::now();
        let pass = images.passes;
        let w = images.width as usize;
        let rows: Option<Vec<Vec<Vec3>>> = (0..images.height as usize)
            .into_par_iter()
            .map(|y| {
                if shared.generation.load(Ordering::Relaxed) != *g {
                    return None; // a newer job: give up this pass
                }
                Some(
                    (0..w)
                        .map(|x| {
                            let i = y * w + x;
                            surfaces[i]
                                .as_ref()
                                .map_or(Vec3::ZERO, |s| ground_truth_pass(s, &job.scene, textures, i, pass))
                        })
                        .collect(),
                )
            })
            .collect();
        let Some(rows) = rows else { continue };
        let p = pass as f32;
        for (i, c) in rows.into_iter().flatten().enumerate() {
            images.ground_truth[i] = (images.ground_truth[i] * p + c) / (p + 1.0);
            let l = f64::from(c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
            images.lum_sq[i] += l * l;
        }
        images.passes += 1;
        images.pass_ms = t.elapsed().as_secs_f64() * 1e3;
        publish(shared, *g, images);
        notify();
    }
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

/// Traces the primary rays and shades the LTC twin.
fn setup(job: &Job) -> ((Vec<Option<Surface>>, LightTextures), Images) {
    let scene = &job.scene;
    let bvh = Bvh::new(scene);
    let textures = light_textures(scene);
    let (w, h) = (job.width, job.height);
    let tables = Tables { ggx: &job.table, diffuse: None };
    let px: Vec<(Option<Surface>, Vec3, Vec3)> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let (o, d) = job.camera.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), w, h);
            match trace(scene, &bvh, &textures, o, d, job.show_lights) {
                Traced::Background => (None, Vec3::ZERO, job.background),
                Traced::Light(c) => (None, Vec3::ZERO, c),
                Traced::Surface(s) => {
                    let ltc: Vec3 = scene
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
                        .map(|c| c.total())
                        .sum();
                    (Some(s), ltc, s.emission)
                }
            }
        })
        .collect();
    let n = px.len();
    let images = Images {
        width: w,
        height: h,
        ltc: px.iter().map(|p| p.1).collect(),
        ground_truth: vec![Vec3::ZERO; n],
        lum_sq: vec![0.0; n],
        emitted: px.iter().map(|p| p.2).collect(),
        surface: px.iter().map(|p| p.0.is_some()).collect(),
        passes: 0,
        setup_ms: 0.0,
        pass_ms: 0.0,
    };
    ((px.into_iter().map(|p| p.0).collect(), textures), images)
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
    let point = ShadingPoint { position: o + d * hit.t, normal: n, view: -d };
    Traced::Surface(Surface { point, material, emission })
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
        };
        let ((surfaces, textures), mut images) = setup(&job);
        for pass in 0..16 {
            for (i, s) in surfaces.iter().enumerate() {
                if let Some(s) = s {
                    let c = ground_truth_pass(s, &job.scene, &textures, i, pass);
                    let p = pass as f32;
                    images.ground_truth[i] = (images.ground_truth[i] * p + c) / (p + 1.0);
                }
            }
            images.passes += 1;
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
        };
        let (plain, textured) = (job(scene), job(textured));
        let ((sp, tp), ip) = setup(&plain);
        let ((st, tt), it) = setup(&textured);
        assert!(tp[0].is_none() && tt[0].is_some());
        for (a, b) in ip.ltc.iter().zip(&it.ltc) {
            assert!((*a - *b).abs().max_element() <= 1e-3 * a.max_element().max(1e-3), "{a} vs {b}");
        }
        let (mut ga, mut gb) = (0.0, 0.0);
        for (i, (a, b)) in sp.iter().zip(&st).enumerate() {
            if let (Some(a), Some(b)) = (a, b) {
                ga += ground_truth_pass(a, &plain.scene, &tp, i, 0).x;
                gb += ground_truth_pass(b, &textured.scene, &tt, i, 0).x;
            }
        }
        // Same seeds, same samples; only the Lambert part differs (exact vs Monte Carlo).
        assert!((ga - gb).abs() < 0.03 * ga, "{ga} vs {gb}");
    }

    #[test]
    fn false_color_ends() {
        assert_eq!(false_color(0.0), [13, 13, 89]);
        assert_eq!(false_color(1.0), [217, 26, 13]);
        assert_eq!(false_color(f32::NAN), [217, 26, 13]);
    }
}
