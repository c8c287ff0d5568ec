//! Seeded fuzzing of the two doors untrusted data comes through (issue 12):
//!
//! * [`LtcTable::from_bytes`]: bit-flipped, overwritten, truncated and extended table files, and
//!   hostile tables whose checksum has been recomputed after their values were changed. Every
//!   input is either a typed error or accepted; none panics; an accepted input is byte-identical
//!   to a valid table (the current version checksums its whole header and payload) and shades
//!   finite and non-negative.
//!
//! * [`shade`] and [`try_shade`]: every horizon mode × edge mode over random and degenerate
//!   lights (collinear and duplicate vertices, concave stars, tiny, huge, near the point's plane,
//!   straddling its horizon, the point near the light's plane), views from the normal to grazing,
//!   roughness 0 … 1, world scales 1e-3 … 1e3 and offsets up to 1e3: no panic, no NaN/Inf, and
//!   every channel within its physical bound (see [`bounds`]).
//!
//! `LTC_FUZZ_N` sets the number of inputs (see each test); the defaults finish in a few seconds
//! in the test profile. The long run of the shading fuzz, 10⁸ inputs:
//! `LTC_FUZZ_N=100000000 LTC_FUZZ_REPORT=docs/fuzz.md cargo test -p ltc-core --release --test fuzz shade`
//! writes its counts to `docs/fuzz.md`, which `ltc-accuracy` embeds in `docs/ACCURACY.md`.

