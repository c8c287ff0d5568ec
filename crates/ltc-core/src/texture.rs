//! Textured polygon lights (Heitz et al. 2016, §5.3): a prefiltered light texture fetched where
//! the LTC's vector form factor points on the light's plane, at a blur matched to the lobe's
//! footprint there.
//!
//! # Prefiltering
//! The texture is turned into a pyramid of increasingly blurred levels: level `k` is the texture
//! convolved with a Gaussian of standard deviation `σ_k = σ₀ · 3^k` (in texture-uv units, `σ₀` =
//! half a texel), stored at `1/3^k` of the resolution (`σ_k` stays half a texel of its own level).
//! Each level is built from the previous one with the incremental blur `√(σ_k² − σ_{k−1}²)`, so the
//! whole pyramid costs about 1.1× one blur of the full texture. The authors' demo also grew the
//! width 3× per level; we keep that factor: with trilinear blending between levels a coarser
//! growth only makes the blend between two widths cruder, a finer one costs levels. What was
//! measured is the blur *footprint* per lobe ([`DEFAULT_FOOTPRINT`], docs/ACCURACY.md compares
//! 0.25, 0.5 and 1); the growth factor itself was not varied.
//!
//! **Normalized convolution**: every level holds `blur(L·m) / blur(m)`, `m` the light's mask in
//! texture space (1 inside the polygon). A blurred fetch is then the *average radiance over the
//! light* near the lookup point, never darkened by the emptiness outside it — the LTC integral
//! already accounts for the polygon's boundary, so a zero-padded blur (the authors') would count
//! it twice. Consequence, tested: a constant texture gives exactly the untextured result.
//!
//! # Texture coordinates
//! A [`TextureFrame`] maps the light's plane affinely to uv: `x = origin + u·u_axis + v·v_axis`.
//! For a quad, [`TextureFrame::for_quad`] uses vertex 0 as `(0,0)`, vertex 1 as `(1,0)` and vertex
//! 3 as `(0,1)` (exact for parallelograms). For an n-gon, [`TextureFrame::for_polygon`] spans its
//! bounding rectangle in the plane, aligned with the first edge; the mask is then the polygon
//! itself, rasterized into texture space ([`polygon_mask`]), so texels outside the n-gon never
//! leak into a fetch.
//!
//! Twin: `ltc_fetch_textured` (WGSL, ltc-render) and its compute prefilter.

use crate::error::LtcError;
use crate::ltc::Ltc;
use crate::polygon::Polygon;
use crate::shade::{
    LocalPolygon, Material, PolygonLight, ShadeOptions, Shaded, ShadingPoint, Tables, integrate_light, shading_frame,
    specular_ltc,
};
use glam::{Mat3, Vec2, Vec3};

/// Growth of the Gaussian width per pyramid level.
pub const LEVEL_GROWTH: f32 = 3.0;

/// Affine texture mapping of a light's plane: `x = origin + u·u_axis + v·v_axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TextureFrame {
    /// World position of uv (0, 0).
    pub origin: Vec3,
    /// World vector from uv (0,0) to (1,0).
    pub u_axis: Vec3,
    /// World vector from uv (0,0) to (0,1).
    pub v_axis: Vec3,
}

impl TextureFrame {
    /// Vertex 0 → (0,0), vertex 1 → (1,0), vertex 3 → (0,1) of a quad.
    #[must_use]
    pub fn for_quad(polygon: &Polygon) -> Self {
        let v = polygon.vertices();
        let last = v.len() - 1;
        Self { origin: v[0], u_axis: v[1] - v[0], v_axis: v[last.min(3)] - v[0] }
    }

