//! Light images on the scene side: loading them from files (PNG, JPEG, EXR, Radiance HDR), from
//! a glTF emissive texture, and the checks that make one usable as a light texture. No GPU:
//! [`crate::light_texture`] prefilters what this module hands it.

#[cfg(feature = "image-io")]
use crate::SceneError;
use crate::error::LightImageError;
use glam::Vec3;
#[cfg(feature = "image-io")]
use std::path::Path;

/// A light texture: linear RGB radiance multipliers (row 0 at `v = 0`, as glTF images and
/// [`ltc_core::texture::LightTexture`]), prefiltered on the GPU ([`crate::light_texture`]) for
/// every light that uses it. Load one with [`LightImage::load`] (PNG, JPEG, EXR, Radiance HDR).
#[derive(Clone, Debug, PartialEq)]
pub struct LightImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width × height` linear RGB texels, row-major, finite and ≥ 0.
    pub texels: Vec<Vec3>,
    /// Name or path, for messages.
    pub name: String,
}

/// Largest light texture, in texels (2048²): the prefilter's two ping-pong images of `vec4f`
/// then fit wgpu's default 128 MiB storage binding.
pub const MAX_TEXELS: usize = 2048 * 2048;
/// Largest side (8192 → 10 levels ≤ [`crate::light_texture::MAX_LEVELS`]).
pub const MAX_SIDE: u32 = 8192;

/// Why an image cannot be a light texture, if it cannot.
///
/// # Errors
/// [`LightImageError`]: empty or size mismatch, too large (see [`MAX_TEXELS`], [`MAX_SIDE`]),
/// a NaN, infinite or negative texel.
pub fn check_image(im: &LightImage) -> Result<(), LightImageError> {
    let n = im.width as usize * im.height as usize;
    if n == 0 || im.texels.len() != n {
        return Err(LightImageError::Size { texels: im.texels.len(), width: im.width, height: im.height });
    }
    if n > MAX_TEXELS || im.width > MAX_SIDE || im.height > MAX_SIDE {
        return Err(LightImageError::TooLarge {
            width: im.width,
            height: im.height,
            max_texels: MAX_TEXELS,
            max_side: MAX_SIDE,
        });
    }
    if let Some(index) = im.texels.iter().position(|t| !t.is_finite() || t.min_element() < 0.0) {
        return Err(LightImageError::Texel { index, value: im.texels[index] });
    }
    Ok(())
}

impl LightImage {
    /// Loads a light texture: PNG and JPEG (sRGB-encoded, decoded to linear), OpenEXR and
    /// Radiance HDR (linear). Alpha is ignored.
    ///
    /// # Errors
    /// [`SceneError::LightTexture`] naming the file when it is missing, cannot be decoded or is
    /// unusable ([`check_image`]).
    #[cfg(feature = "image-io")]
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let fail = |e: crate::error::BoxError| SceneError::LightTexture { path: path.to_owned(), source: e };
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let name = path.display().to_string();
        let image = if ext == "exr" {
            let img = exr::prelude::read_first_rgba_layer_from_file(
                path,
                |res: exr::prelude::Vec2<usize>, _: &exr::prelude::RgbaChannels| {
                    (res.width(), res.height(), vec![Vec3::ZERO; res.width() * res.height()])
                },
                |px: &mut (usize, usize, Vec<Vec3>),
                 pos: exr::prelude::Vec2<usize>,
                 (r, g, b, _a): (f32, f32, f32, f32)| {
                    let w = px.0;
                    px.2[pos.y() * w + pos.x()] = Vec3::new(r, g, b);
                },
            )
            .map_err(|e| fail(e.into()))?;
            let (w, h, texels) = img.layer_data.channel_data.pixels;
            Self { width: w as u32, height: h as u32, texels, name }
        } else {
            let dynamic = image::ImageReader::open(path)
                .map_err(|e| fail(e.into()))?
                .with_guessed_format()
                .map_err(|e| fail(e.into()))?
                .decode()
                .map_err(|e| fail(e.into()))?;
            let linear = matches!(dynamic, image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_));
            let rgb = dynamic.to_rgb32f();
            let decode = |v: f32| if linear { v } else { crate::tonemap::decode_srgb(v) };
            let texels = rgb.pixels().map(|p| Vec3::new(decode(p.0[0]), decode(p.0[1]), decode(p.0[2]))).collect();
            Self { width: rgb.width(), height: rgb.height(), texels, name }
        };
        check_image(&image).map_err(|e| fail(e.into()))?;
        Ok(image)
    }

    /// A light image from `width × height` sRGB-encoded RGBA8 bytes (a glTF emissive
    /// texture, [`crate::Texture`]); alpha is ignored.
    #[must_use]
    pub fn from_srgb8(width: u32, height: u32, rgba8: &[u8], name: &str) -> Self {
        let texels = rgba8
            .chunks_exact(4)
            .map(|c| {
                Vec3::new(f32::from(c[0]), f32::from(c[1]), f32::from(c[2]))
                    .map(|v| crate::tonemap::decode_srgb(v / 255.0))
            })
            .collect();
        Self { width, height, texels, name: name.to_owned() }
    }
}
