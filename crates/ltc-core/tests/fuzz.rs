//! Seeded fuzzing of the two doors untrusted data comes through (issue 12):
//!
//! * [`LtcTable::from_bytes`]: bit-flipped, overwritten, truncated and extended table files, and
//!   hostile tables whose checksum has been recomputed after their values were changed. Every
//!   input is either a typed error or accepted; none panics; an accepted input is byte-identical
//!   to a valid table (the current version checksums its whole header and payload) and shades
//!   finite and non-negative.
//!
//! `LTC_FUZZ_N` scales the runs (see each test); the defaults finish in a few seconds.

use glam::Vec3;
use ltc_core::rng::Pcg32;
use ltc_core::table::{HEADER_BYTES, TABLE_VERSION};
use ltc_core::{
    HorizonMode, LtcError, LtcTable, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, TableBrdf, Tables,
    shade,
};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// `LTC_FUZZ_N`, or `default`.
fn fuzz_n(default: u64) -> u64 {
    std::env::var("LTC_FUZZ_N").ok().and_then(|s| s.replace('_', "").parse().ok()).unwrap_or(default)
}

/// FNV-1a 64, as the documented byte format uses it.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A realistic small table: every 8th cell of the default GGX table (8 × 8).
fn small_table() -> LtcTable {
    let g = ltc_core::defaults::ggx();
    let (n, step) = (8, 9);
    let pick = |plane: &[[f32; 4]]| -> Vec<[f32; 4]> {
        (0..n * n).map(|i| plane[(i / n) * step * 64 + (i % n) * step]).collect()
    };
    LtcTable::try_new(TableBrdf::Ggx, n, pick(g.inv_plane()), pick(g.mag_plane())).unwrap()
}

/// The version-1 bytes of `t` (checksum over the payload only), written from the documented
/// layout: what tables baked before version 2 contain.
fn v1_bytes(t: &LtcTable) -> Vec<u8> {
    let mut b = t.to_bytes();
    b[4..8].copy_from_slice(&1u32.to_le_bytes());
    let sum = fnv1a64(&b[HEADER_BYTES..]);
    b[24..32].copy_from_slice(&sum.to_le_bytes());
    b
}

/// Re-signs bytes after their content was changed (a hostile, not a corrupt, file): version 1
/// checksums the payload, later versions the header's first 24 bytes and the payload.
fn resign(b: &mut [u8]) {
    let mut h = if b[4..8] == 1u32.to_le_bytes() { Vec::new() } else { b[..24].to_vec() };
    h.extend_from_slice(&b[HEADER_BYTES..]);
    let sum = fnv1a64(&h);
    b[24..32].copy_from_slice(&sum.to_le_bytes());
}

/// Shades a few seeded configurations with `t` as both tables in every horizon mode: every channel
/// finite and non-negative.
fn shades_sanely(t: &LtcTable) -> bool {
    let mut r = Pcg32::new(3, 3);
    let light = PolygonLight {
        polygon: Polygon::rectangle(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.7, 0.0, 0.0), Vec3::new(0.0, 0.3, 0.5)),
        radiance: Vec3::splat(3.0),
        two_sided: true,
    };
    (0..24).all(|i| {
        let normal = Vec3::new(r.next_f32() - 0.5, 1.0, r.next_f32() - 0.5).normalize();
        let view = Vec3::new(r.next_f32() - 0.5, r.next_f32(), r.next_f32() - 0.5).normalize_or(normal);
        let view = if view.dot(normal) < 0.0 { -view } else { view };
        let p = ShadingPoint { position: Vec3::new(r.next_f32() - 0.5, 0.0, r.next_f32() - 0.5), normal, view };
        let m = Material { roughness: (i % 5) as f32 / 4.0, metallic: r.next_f32(), ..Material::default() };
        [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable].into_iter().all(|horizon| {
            let o = shade(
                &p,
                &light,
                &m,
                Tables { ggx: t, diffuse: Some(t) },
                ShadeOptions { horizon, ..Default::default() },
            );
            let all = [o.specular, o.diffuse];
            all.iter().all(|c| c.is_finite() && c.min_element() >= 0.0)
        })
    })
}

/// One corruption of `base`, by kind.
fn corrupt(r: &mut Pcg32, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    let pos = |r: &mut Pcg32, len: usize| -> usize {
        // Half of the edits in the header, where a few bytes carry meaning.
        if r.next_u32().is_multiple_of(2) {
            (r.next_u32() as usize) % HEADER_BYTES.min(len)
        } else {
            (r.next_u32() as usize) % len
        }
    };
    match r.next_u32() % 6 {
        // 1 to 8 bit flips.
        0 | 1 => {
            for _ in 0..1 + r.next_u32() % 8 {
                let p = pos(r, b.len());
                b[p] ^= 1 << (r.next_u32() % 8);
            }
        }
        // A random byte overwritten, 1 to 4 times.
        2 => {
            for _ in 0..1 + r.next_u32() % 4 {
                let p = pos(r, b.len());
                b[p] = r.next_u32() as u8;
            }
        }
        // Truncated.
        3 => b.truncate((r.next_u32() as usize) % b.len()),
        // Extended.
        4 => {
            for _ in 0..1 + r.next_u32() % 64 {
                b.push(r.next_u32() as u8);
            }
        }
        // A header field set to a small random value (the likeliest wrong value).
        _ => {
            let field = 4 * (1 + r.next_u32() as usize % 5);
            b[field..field + 4].copy_from_slice(&(r.next_u32() % 4).to_le_bytes());
        }
    }
    b
}

