//! The CPU fallback: renders a [`Scene`] without a GPU through ltc-core's [`shade()`] (the Rust
//! twin of the shaders), with primary rays against the scene's [`Bvh`], in parallel over rows (rayon; the
//! image is the same on any thread count). Textures are sampled bilinearly from level 0 (no
//! mipmaps), so minified textures alias where the GPU's are filtered; otherwise the image is
//! the GPU's up to f32 rounding. Textured lights go through ltc-core's
//! [`ltc_core::texture::shade_textured`] with pyramids from
//! [`ltc_core::texture::LightTexture::prefilter`] (the CPU twins of the GPU's).
//!
//! [`render_shadowed`] adds area-light shadows for polygon lights: the ratio estimator of
//! [`ltc_core::shadow`] with shadow rays through the same [`Bvh`] ([`CpuShadows`]: samples per
//! pixel per light, seed), and for disk, sphere, line and tube lights the same estimator with
//! their own samplers ([`ltc_core::shadow::shape_shadow_sums`], as the GPU does); point lights cast hard shadows (one exact shadow ray each).
//!
//! [`render_monte_carlo`] is the competitor and the ground truth of both: the same primary hits,
//! materials and shadow rays, with each polygon light's reflected radiance estimated by Monte
//! Carlo of the true BRDF (no LTC), [`CpuMonteCarlo`] samples per pixel per light, and a
//! standard error per pixel.

use crate::RenderError;
use crate::bvh::{Bvh, ray_triangle};
use crate::image::HdrImage;
use crate::scene::{Scene, Texture};
use crate::settings::{DebugView, DiffuseModel, RenderSettings};
use crate::tonemap::decode_srgb;
use glam::{DVec2, DVec3, Vec2, Vec3, Vec4};
use ltc_core::brdf::{Brdf, DisneyDiffuse, Ggx, Lambert, schlick_weight, view_dir};
use ltc_core::ground_truth::PolygonSampler;
use ltc_core::ground_truth::shapes::{DirectionSampler, shape_sampler};
use ltc_core::rng::pcg4d;
use ltc_core::shade::{LocalPolygon, shading_frame};
use ltc_core::shadow::{SHADOW_RAY_SHRINK, ShadowSampling, ShadowSums, pixel_seed, shadow_sums, shape_shadow_sums};
use ltc_core::texture::{LightTexture, TextureFrame, polygon_mask, shade_textured};
use ltc_core::{Material, ShadeOptions, Shaded, ShadingPoint, Tables, shade};
use rayon::prelude::*;

fn sample(tex: &Texture, uv: Vec2, srgb: bool) -> Vec4 {
    let (w, h) = (tex.width as f32, tex.height as f32);
    let x = uv.x * w - 0.5;
    let y = uv.y * h - 0.5;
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

/// Most pixels [`render`] makes (8192², a 1 GiB HDR image): larger requests are a
/// [`RenderError::Limit`], not an allocation failure.
pub const MAX_PIXELS: u64 = 1 << 26;

/// Renders `scene` at `width × height` on the CPU: linear HDR radiance (apply
/// [`HdrImage::to_ldr`] for display). Uses ltc-core's default tables. With
/// [`RenderSettings::shadows`] it is [`render_shadowed`] with their samples, seed and denoiser
/// iterations, and as many frames as [`crate::Shadows::accumulate`]: the GPU's image for the same
/// settings once it has accumulated them, sample for sample.
///
/// # Errors
/// [`RenderError::Scene`] if [`Scene::validate`] fails (as [`crate::Renderer::prepare`]);
/// [`RenderError::Settings`] for a zero size or zero shadow samples; [`RenderError::Limit`]
/// beyond [`MAX_PIXELS`].
pub fn render(scene: &Scene, width: u32, height: u32, settings: &RenderSettings) -> Result<HdrImage, RenderError> {
    if let Some(s) = settings.shadows {
        let shadows = CpuShadows {
            samples: s.samples_per_pixel as usize,
            seed: s.seed,
            frames: s.accumulate.max(1),
            denoise: s.denoise,
        };
        return render_shadowed(scene, width, height, &RenderSettings { shadows: None, ..*settings }, &shadows);
    }
    render_with(scene, width, height, settings, Lighting::Ltc).map(|(image, _)| image)
}

/// The shadow settings of [`render_shadowed`] (CPU only; the GPU's live in [`RenderSettings`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CpuShadows {
    /// Shadow rays per pixel per area light (the ratio estimator's samples); at least 1.
    pub samples: usize,
    /// Seed: each pixel and light draws from its own sequence derived from it
    /// ([`ltc_core::shadow::pixel_seed`], the GPU pass's too).
    pub seed: u32,
    /// Still frames averaged, as the GPU's temporal accumulation ([`crate::Shadows::accumulate`])
    /// averages them: frame `k` draws with seed `seed + k`, and the frames' numerator and
    /// denominator sums are averaged apart ([`ltc_core::ShadowSums::mean`]) before their ratio
    /// is taken. 0 and 1: one frame.
    pub frames: u32,
    /// À-trous iterations of the denoiser (0: none), the twin of the GPU's
    /// ([`crate::Shadows::denoise`], `shaders/denoise.wgsl`): every area light's sums, over the
    /// whole image, filtered numerator and denominator apart with the same weights — the B3
    /// spline's 5 × 5 taps `2^i` pixels apart, guided by the shading normals (cosine^32), the
    /// distances to the eye and each lobe's visible fraction ([`crate::gpu::denoise_sigma`]) —
    /// before each pixel takes their ratio. Guide where a light polygon
    /// covers the surface: none (the GPU's G-buffer sees the surface behind it).
    pub denoise: u32,
}