mod common;
use common::{log_uniform, random_unit};
use glam::Vec3;
use ltc_core::rng::Pcg32;
use ltc_core::table::{HEADER_BYTES, TABLE_VERSION};
use ltc_core::{
    EdgeMode, HorizonMode, LtcError, LtcTable, Material, Polygon, PolygonLight, ShadeOptions, Shaded, ShadingPoint,
    TableBrdf, Tables, shade, try_shade,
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

// ---------------------------------------------------------------------------------------------
// Shading.

const HORIZONS: [HorizonMode; 3] = [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable];
const EDGES: [EdgeMode; 3] = [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast];
const MODES: usize = 9;

/// One random light in the plane with unit normal `front` through `centre`, of size `size`: a
/// convex n-gon, a concave star, a rectangle with collinear (and duplicate) vertices on its
/// sides, or a thin sliver. CCW about `front`.
fn light_shape(r: &mut Pcg32, centre: Vec3, front: Vec3, size: f32) -> Vec<Vec3> {
    let (e1, e2) = ltc_core::numerics::orthonormal_basis(front);
    let at = |x: f32, y: f32| centre + e1 * (x * size) + e2 * (y * size);
    match r.next_u32() % 5 {
        0 => {
            let n = 3 + r.next_u32() as usize % 14;
            (0..n)
                .map(|i| {
                    let p = std::f32::consts::TAU * (i as f32 + 0.8 * r.next_f32()) / n as f32;
                    at(p.cos(), p.sin())
                })
                .collect()
        }
        1 => {
            let n = 2 * (3 + r.next_u32() as usize % 6);
            (0..n)
                .map(|i| {
                    let p = std::f32::consts::TAU * i as f32 / n as f32;
                    let rad = if i % 2 == 0 { 1.0 } else { 0.1 + 0.8 * r.next_f32() };
                    at(rad * p.cos(), rad * p.sin())
                })
                .collect()
        }
        2 => {
            vec![at(-1.0, -1.0), at(0.0, -1.0), at(1.0, -1.0), at(1.0, -1.0), at(1.0, 1.0), at(0.3, 1.0), at(-1.0, 1.0)]
        }
        3 => {
            let w = log_uniform(r, -4.0, -1.0);
            vec![at(-1.0, -w), at(1.0, -w), at(1.0, w), at(-1.0, w)]
        }
        _ => vec![at(-1.0, -0.6), at(1.0, -0.4), at(0.2, 1.0)],
    }
}

/// One fuzz configuration (valid inputs of [`shade`]), or `None` if the random polygon was
/// rejected by [`Polygon::try_new`] (then nothing is shaded).
fn configuration(r: &mut Pcg32) -> Option<(ShadingPoint, PolygonLight, Material)> {
    let scale = log_uniform(r, -3.0, 3.0);
    let origin =
        if r.next_u32().is_multiple_of(4) { (random_unit(r) * log_uniform(r, 0.0, 3.0)).round() } else { Vec3::ZERO };
    let normal = random_unit(r);
    // The light: tiny to huge, at a distance, with its plane anywhere; or laid near the point's
    // tangent plane; or with the point near the light's plane.
    let dist = log_uniform(r, -2.0, 1.0);
    let size = dist * log_uniform(r, -4.0, 4.0);
    let mut front = random_unit(r);
    let mut centre = random_unit(r) * dist;
    match r.next_u32() % 4 {
        // The light's plane within 1e-7 … 1 of its size from the point.
        0 => {
            let h = size * log_uniform(r, -7.0, 0.0) * if r.next_u32().is_multiple_of(2) { 1.0 } else { -1.0 };
            let (e1, e2) = ltc_core::numerics::orthonormal_basis(front);
            centre = front * h + (e1 * (r.next_f32() - 0.5) + e2 * (r.next_f32() - 0.5)) * (3.0 * size);
        }
        // Straddling or touching the point's horizon.
        1 => {
            let (t, _) = ltc_core::numerics::orthonormal_basis(normal);
            front = (t + normal * (r.next_f32() - 0.5) * 0.01).normalize();
            centre = (normal * (r.next_f32() - 0.5) * size * 0.1) + random_unit(r) * dist;
        }
        _ => {}
    }
    let verts: Vec<Vec3> = light_shape(r, centre, front, size).into_iter().map(|v| (v * scale) + origin).collect();
    let polygon = Polygon::try_new(&verts).ok()?;
    let view = {
        let (t, _) = ltc_core::numerics::orthonormal_basis(normal);
        match r.next_u32() % 4 {
            0 => normal,
            1 => (normal * log_uniform(r, -7.0, -1.0) + t).normalize(),
            _ => {
                let v = random_unit(r);
                if v.dot(normal) < 0.0 { -v } else { v }
            }
        }
    };
    let radiance = if r.next_u32().is_multiple_of(16) {
        Vec3::splat(log_uniform(r, -30.0, 30.0))
    } else {
        Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 10.0
    };
    let light = PolygonLight { polygon, radiance, two_sided: r.next_u32().is_multiple_of(3) };
    let pick01 = |r: &mut Pcg32| match r.next_u32() % 5 {
        0 => 0.0,
        1 => 1.0,
        _ => r.next_f32(),
    };
    let material = Material {
        base_color: Vec3::new(pick01(r), pick01(r), pick01(r)),
        metallic: pick01(r),
        roughness: pick01(r),
        dielectric_f0: pick01(r),
    };
    Some((ShadingPoint { position: origin, normal, view }, light, material))
}

/// The physical bounds `(specular, diffuse)` of [`shade`]'s output, per channel.
///
/// `shade` computes `specular = L·w·I_s` with `w = F0·norm + (1 − F0)·fresnel` from the GGX
/// table at `(roughness, cos θ)` (Hill & Heitz 2016's Schlick split), and
/// `diffuse = L·base·(1 − metallic)·(n_d·I_d)` with `n_d` the diffuse table's norm (1 for Lambert).
/// `I_s`, `I_d` are LTC integrals of normalized distributions over (part of) the sphere: in
/// [0, 1] (clamped at 0; the sphere modes' formula is at most 1 for `|F|` clamped at 1). With
/// `F0 ∈ [0, 1]` and a validated table (`norm`, `fresnel` ≥ 0), `w ≥ 0`, so
/// `0 ≤ specular ≤ L·w` and `0 ≤ diffuse ≤ L·base·(1 − metallic)·n_d`: the same products `shade`
/// forms, in the same order, so rounding only enters through `I` (see [`tolerance`]).
fn bounds(p: &ShadingPoint, light: &PolygonLight, m: &Material, tables: Tables<'_>) -> (Vec3, Vec3) {
    let cos = ltc_core::shade::shading_frame(p.normal, p.view).1;
    let roughness = m.roughness.clamp(0.0, 1.0);
    let s = tables.ggx.sample(roughness, cos);
    let f0 = m.f0();
    let w = f0 * s.norm + (Vec3::ONE - f0) * s.fresnel;
    let n_d = tables.diffuse.map_or(1.0, |t| t.sample(roughness, cos).norm);
    (light.radiance * w, light.radiance * m.diffuse_color() * n_d)
}

/// How far above 1 an integral of an `n`-vertex light may round: after two clips at most `9n/4`
/// edges, each contributing `|θ n̂_z|/(2π) ≤ 1/2` with the relative error of its `θ/sin θ`
/// (≤ 3e-6 for the fast fit, the largest, measured in `edge.rs`) plus ~10u from its products and
/// normalizations; plus a few ulps for the products of the bound. Measured: well below (see the
/// printed maxima).
fn tolerance(n: usize) -> f32 {
    let u = f32::EPSILON / 2.0;
    2.25 * n as f32 * 0.5 * (3e-6 + 10.0 * u) + 8.0 * u
}

#[derive(Clone, Copy, Default, Debug)]
struct ModeCounts {
    inputs: u64,
    panics: u64,
    non_finite: u64,
    negative: u64,
    above_bound: u64,
    /// Largest `output / bound` seen.
    max_ratio: f32,
}

impl ModeCounts {
    fn merge(&mut self, o: &Self) {
        self.inputs += o.inputs;
        self.panics += o.panics;
        self.non_finite += o.non_finite;
        self.negative += o.negative;
        self.above_bound += o.above_bound;
        self.max_ratio = self.max_ratio.max(o.max_ratio);
    }

    fn check(&mut self, out: Option<Shaded>, (bs, bd): (Vec3, Vec3), tol: f32) {
        self.inputs += 1;
        let Some(out) = out else {
            self.panics += 1;
            return;
        };
        for (v, b) in [(out.specular, bs), (out.diffuse, bd)] {
            if !v.is_finite() {
                self.non_finite += 1;
            } else if v.min_element() < 0.0 {
                self.negative += 1;
            } else {
                for k in 0..3 {
                    if v[k] > b[k] * (1.0 + tol) {
                        self.above_bound += 1;
                    }
                    if b[k] > 0.0 && b[k].is_finite() {
                        self.max_ratio = self.max_ratio.max(v[k] / b[k]);
                    }
                }
            }
        }
    }
}

/// Runs configurations `chunk·CHUNK .. (chunk + 1)·CHUNK` (each chunk its own PCG stream, so the
/// counts do not depend on the thread count).
fn fuzz_chunk(chunk: u64, configs: u64, counts: &mut [ModeCounts; MODES + 1], rejected: &mut u64) {
    let ggx = ltc_core::defaults::ggx();
    let disney = ltc_core::defaults::disney_diffuse();
    let mut r = Pcg32::new(2024, chunk);
    for _ in 0..configs {
        let Some((p, light, m)) = configuration(&mut r) else {
            *rejected += 1;
            continue;
        };
        let tables = Tables { ggx, diffuse: if r.next_u32().is_multiple_of(2) { Some(disney) } else { None } };
        let b = bounds(&p, &light, &m, tables);
        let tol = tolerance(light.polygon.len());
        for (k, (horizon, edge)) in HORIZONS.iter().flat_map(|h| EDGES.iter().map(move |e| (*h, *e))).enumerate() {
            let options = ShadeOptions { horizon, edge };
            let out = catch_unwind(|| shade(&p, &light, &m, tables, options)).ok();
            counts[k].check(out, b, tol);
        }
        // try_shade on the same point given with arbitrary lengths of normal and view: accepted,
        // and within the bounds of the unit vectors it shades with.
        let q = ShadingPoint {
            normal: p.normal * log_uniform(&mut r, -30.0, 30.0),
            view: p.view * log_uniform(&mut r, -30.0, 30.0),
            ..p
        };
        let unit = |v: Vec3| ltc_core::shade::unit_for_shading(v).expect("non-zero");
        let bq = bounds(&ShadingPoint { normal: unit(q.normal), view: unit(q.view), ..q }, &light, &m, tables);
        let out = catch_unwind(|| try_shade(&q, &light, &m, tables, ShadeOptions::default()));
        match out {
            Ok(Ok(s)) => counts[MODES].check(Some(s), bq, tol),
            Ok(Err(e)) => panic!("try_shade rejected valid input {q:?}: {e}"),
            Err(_) => counts[MODES].check(None, b, tol),
        }
    }
}

#[test]
fn shade_never_panics_and_never_exceeds_the_bounds() {
    // Inputs = shade calls: configurations × 9 modes (+ one try_shade each); 1.2·10⁶
    // configurations' worth by default, of which ~10% are polygons try_new rejects.
    let n = fuzz_n(1_200_000);
    let started = std::time::Instant::now();
    const CHUNK: u64 = 4_000;
    let configs = n.div_ceil(MODES as u64);
    let chunks = configs.div_ceil(CHUNK);
    let next = std::sync::atomic::AtomicU64::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(16);
    // A panic inside `shade` is counted, not printed once per case.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let results: Vec<([ModeCounts; MODES + 1], u64)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut c = [ModeCounts::default(); MODES + 1];
                    let mut rejected = 0;
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= chunks {
                            break;
                        }
                        fuzz_chunk(k, CHUNK.min(configs - k * CHUNK), &mut c, &mut rejected);
                    }
                    (c, rejected)
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    std::panic::set_hook(hook);
    let mut total = [ModeCounts::default(); MODES + 1];
    let mut rejected = 0;
    for (c, rj) in &results {
        for k in 0..=MODES {
            total[k].merge(&c[k]);
        }
        rejected += rj;
    }
    let names: Vec<String> = HORIZONS
        .iter()
        .flat_map(|h| EDGES.iter().map(move |e| format!("{h:?} × {e:?}")))
        .chain(std::iter::once("try_shade (Clip × Polynomial)".to_string()))
        .collect();
    eprintln!("shade fuzz: {configs} configurations ({rejected} polygons rejected by try_new), {threads} threads");
    let mut bad = 0;
    for (name, c) in names.iter().zip(&total) {
        eprintln!(
            "  {name:32} inputs {:>9}  panics {}  NaN/Inf {}  negative {}  above bound {}  max output/bound {:.7}",
            c.inputs, c.panics, c.non_finite, c.negative, c.above_bound, c.max_ratio
        );
        bad += c.panics + c.non_finite + c.negative + c.above_bound;
    }
    let shaded: u64 = total[..MODES].iter().map(|c| c.inputs).sum();
    eprintln!("  {shaded} shade calls");
    // LTC_FUZZ_REPORT=docs/fuzz.md: the counts as the markdown docs/ACCURACY.md embeds.
    if let Ok(path) = std::env::var("LTC_FUZZ_REPORT") {
        let mut md = format!(
            "Generated by `LTC_FUZZ_N={n} LTC_FUZZ_REPORT={path} cargo test -p ltc-core --release --test fuzz shade` \
             ({}, {threads} threads, {:.0} s): {configs} seeded configurations, {rejected} rejected by \
             `Polygon::try_new`, {shaded} `shade` calls. Bound per channel: specular ≤ L·(F0·norm + \
             (1 − F0)·fresnel), diffuse ≤ L·base·(diffuse norm), both + at most {:.1e} relative rounding (see `bounds`, `tolerance` in \
             `crates/ltc-core/tests/fuzz.rs`).\n\n\
             | mode | inputs | panics | NaN/Inf | negative | above bound | max output/bound |\n\
             |---|---:|---:|---:|---:|---:|---:|\n",
            std::env::consts::ARCH,
            started.elapsed().as_secs_f64(),
            tolerance(ltc_core::MAX_VERTICES),
        );
        for (name, c) in names.iter().zip(&total) {
            md += &format!(
                "| {name} | {} | {} | {} | {} | {} | {:.7} |\n",
                c.inputs, c.panics, c.non_finite, c.negative, c.above_bound, c.max_ratio
            );
        }
        // Relative to the workspace root (tests run in the package's directory).
        let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(&path);
        std::fs::write(&out, md).unwrap_or_else(|e| panic!("write {}: {e}", out.display()));
    }
    assert!(shaded >= n * 3 / 4, "too many rejected configurations: {shaded} of {n}");
    assert_eq!(bad, 0, "see the table above");
}