    /// The bounding rectangle of the polygon in its plane, `u` along the first edge.
    #[must_use]
    pub fn for_polygon(polygon: &Polygon) -> Self {
        let v = polygon.vertices();
        let n = polygon.normal();
        let u = (v[1] - v[0]).normalize_or_zero();
        let w = n.cross(u);
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in v {
            let q = Vec2::new((*p - v[0]).dot(u), (*p - v[0]).dot(w));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let size = (hi - lo).max(Vec2::splat(f32::MIN_POSITIVE));
        Self { origin: v[0] + lo.x * u + lo.y * w, u_axis: size.x * u, v_axis: size.y * w }
    }

    /// Texture coordinates of a point of the plane.
    #[must_use]
    pub fn uv(&self, x: Vec3) -> Vec2 {
        // Dual basis of (u_axis, v_axis) within the plane.
        let (a, b) = (self.u_axis, self.v_axis);
        let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
        let det = aa * bb - ab * ab;
        let d = x - self.origin;
        let (da, db) = (d.dot(a), d.dot(b));
        Vec2::new((bb * da - ab * db) / det, (aa * db - ab * da) / det)
    }
}

/// The mask of `polygon` in the texture space of `frame`, `w × h` texels (1 inside, 0 outside,
/// texel centres tested; a 4×4 supersample gives fractional coverage at the edges).
#[must_use]
pub fn polygon_mask(polygon: &Polygon, frame: &TextureFrame, w: usize, h: usize) -> Vec<f32> {
    let uv: Vec<Vec2> = polygon.vertices().iter().map(|p| frame.uv(*p)).collect();
    let inside = |q: Vec2| {
        // Crossing number.
        let mut c = false;
        for i in 0..uv.len() {
            let (a, b) = (uv[i], uv[(i + 1) % uv.len()]);
            if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                c = !c;
            }
        }
        c
    };
    let mut m = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut hits = 0;
            for sy in 0..4 {
                for sx in 0..4 {
                    let q = Vec2::new(
                        (x as f32 + (sx as f32 + 0.5) / 4.0) / w as f32,
                        (y as f32 + (sy as f32 + 0.5) / 4.0) / h as f32,
                    );
                    hits += usize::from(inside(q));
                }
            }
            m[y * w + x] = hits as f32 / 16.0;
        }
    }
    m
}

/// One level of a [`LightTexture`].
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Normalized radiance `blur(L·m)/blur(m)`, row-major, linear RGB.
    pub texels: Vec<Vec3>,
    /// Gaussian σ of this level in uv units (of the narrower texture axis).
    pub sigma: f32,
}

/// A prefiltered light texture (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct LightTexture {
    levels: Vec<Level>,
}

