//! Image buffers, readback of a frame, and PNG (sRGB) / EXR (linear) output.

use crate::gpu_scene::GpuScene;
use crate::renderer::{FrameStats, Renderer};
use crate::settings::{HdrFormat, RenderSettings};
use crate::{RenderError, readback};
use glam::Vec3;
use std::path::Path;

/// An 8-bit RGBA image, sRGB-encoded, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba8: Vec<u8>,
}

/// A linear floating-point RGBA image (radiance), rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct HdrImage {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `width × height` pixels.
    pub rgba: Vec<[f32; 4]>,
}

impl HdrImage {
    /// The pixel at `(x, y)` (rgb).
    #[must_use]
    pub fn rgb(&self, x: u32, y: u32) -> Vec3 {
        let p = self.rgba[(y * self.width + x) as usize];
        Vec3::new(p[0], p[1], p[2])
    }

    /// Exposes, tone maps and sRGB-encodes (the CPU twin of the tonemap pass).
    #[must_use]
    pub fn to_ldr(&self, tonemap: crate::Tonemap, exposure_ev: f32) -> Image {
        let e = crate::tonemap::exposure_scale(exposure_ev);
        let mut rgba8 = Vec::with_capacity(self.rgba.len() * 4);
        for p in &self.rgba {
            let c = tonemap.apply(Vec3::new(p[0], p[1], p[2]), e);
            for v in c.to_array() {
                rgba8.push((crate::tonemap::encode_srgb(v) * 255.0 + 0.5) as u8);
            }
            rgba8.push(255);
        }
        Image { width: self.width, height: self.height, rgba8 }
    }
}

/// A frame read back to the CPU.
#[derive(Clone, Debug)]
pub struct Offscreen {
    /// The tone-mapped sRGB image.
    pub ldr: Image,
    /// The linear HDR radiance (before exposure).
    pub hdr: HdrImage,
    /// What the frame did.
    pub stats: FrameStats,
}

impl Renderer {
    /// Checks an offscreen render against the device's limits before anything is created: the
    /// targets, and the staging buffers its readback needs.
    fn check_offscreen_size(&self, width: u32, height: u32, settings: &RenderSettings) -> Result<(), RenderError> {
        let max_dim = u64::from(self.device().limits().max_texture_dimension_2d);
        crate::error::check_limit("image width", u64::from(width), max_dim, "max_texture_dimension_2d")?;
        crate::error::check_limit("image height", u64::from(height), max_dim, "max_texture_dimension_2d")?;
        let bytes_per_pixel = match settings.hdr_format {
            HdrFormat::F32 => 16,
            HdrFormat::F16 => 8,
        };
        let row = u64::from(width * bytes_per_pixel).next_multiple_of(u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT));
        crate::error::check_limit(
            "HDR readback buffer (bytes)",
            row * u64::from(height),
            self.device().limits().max_buffer_size,
            "max_buffer_size",
        )
    }

    /// Renders into an internal `Rgba8UnormSrgb` texture of `width × height` and reads back both
    /// the tone-mapped image and the linear HDR target: the headless path of the example and
    /// the tests (which therefore run exactly [`Renderer::render`]).
    ///
    /// # Errors
    /// As [`Renderer::render`]; [`RenderError::Limit`] when the image or its readback buffers
    /// exceed the device's limits (checked first); [`RenderError::Poll`] or [`RenderError::Map`] if readback fails.
    pub fn render_offscreen(
        &self,
        scene: &GpuScene,
        width: u32,
        height: u32,
        settings: &RenderSettings,
    ) -> Result<Offscreen, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::Settings(format!("image size {width}×{height}")));
        }
        self.check_offscreen_size(width, height, settings)?;
        let target = crate::error::captured(self.device(), "creating the offscreen target", || {
            self.device().create_texture(&wgpu::TextureDescriptor {
                label: Some("ltc offscreen"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        })?;
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let stats = self.render(scene, &view, settings)?;
        let rgba8 = readback::read_texture(self.device(), self.queue(), &target, 4)?;
        let hdr_tex = self.hdr_texture().ok_or(RenderError::Internal("no HDR target after a frame"))?;
        let rgba = match settings.hdr_format {
            HdrFormat::F32 => {
                let b = readback::read_texture(self.device(), self.queue(), &hdr_tex, 16)?;
                bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&b)
            }
            HdrFormat::F16 => {
                let b = readback::read_texture(self.device(), self.queue(), &hdr_tex, 8)?;
                let h: Vec<u16> = bytemuck::pod_collect_to_vec(&b);
                h.chunks_exact(4).map(|c| [0, 1, 2, 3].map(|k| half::f16::from_bits(c[k]).to_f32())).collect()
            }
        };
        Ok(Offscreen { ldr: Image { width, height, rgba8 }, hdr: HdrImage { width, height, rgba }, stats })
    }
}

