//! LTC lookup tables: `N × N` cells over (roughness, view angle).
//!
//! # Layout
//! Cell `(t, a)` is at index `t·N + a`, with
//! * `a` = roughness index: roughness `r = √α = a/(N−1)`;
//! * `t` = view index: `√(1 − cos θ) = t/(N−1)`.
//!
//! Two planes of 4 channels each, stored exactly as the two RGBA textures the renderer uploads
//! (and as the authors' published `ltc_1` / `ltc_2`):
//! * `inv`: `M⁻¹` divided by its middle entry, packed `(m00, m20, m02, m22)`: rows
//!   `[[m00, 0, m02], [0, 1, 0], [m20, 0, m22]]` in the frame `(T1, T2, N)` (T1 towards the view).
//! * `mag`: `(norm, fresnel, fit_error, sphere)`: `norm = ∫ f_r cos` (directional albedo with
//!   F = 1), `fresnel = ∫ f_r cos (1 − ωo·h)^5`, the fitter's final error for the cell (0 when
//!   unknown), and the horizon-clipped sphere factor. The sphere channel has its own axes:
//!   `u = z/2 + 1/2` (z = cosine of the vector form factor's elevation), `v = |F|`, and holds
//!   `sphere_form_factor(F) / |F|`.
//!
//! Lookups are bilinear between texel centres, clamped to the edge, computed exactly as a GPU
//! linear sampler does it: `uv = x·(N−1)/N + 1/(2N)`, texel coordinate `uv·N − 1/2`.
//!
//! # Bytes
//! A 32-byte little-endian header — magic `LTCT`, version `u32`, BRDF id `u32`, `N` `u32`, flags
//! `u32` (0), reserved `u32` (0), FNV-1a-64 checksum `u64` — then the `inv` and `mag` planes as
//! `f32`. Version 2 (written since issue 12) checksums the header's first 24 bytes and the
//! payload; version 1 checksummed the payload only (a corrupted BRDF id, flags or reserved field
//! went through) and is still read, with its flags and reserved fields required to be 0.
//! [`LtcTable::from_bytes`] rejects anything else, and any value outside the ranges of
//! [`LtcTable::try_new`], with a [`TableError`].

use crate::edge::sphere_form_factor_polar;
use crate::error::{LtcError, TableError};
use glam::{Vec2, Vec3};

/// Which BRDF a table was fitted to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(u32)]
pub enum TableBrdf {
    /// GGX, height-correlated Smith, no Fresnel ([`crate::brdf::Ggx`]).
    Ggx = 1,
    /// Disney/Burley diffuse ([`crate::brdf::DisneyDiffuse`]).
    DisneyDiffuse = 2,
}

impl TableBrdf {
    /// From the header id.
    #[must_use]
    pub fn from_id(id: u32) -> Option<Self> {
        match id {
            1 => Some(Self::Ggx),
            2 => Some(Self::DisneyDiffuse),
            _ => None,
        }
    }
    /// Short name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Ggx => "ggx",
            Self::DisneyDiffuse => "disney-diffuse",
        }
    }
}

/// Current version of the byte format (see the module docs; version 1 is still read).
pub const TABLE_VERSION: u32 = 2;
/// Largest `norm` and `fresnel` a table may hold. Both are albedo-like moments `∫ f cos (…)`: at
/// most 1 for an energy-conserving BRDF, and 1.57 in the default tables (Disney diffuse's
/// retro-reflection, and the norm renormalized by the LTC's mass above the horizon); the bound
/// rejects garbage such as 1e30, and with it shading stays finite for any radiance below
/// `f32::MAX / 16`.
pub const MAX_MOMENT: f32 = 16.0;
/// Largest magnitude of a stored `M⁻¹` entry. Normalized by its middle entry, a fit's `M⁻¹` has
/// entries of order 1 (the default GGX table's largest is 1.73); the bound keeps `M⁻¹ v` finite
/// for any vertex within 1e32 of the point.
pub const MAX_INV_ENTRY: f32 = 1e6;
/// Smallest determinant `m00·m22 − m02·m20` of a stored `M⁻¹`: invertible and orientation
/// preserving (an LTC never reflects; a reflected lobe integrates to minus itself), the same
/// threshold below which shading falls back to the identity (the default GGX table's smallest is
/// 1.3e-10, near the mirror).
pub const MIN_INV_DET: f32 = 1e-20;
/// Header size in bytes.
pub const HEADER_BYTES: usize = 32;
const MAGIC: &[u8; 4] = b"LTCT";