impl LightTexture {
    /// Prefilters `texels` (`width × height`, row-major, linear RGB, row 0 at v = 0) with an
    /// optional coverage `mask` of the same size (see [`polygon_mask`]; `None` = the whole
    /// rectangle).
    ///
    /// # Errors
    /// [`LtcError::OutOfRange`] for an empty image or mismatched sizes, [`LtcError::NonFinite`]
    /// for a NaN/Inf or negative texel.
    pub fn prefilter(width: usize, height: usize, texels: &[Vec3], mask: Option<&[f32]>) -> Result<Self, LtcError> {
        if width == 0 || height == 0 || texels.len() != width * height {
            return Err(LtcError::OutOfRange {
                what: "texture size",
                value: texels.len() as f32,
                range: "width·height > 0",
            });
        }
        if mask.is_some_and(|m| m.len() != texels.len()) {
            return Err(LtcError::OutOfRange { what: "mask size", value: 0.0, range: "width·height" });
        }
        if texels.iter().any(|t| !t.is_finite() || t.min_element() < 0.0) {
            return Err(LtcError::NonFinite { what: "light texel (NaN, infinite or negative)" });
        }
        let ones = vec![1.0; texels.len()];
        let m = mask.unwrap_or(&ones);
        // Premultiplied chain: (L·m, m) blurred together.
        let mut lm: Vec<Vec3> = texels.iter().zip(m).map(|(t, w)| *t * *w).collect();
        let mut mm: Vec<f32> = m.to_vec();
        let (mut w, mut h) = (width, height);
        let texel = 1.0 / width.min(height) as f32;
        // σ actually applied (the discrete kernel's own variance, tracked in uv² units, rather
        // than the nominal widths: a sampled Gaussian of σ = 0.5 texel has σ ≈ 0.46).
        let mut sigma_texels = 0.5_f32; // nominal σ of the current level in its own texels
        let mut var_uv = kernel_variance(sigma_texels) * texel * texel;
        blur(&mut lm, &mut mm, w, h, sigma_texels);
        let mut levels = vec![normalize(&lm, &mm, w, h, var_uv.sqrt())];
        let mut covered: Vec<Vec<bool>> = vec![mm.iter().map(|m| *m > 1e-20).collect()];
        let mut texel_uv = texel;
        while w > 1 || h > 1 {
            // Next level: σ grows 3×; blur incrementally at the current resolution, then resample
            // at a third of the resolution (the blur already removed what that would alias).
            let target = sigma_texels * LEVEL_GROWTH;
            let inc = (target * target - sigma_texels * sigma_texels).sqrt();
            blur(&mut lm, &mut mm, w, h, inc);
            var_uv += kernel_variance(inc) * texel_uv * texel_uv;
            let (nw, nh) = (w.div_ceil(3), h.div_ceil(3));
            // Resample at the coarse texel centres (bilinear; exact alignment for any size).
            let at = |x: usize, y: usize| Vec2::new((x as f32 + 0.5) / nw as f32, (y as f32 + 0.5) / nh as f32);
            let src_l = Level { width: w, height: h, texels: lm, sigma: 0.0 };
            let src_m = Level { width: w, height: h, texels: mm.iter().map(|m| Vec3::splat(*m)).collect(), sigma: 0.0 };
            let lm2: Vec<Vec3> = (0..nw * nh).map(|i| bilinear(&src_l, at(i % nw, i / nw))).collect();
            let mm2: Vec<f32> = (0..nw * nh).map(|i| bilinear(&src_m, at(i % nw, i / nw)).x).collect();
            lm = lm2;
            mm = mm2;
            w = nw;
            h = nh;
            sigma_texels = target / 3.0;
            texel_uv *= 3.0;
            levels.push(normalize(&lm, &mm, w, h, var_uv.sqrt()));
            covered.push(mm.iter().map(|m| *m > 1e-20).collect());
        }
        // Texels no blurred coverage reaches take the next coarser level's value there, so every
        // fetch is a weighted average of the light's own radiance (never a fade to black).
        for k in (0..levels.len() - 1).rev() {
            let (fine, coarse) = levels.split_at_mut(k + 1);
            let (l, c) = (&mut fine[k], &coarse[0]);
            for y in 0..l.height {
                for x in 0..l.width {
                    if !covered[k][y * l.width + x] {
                        let uv = Vec2::new((x as f32 + 0.5) / l.width as f32, (y as f32 + 0.5) / l.height as f32);
                        l.texels[y * l.width + x] = bilinear(c, uv);
                    }
                }
            }
        }
        Ok(Self { levels })
    }

    /// A 1×1 texture of one colour.
    #[must_use]
    pub fn constant(c: Vec3) -> Self {
        Self { levels: vec![Level { width: 1, height: 1, texels: vec![c], sigma: 0.0 }] }
    }

    /// The levels, finest first.
    #[must_use]
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// The continuous level whose blur is `sigma` (uv units), clamped to the pyramid.
    #[must_use]
    pub fn lod_for_sigma(&self, sigma: f32) -> f32 {
        let s0 = self.levels[0].sigma.max(f32::MIN_POSITIVE);
        ((sigma / s0).max(1.0).ln() / LEVEL_GROWTH.ln()).clamp(0.0, (self.levels.len() - 1) as f32)
    }

    /// Trilinear fetch at `uv` (clamped to `[0,1]²`) and level `lod`.
    #[must_use]
    pub fn sample(&self, uv: Vec2, lod: f32) -> Vec3 {
        let lod = lod.clamp(0.0, (self.levels.len() - 1) as f32);
        let k0 = lod.floor() as usize;
        let k1 = (k0 + 1).min(self.levels.len() - 1);
        let f = lod - k0 as f32;
        let a = bilinear(&self.levels[k0], uv);
        if f == 0.0 || k0 == k1 { a } else { a.lerp(bilinear(&self.levels[k1], uv), f) }
    }
}

/// Variance (in texels²) of the sampled, truncated Gaussian kernel that [`blur`] applies.
fn kernel_variance(sigma: f32) -> f32 {
    let r = (3.0 * sigma).ceil() as i32;
    let (mut s, mut s2) = (0.0, 0.0);
    for i in -r..=r {
        let k = (-(i * i) as f32 / (2.0 * sigma * sigma)).exp();
        s += k;
        s2 += k * (i * i) as f32;
    }
    s2 / s
}