impl Default for CpuShadows {
    fn default() -> Self {
        Self { samples: 16, seed: 0, frames: 1, denoise: 0 }
    }
}

/// [`render`] with area-light shadows: every polygon light's shading is multiplied, per lobe, by
/// the visible fraction the ratio estimator of [`ltc_core::shadow`] finds with `shadows.samples`
/// shadow rays through the scene's [`Bvh`] (Heitz, Hill & McGuire 2018). Pixels whose rays are
/// all unblocked are [`render`]'s, bit for bit. Textured lights get the ratio of their
/// untextured polygon (the texture's variation across the occluded part is ignored); shape
/// lights (disk, sphere, tube, line) take the same estimator with their own samplers
/// ([`ltc_core::shadow::shape_shadow_sums`], the GPU's twin: the same samples); a point
/// light's one shadow ray decides its light (a hard shadow, exact, as on the GPU). Same image on any thread
/// count (per-pixel seeds).
///
/// # Errors
/// As [`render`]; [`RenderError::Settings`] for zero samples.
pub fn render_shadowed(
    scene: &Scene,
    width: u32,
    height: u32,
    settings: &RenderSettings,
    shadows: &CpuShadows,
) -> Result<HdrImage, RenderError> {
    if shadows.samples == 0 {
        return Err(RenderError::Settings("shadow samples per pixel must be at least 1".into()));
    }
    render_with(scene, width, height, settings, Lighting::Shadowed(shadows)).map(|(image, _)| image)
}

/// The settings of [`render_monte_carlo`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CpuMonteCarlo {
    /// Samples (and so at most as many shadow rays) per pixel per polygon light; at least 1, at
    /// most `u32::MAX`.
    pub samples: usize,
    /// Seed: each pixel and light draws from its own sequence ([`ltc_core::shadow::pixel_seed`]
    /// of it, hashed with a stream of its own, so the samples are independent of
    /// [`render_shadowed`]'s for the same seed).
    pub seed: u32,
    /// Cast shadow rays (`false`: every sample is visible — the unshadowed ground truth of
    /// [`render`]).
    pub visibility: bool,
}

impl Default for CpuMonteCarlo {
    fn default() -> Self {
        Self { samples: 16, seed: 0, visibility: true }
    }
}

/// What [`render_monte_carlo`] returns: the estimate and its standard error.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarloImage {
    /// The estimated radiance (linear HDR, alpha 1).
    pub image: HdrImage,
    /// Per pixel and channel, the standard error of [`MonteCarloImage::image`] (alpha 0): per
    /// polygon light from the sample variance within each strategy (see
    /// [`render_monte_carlo`]), added in quadrature over the lights (sampled independently). 0
    /// for what is analytic (shape and point lights, emission, a light seen directly) and where
    /// no strategy was dealt two samples; an underestimate where a strategy hit the light only a
    /// few times (its sample variance is then noisy itself).
    pub std_error: HdrImage,
}

/// The stream word of [`render_monte_carlo`]'s `pcg4d` input (the ratio estimator's is
/// [`ltc_core::shadow::SHADOW_STREAM`]).
const MONTE_CARLO_STREAM: u32 = 0x6d63_7274;

/// A Monte Carlo direct-lighting render of `scene`, the same scene, camera, primary hits,
/// materials and shadow rays (from the same offset origin, through the same [`Bvh`]) as
/// [`render`] and [`render_shadowed`], without LTCs: for each polygon light it estimates
///
/// `L = ∫_light V(ωi) L_e(x(ωi)) f_r(ωi, ωo) cos θi dωi`
///
/// with `f_r` the true BRDF the tables were fitted to — GGX (height-correlated Smith, α =
/// roughness²) with Schlick's Fresnel on `ωo·h` per channel, plus the diffuse colour × Lambert or
/// Burley's diffuse ([`RenderSettings::diffuse`]) — in the shading frame of `shade()` (the same
/// normal, the view cosine clamped to [1e-4, 1]). The `N = mc.samples` samples are dealt
/// round-robin to three strategies — the light (uniform in solid angle, by area for tiny lights:
/// [`PolygonSampler`]), GGX visible normals and the cosine (the diffuse lobe; not dealt to for a
/// material with no diffuse colour) — and combined by the multi-sample balance heuristic
/// `Σ_i f(ωi)/Σ_j n_j p_j(ωi)` (Veach 1997, §9.2.2; `n_j` the samples dealt to strategy `j`, the
/// ratio estimator's scheme): unbiased at any `N`; one sample is one light sample. The standard
/// error is `√(Σ_j n_j s_j²)` with `s_j²` the sample variance within strategy `j` (a strategy
/// with one sample adds none). A sample that reaches the light casts one shadow ray
/// (`V = 1` without [`CpuMonteCarlo::visibility`]), so `N` samples cost at most `N` shadow rays
/// per light and pixel — the ratio estimator's count. Textured lights emit their texture's finest
/// level at the point hit (the texture [`render`] draws on the light), not a prefiltered
/// lookup. Shape lights (disk, sphere, tube, line) take the same estimator with their own
/// samplers for the light strategy (`ltc_core::ground_truth::shapes::shape_sampler`: disks by
/// area, spheres in their cone, lines and tubes by area) and the same shadow rays; a point inside
/// a sphere or tube, or within a line's radius, gets [`render`]'s analytic value (emitter all
/// around: nothing to aim at). Emission is [`render`]'s; point lights are analytic, behind their
/// one shadow ray (with [`CpuMonteCarlo::visibility`]), as in [`render_shadowed`].
///
/// Small `samples` make the plain-Monte-Carlo competitor of [`render_shadowed`] at equal shadow
/// rays; large `samples` (with [`MonteCarloImage::std_error`]) its path-traced ground truth.
/// Cost: per pixel, per polygon light and sample, a GGX sample or a light sample, three
/// densities, a point-in-polygon test and at most one BVH shadow ray (f64 throughout); nothing
/// is cached between pixels. Same image on any thread count (per-pixel, per-light seeds).
///
/// # Errors
/// As [`render`]; [`RenderError::Settings`] for zero samples or more than `u32::MAX`.
pub fn render_monte_carlo(
    scene: &Scene,
    width: u32,
    height: u32,
    settings: &RenderSettings,
    mc: &CpuMonteCarlo,
) -> Result<MonteCarloImage, RenderError> {
    if mc.samples == 0 || u32::try_from(mc.samples).is_err() {
        return Err(RenderError::Settings(format!(
            "Monte Carlo samples per pixel must be in [1, {}], not {}",
            u32::MAX,
            mc.samples
        )));
    }
    let (image, std_error) = render_with(scene, width, height, settings, Lighting::MonteCarlo(mc))?;
    Ok(MonteCarloImage { image, std_error })
}

