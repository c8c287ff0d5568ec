//! Writers: the compact binary of ltc-core, EXR (f32/f16), the authors' `ltc_1`/`ltc_2` f32 layout,
//! and PNG previews of every channel.
//!
//! # Interop layout (`--format f32-pair`)
//! `ltc_1.f32` and `ltc_2.f32`: raw little-endian f32, array `[t][a][4]`, `a` = roughness index
//! (roughness = a/(N−1), α = roughness²), `t` = index of √(1 − cos θ) (t/(N−1)).
//! `ltc_1` = inverse(M) divided by its middle (1,1) entry, packed `(m00, m20, m02, m22)`, so the
//! runtime matrix is `[[x,0,z],[0,1,0],[y,0,w]]` (row-major); `ltc_2 = (norm, fresnel, 0, sphere)`,
//! where the sphere channel has its own axes (`a` ↔ z/2 + 1/2, `t` ↔ |F|). This is the layout of
//! the authors' published tables, so engines already using them (three.js, Bevy) can swap ours in.

use half::f16;
use ltc_core::LtcTable;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A write failed.
#[derive(Debug, Error)]
pub enum ExportError {
    /// Filesystem error, with the path.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// EXR encoder error.
    #[error("writing EXR {path}: {source}")]
    Exr {
        /// The file.
        path: PathBuf,
        /// Why.
        source: exr::error::Error,
    },
    /// PNG encoder error.
    #[error("writing PNG {path}: {source}")]
    Png {
        /// The file.
        path: PathBuf,
        /// Why.
        source: image::ImageError,
    },
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    std::fs::write(path, bytes).map_err(|source| ExportError::Io { path: path.to_owned(), source })
}

/// Writes the compact binary ([`LtcTable::to_bytes`]).
///
/// # Errors
/// [`ExportError::Io`].
pub fn write_binary(table: &LtcTable, path: &Path) -> Result<(), ExportError> {
    write_bytes(path, &table.to_bytes())
}

/// The two planes in the interop layout (`ltc_2` with the fit-error channel zeroed).
#[must_use]
pub fn interop_planes(table: &LtcTable) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    let inv = table.inv_plane().to_vec();
    let mag = table.mag_plane().iter().map(|m| [m[0], m[1], 0.0, m[3]]).collect();
    (inv, mag)
}

/// Writes `dir/ltc_1.f32` and `dir/ltc_2.f32` (see the module docs).
///
/// # Errors
/// [`ExportError::Io`].
pub fn write_f32_pair(table: &LtcTable, dir: &Path) -> Result<[PathBuf; 2], ExportError> {
    let (inv, mag) = interop_planes(table);
    let p1 = dir.join("ltc_1.f32");
    let p2 = dir.join("ltc_2.f32");
    write_bytes(&p1, &plane_bytes(&inv))?;
    write_bytes(&p2, &plane_bytes(&mag))?;
    Ok([p1, p2])
}

fn plane_bytes(p: &[[f32; 4]]) -> Vec<u8> {
    p.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
}

/// Reads a table in the interop layout (e.g. the authors' published one, for comparison).
///
/// # Errors
/// [`ExportError::Io`], or an `InvalidData` I/O error for files of the wrong size or values
/// the table type rejects.
pub fn read_f32_pair(dir: &Path, brdf: ltc_core::TableBrdf) -> Result<LtcTable, ExportError> {
    let read = |name: &str| -> Result<Vec<[f32; 4]>, ExportError> {
        let path = dir.join(name);
        let b = std::fs::read(&path).map_err(|source| ExportError::Io { path: path.clone(), source })?;
        Ok(b.chunks_exact(16)
            .map(|c| {
                let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                [f(0), f(4), f(8), f(12)]
            })
            .collect())
    };
    let inv = read("ltc_1.f32")?;
    let mag = read("ltc_2.f32")?;
    let n = (inv.len() as f64).sqrt().round() as usize;
    let bad = |msg: String| ExportError::Io {
        path: dir.to_owned(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, msg),
    };
    if n * n != inv.len() || mag.len() != inv.len() {
        return Err(bad(format!("ltc_1/ltc_2 hold {} and {} cells, not N² each", inv.len(), mag.len())));
    }
    LtcTable::try_new(brdf, n, inv, mag).map_err(|e| bad(e.to_string()))
}