fn normalize(lm: &[Vec3], mm: &[f32], w: usize, h: usize, sigma: f32) -> Level {
    let texels = lm.iter().zip(mm).map(|(l, m)| if *m > 1e-6 { *l / *m } else { Vec3::ZERO }).collect();
    Level { width: w, height: h, texels, sigma }
}

fn bilinear(l: &Level, uv: Vec2) -> Vec3 {
    let p = uv.clamp(Vec2::ZERO, Vec2::ONE) * Vec2::new(l.width as f32, l.height as f32) - 0.5;
    let i0 = p.floor();
    let f = p - i0;
    let cx = |x: f32| (x.max(0.0) as usize).min(l.width - 1);
    let cy = |y: f32| (y.max(0.0) as usize).min(l.height - 1);
    let (x0, x1, y0, y1) = (cx(i0.x), cx(i0.x + 1.0), cy(i0.y), cy(i0.y + 1.0));
    let t = |x: usize, y: usize| l.texels[y * l.width + x];
    let top = t(x0, y0).lerp(t(x1, y0), f.x);
    let bottom = t(x0, y1).lerp(t(x1, y1), f.x);
    top.lerp(bottom, f.y)
}

/// Mirror index into `0..len` (edge texels repeated: `… 1 0 | 0 1 … len−1 | len−1 …`).
fn reflect(mut q: isize, len: usize) -> usize {
    let n = len as isize;
    loop {
        if q < 0 {
            q = -q - 1;
        } else if q >= n {
            q = 2 * n - q - 1;
        } else {
            return q as usize;
        }
    }
}

/// Separable Gaussian blur of both planes with mirrored borders: no weight leaves the texture,
/// so texels near its edges keep their share of every coarser level (a zero-padded blur would
/// let it drain out and bias coarse fetches towards the centre).
fn blur(lm: &mut [Vec3], mm: &mut [f32], w: usize, h: usize, sigma: f32) {
    if sigma <= 0.0 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f32> = (-r..=r).map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp()).collect();
    let pass = |lm: &mut [Vec3], mm: &mut [f32], len: usize, count: usize, stride: usize, step: usize| {
        let mut tl = vec![Vec3::ZERO; len];
        let mut tm = vec![0.0; len];
        for c in 0..count {
            let at = |i: usize| c * stride + i * step;
            for i in 0..len {
                let (mut sl, mut sm) = (Vec3::ZERO, 0.0);
                for (j, kj) in k.iter().enumerate() {
                    let q = reflect(i as isize + j as isize - r, len);
                    sl += *kj * lm[at(q)];
                    sm += *kj * mm[at(q)];
                }
                tl[i] = sl;
                tm[i] = sm;
            }
            for i in 0..len {
                lm[at(i)] = tl[i];
                mm[at(i)] = tm[i];
            }
        }
    };
    pass(lm, mm, w, h, w, 1); // rows
    pass(lm, mm, h, w, 1, w); // columns
}

/// Where to fetch for one lobe, and how blurred: the LTC's vector form factor of the clipped,
/// transformed polygon, intersected with the transformed light plane and mapped back; the blur is
/// `footprint · distance / √area` in that space (the cosine's spread at the plane), in uv units.
/// Returns `(uv, sigma_uv)`, or `None` when the lobe sees nothing of the light.
#[must_use]
pub fn fetch_point(ltc: &Ltc, local: &LocalPolygon, frame_local: &TextureFrame, footprint: f32) -> Option<(Vec2, f32)> {
    // The same region the integral sees (`integrate_light`): clipped at the surface's horizon,
    // transformed, clipped at the cosine's horizon.
    let above = crate::polygon::clip_to_horizon(local.vertices());
    let mut ta = [Vec3::ZERO; crate::polygon::MAX_ONCE_CLIPPED_VERTICES];
    for (ti, v) in ta.iter_mut().zip(above.vertices()) {
        *ti = ltc.inv_m * *v;
    }
    let clipped = crate::polygon::clip_to_horizon(&ta[..above.len()]);
    if clipped.is_empty() {
        return None;
    }
    let f = crate::edge::form_factor_vector(clipped.vertices(), crate::edge::EdgeMode::Exact);
    Some(fetch_point_at(ltc, local, frame_local, f, footprint))
}