/// How [`shade_ray`] lights a point with the polygon lights.
#[derive(Clone, Copy, Debug)]
enum Lighting<'a> {
    /// `shade()` (LTC, unshadowed): [`render`].
    Ltc,
    /// LTC × the ratio estimator: [`render_shadowed`].
    Shadowed(&'a CpuShadows),
    /// Monte Carlo of the true BRDF: [`render_monte_carlo`].
    MonteCarlo(&'a CpuMonteCarlo),
}

/// The image and the per-pixel standard error (0 but for [`Lighting::MonteCarlo`]).
fn render_with(
    scene: &Scene,
    width: u32,
    height: u32,
    settings: &RenderSettings,
    lighting: Lighting<'_>,
) -> Result<(HdrImage, HdrImage), RenderError> {
    scene.validate()?;
    if width == 0 || height == 0 {
        return Err(RenderError::Settings(format!("image size {width}×{height}")));
    }
    crate::error::check_limit("CPU image pixels", u64::from(width) * u64::from(height), MAX_PIXELS, "cpu::MAX_PIXELS")?;
    let bvh = Bvh::new(scene);
    let camera = settings.camera.unwrap_or_else(|| scene.camera_or_default());
    let ggx = ltc_core::defaults::ggx();
    let disney = ltc_core::defaults::disney_diffuse();
    let tables = Tables { ggx, diffuse: (settings.diffuse == DiffuseModel::Disney).then_some(disney) };
    let options = ShadeOptions { horizon: settings.horizon, edge: settings.edge };
    let textures = light_textures(scene);
    if let Lighting::Shadowed(sh) = lighting
        && sh.denoise > 0
    {
        let image = render_denoised(scene, &bvh, &textures, width, height, tables, options, settings, sh);
        let se = vec![[0.0; 4]; image.len()];
        return Ok((HdrImage { width, height, rgba: image }, HdrImage { width, height, rgba: se }));
    }
    let rows: Vec<Vec<([f32; 4], [f32; 4])>> = (0..height)
        .into_par_iter()
        .map(|y| {
            (0..width)
                .map(|x| {
                    let (o, d) = camera.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), width, height);
                    let pixel = y * width + x;
                    let (c, var) =
                        shade_ray(scene, &bvh, &textures, o, d, tables, options, settings, lighting, pixel, None);
                    let se = var.max(Vec3::ZERO).map(f32::sqrt);
                    ([c.x, c.y, c.z, 1.0], [se.x, se.y, se.z, 0.0])
                })
                .collect()
        })
        .collect();
    let (rgba, se): (Vec<_>, Vec<_>) = rows.into_iter().flatten().unzip();
    Ok((HdrImage { width, height, rgba }, HdrImage { width, height, rgba: se }))
}