#[derive(Default, Debug)]
struct Counts {
    inputs: u64,
    errors: u64,
    accepted_identical: u64,
    accepted_other: u64,
    /// Accepted inputs that the rule for the version does not allow.
    accepted_wrongly: u64,
    /// Accepted inputs that shade NaN, Inf or negative.
    bad_shading: u64,
    panics: u64,
}

fn fuzz_bytes(base: &[u8], seed: u64, n: u64, accept_ok: impl Fn(&[u8]) -> bool) -> Counts {
    let mut r = Pcg32::new(seed, 11);
    let mut c = Counts::default();
    for _ in 0..n {
        let b = corrupt(&mut r, base);
        c.inputs += 1;
        match catch_unwind(AssertUnwindSafe(|| LtcTable::from_bytes(&b))) {
            Err(_) => c.panics += 1,
            Ok(Err(LtcError::Table(_))) => c.errors += 1,
            Ok(Err(e)) => panic!("untyped table error {e:?}"),
            Ok(Ok(t)) => {
                c.bad_shading += u64::from(!shades_sanely(&t));
                if b == base {
                    c.accepted_identical += 1;
                } else {
                    c.accepted_other += 1;
                    c.accepted_wrongly += u64::from(!accept_ok(&b));
                }
            }
        }
    }
    c
}

#[test]
fn from_bytes_rejects_every_corruption() {
    // 10⁵ by default (~1 s); LTC_FUZZ_N=10_000_000 for a long run.
    let n = fuzz_n(100_000);
    let t = small_table();
    let current = t.to_bytes();
    assert_eq!(u32::from_le_bytes(current[4..8].try_into().unwrap()), TABLE_VERSION);
    let c = fuzz_bytes(&current, 1, n, |_| false);
    eprintln!("from_bytes, current version: {c:?}");
    eprintln!("  accepted and not identical: {:.3}%", 100.0 * c.accepted_other as f64 / c.inputs as f64);
    assert_eq!((c.panics, c.accepted_other, c.bad_shading), (0, 0, 0), "{c:?}");
    assert_eq!(c.inputs, c.errors + c.accepted_identical);

    // Version 1 (still read): its checksum covers the payload only, and its header has one
    // field the format cannot protect, the BRDF id (1 ↔ 2 are both valid): an accepted
    // corruption may differ from the original in that field and nowhere else.
    let old = v1_bytes(&t);
    assert_eq!(LtcTable::from_bytes(&old).unwrap(), t);
    let only_brdf_differs =
        |b: &[u8]| b.len() == old.len() && (0..b.len()).all(|i| (8..12).contains(&i) || b[i] == old[i]);
    let c = fuzz_bytes(&old, 2, n / 4, only_brdf_differs);
    eprintln!("from_bytes, version 1: {c:?}");
    assert_eq!((c.panics, c.accepted_wrongly, c.bad_shading), (0, 0, 0), "{c:?}");

    // The real default table, fewer times (128 KiB each).
    let c = fuzz_bytes(ltc_core::defaults::ggx_bytes(), 3, (n / 200).max(50), |_| false);
    eprintln!("from_bytes, default GGX table: {c:?}");
    assert_eq!((c.panics, c.accepted_other, c.bad_shading), (0, 0, 0), "{c:?}");
}

#[test]
fn from_bytes_rejects_hostile_values() {
    // Well-formed files (checksum recomputed) whose values were changed: each is either rejected
    // as a typed error or shades finite and non-negative.
    let n = fuzz_n(100_000) / 10;
    let base = small_table().to_bytes();
    let mut r = Pcg32::new(5, 5);
    let nasty = [f32::NAN, f32::INFINITY, -1.0, -1e-30, 0.0, 1e30, -1e30, 3.0e38, 1e-38, 2.0, 1.0001, 100.0];
    let (mut rejected, mut accepted, mut bad) = (0u64, 0u64, 0u64);
    for _ in 0..n {
        let mut b = base.clone();
        for _ in 0..1 + r.next_u32() % 3 {
            let cells = (b.len() - HEADER_BYTES) / 4;
            let at = HEADER_BYTES + 4 * (r.next_u32() as usize % cells);
            let v = if r.next_u32().is_multiple_of(2) {
                nasty[r.next_u32() as usize % nasty.len()]
            } else {
                f32::from_bits(r.next_u32())
            };
            b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
        resign(&mut b);
        match catch_unwind(AssertUnwindSafe(|| LtcTable::from_bytes(&b))) {
            Err(_) => panic!("from_bytes panicked"),
            Ok(Err(LtcError::Table(_))) => rejected += 1,
            Ok(Err(e)) => panic!("untyped table error {e:?}"),
            Ok(Ok(t)) => {
                bad += u64::from(!shades_sanely(&t));
                accepted += 1;
            }
        }
    }
    eprintln!("hostile values: {n} tables, {rejected} rejected, {accepted} accepted, {bad} of them shade NaN/Inf/< 0");
    assert_eq!(bad, 0);
}