/// The second half of [`fetch_point`], from the lobe's vector form factor `f`: where the ray
/// along `f` meets the transformed light plane, mapped back by `M`, as `(uv, sigma_uv)`.
///
/// The transformed polygon `M⁻¹ P` is never built. With `a` the light's area vector in the local
/// frame (the fan sum `Σ (vᵢ − v₀) × (vᵢ₊₁ − v₀)`, twice the area along the normal), the
/// transformed plane's normal is `cof(M⁻¹) a = det(M⁻¹) Mᵀa`, so with `g = M f`:
/// * the intersection, mapped back, is `x = g (a·v₀)/(a·g)` (on the light's own plane);
/// * the transformed plane's distance is `|a·v₀| / |Mᵀa|` and the transformed area
///   `|det M⁻¹| |Mᵀa| / 2`;
/// * where `f` runs along the plane (`|a·g| ≤ 1e-12 |f| |Mᵀa|`, or the intersection behind),
///   `x` is the centroid of the light (`M` of the transformed centroid).
///
/// Two 3×3 products per lobe instead of transforming, crossing and summing the polygon (the WGSL
/// twins run this per lobe, light and pixel).
#[must_use]
pub fn fetch_point_at(
    ltc: &Ltc,
    local: &LocalPolygon,
    frame_local: &TextureFrame,
    f: Vec3,
    footprint: f32,
) -> (Vec2, f32) {
    let v = local.vertices();
    let n = v.len();
    let mut a = Vec3::ZERO;
    for i in 1..n - 1 {
        a += (v[i] - v[0]).cross(v[i + 1] - v[0]);
    }
    let g = ltc.m * f;
    let k = (ltc.m.transpose() * a).length();
    let offset = a.dot(v[0]);
    let along = a.dot(g);
    let x = if along.abs() > 1e-12 * f.length() * k && (offset / along) > 0.0 {
        g * (offset / along)
    } else {
        v.iter().copied().sum::<Vec3>() / n as f32
    };
    let uv = frame_local.uv(x);
    let dist = offset / k.max(f32::MIN_POSITIVE);
    let area = 0.5 * ltc.det_inv_m * k;
    let sigma = footprint * dist.abs() / area.max(f32::MIN_POSITIVE).sqrt();
    (uv, sigma)
}

/// The default footprint factor of [`fetch_point`]'s blur (σ = 0.5 · distance / √area), chosen
/// on the accuracy corpus of docs/ACCURACY.md (0.25, 0.5, 1 were compared).
pub const DEFAULT_FOOTPRINT: f32 = 0.5;