/// The prefiltered texture of every textured light (`None` for the others), masked by the
/// light's polygon as the GPU's.
fn light_textures(scene: &Scene) -> Vec<Option<(LightTexture, TextureFrame)>> {
    scene
        .lights
        .par_iter()
        .map(|l| {
            let t = l.texture.as_ref()?;
            let im = scene.light_images.get(t.image)?;
            let (w, h) = (im.width as usize, im.height as usize);
            let mask = polygon_mask(&l.light.polygon, &t.frame, w, h);
            LightTexture::prefilter(w, h, &im.texels, Some(&mask)).ok().map(|p| (p, t.frame))
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn shade_ray(
    scene: &Scene,
    bvh: &Bvh,
    textures: &[Option<(LightTexture, TextureFrame)>],
    o: Vec3,
    d: Vec3,
    tables: Tables<'_>,
    options: ShadeOptions,
    settings: &RenderSettings,
    lighting: Lighting<'_>,
    pixel: u32,
    mut deferred: Option<&mut Deferred>,
) -> (Vec3, Vec3) {
    let hit = bvh.intersect(o, d);
    let mut t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
    // Visible light polygons in front of the surface.
    let mut light_color = None;
    if settings.show_lights {
        for (l, tex) in scene.lights.iter().zip(textures).filter(|(l, _)| l.visible) {
            let poly = &l.light.polygon;
            // Spheres, lines and tubes are drawn by their outline facing the eye (twin of
            // lights.wgsl), disks and polygons by their own.
            let facing = l.shape.as_ref().and_then(|s| crate::scene::facing_outline(s, o));
            let v = facing.as_deref().unwrap_or(poly.vertices());
            for k in 1..v.len() - 1 {
                if let Some((t, _)) = ray_triangle(o, d, [v[0], v[k], v[k + 1]])
                    && t < t_hit
                {
                    t_hit = t;
                    let front = poly.normal().dot(d) < 0.0;
                    // A textured light shows its finest level (twin: ltc_light_texture_at).
                    let radiance = match tex {
                        Some((p, frame)) => l.light.radiance * p.sample(frame.uv(o + d * t), 0.0),
                        None => l.light.radiance,
                    };
                    light_color = Some(if front || l.light.two_sided { radiance } else { Vec3::ZERO });
                }
            }
        }
    }
    if let Some(c) = light_color {
        if let Some(df) = deferred {
            df.fixed = Some(c);
        }
        return (c, Vec3::ZERO);
    }
    let Some(hit) = hit else {
        if let Some(df) = deferred {
            df.fixed = Some(settings.background);
        }
        return (settings.background, Vec3::ZERO);
    };
    let tri = &bvh.triangles()[hit.triangle];
    let mat = &scene.materials[tri.material];
    let w = Vec3::new(1.0 - hit.barycentrics.x - hit.barycentrics.y, hit.barycentrics.x, hit.barycentrics.y);
    let p = o + d * hit.t;
    let mut n = (tri.n[0] * w.x + tri.n[1] * w.y + tri.n[2] * w.z).normalize_or_zero();
    let geo = tri.geometric_normal();
    let front = geo.dot(d) < 0.0;
    if !front {
        if !mat.double_sided {
            // A back face of a single-sided surface: culled.
            if let Some(df) = deferred {
                df.fixed = Some(settings.background);
            }
            return (settings.background, Vec3::ZERO);
        }
        n = -n;
    }
    let uv = tri.uv[0] * w.x + tri.uv[1] * w.y + tri.uv[2] * w.z;
    let tex = |i: Option<usize>, srgb: bool| i.map_or(Vec4::ONE, |i| sample(&scene.textures[i], uv, srgb));
    let base = mat.base_color * tex(mat.base_color_texture, true);
    let mr = tex(mat.metallic_roughness_texture, false);
    let emissive = mat.emissive * tex(mat.emissive_texture, true).truncate();
    if let Some(ni) = mat.normal_texture {
        let tg = tri.tangent[0] * w.x + tri.tangent[1] * w.y + tri.tangent[2] * w.z;
        let t = tg.truncate() - n * n.dot(tg.truncate());
        if t.length() > 1e-8 {
            let t = t.normalize();
            let sgn = if front { tg.w } else { -tg.w };
            let b = n.cross(t) * sgn;
            let s = sample(&scene.textures[ni], uv, false).truncate() * 2.0 - Vec3::ONE;
            let s = Vec3::new(s.x * mat.normal_scale, s.y * mat.normal_scale, s.z);
            n = (t * s.x + b * s.y + n * s.z).normalize_or_zero();
        }
    }
    let material = Material {
        base_color: base.truncate(),
        metallic: (mat.metallic * mr.z).clamp(0.0, 1.0),
        roughness: (mat.roughness * mr.y).clamp(0.0, 1.0),
        dielectric_f0: mat.dielectric_f0,
    };
    let view = -d;
    let point = ShadingPoint { position: p, normal: n, view };
    let (mut spec, mut diff) = (Vec3::ZERO, Vec3::ZERO);
    // Specular + diffuse before the shadow ratios (the shadow-ratio view).
    let mut unshadowed = Vec3::ZERO;
    // The variance of the output's Monte Carlo estimate (Monte Carlo lighting only), and which
    // lobes the output shows (the variance is that of their sum).
    let mut variance = Vec3::ZERO;
    let lobes = match settings.debug_view {
        DebugView::Specular => (1.0, 0.0),
        DebugView::Diffuse => (0.0, 1.0),
        DebugView::Normal => (0.0, 0.0),
        DebugView::Full | DebugView::LightCount | DebugView::ShadowRatio => (1.0, 1.0),
    };
    // Shadow rays leave from just off the surface, on the side the eye sees (the geometric
    // normal: the shading normal can point into a curved mesh), by a scene-scaled epsilon.
    let shadow_origin =
        p + geo.normalize_or_zero() * if front { 1.0 } else { -1.0 } * (1e-4 * (1.0 + p.abs().max_element()));
    for (li, (l, tex)) in scene.lights.iter().zip(textures).enumerate() {
        if let Some(r) = l.range {
            let (c, rad) = crate::gpu::bounding_sphere(l.light.polygon.vertices());
            if c.distance(p) - rad > r {
                continue;
            }
        }
        let s = match (tex, l.shape_light(), lighting) {
            // Inside a shape light the emitter is all around: nothing to aim at (the LTC's
            // value, as `render`).
            (_, Some(shape), Lighting::MonteCarlo(_))
                if ltc_core::shapes::LocalShape::new(&shape.shape, p, glam::Mat3::IDENTITY).contains_origin() =>
            {
                ltc_core::shapes::shade_shape(&point, &shape, &material, tables, options)
            }
            (_, shape, Lighting::MonteCarlo(mc)) => {
                let seed = pixel_seed(mc.seed, pixel, li as u32);
                // Aimed from the offset origin at the point the ray from `p` ends at (see the
                // ratio estimator's closure below).
                let visible = |d: Vec3, t_max: f32| !mc.visibility || bvh.segment_visible(shadow_origin, p + d * t_max);
                let light = &l.light;
                // The light's own sampler: a shape's (`shape_sampler`), a polygon's by solid angle.
                let emitter = |to_local: glam::Mat3| -> Option<Box<dyn DirectionSampler>> {
                    if let Some(shape) = &shape {
                        let local = ltc_core::shapes::LocalShape::new(&shape.shape, p, to_local);
                        return shape_sampler(&local.to_f64(), shape.two_sided);
                    }
                    let local = LocalPolygon::new(&light.polygon, p, to_local);
                    // The facing rule of `shade()`: nothing behind a one-sided light or on its plane.
                    if local.facing == 0.0 || (!light.two_sided && local.facing < 0.0) {
                        return None;
                    }
                    let v64: Vec<DVec3> = local.vertices().iter().map(|v| v.as_dvec3()).collect();
                    PolygonSampler::new(&v64).map(|s| Box::new(s) as Box<dyn DirectionSampler>)
                };
                let (radiance, texture) = match &shape {
                    Some(shape) => (shape.radiance, None),
                    None => (light.radiance, tex.as_ref()),
                };
                let (s, var) = monte_carlo_light(
                    &point,
                    &emitter,
                    radiance,
                    texture,
                    &material,
                    settings.diffuse,
                    mc.samples,
                    seed,
                    lobes,
                    visible,
                );
                variance += var;
                s
            }
            (_, Some(shape), _) => ltc_core::shapes::shade_shape(&point, &shape, &material, tables, options),
            (Some((pyramid, frame)), None, _) => {
                shade_textured(&point, &l.light, frame, pyramid, &material, tables, options)
            }
            (None, None, _) => shade(&point, &l.light, &material, tables, options),
        };
        unshadowed += s.specular + s.diffuse;
        let denoised = deferred.is_some();
        let s = match lighting {
            Lighting::Shadowed(sh) if s != Shaded::default() || denoised => {
                // Aimed from the offset origin at the light point the estimator's ray (from `o`,
                // the shading point) ends at: offsetting the origin must not carry the ray past
                // the light into its own emissive geometry.
                let visible = |o: Vec3, d: Vec3, t_max: f32| bvh.segment_visible(shadow_origin, o + d * t_max);
                // Frame k of an accumulation draws with seed + k (the GPU's too).
                // Shape lights through their own samplers.
                let shape = l.shape_light();
                let frame = |k: u32| {
                    let seed = pixel_seed(sh.seed.wrapping_add(k), pixel, li as u32);
                    let sampling = ShadowSampling { samples: sh.samples, seed };
                    match &shape {
                        Some(shape) => shape_shadow_sums(&point, shape, &material, tables, sampling, visible),
                        None => shadow_sums(&point, &l.light, &material, tables, sampling, visible),
                    }
                };
                // Inputs that `shade` accepted pass validation; an error leaves the light unshadowed.
                let sums: Result<Vec<ShadowSums>, _> = (0..sh.frames.max(1)).map(frame).collect();
                match (sums, deferred.as_deref_mut()) {
                    // Denoised: the sums wait for the filter (every light in range has them, as
                    // the GPU's estimate pass gives every shadow slot its sums).
                    (Ok(f), Some(df)) => {
                        let m = ShadowSums::mean(&f);
                        let (n, d) = (m.numerator, m.denominator);
                        df.lights[li] = Some((s, [n[0], d[0], n[1], d[1]].map(|x| x as f32)));
                        Shaded::default()
                    }
                    (Ok(f), None) => ShadowSums::mean(&f).ratio().apply(s),
                    (Err(_), _) => s,
                }
            }
            _ => s,
        };
        spec += s.specular;
        diff += s.diffuse;
    }
    // Point lights cast hard shadows: their one shadow ray, aimed as the area lights' are, from
    // the offset origin at the point just short of the light (the GPU's too), decides exactly.
    let point_shadows = match lighting {
        Lighting::Shadowed(_) => true,
        Lighting::MonteCarlo(mc) => mc.visibility,
        Lighting::Ltc => false,
    };
    for pl in &scene.point_lights {
        let (s, dd) = point_light(pl.position, pl.intensity, p, n, view, &material);
        unshadowed += s + dd;
        let lit = s != Vec3::ZERO || dd != Vec3::ZERO;
        if lit
            && point_shadows
            && !bvh.segment_visible(shadow_origin, p + (pl.position - p) * (1.0 - SHADOW_RAY_SHRINK))
        {
            continue;
        }
        spec += s;
        diff += dd;
    }
    if let Some(df) = deferred {
        df.guide = [n.x, n.y, n.z, o.distance(p).max(1e-6)];
        df.rest = (spec, diff, emissive, n, unshadowed);
    }
    (output(settings.debug_view, spec, diff, emissive, n, unshadowed), variance)
}

/// The shading pass's output for the debug view: the lobes and emission, the normal, or the
/// visible fraction (twin of scene.wgsl's views).
fn output(view: DebugView, spec: Vec3, diff: Vec3, emissive: Vec3, n: Vec3, unshadowed: Vec3) -> Vec3 {
    match view {
        DebugView::Specular => spec,
        DebugView::Diffuse => diff,
        DebugView::Normal => n * 0.5 + Vec3::splat(0.5),
        DebugView::Full | DebugView::LightCount => spec + diff + emissive,
        // Twin of scene.wgsl's debug view 5.
        DebugView::ShadowRatio => {
            let u = unshadowed.element_sum();
            Vec3::splat(if u > 0.0 { (spec + diff).element_sum() / u } else { 1.0 })
        }
    }
}

/// What the denoised path keeps of a pixel until its sums are filtered ([`render_denoised`]).
#[derive(Clone, Debug, Default)]
struct Deferred {
    /// The denoiser's guide: shading normal, distance to the eye (`w` = 0: no surface).
    guide: [f32; 4],
    /// Per scene light: its unshadowed lobes and its sums (specular numerator, denominator,
    /// diffuse numerator, denominator, over the samples), for the polygon lights in range.
    lights: Vec<Option<(Shaded, [f32; 4])>>,
    /// Everything else: the other lights' lobes, emission, the normal, the unshadowed total.
    rest: (Vec3, Vec3, Vec3, Vec3, Vec3),
    /// A colour that is not shaded (the background, a light polygon).
    fixed: Option<Vec3>,
}

/// [`render_shadowed`] with the denoiser: every pixel's sums per polygon light, then
/// `sh.denoise` à-trous iterations over each light's sums ([`atrous`]), then each pixel's
/// lights × the ratios of their filtered sums (1 where a denominator is 0: no information).
#[allow(clippy::too_many_arguments)]
fn render_denoised(
    scene: &Scene,
    bvh: &Bvh,
    textures: &[Option<(LightTexture, TextureFrame)>],
    width: u32,
    height: u32,
    tables: Tables<'_>,
    options: ShadeOptions,
    settings: &RenderSettings,
    sh: &CpuShadows,
) -> Vec<[f32; 4]> {
    let camera = settings.camera.unwrap_or_else(|| scene.camera_or_default());
    let lighting = Lighting::Shadowed(sh);
    let pixels: Vec<Deferred> = (0..width * height)
        .into_par_iter()
        .map(|pixel| {
            let (x, y) = (pixel % width, pixel / width);
            let (o, d) = camera.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), width, height);
            let mut df = Deferred { lights: vec![None; scene.lights.len()], ..Deferred::default() };
            shade_ray(scene, bvh, textures, o, d, tables, options, settings, lighting, pixel, Some(&mut df));
            df
        })
        .collect();
    let guide: Vec<[f32; 4]> = pixels.iter().map(|p| if p.fixed.is_some() { [0.0; 4] } else { p.guide }).collect();
    let filtered: Vec<Option<Vec<[f32; 4]>>> = (0..scene.lights.len())
        .into_par_iter()
        .map(|li| {
            pixels.iter().any(|p| p.lights[li].is_some()).then(|| {
                let sums = pixels.iter().map(|p| p.lights[li].map_or([0.0; 4], |(_, s)| s)).collect();
                atrous(
                    width,
                    height,
                    &guide,
                    sums,
                    sh.denoise,
                    u32::try_from(sh.samples).unwrap_or(u32::MAX).saturating_mul(sh.frames.max(1)),
                )
            })
        })
        .collect();
    pixels
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            if let Some(c) = p.fixed {
                return [c.x, c.y, c.z, 1.0];
            }
            let (mut spec, mut diff, emissive, n, unshadowed) = p.rest;
            for (li, light) in p.lights.iter().enumerate() {
                if let (Some((s, _)), Some(f)) = (light, &filtered[li]) {
                    let [ns, ds, nd, dd] = f[i];
                    spec += s.specular * denoise_fraction(ns, ds);
                    diff += s.diffuse * denoise_fraction(nd, dd);
                }
            }
            let c = output(settings.debug_view, spec, diff, emissive, n, unshadowed);
            [c.x, c.y, c.z, 1.0]
        })
        .collect()
}

