//! LTC tables on the GPU.
//!
//! # Format, precision, filtering
//! Each [`LtcTable`] becomes two `N × N` RGBA textures, exactly its two planes (`inv` =
//! packed `M⁻¹`, `mag` = norm, Fresnel, fit error, sphere), one mip level, sampled with a
//! bilinear, clamp-to-edge sampler at `uv·(N−1)/N + 1/(2N)` — the lookup
//! [`LtcTable::sample`] reproduces on the CPU.
//! * [`TableFormat::F32`] (`Rgba32Float`) when the adapter can filter 32-bit floats
//!   (`FLOAT32_FILTERABLE`, e.g. lavapipe and desktop GPUs): the GPU sees the CPU's values.
//! * [`TableFormat::F16`] (`Rgba16Float`) otherwise: every value is rounded to f16 (11-bit
//!   significand, relative rounding error ≤ 2⁻¹¹ ≈ 4.9e-4). The effect on shading is measured by
//!   the test `f16_table_error` in this crate (`cargo test -p ltc-render f16 -- --nocapture`);
//!   against Monte Carlo ground truth, its numbers are in `docs/ACCURACY.md` ("The default table
//!   rounded to f16"). wgpu's GL backend on llvmpipe is such an adapter (it runs the GPU tests in CI).
//!
//! The GPU sampler's own interpolation precision is adapter dependent (some GPUs use 8-bit
//! fractional weights); the conformance test measures it on the adapter it runs on.

use ltc_core::LtcTable;

/// Texel format of the uploaded tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TableFormat {
    /// `Rgba32Float` (needs `Features::FLOAT32_FILTERABLE` for linear filtering).
    F32,
    /// `Rgba16Float`.
    F16,
}

impl TableFormat {
    /// The best format the device supports.
    #[must_use]
    pub fn for_device(device: &wgpu::Device) -> Self {
        if device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) { Self::F32 } else { Self::F16 }
    }

    /// The wgpu format.
    #[must_use]
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            Self::F32 => wgpu::TextureFormat::Rgba32Float,
            Self::F16 => wgpu::TextureFormat::Rgba16Float,
        }
    }
}

/// A table plane rounded through f16 and back (what an `Rgba16Float` texture holds).
#[must_use]
pub fn round_plane_f16(plane: &[[f32; 4]]) -> Vec<[f32; 4]> {
    plane.iter().map(|c| c.map(|x| half::f16::from_f32(x).to_f32())).collect()
}

/// A table with both planes rounded through f16 (for measuring [`TableFormat::F16`] on the CPU).
///
/// # Panics
/// If rounding produced a non-finite value (a table value beyond f16's 65504).
#[must_use]
pub fn round_table_f16(t: &LtcTable) -> LtcTable {
    LtcTable::try_new(t.brdf(), t.size(), round_plane_f16(t.inv_plane()), round_plane_f16(t.mag_plane()))
        .expect("f16-rounded table stays finite")
}

/// The four table planes on the GPU and their sampler: what [`ltc_wgsl::TABLE_BINDINGS`] binds,
/// for any group and first binding (the [`crate::LtcLighting`] layer's group holds them; the
/// scenes of one [`crate::Renderer`] share one upload: the handles are reference-counted).
#[derive(Clone, Debug)]
pub struct TablePlanes {
    /// `ltc_ggx_inv`, `ltc_ggx_mag`, `ltc_diffuse_inv`, `ltc_diffuse_mag`, in binding order.
    pub views: [wgpu::TextureView; 4],
    /// `ltc_lut_sampler`: bilinear, clamp to edge.
    pub sampler: wgpu::Sampler,
    /// The texel format in use.
    pub format: TableFormat,
    /// Whether a diffuse (Disney) table is bound (else the GGX planes are, twice).
    pub has_diffuse: bool,
    /// `N` of the GGX table.
    pub size: u32,
}

impl TablePlanes {
    /// The texel format in use.
    #[must_use]
    pub fn format(&self) -> TableFormat {
        self.format
    }