/// Shades a textured light: as [`crate::shade()`] with each lobe's result multiplied by the
/// prefiltered texture fetched for that lobe. `light.radiance` scales the texture.
#[must_use]
pub fn shade_textured(
    point: &ShadingPoint,
    light: &PolygonLight,
    frame: &TextureFrame,
    texture: &LightTexture,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Shaded {
    let (to_local, cos_theta) = shading_frame(point.normal, point.view);
    let local = LocalPolygon::new(&light.polygon, point.position, to_local);
    let roughness = material.roughness.clamp(0.0, 1.0);
    let frame_local = TextureFrame {
        origin: to_local * (frame.origin - point.position),
        u_axis: to_local * frame.u_axis,
        v_axis: to_local * frame.v_axis,
    };
    // Behind a two-sided light the fetch must see the flipped polygon: the facing flip is only
    // a sign on the integral, the fetch point does not depend on it.
    let fetch = |ltc: &Ltc| match fetch_point(ltc, &local, &frame_local, DEFAULT_FOOTPRINT) {
        Some((uv, sigma)) => texture.sample(uv, texture.lod_for_sigma(sigma)),
        None => Vec3::ZERO,
    };
    let (ltc, s) = specular_ltc(tables.ggx, roughness, cos_theta);
    let i_spec = integrate_light(&ltc, &local, light.two_sided, options, Some(tables.ggx));
    let f0 = material.f0();
    let spec_weight = f0 * s.norm + (Vec3::ONE - f0) * s.fresnel;
    let t_spec = if i_spec > 0.0 { fetch(&ltc) } else { Vec3::ZERO };
    let (diffuse_ltc, diffuse_norm) = match tables.diffuse {
        None => (Ltc::IDENTITY, 1.0),
        Some(t) => {
            let (d, ds) = specular_ltc(t, roughness, cos_theta);
            (d, ds.norm)
        }
    };
    let i_diff = diffuse_norm * integrate_light(&diffuse_ltc, &local, light.two_sided, options, Some(tables.ggx));
    let t_diff = if i_diff > 0.0 { fetch(&diffuse_ltc) } else { Vec3::ZERO };
    Shaded {
        specular: light.radiance * t_spec * spec_weight * i_spec,
        diffuse: light.radiance * t_diff * material.diffuse_color() * i_diff,
    }
}

/// The identity transform, for callers that already work in the local frame.
pub const LOCAL: Mat3 = Mat3::IDENTITY;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_texture_stays_constant_at_every_level() {
        let (w, h) = (37, 20);
        let tex = vec![Vec3::new(0.2, 0.5, 1.5); w * h];
        let p = Polygon::regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, 7);
        let frame = TextureFrame::for_polygon(&p);
        let mask = polygon_mask(&p, &frame, w, h);
        let t = LightTexture::prefilter(w, h, &tex, Some(&mask)).unwrap();
        assert!(t.levels().len() >= 4);
        for lod in [0.0, 0.5, 1.0, 2.3, 10.0] {
            for uv in [Vec2::new(0.5, 0.5), Vec2::new(0.9, 0.4), Vec2::new(0.0, 0.0)] {
                let c = t.sample(uv, lod);
                // Normalized convolution: the mask cancels exactly up to f32 rounding; uncovered
                // texels are filled from coarser levels of the same constant.
                assert!((c - Vec3::new(0.2, 0.5, 1.5)).abs().max_element() < 1e-5, "{uv} {lod}: {c}");
            }
        }
        assert!((t.sample(Vec2::new(0.5, 0.5), 0.0) - Vec3::new(0.2, 0.5, 1.5)).abs().max_element() < 1e-5);
    }

    #[test]
    fn levels_blur_as_stated() {
        // A Gaussian of σ attenuates a sinusoid of frequency f by exp(−2π²σ²f²) whatever the
        // sampling grid, so the amplitude left at each level measures the blur it applied.
        let n = 729;
        let f = 9.0_f64;
        let wave = |x: f64| (std::f64::consts::TAU * f * x).sin();
        let tex: Vec<Vec3> =
            (0..n * n).map(|i| Vec3::splat(1.5 + wave(((i % n) as f64 + 0.5) / n as f64) as f32)).collect();
        let t = LightTexture::prefilter(n, n, &tex, None).unwrap();
        for (k, l) in t.levels().iter().enumerate().take(4) {
            // Least squares of c + a·sin + b·cos over the interior 60% of the middle row (the
            // zero padding outside the texture distorts the wave within ~3σ of the borders).
            let y = l.height / 2;
            let mut ata = [[0.0f64; 3]; 3];
            let mut atb = [0.0f64; 3];
            for x in (l.width / 5)..(l.width * 4 / 5) {
                let u = (x as f64 + 0.5) / l.width as f64;
                let row = [1.0, wave(u), (std::f64::consts::TAU * f * u).cos()];
                let v = f64::from(l.texels[y * l.width + x].x);
                for i in 0..3 {
                    atb[i] += row[i] * v;
                    for j in 0..3 {
                        ata[i][j] += row[i] * row[j];
                    }
                }
            }
            let m = glam::DMat3::from_cols_array_2d(&ata);
            let sol = m.inverse() * glam::DVec3::from_array(atb);
            let amp = sol.y.hypot(sol.z) as f32;
            let sigma = f64::from(l.sigma);
            let expect = (-2.0 * std::f64::consts::PI.powi(2) * sigma * sigma * f * f).exp() as f32;
            eprintln!("level {k}: amplitude {amp:.4}, expected {expect:.4} for σ = {sigma:.5}");
            // Remaining perturbation: f32 sums and the every-3rd-texel subsampling (exact for a
            // band-limited signal, which the blurred wave nearly is): measured < 0.5%.
            assert!((amp - expect).abs() < 0.01, "level {k}: {amp} vs {expect}");
        }
    }

    #[test]
    fn rejects_bad_texels() {
        assert!(LightTexture::prefilter(2, 1, &[Vec3::ONE, Vec3::NAN], None).is_err());
        assert!(LightTexture::prefilter(2, 2, &[Vec3::ONE], None).is_err());
        assert!(LightTexture::prefilter(1, 1, &[-Vec3::ONE], None).is_err());
    }

    #[test]
    fn constant_texture_equals_the_untextured_path() {
        use crate::shade::{HorizonMode, shade};
        let tables = Tables { ggx: crate::defaults::ggx(), diffuse: None };
        let c = Vec3::new(0.3, 0.6, 0.9);
        let mut r = crate::rng::Pcg32::new(5, 5);
        for i in 0..200 {
            let n = 4 + i % 9;
            let center = Vec3::new(r.next_f32() * 2.0 - 1.0, 0.2 + r.next_f32(), r.next_f32() * 2.0 - 1.0);
            let poly = if n == 4 {
                Polygon::rectangle(
                    center,
                    Vec3::new(0.3 + r.next_f32(), 0.0, 0.0),
                    Vec3::new(0.0, 0.2, 0.4 * r.next_f32() + 0.1),
                )
            } else {
                Polygon::regular(center, Vec3::X, Vec3::new(0.0, -0.6, 0.8), 0.5, n)
            };
            let frame = if n == 4 { TextureFrame::for_quad(&poly) } else { TextureFrame::for_polygon(&poly) };
            let (w, h) = (16, 12);
            let mask = polygon_mask(&poly, &frame, w, h);
            let tex = LightTexture::prefilter(w, h, &vec![c; w * h], Some(&mask)).unwrap();
            let light = PolygonLight { polygon: poly, radiance: Vec3::splat(2.0), two_sided: i % 2 == 0 };
            let point = ShadingPoint {
                position: Vec3::ZERO,
                normal: Vec3::Y,
                view: Vec3::new(r.next_f32() - 0.5, 1.0, r.next_f32() - 0.5).normalize(),
            };
            let m = Material { roughness: r.next_f32(), ..Material::default() };
            for horizon in [HorizonMode::Clip, HorizonMode::SphereTable] {
                let o = ShadeOptions { horizon, ..ShadeOptions::default() };
                let plain = shade(&point, &PolygonLight { radiance: light.radiance * c, ..light }, &m, tables, o);
                let tex_out = shade_textured(&point, &light, &frame, &tex, &m, tables, o);
                // Same operations but one product reordered: f32 rounding only.
                let d = (plain.total() - tex_out.total()).abs().max_element();
                assert!(d <= 1e-5 * plain.total().max_element().max(1e-3), "case {i}: {plain:?} vs {tex_out:?}");
            }
        }
    }

    /// `fetch_point_at`'s closed form against the construction it replaces, in f64: the polygon
    /// transformed by M⁻¹, its plane from the fan, the ray along `f` intersected with it and mapped
    /// back by M, the transformed area from the fan. Lobes of the default table over roughness and
    /// view angle, triangles to 9-gons at varied distances and tilts, `f` of the lobe itself.
    #[test]
    fn fetch_point_at_matches_the_explicit_construction() {
        use glam::{DMat3, DVec3};
        let table = crate::defaults::ggx();
        let mut r = crate::rng::Pcg32::new(41, 2);
        let mut u = move || f64::from(r.next_f32());
        let (mut worst_uv, mut worst_sigma, mut checked) = (0.0_f64, 0.0_f64, 0);
        for i in 0..2000 {
            let n = 3 + i % 7;
            let center = Vec3::new((u() * 4.0 - 2.0) as f32, (0.05 + u() * 2.0) as f32, (u() * 4.0 - 2.0) as f32);
            let tilt = Vec3::new((u() - 0.5) as f32, -1.0, (u() - 0.5) as f32).normalize();
            let a_axis = tilt.any_orthonormal_vector();
            let b_axis = tilt.cross(a_axis);
            let poly = Polygon::regular(center, a_axis, b_axis, (0.05 + u()) as f32, n);
            let frame = TextureFrame::for_polygon(&poly);
            let (to_local, cos_theta) = crate::shade::shading_frame(Vec3::Y, {
                let phi = u() * std::f64::consts::TAU;
                let ct = u().max(0.02);
                let st = (1.0 - ct * ct).sqrt();
                Vec3::new((st * phi.cos()) as f32, ct as f32, (st * phi.sin()) as f32)
            });
            let local = LocalPolygon::new(&poly, Vec3::ZERO, to_local);
            let frame_local = TextureFrame {
                origin: to_local * frame.origin,
                u_axis: to_local * frame.u_axis,
                v_axis: to_local * frame.v_axis,
            };
            let (ltc, _) = crate::shade::specular_ltc(table, u() as f32, cos_theta);
            let Some((uv, sigma)) = fetch_point(&ltc, &local, &frame_local, DEFAULT_FOOTPRINT) else { continue };
            // The lobe's f, as fetch_point computes it (its first half is unchanged).
            let above = crate::polygon::clip_to_horizon(local.vertices());
            let ta: Vec<Vec3> = above.vertices().iter().map(|v| ltc.inv_m * *v).collect();
            let clipped = crate::polygon::clip_to_horizon(&ta);
            let f = crate::edge::form_factor_vector(clipped.vertices(), crate::edge::EdgeMode::Exact).as_dvec3();
            // The explicit construction, f64.
            let (inv, m) = (ltc.inv_m.as_dmat3(), ltc.m.as_dmat3());
            let t: Vec<DVec3> = local.vertices().iter().map(|v| inv * v.as_dvec3()).collect();
            let mut area_vec = DVec3::ZERO;
            for k in 1..n - 1 {
                area_vec += (t[k] - t[0]).cross(t[k + 1] - t[0]);
            }
            let nn = area_vec.normalize();
            let (dist, denom) = (nn.dot(t[0]), nn.dot(f));
            if !(denom.abs() > 1e-9 * f.length() && dist / denom > 0.0) {
                continue; // the centroid fallback: the same expression in both
            }
            let x = m * (f * (dist / denom));
            let (o, a, b) =
                (frame_local.origin.as_dvec3(), frame_local.u_axis.as_dvec3(), frame_local.v_axis.as_dvec3());
            let gram = DMat3::from_cols(a, b, a.cross(b)).inverse();
            let uvw = gram * (x - o);
            let sigma64 = f64::from(DEFAULT_FOOTPRINT) * dist.abs() / (0.5 * area_vec.length()).sqrt();
            // The uv of a lobe whose direction is close to the plane moves fast with rounding:
            // scale by the conditioning |f| / |denom| (1 where the ray meets the plane head-on).
            let cond = f.length() / denom.abs();
            let duv = (uv.as_dvec2() - uvw.truncate()).abs().max_element() / (1.0 + uvw.truncate().abs().max_element());
            worst_uv = worst_uv.max(duv / cond);
            worst_sigma = worst_sigma.max((f64::from(sigma) - sigma64).abs() / sigma64);
            checked += 1;
        }
        eprintln!(
            "fetch_point_at vs construction: {checked} lobes, uv {worst_uv:e} (÷ conditioning), σ {worst_sigma:e}"
        );
        assert!(checked > 1000, "{checked}");
        // f32 rounding, amplified by the LTC's conditioning (M M⁻¹ = I only to f32): the
        // construction this replaces, run in f32 on the same lobes, measured uv 1.4e-6 and
        // σ 1.8e-5 (this one: 3.4e-6 and 8.1e-6); the bounds leave a factor ~2–3 over both.
        assert!(worst_uv < 1e-5 && worst_sigma < 4e-5, "uv {worst_uv:e}, σ {worst_sigma:e}");
    }

    #[test]
    fn frame_maps_quad_corners() {
        let p = Polygon::rectangle(Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0));
        let f = TextureFrame::for_quad(&p);
        let v = p.vertices();
        assert!((f.uv(v[0]) - Vec2::ZERO).length() < 1e-6);
        assert!((f.uv(v[1]) - Vec2::X).length() < 1e-6);
        assert!((f.uv(v[2]) - Vec2::ONE).length() < 1e-6);
        assert!((f.uv(v[3]) - Vec2::Y).length() < 1e-6);
    }
}