/// EXR sample precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExrPrecision {
    /// 32-bit float.
    F32,
    /// 16-bit half float.
    F16,
}

/// Counts values that are non-zero in f32 but round to zero (or subnormal zero) in f16 — the
/// authors' half-float export lost 13 entries that way.
#[must_use]
pub fn f16_underflows(table: &LtcTable) -> usize {
    table
        .inv_plane()
        .iter()
        .chain(table.mag_plane())
        .flatten()
        .filter(|v| **v != 0.0 && f16::from_f32(**v).to_f32() == 0.0)
        .count()
}

/// Writes the two planes as `stem_1.exr` and `stem_2.exr` (RGBA, width = roughness axis).
///
/// # Errors
/// [`ExportError::Exr`].
pub fn write_exr(
    table: &LtcTable,
    dir: &Path,
    stem: &str,
    precision: ExrPrecision,
) -> Result<[PathBuf; 2], ExportError> {
    let n = table.size();
    let (inv, mag) = (table.inv_plane(), table.mag_plane());
    let p1 = dir.join(format!("{stem}_1.exr"));
    let p2 = dir.join(format!("{stem}_2.exr"));
    // Tiles in increasing order: the same table gives the same bytes (exr's default order writes
    // tiles as its compression threads finish them, which differs from run to run for tables of
    // more than one 64² tile).
    use exr::prelude::{Encoding, Image, IntoSample, LineOrder, SpecificChannels, Vec2, WritableImage};
    fn write<T: IntoSample>(
        path: &Path,
        n: usize,
        px: impl Sync + Fn(Vec2<usize>) -> [T; 4],
    ) -> exr::error::UnitResult {
        let encoding = Encoding { line_order: LineOrder::Increasing, ..Encoding::FAST_LOSSLESS };
        let channels = SpecificChannels::rgba(|p| {
            let [r, g, b, a] = px(p);
            (r, g, b, a)
        });
        Image::from_encoded_channels((n, n), encoding, channels).write().to_file(path)
    }
    for (path, plane) in [(&p1, inv), (&p2, mag)] {
        let px = |Vec2(x, y): Vec2<usize>| plane[y * n + x];
        let r = match precision {
            ExrPrecision::F32 => write(path, n, px),
            ExrPrecision::F16 => write(path, n, |p| px(p).map(f16::from_f32)),
        };
        r.map_err(|source| ExportError::Exr { path: path.clone(), source })?;
    }
    Ok([p1, p2])
}

/// Channel names, in plane order.
pub const CHANNELS: [&str; 8] = ["m00", "m20", "m02", "m22", "norm", "fresnel", "fit_error", "sphere"];

/// Writes one grey PNG per channel, `dir/stem_<channel>.png`, each stretched from its own
/// min (black) to max (white); returns `(path, min, max)` per channel so a caption can state the
/// scale. The `fit_error` preview is the per-cell fit error map.
///
/// # Errors
/// [`ExportError::Png`] or [`ExportError::Io`].
pub fn write_previews(table: &LtcTable, dir: &Path, stem: &str) -> Result<Vec<(PathBuf, f32, f32)>, ExportError> {
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Io { path: dir.to_owned(), source })?;
    let n = table.size();
    let mut out = Vec::new();
    for (k, name) in CHANNELS.iter().enumerate() {
        let value = |i: usize| if k < 4 { table.inv_plane()[i][k] } else { table.mag_plane()[i][k - 4] };
        let (lo, hi) = (0..n * n).map(value).fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        // Row 0 of the image is the grazing row so that view angle grows upwards.
        let img = image::GrayImage::from_fn(n as u32, n as u32, |x, y| {
            let t = n - 1 - y as usize;
            image::Luma([(((value(t * n + x as usize) - lo) / span) * 255.0).round() as u8])
        });
        let path = dir.join(format!("{stem}_{name}.png"));
        img.save(&path).map_err(|source| ExportError::Png { path: path.clone(), source })?;
        out.push((path, lo, hi));
    }
    Ok(out)
}