/// One bilinear lookup of both planes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableSample {
    /// Packed inverse matrix `(m00, m20, m02, m22)`.
    pub inv: [f32; 4],
    /// `∫ f_r cos`.
    pub norm: f32,
    /// `∫ f_r cos (1 − ωo·h)^5`.
    pub fresnel: f32,
}

/// A lookup table (see the module docs for its layout).
#[derive(Clone, Debug, PartialEq)]
pub struct LtcTable {
    brdf: TableBrdf,
    size: usize,
    inv: Vec<[f32; 4]>,
    mag: Vec<[f32; 4]>,
}

impl LtcTable {
    /// From its two planes (`size²` cells each).
    ///
    /// Every value must be finite, and: `M⁻¹` entries within ±[`MAX_INV_ENTRY`] with determinant
    /// above [`MIN_INV_DET`]; `norm` and `fresnel` in [0, [`MAX_MOMENT`]]; the fit error ≥ 0; the
    /// sphere channel in [0, 1] (`sphere_form_factor(F)/|F|` is at most 1). These ranges are what
    /// make shading with a validated table finite and non-negative.
    ///
    /// # Errors
    /// [`TableError::Resolution`], [`TableError::Size`], [`TableError::Value`] or
    /// [`TableError::Singular`].
    pub fn try_new(brdf: TableBrdf, size: usize, inv: Vec<[f32; 4]>, mag: Vec<[f32; 4]>) -> Result<Self, TableError> {
        if !(2..=1024).contains(&size) {
            return Err(TableError::Resolution(size as u32));
        }
        let cells = size * size;
        if inv.len() != cells || mag.len() != cells {
            return Err(TableError::Size { expected: cells, got: inv.len().min(mag.len()) });
        }
        let t = Self { brdf, size, inv, mag };
        t.validate()?;
        Ok(t)
    }

    fn validate(&self) -> Result<(), TableError> {
        for (cell, (i, m)) in self.inv.iter().zip(&self.mag).enumerate() {
            for (channel, &value) in i.iter().chain(m.iter()).enumerate() {
                // `!(a <= x && x <= b)` is also true for NaN.
                let ok = match channel {
                    0..=3 => value.abs() <= MAX_INV_ENTRY,
                    4 | 5 => (0.0..=MAX_MOMENT).contains(&value),
                    6 => (0.0..=f32::MAX).contains(&value),
                    // The analytic channel rounds to at most 1 + a few ulps.
                    _ => (0.0..=1.0 + 1e-6).contains(&value),
                };
                if !ok {
                    return Err(TableError::Value { cell, channel, value });
                }
            }
            // Packed (m00, m20, m02, m22): det = m00·m22 − m20·m02, as `Lobe::from_packed`.
            let det = i[0] * i[3] - i[1] * i[2];
            if !(det > MIN_INV_DET) {
                return Err(TableError::Singular { cell, det });
            }
        }
        Ok(())
    }

    /// A table whose every cell is the identity LTC with norm 1 (Lambert) and the exact sphere
    /// channel; for tests and as a placeholder.
    #[must_use]
    pub fn identity(brdf: TableBrdf, size: usize) -> Self {
        let cells = size * size;
        let mut t = Self { brdf, size, inv: vec![[1.0, 0.0, 0.0, 1.0]; cells], mag: vec![[1.0, 0.0, 0.0, 0.0]; cells] };
        t.fill_sphere_channel();
        t
    }

    /// Writes the analytic horizon-clipped sphere factor into channel 3 of `mag`.
    pub fn fill_sphere_channel(&mut self) {
        let n = self.size;
        for t in 0..n {
            for a in 0..n {
                let z = 2.0 * a as f32 / (n - 1) as f32 - 1.0;
                let len = t as f32 / (n - 1) as f32;
                let v = if len > 0.0 { sphere_form_factor_polar(z, len) / len } else { z.max(0.0) };
                self.mag[t * n + a][3] = v;
            }
        }
    }