/// The B3 spline's weights (twin: `DENOISE_KERNEL` in denoise.wgsl).
pub const DENOISE_KERNEL: [f32; 5] = [0.0625, 0.25, 0.375, 0.25, 0.0625];
/// The normals' edge-stopping exponent (twin: `DENOISE_NORMAL_POWER`).
pub const DENOISE_NORMAL_POWER: f32 = 32.0;
/// The relative distance difference of weight 1/e at step 1 (twin: `DENOISE_DEPTH_SIGMA`).
pub const DENOISE_DEPTH_SIGMA: f32 = 0.01;
/// A lobe's visible fraction from its (numerator, denominator) sums: 1 where the denominator
/// is 0 (no information). The denoiser's edge stopping and the final ratio both take it (twins:
/// denoise.wgsl's `denoise_fraction`, shadow.wgsl's `ltc_shadow_ratio_from_sums`).
fn denoise_fraction(num: f32, den: f32) -> f32 {
    if den > 0.0 { (num / den).clamp(0.0, 1.0) } else { 1.0 }
}

/// `iterations` edge-avoiding à-trous iterations of one light's `sums` of `rays` shadow rays
/// (per pixel, rows top to bottom) guided by `guide` (shading normal, distance to the eye; `w` =
/// 0: no surface, left out and set to 0) and, per lobe, by the visible fractions
/// ([`crate::gpu::denoise_sigma`]): the CPU twin of `shaders/denoise.wgsl`'s `cs_atrous`, iteration `i` with
/// taps `2^i` pixels apart, in f32 as there.
fn atrous(
    width: u32,
    height: u32,
    guide: &[[f32; 4]],
    mut sums: Vec<[f32; 4]>,
    iterations: u32,
    rays: u32,
) -> Vec<[f32; 4]> {
    let (w, h) = (width as i32, height as i32);
    for it in 0..iterations {
        let step = 1i32 << it;
        let sigma = crate::gpu::denoise_sigma(rays, it);
        let inv = 1.0 / (2.0 * sigma * sigma);
        let src = sums;
        sums = (0..width * height)
            .into_par_iter()
            .map(|pixel| {
                let g = guide[pixel as usize];
                if g[3] == 0.0 {
                    return [0.0; 4];
                }
                let (x, y) = ((pixel % width) as i32, (pixel / width) as i32);
                let own = src[pixel as usize];
                let fp = [denoise_fraction(own[0], own[1]), denoise_fraction(own[2], own[3])];
                let (mut sum, mut weight) = ([0.0f32; 4], [0.0f32; 2]);
                for j in 0..5 {
                    for i in 0..5 {
                        let (qx, qy) = (x + (i - 2) * step, y + (j - 2) * step);
                        if qx < 0 || qy < 0 || qx >= w || qy >= h {
                            continue;
                        }
                        let q = (qy * w + qx) as usize;
                        let gq = guide[q];
                        if gq[3] == 0.0 {
                            continue;
                        }
                        let cos = (g[0] * gq[0] + g[1] * gq[1] + g[2] * gq[2]).max(0.0);
                        let wn = cos.powf(DENOISE_NORMAL_POWER);
                        let wz = (-(g[3] - gq[3]).abs() / (DENOISE_DEPTH_SIGMA * g[3] * step as f32)).exp();
                        let wt = DENOISE_KERNEL[i as usize] * DENOISE_KERNEL[j as usize] * wn * wz;
                        let v = src[q];
                        // Per lobe: numerator and denominator with the same weight.
                        for lobe in 0..2 {
                            let d = fp[lobe] - denoise_fraction(v[2 * lobe], v[2 * lobe + 1]);
                            let wl = wt * (-d * d * inv).exp();
                            sum[2 * lobe] += wl * v[2 * lobe];
                            sum[2 * lobe + 1] += wl * v[2 * lobe + 1];
                            weight[lobe] += wl;
                        }
                    }
                }
                let lobe = |k: usize| if weight[k / 2] > 0.0 { sum[k] / weight[k / 2] } else { own[k] };
                [lobe(0), lobe(1), lobe(2), lobe(3)]
            })
            .collect();
    }
    sums
}