    /// Uploads `ggx` and, if given, a diffuse table (else the GGX table is bound in its slots and
    /// the shaders use Lambert).
    #[must_use]
    pub fn upload(device: &wgpu::Device, queue: &wgpu::Queue, ggx: &LtcTable, diffuse: Option<&LtcTable>) -> Self {
        let format = TableFormat::for_device(device);
        let upload = |plane: &[[f32; 4]], n: usize, label: &str| -> wgpu::TextureView {
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: n as u32, height: n as u32, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: format.texture_format(),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            // Row t of the texture is view index t, column a roughness index a (cell t·N + a).
            let (bytes, bpp): (Vec<u8>, usize) = match format {
                TableFormat::F32 => (bytemuck::cast_slice(plane).to_vec(), 16),
                TableFormat::F16 => {
                    let h: Vec<u16> = plane.iter().flatten().map(|x| half::f16::from_f32(*x).to_bits()).collect();
                    (bytemuck::cast_slice(&h).to_vec(), 8)
                }
            };
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &tex,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some((n * bpp) as u32),
                    rows_per_image: Some(n as u32),
                },
                wgpu::Extent3d { width: n as u32, height: n as u32, depth_or_array_layers: 1 },
            );
            tex.create_view(&wgpu::TextureViewDescriptor::default())
        };
        let gi = upload(ggx.inv_plane(), ggx.size(), "ltc ggx inv");
        let gm = upload(ggx.mag_plane(), ggx.size(), "ltc ggx mag");
        let (di, dm) = match diffuse {
            Some(d) => {
                (upload(d.inv_plane(), d.size(), "ltc diffuse inv"), upload(d.mag_plane(), d.size(), "ltc diffuse mag"))
            }
            None => (gi.clone(), gm.clone()),
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("ltc lut"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        Self { views: [gi, gm, di, dm], sampler, format, has_diffuse: diffuse.is_some(), size: ggx.size() as u32 }
    }

    /// The bind group entries of the planes at `slot` ([`ltc_wgsl::TABLE_BINDINGS`]' order).
    #[must_use]
    pub fn entries(&self, slot: ltc_wgsl::Slot) -> Vec<wgpu::BindGroupEntry<'_>> {
        let mut out: Vec<wgpu::BindGroupEntry<'_>> = self
            .views
            .iter()
            .enumerate()
            .map(|(i, v)| wgpu::BindGroupEntry {
                binding: slot.first_binding + i as u32,
                resource: wgpu::BindingResource::TextureView(v),
            })
            .collect();
        out.push(wgpu::BindGroupEntry {
            binding: crate::bindings::binding(&ltc_wgsl::TABLE_BINDINGS, slot, "ltc_lut_sampler"),
            resource: wgpu::BindingResource::Sampler(&self.sampler),
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use ltc_core::{Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, shade};

    /// What `Rgba16Float` tables do to shading, measured on the CPU through f16-rounded copies
    /// of the default tables (`cargo test -p ltc-render f16 -- --nocapture`).
    #[test]
    fn f16_table_error() {
        let ggx = ltc_core::defaults::ggx();
        let g16 = round_table_f16(ggx);
        let mut r = ltc_core::rng::Pcg32::new(5, 5);
        let (mut worst, mut sum, mut n) = (0.0f32, 0.0f64, 0);
        for _ in 0..20_000 {
            let rough = 0.02 + 0.98 * r.next_f32();
            let theta = r.next_f32() * 1.5;
            let view = Vec3::new(theta.sin(), 0.0, theta.cos());
            let c = Vec3::new(r.next_f32() * 2.0 - 1.0, r.next_f32() * 2.0 - 1.0, 0.5 + r.next_f32());
            let light = PolygonLight {
                polygon: Polygon::rectangle(c, Vec3::Y * 0.3, Vec3::X * 0.4),
                radiance: Vec3::ONE,
                two_sided: false,
            };
            let p = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Z, view };
            let m = Material { base_color: Vec3::ONE, metallic: 1.0, roughness: rough, dielectric_f0: 0.04 };
            let a = shade(&p, &light, &m, Tables { ggx, diffuse: None }, ShadeOptions::default()).specular.x;
            let b = shade(&p, &light, &m, Tables { ggx: &g16, diffuse: None }, ShadeOptions::default()).specular.x;
            if a > 1e-3 {
                let e = (a - b).abs() / a;
                worst = worst.max(e);
                sum += f64::from(e);
                n += 1;
            }
        }
        eprintln!(
            "f16 tables vs f32: specular relative error mean {:.2e}, max {worst:.2e} over {n} cases",
            sum / n as f64
        );
        // f16 keeps 11 significant bits: entries are off by ≤ 2⁻¹¹ relative, and M⁻¹'s large
        // entries at low roughness amplify that in the integral. Bound from the measurement.
        assert!(worst < 5e-2, "{worst}");
    }
}
