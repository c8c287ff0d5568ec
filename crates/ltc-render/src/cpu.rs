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
//! pixel per light, seed). Shape lights and point lights stay unshadowed in this step.

use crate::RenderError;
use crate::bvh::{Bvh, ray_triangle};
use crate::image::HdrImage;
use crate::scene::{Scene, Texture};
use crate::settings::{DebugView, DiffuseModel, RenderSettings};
use crate::tonemap::decode_srgb;
use glam::{Vec2, Vec3, Vec4};
use ltc_core::shadow::{ShadowSampling, pixel_seed, shadow_ratio};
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
/// [`HdrImage::to_ldr`] for display). Uses ltc-core's default tables.
///
/// # Errors
/// [`RenderError::Scene`] if [`Scene::validate`] fails (as [`crate::Renderer::prepare`]);
/// [`RenderError::Settings`] for a zero size; [`RenderError::Limit`] beyond [`MAX_PIXELS`].
pub fn render(scene: &Scene, width: u32, height: u32, settings: &RenderSettings) -> Result<HdrImage, RenderError> {
    render_with(scene, width, height, settings, None)
}

/// The shadow settings of [`render_shadowed`] (CPU only; the GPU's live in [`RenderSettings`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CpuShadows {
    /// Shadow rays per pixel per polygon light (the ratio estimator's samples); at least 1.
    pub samples: usize,
    /// Seed: each pixel and light draws from its own sequence derived from it
    /// ([`ltc_core::shadow::pixel_seed`], the GPU pass's too).
    pub seed: u32,
}

impl Default for CpuShadows {
    fn default() -> Self {
        Self { samples: 16, seed: 0 }
    }
}

/// [`render`] with area-light shadows: every polygon light's shading is multiplied, per lobe, by
/// the visible fraction the ratio estimator of [`ltc_core::shadow`] finds with `shadows.samples`
/// shadow rays through the scene's [`Bvh`] (Heitz, Hill & McGuire 2018). Pixels whose rays are
/// all unblocked are [`render`]'s, bit for bit. Textured lights get the ratio of their
/// untextured polygon (the texture's variation across the occluded part is ignored); shape
/// lights (disk, sphere, tube, line) and point lights stay unshadowed. Same image on any thread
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
    render_with(scene, width, height, settings, Some(shadows))
}

fn render_with(
    scene: &Scene,
    width: u32,
    height: u32,
    settings: &RenderSettings,
    shadows: Option<&CpuShadows>,
) -> Result<HdrImage, RenderError> {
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
    let rows: Vec<Vec<[f32; 4]>> = (0..height)
        .into_par_iter()
        .map(|y| {
            (0..width)
                .map(|x| {
                    let (o, d) = camera.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), width, height);
                    let shadow = shadows.map(|s| (s, y * width + x));
                    let c = shade_ray(scene, &bvh, &textures, o, d, tables, options, settings, shadow);
                    [c.x, c.y, c.z, 1.0]
                })
                .collect()
        })
        .collect();
    Ok(HdrImage { width, height, rgba: rows.into_iter().flatten().collect() })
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
    shadows: Option<(&CpuShadows, u32)>,
) -> Vec3 {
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
        return c;
    }
    let Some(hit) = hit else { return settings.background };
    let tri = &bvh.triangles()[hit.triangle];
    let mat = &scene.materials[tri.material];
    let w = Vec3::new(1.0 - hit.barycentrics.x - hit.barycentrics.y, hit.barycentrics.x, hit.barycentrics.y);
    let p = o + d * hit.t;
    let mut n = (tri.n[0] * w.x + tri.n[1] * w.y + tri.n[2] * w.z).normalize_or_zero();
    let geo = tri.geometric_normal();
    let front = geo.dot(d) < 0.0;
    if !front {
        if !mat.double_sided {
            return settings.background; // back face of a single-sided surface: culled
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
        let s = match (tex, l.shape_light()) {
            (_, Some(shape)) => ltc_core::shapes::shade_shape(&point, &shape, &material, tables, options),
            (Some((pyramid, frame)), None) => {
                shade_textured(&point, &l.light, frame, pyramid, &material, tables, options)
            }
            (None, None) => shade(&point, &l.light, &material, tables, options),
        };
        let s = match shadows {
            Some((sh, pixel)) if l.shape.is_none() && s != Shaded::default() => {
                let sampling = ShadowSampling { samples: sh.samples, seed: pixel_seed(sh.seed, pixel, li as u32) };
                let visible = |_: Vec3, d: Vec3, t_max: f32| !bvh.occluded(shadow_origin, d, t_max);
                // Inputs that `shade` accepted pass validation; an error leaves the light unshadowed.
                shadow_ratio(&point, &l.light, &material, tables, sampling, visible).map_or(s, |r| r.apply(s))
            }
            _ => s,
        };
        spec += s.specular;
        diff += s.diffuse;
    }
    for pl in &scene.point_lights {
        let (s, dd) = point_light(pl.position, pl.intensity, p, n, view, &material);
        spec += s;
        diff += dd;
    }
    match settings.debug_view {
        DebugView::Specular => spec,
        DebugView::Diffuse => diff,
        DebugView::Normal => n * 0.5 + Vec3::splat(0.5),
        DebugView::Full | DebugView::LightCount => spec + diff + emissive,
    }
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