/// `x`'s 32 bits as a uniform number in `[0, 1)`.
fn unit_f64(x: u32) -> f64 {
    f64::from(x) * (1.0 / 4_294_967_296.0)
}

/// One polygon light's reflected radiance at `point` by Monte Carlo (the body of
/// [`render_monte_carlo`], whose docs give the estimator), and the variance of the mean of
/// `lobes.0 · specular + lobes.1 · diffuse`. `visible(direction, t_max)` answers a world-space
/// shadow ray towards the light point at distance `t_max / (1 − SHADOW_RAY_SHRINK)`.
#[allow(clippy::too_many_arguments)]
fn monte_carlo_light(
    point: &ShadingPoint,
    emitter: &dyn Fn(glam::Mat3) -> Option<Box<dyn DirectionSampler>>,
    radiance: Vec3,
    texture: Option<&(LightTexture, TextureFrame)>,
    material: &Material,
    diffuse: DiffuseModel,
    samples: usize,
    seed: u64,
    lobes: (f64, f64),
    mut visible: impl FnMut(Vec3, f32) -> bool,
) -> (Shaded, Vec3) {
    let nothing = (Shaded::default(), Vec3::ZERO);
    let (to_local, cos_theta) = shading_frame(point.normal, point.view);
    let Some(sampler) = emitter(to_local) else { return nothing };
    // `shade()` looks its tables up at the clamped cosine; the BRDFs are 0 at exactly 0 (the
    // floor is `point_light`'s).
    let wo = view_dir(f64::from(cos_theta).max(1e-4));
    let roughness = f64::from(material.roughness.clamp(0.0, 1.0));
    let ggx = Ggx::from_roughness(roughness);
    let disney = DisneyDiffuse::new(roughness);
    let diff_brdf: &dyn Brdf = match diffuse {
        DiffuseModel::Lambert => &Lambert,
        DiffuseModel::Disney => &disney,
    };
    let f0 = material.f0().as_dvec3();
    let kd = material.diffuse_color().as_dvec3();
    // The strategies in the order samples are dealt to them (light first: one sample is a light
    // sample), and the samples each gets: ⌈(N − j)/k⌉ for the j-th of k.
    let k = if kd.max_element() > 0.0 { 3 } else { 2 };
    let counts: [usize; 3] = std::array::from_fn(|j| if j < k { samples.saturating_sub(j).div_ceil(k) } else { 0 });
    let [n_light, n_spec, n_diff] = counts.map(|c| c as f64);
    let radiance = radiance.as_dvec3();
    let to_world = to_local.transpose();
    let (mut sum_s, mut sum_d) = (DVec3::ZERO, DVec3::ZERO);
    // Per strategy, the sum and the sum of squares of the output's terms.
    let mut moments = [(DVec3::ZERO, DVec3::ZERO); 3];
    for i in 0..samples {
        let h = pcg4d([seed as u32, (seed >> 32) as u32, i as u32, MONTE_CARLO_STREAM]);
        let u = DVec2::new(unit_f64(h[0]), unit_f64(h[1]));
        let strategy = i % k;
        let wi = match strategy {
            0 => sampler.sample(u, unit_f64(h[2])).unwrap_or(DVec3::ZERO),
            1 => ggx.sample(wo, u),
            _ => diff_brdf.sample(wo, u),
        }
        .normalize_or_zero();
        let (cs, cd) = monte_carlo_sample(
            wi,
            wo,
            sampler.as_ref(),
            &ggx,
            diff_brdf,
            [n_light, n_spec, n_diff],
            f0,
            kd,
            |wi, dist| {
                let dir = (to_world * wi.as_vec3()).normalize_or_zero();
                let le =
                    texture.map_or(Vec3::ONE, |(p, frame)| p.sample(frame.uv(point.position + dir * dist as f32), 0.0));
                let le = radiance * le.as_dvec3();
                let seen = le != DVec3::ZERO && visible(dir, dist as f32 * (1.0 - SHADOW_RAY_SHRINK));
                if seen { le } else { DVec3::ZERO }
            },
        );
        sum_s += cs;
        sum_d += cd;
        let c = cs * lobes.0 + cd * lobes.1;
        moments[strategy].0 += c;
        moments[strategy].1 += c * c;
    }
    // Var(Σ_i) = Σ_j n_j Var_j, Var_j by the unbiased sample variance of strategy j's terms.
    let mut var = DVec3::ZERO;
    for (&(s1, s2), &nj) in moments.iter().zip(&counts) {
        if nj > 1 {
            let nj = nj as f64;
            var += nj * ((s2 - s1 * s1 / nj) / (nj - 1.0)).max(DVec3::ZERO);
        }
    }
    (Shaded { specular: sum_s.as_vec3(), diffuse: sum_d.as_vec3() }, var.as_vec3())
}