    /// The BRDF it was fitted to.
    #[must_use]
    pub fn brdf(&self) -> TableBrdf {
        self.brdf
    }
    /// `N`.
    #[must_use]
    pub fn size(&self) -> usize {
        self.size
    }
    /// The `inv` plane, `N²` cells.
    #[must_use]
    pub fn inv_plane(&self) -> &[[f32; 4]] {
        &self.inv
    }
    /// The `mag` plane, `N²` cells.
    #[must_use]
    pub fn mag_plane(&self) -> &[[f32; 4]] {
        &self.mag
    }
    /// Mutable planes (for the fitter); call [`LtcTable::revalidate`] after writing.
    pub fn planes_mut(&mut self) -> (&mut [[f32; 4]], &mut [[f32; 4]]) {
        (&mut self.inv, &mut self.mag)
    }
    /// Re-checks the values after [`LtcTable::planes_mut`] (the ranges of [`LtcTable::try_new`]).
    ///
    /// # Errors
    /// [`TableError::Value`] or [`TableError::Singular`].
    pub fn revalidate(&self) -> Result<(), TableError> {
        self.validate()
    }

    /// Table coordinates `(u, v) ∈ [0,1]²` for a roughness and view cosine.
    #[inline]
    #[must_use]
    pub fn coords(roughness: f32, cos_theta: f32) -> Vec2 {
        Vec2::new(roughness.clamp(0.0, 1.0), (1.0 - cos_theta.clamp(0.0, 1.0)).sqrt())
    }