/// Writes an sRGB PNG.
///
/// # Errors
/// [`RenderError::Output`].
#[cfg(feature = "image-io")]
pub fn write_png(path: &Path, image: &Image) -> Result<(), RenderError> {
    image::save_buffer(path, &image.rgba8, image.width, image.height, image::ExtendedColorType::Rgba8)
        .map_err(|e| RenderError::Output { path: path.to_owned(), source: e.into() })
}

/// Reads a PNG as RGBA8.
///
/// # Errors
/// [`RenderError::Input`] (naming the file) if it cannot be read or decoded.
#[cfg(feature = "image-io")]
pub fn read_png(path: &Path) -> Result<Image, RenderError> {
    let img = image::open(path).map_err(|e| RenderError::Input { path: path.to_owned(), source: e.into() })?;
    let rgba = img.to_rgba8();
    Ok(Image { width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw() })
}

/// Writes a linear RGBA EXR (32-bit float channels, RLE in 64² tiles, tiles in increasing
/// order): the same image gives the same bytes. (exr's default order, `Unspecified`, writes the
/// tiles as its compression threads finish them, so two writes of one image differed.)
///
/// # Errors
/// [`RenderError::Output`].
#[cfg(feature = "image-io")]
pub fn write_exr(path: &Path, image: &HdrImage) -> Result<(), RenderError> {
    use exr::prelude::{Encoding, Image as ExrImage, LineOrder, SpecificChannels, Vec2, WritableImage};
    let w = image.width as usize;
    let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
        let p = image.rgba[y * w + x];
        (p[0], p[1], p[2], p[3])
    });
    let encoding = Encoding { line_order: LineOrder::Increasing, ..Encoding::FAST_LOSSLESS };
    ExrImage::from_encoded_channels((w, image.height as usize), encoding, channels)
        .write()
        .to_file(path)
        .map_err(|e| RenderError::Output { path: path.to_owned(), source: e.into() })
}

/// Checks, before any rendering, that an image can be written to `path`: its extension is one
/// of `extensions` (case-insensitive), it is not a directory, and its directory exists and
/// accepts a new file (tested by creating and removing a probe file beside it).
///
/// # Errors
/// [`RenderError::Output`] naming the path and the reason.
pub fn check_output_path(path: &Path, extensions: &[&str]) -> Result<(), RenderError> {
    let fail = |reason: String| Err(RenderError::Output { path: path.to_owned(), source: reason.into() });
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        return fail(format!("the file name must end in .{}", extensions.join(" or .")));
    }
    if path.is_dir() {
        return fail("is a directory".into());
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return fail(format!("directory {} does not exist", dir.display()));
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let probe = dir.join(format!(".{name}.{}.ltc-probe", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(RenderError::Output { path: path.to_owned(), source: e.into() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_paths_are_checked_before_rendering() {
        let dir = std::env::temp_dir();
        assert!(check_output_path(&dir.join("o.png"), &["png"]).is_ok());
        assert!(check_output_path(&dir.join("O.PNG"), &["png"]).is_ok());
        assert!(check_output_path(Path::new("o.png"), &["png"]).is_ok()); // the working directory
        for (bad, why) in [
            (Path::new("/nonexistent/dir/o.png").to_owned(), "does not exist"),
            (dir.join("o.jpg"), "must end in .png"),
            (dir.join("o"), "must end in .png"),
            (dir.clone(), "must end in .png"),
        ] {
            let e = check_output_path(&bad, &["png"]).expect_err("bad path accepted");
            assert!(e.to_string().contains(why), "{}: {e}", bad.display());
        }
        let d = dir.join(format!("ltc-check-{}.png", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let e = check_output_path(&d, &["png"]).expect_err("a directory accepted");
        assert!(e.to_string().contains("is a directory"), "{e}");
        std::fs::remove_dir(&d).unwrap();
    }
}