/// One sample of [`monte_carlo_light`] in the direction `wi` (local frame): the (specular,
/// diffuse) terms `L_e V f_r cos θi / Σ_j n_j p_j(ωi)` (`counts`: light, GGX, cosine), 0 for a
/// direction below the horizon or off the light. `emitted(ωi, distance)` is `L_e V` of the
/// light point hit.
#[allow(clippy::too_many_arguments)]
fn monte_carlo_sample(
    wi: DVec3,
    wo: DVec3,
    sampler: &dyn DirectionSampler,
    ggx: &Ggx,
    diff: &dyn Brdf,
    [n_light, n_spec, n_diff]: [f64; 3],
    f0: DVec3,
    kd: DVec3,
    emitted: impl FnOnce(DVec3, f64) -> DVec3,
) -> (DVec3, DVec3) {
    let zero = (DVec3::ZERO, DVec3::ZERO);
    let light_pdf = if wi.z > 0.0 { sampler.pdf(wi) } else { 0.0 };
    let Some(dist) = sampler.distance(wi).filter(|_| light_pdf > 0.0) else { return zero };
    let q = n_light * light_pdf + n_spec * ggx.pdf(wo, wi) + n_diff * diff.pdf(wo, wi);
    let usable = q > 0.0 && q.is_finite() && dist > 0.0 && dist.is_finite();
    if !usable {
        return zero;
    }
    let h = (wo + wi).normalize();
    // Schlick per channel (Schlick 1994): F0 + (1 − F0)(1 − ωo·h)⁵.
    let fresnel = f0 + (DVec3::ONE - f0) * schlick_weight(wo.dot(h));
    let fs = fresnel * ggx.eval_cos(wo, wi);
    let fd = kd * diff.eval_cos(wo, wi);
    if fs == DVec3::ZERO && fd == DVec3::ZERO {
        return zero;
    }
    let le = emitted(wi, dist) / q;
    (le * fs, le * fd)
}

/// Twin of `shade_point` in `scene.wgsl`.
fn point_light(pos: Vec3, intensity: Vec3, p: Vec3, n: Vec3, v: Vec3, m: &Material) -> (Vec3, Vec3) {
    let d = pos - p;
    let dist2 = d.length_squared();
    let l = d / dist2.sqrt();
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let h = (l + v).normalize();
    let ndh = n.dot(h).max(0.0);
    let ndv = n.dot(v).max(1e-4);
    let vdh = v.dot(h).max(0.0);
    let a = m.roughness * m.roughness;
    let a2 = (a * a).max(1e-8);
    let t = ndh * ndh * (a2 - 1.0) + 1.0;
    let dist = a2 / (std::f32::consts::PI * t * t);
    let vis = 0.5 / (ndl * (ndv * ndv * (1.0 - a2) + a2).sqrt() + ndv * (ndl * ndl * (1.0 - a2) + a2).sqrt());
    let f0 = m.f0();
    let fres = f0 + (Vec3::ONE - f0) * (1.0 - vdh).powi(5);
    let e = intensity * (ndl / dist2);
    (e * fres * (dist * vis), e * m.diffuse_color() * std::f32::consts::FRAC_1_PI)
}