    /// The four texels (`c00, c10, c01, c11`, as plane indices) and the weights of a bilinear
    /// lookup at `uv`, shared by both planes of [`Self::sample`].
    #[inline(always)]
    fn footprint(&self, uv: Vec2) -> ([usize; 4], Vec2) {
        let n = self.size as f32;
        // The shader's LUT scale/bias, then the sampler's texel-centre convention.
        let scale = (n - 1.0) / n;
        let bias = 0.5 / n;
        let tex = (uv.clamp(Vec2::ZERO, Vec2::ONE) * scale + bias) * n - 0.5;
        // `tex` is in [0, n − 1] (NaN clamps to 0), so truncation is the floor (and libm's
        // `floorf`, a call on the SSE2 baseline, is not needed).
        let last = self.size - 1;
        let x0 = (tex.x as usize).min(last);
        let y0 = (tex.y as usize).min(last);
        let f = tex - Vec2::new(x0 as f32, y0 as f32);
        let x1 = (x0 + 1).min(last);
        let y1 = (y0 + 1).min(last);
        let at = |x: usize, y: usize| y * self.size + x;
        ([at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)], f)
    }

    #[inline(always)]
    fn blend(plane: &[[f32; 4]], [i00, i10, i01, i11]: [usize; 4], f: Vec2) -> [f32; 4] {
        let (c00, c10, c01, c11) = (plane[i00], plane[i10], plane[i01], plane[i11]);
        let mut out = [0.0; 4];
        for k in 0..4 {
            let top = c00[k] + f.x * (c10[k] - c00[k]);
            let bottom = c01[k] + f.x * (c11[k] - c01[k]);
            out[k] = top + f.y * (bottom - top);
        }
        out
    }

    #[inline]
    fn bilinear(&self, plane: &[[f32; 4]], uv: Vec2) -> [f32; 4] {
        let (texels, f) = self.footprint(uv);
        Self::blend(plane, texels, f)
    }

    /// Bilinear lookup for a roughness (`√α`) and view cosine.
    #[inline(always)]
    #[must_use]
    pub fn sample(&self, roughness: f32, cos_theta: f32) -> TableSample {
        let (texels, f) = self.footprint(Self::coords(roughness, cos_theta));
        let inv = Self::blend(&self.inv, texels, f);
        let m = Self::blend(&self.mag, texels, f);
        TableSample { inv, norm: m[0], fresnel: m[1] }
    }

    /// The fit error recorded for cell `(t, a)`.
    #[must_use]
    pub fn fit_error(&self, t: usize, a: usize) -> f32 {
        self.mag[t * self.size + a][2]
    }

    /// The horizon-clipped sphere form factor for the vector form factor `f`, from the table's
    /// sphere channel: `|f| · sphere(f.z/|f|, |f|)`, with `|f|` clamped at 1 (a sphere of
    /// angular radius 90°) as [`crate::edge::sphere_form_factor`] does, so the result is at most
    /// the channel's largest value (1).
    ///
    /// Twin: `ltc_sphere_form_factor_table` (WGSL).
    #[must_use]
    pub fn sphere_form_factor(&self, f: Vec3) -> f32 {
        let len = f.length();
        if !(len > 0.0) {
            return 0.0;
        }
        let sin2 = len.min(1.0);
        let uv = Vec2::new(f.z / len * 0.5 + 0.5, sin2);
        sin2 * self.bilinear(&self.mag, uv)[3]
    }

    /// Serializes (see the module docs).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut payload = Vec::with_capacity(self.size * self.size * 32);
        for c in self.inv.iter().chain(&self.mag) {
            for v in c {
                payload.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut out = Vec::with_capacity(HEADER_BYTES + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&TABLE_VERSION.to_le_bytes());
        out.extend_from_slice(&(self.brdf as u32).to_le_bytes());
        out.extend_from_slice(&(self.size as u32).to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        let sum = checksum(TABLE_VERSION, &out, &payload);
        out.extend_from_slice(&sum.to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Deserializes and validates (versions 1 and 2, see the module docs).
    ///
    /// # Errors
    /// Any [`TableError`]: short or long input, bad magic, unknown version or BRDF, non-zero
    /// flags or reserved field, bad size, checksum mismatch, or a value outside the ranges of
    /// [`LtcTable::try_new`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, LtcError> {
        if bytes.len() < HEADER_BYTES {
            return Err(TableError::Size { expected: HEADER_BYTES, got: bytes.len() }.into());
        }
        if &bytes[0..4] != MAGIC {
            return Err(TableError::Magic.into());
        }
        let u32_at = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        let version = u32_at(4);
        if !(1..=TABLE_VERSION).contains(&version) {
            return Err(TableError::Version(version).into());
        }
        let brdf = TableBrdf::from_id(u32_at(8)).ok_or(TableError::Brdf(u32_at(8)))?;
        let size = u32_at(12);
        if !(2..=1024).contains(&size) {
            return Err(TableError::Resolution(size).into());
        }
        // Both versions write 0 in both fields; no flag is defined.
        for (field, offset) in [("flags", 16), ("reserved", 20)] {
            if u32_at(offset) != 0 {
                return Err(TableError::Header { field, value: u32_at(offset) }.into());
            }
        }
        let size = size as usize;
        let expected = HEADER_BYTES + size * size * 32;
        if bytes.len() != expected {
            return Err(TableError::Size { expected, got: bytes.len() }.into());
        }
        let mut sum = [0u8; 8];
        sum.copy_from_slice(&bytes[24..32]);
        let stored = u64::from_le_bytes(sum);
        let payload = &bytes[HEADER_BYTES..];
        let computed = checksum(version, &bytes[..24], payload);
        if stored != computed {
            return Err(TableError::Checksum { stored, computed }.into());
        }
        let floats: Vec<f32> = payload.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let cells = size * size;
        let plane = |k: usize| -> Vec<[f32; 4]> {
            (0..cells)
                .map(|i| {
                    let o = (k * cells + i) * 4;
                    [floats[o], floats[o + 1], floats[o + 2], floats[o + 3]]
                })
                .collect()
        };
        Ok(Self::try_new(brdf, size, plane(0), plane(1))?)
    }
}

/// The checksum of a table file of `version`: FNV-1a 64 of the payload (version 1), or of the
/// header's first 24 bytes (magic to reserved) followed by the payload (version 2).
fn checksum(version: u32, header24: &[u8], payload: &[u8]) -> u64 {
    let start = 0xcbf2_9ce4_8422_2325;
    if version == 1 { fnv1a64(start, payload) } else { fnv1a64(fnv1a64(start, &header24[..24]), payload) }
}

/// FNV-1a, 64 bit, continuing from the state `h`: a corruption check for table files (not worth a
/// dependency, and not a security measure).
fn fnv1a64(mut h: u64, bytes: &[u8]) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: usize) -> LtcTable {
        let mut t = LtcTable::identity(TableBrdf::Ggx, n);
        let (inv, mag) = t.planes_mut();
        for (i, c) in inv.iter_mut().enumerate() {
            c[0] = 1.0 + i as f32;
            c[3] = 2.0 + (i % n) as f32;
        }
        for (i, c) in mag.iter_mut().enumerate() {
            c[0] = (i / n) as f32;
            c[1] = (i % n) as f32;
        }
        t
    }

    #[test]
    fn round_trip_and_corruption() {
        let t = ramp(8);
        let b = t.to_bytes();
        assert_eq!(LtcTable::from_bytes(&b).unwrap(), t);
        assert!(matches!(LtcTable::from_bytes(&b[..b.len() - 1]), Err(LtcError::Table(TableError::Size { .. }))));
        let mut v = b.clone();
        v[4] = 9;
        assert!(matches!(LtcTable::from_bytes(&v), Err(LtcError::Table(TableError::Version(9)))));
        let mut m = b.clone();
        m[0] = b'X';
        assert!(matches!(LtcTable::from_bytes(&m), Err(LtcError::Table(TableError::Magic))));
        let mut c = b.clone();
        c[HEADER_BYTES + 5] ^= 0x40;
        assert!(matches!(LtcTable::from_bytes(&c), Err(LtcError::Table(TableError::Checksum { .. }))));
        let mut k = b.clone();
        k[8] = 77;
        assert!(matches!(LtcTable::from_bytes(&k), Err(LtcError::Table(TableError::Brdf(77)))));
        // A NaN with a matching checksum is still rejected.
        let mut bad = t.clone();
        bad.planes_mut().0[3][1] = f32::NAN;
        assert!(matches!(LtcTable::from_bytes(&bad.to_bytes()), Err(LtcError::Table(TableError::Value { .. }))));
        // Version 2 checksums the header: a flipped BRDF id (1 → 2, both valid) is caught, and
        // the flags and reserved fields must be 0 in any version.
        let mut k = b.clone();
        k[8] = 2;
        assert!(matches!(LtcTable::from_bytes(&k), Err(LtcError::Table(TableError::Checksum { .. }))));
        for at in [16, 23] {
            let mut f = b.clone();
            f[at] = 1;
            assert!(matches!(LtcTable::from_bytes(&f), Err(LtcError::Table(TableError::Header { .. }))), "{at}");
        }
    }

    /// Version-1 bytes of `t`: the checksum covers the payload only.
    fn v1(t: &LtcTable) -> Vec<u8> {
        let mut b = t.to_bytes();
        b[4..8].copy_from_slice(&1u32.to_le_bytes());
        let sum = checksum(1, &b[..24], &b[HEADER_BYTES..]);
        b[24..32].copy_from_slice(&sum.to_le_bytes());
        b
    }

    #[test]
    fn version_1_is_still_read_with_its_header_checks() {
        let t = ramp(8);
        let old = v1(&t);
        assert_eq!(LtcTable::from_bytes(&old).unwrap(), t);
        let mut f = old.clone();
        f[17] = 4;
        assert!(matches!(LtcTable::from_bytes(&f), Err(LtcError::Table(TableError::Header { field: "flags", .. }))));
        let mut p = old.clone();
        p[HEADER_BYTES + 9] ^= 1;
        assert!(matches!(LtcTable::from_bytes(&p), Err(LtcError::Table(TableError::Checksum { .. }))));
        // Version 3 does not exist yet.
        let mut v = t.to_bytes();
        v[4] = 3;
        assert!(matches!(LtcTable::from_bytes(&v), Err(LtcError::Table(TableError::Version(3)))));
    }

    #[test]
    fn values_outside_their_ranges_are_rejected() {
        let t = ramp(4);
        // (plane, channel, value): mag channels are 4 + k in the error.
        let cases: [(usize, usize, f32); 9] = [
            (1, 0, -1e-3), // norm < 0
            (1, 0, 1e30),  // norm beyond MAX_MOMENT
            (1, 1, -0.5),  // fresnel < 0
            (1, 2, -1.0),  // fit error < 0
            (1, 3, 1.5),   // sphere > 1
            (1, 3, -0.1),  // sphere < 0
            (0, 0, 1e30),  // M⁻¹ entry beyond MAX_INV_ENTRY
            (0, 0, 0.0),   // singular: det = 0·m22 − 0·0
            (0, 0, -1.0),  // reflecting: det < 0
        ];
        for (plane, ch, value) in cases {
            let mut bad = t.clone();
            let (inv, mag) = bad.planes_mut();
            if plane == 0 {
                inv[5][ch] = value
            } else {
                mag[5][ch] = value
            }
            let err = bad.revalidate().unwrap_err();
            assert!(matches!(err, TableError::Value { cell: 5, .. } | TableError::Singular { cell: 5, .. }), "{err:?}");
            assert!(LtcTable::from_bytes(&bad.to_bytes()).is_err());
        }
        assert!(LtcTable::identity(TableBrdf::Ggx, 64).revalidate().is_ok());
    }

    #[test]
    fn lookup_hits_texel_centres_and_interpolates() {
        let n = 8;
        let t = ramp(n);
        // u = a/(N−1), v² = 1 − cosθ with v = t/(N−1) hits cell (t, a) exactly.
        for (tt, a) in [(0, 0), (3, 5), (7, 7), (2, 0)] {
            let r = a as f32 / (n - 1) as f32;
            let v = tt as f32 / (n - 1) as f32;
            let s = t.sample(r, 1.0 - v * v);
            let cell = t.inv_plane()[tt * n + a];
            assert!((s.inv[0] - cell[0]).abs() < 1e-4, "{tt},{a}: {} vs {}", s.inv[0], cell[0]);
            assert!((s.norm - tt as f32).abs() < 1e-4);
        }
        // Halfway between a = 2 and a = 3 in u: the mean of the two.
        let s = t.sample(2.5 / 7.0, 1.0);
        assert!((s.inv[3] - 4.5).abs() < 1e-4);
        // Clamped outside [0, 1].
        assert_eq!(t.sample(-1.0, 2.0), t.sample(0.0, 1.0));
    }

    #[test]
    fn sphere_form_factor_is_clamped_like_the_analytic_one() {
        // |F| > 1 (an over-long vector form factor from rounding or an approximate edge) is a
        // sphere of σ = 90°: the analytic version clamps sin²σ at 1; the table's must too.
        let t = LtcTable::identity(TableBrdf::Ggx, 64);
        for f in [1.2 * Vec3::Z, 3.0 * Vec3::new(0.6, 0.0, 0.8), 1.0001 * Vec3::new(0.0, 0.6, -0.8)] {
            let got = t.sphere_form_factor(f);
            let want = crate::edge::sphere_form_factor(f);
            assert!(got <= 1.0 && (got - want).abs() < 2.5e-2, "{f}: table {got}, analytic {want}");
        }
        assert_eq!(t.sphere_form_factor(1.2 * Vec3::Z), 1.0);
    }

    #[test]
    fn sphere_channel_matches_analytic() {
        let t = LtcTable::identity(TableBrdf::Ggx, 64);
        let (mut worst, mut worst_small) = (0.0_f32, 0.0_f32);
        for i in 0..=200 {
            for j in 1..=200 {
                let z = -1.0 + 2.0 * i as f32 / 200.0;
                let len = j as f32 / 200.0;
                let f = len * Vec3::new((1.0 - z * z).max(0.0).sqrt(), 0.0, z);
                let e = (t.sphere_form_factor(f) - crate::edge::sphere_form_factor(f)).abs();
                worst = worst.max(e);
                if len <= 0.9 {
                    worst_small = worst_small.max(e);
                }
            }
        }
        eprintln!("64² sphere table: max abs error {worst:e} overall, {worst_small:e} for |F| ≤ 0.9");
        // Bilinear interpolation of a smooth function on a 1/63 grid: ~h²/8·|f''| ≲ 1e-3 where the
        // factor is smooth; near |F| = 1 (σ → 90°) it behaves like √(1 − |F|), whose curvature is
        // unbounded, and the linear |F| axis of the published layout gives ~2e-2 there.
        // Measured: 2.8e-4 for |F| ≤ 0.9, 1.95e-2 overall.
        assert!(worst_small < 5e-4, "{worst_small}");
        assert!(worst < 2.5e-2, "{worst}");
    }
}
