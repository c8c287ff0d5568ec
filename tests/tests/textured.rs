//! Textured polygon lights (Heitz et al. 2016 §5.3): the GPU twins against ltc-core's CPU
//! reference (`ltc_core::texture`), on whatever adapter is present (lavapipe in CI).
//!
//! * `fetch_point_lod_and_sample_match_ltc_core`: the texture conformance kernel — the WGSL
//!   `ltc_inverse`, `ltc_fetch_point`, `ltc_lod_for_sigma`, `ltc_texture_sample` and the fetch end
//!   to end against `Mat3::inverse`, `fetch_point`, `lod_for_sigma`, `LightTexture::sample`, each
//!   stage fed the CPU's input, on a seeded battery of cases.
//! * `gpu_prefilter_equals_cpu_pyramid`: the compute prefilter's levels against
//!   `LightTexture::prefilter`, texel by texel.
//! * `textured_plane_matches_shade_textured`: a plane lit by a textured quad and a textured n-gon,
//!   pixel by pixel against `shade_textured` (Lambert and Disney diffuse).
//! * `constant_texture_equals_untextured_image`: the textured path with a constant texture
//!   (uploaded at prepare, and through the dynamic-texture update) equals the untextured one.
//!
//! The timing in docs/BENCHMARKS.md ("Textured lights") comes from the ignored
//! `prefilter_benchmark` (command in its doc comment).

use glam::{Mat3, Vec2, Vec3, Vec4};
use ltc_core::rng::Pcg32;
use ltc_core::shade::{LocalPolygon, shading_frame, specular_ltc};
use ltc_core::texture::{
    DEFAULT_FOOTPRINT, Level, LightTexture, TextureFrame, fetch_point, polygon_mask, shade_textured,
};
use ltc_core::{Ltc, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, shade};
use ltc_render::LtcLighting;
use ltc_render::conformance::{TexConfCase, run_texture};
use ltc_render::light_texture::{Atlas, PrefilterPlan, SAMPLER_PATH_TOLERANCE, prefilter_on_gpu};
use ltc_render::{
    AreaLight, Camera, DebugView, DiffuseModel, LightImage, LightTextureFetch, Mesh, PbrMaterial, PipelineKey,
    RenderSettings, Renderer, Scene, Tonemap,
};

/// A colourful procedural texture: stripes, a checker and a gradient (every level differs).
fn pattern(w: usize, h: usize) -> Vec<Vec3> {
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            let checker = if ((x * 6.0) as i32 + (y * 4.0) as i32) % 2 == 0 { 1.0 } else { 0.15 };
            Vec3::new(0.2 + 1.8 * x, checker, 0.5 + 0.5 * (x * 23.0 + y * 7.0).sin()) * (0.5 + y)
        })
        .collect()
}

fn rand_unit(r: &mut Pcg32) -> Vec3 {
    loop {
        let v = Vec3::new(r.next_f32() * 2.0 - 1.0, r.next_f32() * 2.0 - 1.0, r.next_f32() * 2.0 - 1.0);
        let l = v.length();
        if l > 1e-3 && l <= 1.0 {
            return v / l;
        }
    }
}

/// A regular n-gon (counter-clockwise about `normal`).
fn ngon(center: Vec3, normal: Vec3, radius: f32, n: usize, twist: f32) -> Polygon {
    let (a, b) = normal.any_orthonormal_pair();
    let b = if a.cross(b).dot(normal) < 0.0 { -b } else { b };
    let v: Vec<Vec3> = (0..n)
        .map(|i| {
            let phi = twist + std::f32::consts::TAU * i as f32 / n as f32;
            center + radius * (phi.cos() * a + phi.sin() * b)
        })
        .collect();
    Polygon::try_new(&v).unwrap()
}

fn frame_for(p: &Polygon) -> TextureFrame {
    if p.len() == 4 { TextureFrame::for_quad(p) } else { TextureFrame::for_polygon(p) }
}

/// The GPU's atan2 error the form-factor tolerances assume (conformance.rs: 3× the lavapipe sweep
/// of gpu_precision.rs).
const GPU_ATAN2: f32 = 6e-5;

/// The lobe's form-factor vector exactly as `fetch_point` computes it (surface clip, M⁻¹,
/// cosine clip, exact edges) and `S = Σ|edge term|/2π`, the magnitude its sum cancels from.
fn lobe_f(ltc: &Ltc, local: &LocalPolygon) -> Option<(Vec3, f32)> {
    let above = ltc_core::clip_to_horizon(local.vertices());
    let t: Vec<Vec3> = above.vertices().iter().map(|v| ltc.inv_m * *v).collect();
    let clipped = ltc_core::clip_to_horizon(&t);
    if clipped.is_empty() {
        return None;
    }
    let v = clipped.vertices();
    let f = ltc_core::form_factor_vector(v, ltc_core::EdgeMode::Exact);
    let s: f32 = (0..v.len())
        .map(|i| ltc_core::edge::edge_vector(v[i].normalize(), v[(i + 1) % v.len()].normalize()).length())
        .sum::<f32>()
        * ltc_core::edge::INV_TWO_PI;
    Some((f, s))
}

/// The second half of `fetch_point` from a given form-factor vector (the error propagation
/// below perturbs `f`).
fn fetch_at(ltc: &Ltc, local: &LocalPolygon, frame: &TextureFrame, f: Vec3) -> (Vec2, f32) {
    ltc_core::texture::fetch_point_at(ltc, local, frame, f, DEFAULT_FOOTPRINT)
}

/// How far the fetch uv (clamped to the texture) moves when `f` moves by up to `delta` per
/// component (the 26 corners, edge and face centres of that box): the propagated bound of a
/// stage fed an `f` within `delta` of the CPU's.
fn uv_sensitivity(ltc: &Ltc, local: &LocalPolygon, frame: &TextureFrame, f: Vec3, delta: f32) -> f32 {
    let base = fetch_at(ltc, local, frame, f).0.clamp(Vec2::ZERO, Vec2::ONE);
    let mut worst = 0.0f32;
    for k in 0..27 {
        let d = Vec3::new((k % 3) as f32 - 1.0, ((k / 3) % 3) as f32 - 1.0, (k / 9) as f32 - 1.0);
        let uv = fetch_at(ltc, local, frame, f + d * delta).0.clamp(Vec2::ZERO, Vec2::ONE);
        worst = worst.max((uv - base).abs().max_element());
    }
    worst
}

fn cols(m: Mat3) -> [[f32; 4]; 3] {
    [m.x_axis.extend(0.0).to_array(), m.y_axis.extend(0.0).to_array(), m.z_axis.extend(0.0).to_array()]
}

struct Case {
    family: &'static str,
    ltc: Ltc,
    local: LocalPolygon,
    frame: TextureFrame,
    sample: Vec4,
}

/// The seeded battery: ordinary lights, lights straddling the horizon, grazing views, tiny far
/// lights, huge near lights, points behind the light; quads (`for_quad`) and 3..16-gons
/// (`for_polygon`); GGX lobes of any roughness, the identity (Lambert) and Disney lobes.
fn cases(seed: u64, count: usize) -> Vec<Case> {
    let ggx = ltc_core::defaults::ggx();
    let disney = ltc_core::defaults::disney_diffuse();
    let mut r = Pcg32::new(seed, 11);
    let families = ["ordinary", "straddling", "grazing", "tiny far", "huge near", "behind"];
    (0..count)
        .map(|i| {
            let family = families[i % families.len()];
            let n = if i % 3 == 0 { 4 } else { 3 + (r.next_u32() % 14) as usize };
            let (dist, size) = match family {
                "tiny far" => (20.0 + 30.0 * r.next_f32(), 0.02 + 0.05 * r.next_f32()),
                "huge near" => (0.05 + 0.2 * r.next_f32(), 3.0 + 5.0 * r.next_f32()),
                _ => (0.5 + 2.0 * r.next_f32(), 0.2 + 1.0 * r.next_f32()),
            };
            let mut dir = rand_unit(&mut r);
            dir.y = match family {
                "straddling" => 0.05 * (r.next_f32() - 0.5),
                "behind" => dir.y.abs().max(0.2),
                _ => dir.y.abs().max(0.1),
            };
            let center = dir.normalize() * dist;
            // Facing the point (or away from it for "behind"), tilted at random.
            let towards = (-center).normalize();
            let facing = if family == "behind" { -towards } else { towards };
            let normal = (facing + 0.6 * rand_unit(&mut r)).normalize();
            let poly = if n == 4 {
                let (a, b) = normal.any_orthonormal_pair();
                let b = if a.cross(b).dot(normal) < 0.0 { -b } else { b };
                let (sx, sy) = (size * (0.3 + r.next_f32()), size * (0.3 + r.next_f32()));
                Polygon::rectangle(center, a * sx, b * sy)
            } else {
                ngon(center, normal, size, n, r.next_f32() * 6.0)
            };
            let view_y = if family == "grazing" { 0.002 + 0.02 * r.next_f32() } else { 0.1 + r.next_f32() };
            let view = Vec3::new(r.next_f32() - 0.5, view_y, r.next_f32() - 0.5).normalize();
            let (to_local, cos) = shading_frame(Vec3::Y, view);
            let local = LocalPolygon::new(&poly, Vec3::ZERO, to_local);
            let f = frame_for(&poly);
            let frame =
                TextureFrame { origin: to_local * f.origin, u_axis: to_local * f.u_axis, v_axis: to_local * f.v_axis };
            let roughness = r.next_f32();
            let ltc = match i % 5 {
                0 => Ltc::IDENTITY,
                1 => specular_ltc(disney, roughness, cos).0,
                _ => specular_ltc(ggx, roughness, cos).0,
            };
            let sample = Vec4::new(
                1.4 * r.next_f32() - 0.2,
                1.4 * r.next_f32() - 0.2,
                7.0 * r.next_f32() - 0.5,
                10f32.powf(4.0 * r.next_f32() - 3.5),
            );
            Case { family, ltc, local, frame, sample }
        })
        .collect()
}

/// The CPU pyramid as the GPU lays it out (levels concatenated) and its descriptor.
fn upload(texs: &[LightTexture]) -> (Vec<ltc_render::light_texture::GpuLightTexture>, Vec<[f32; 4]>) {
    let (mut descs, mut texels) = (Vec::new(), Vec::new());
    for tex in texs {
        let l0 = &tex.levels()[0];
        let plan = PrefilterPlan::new(l0.width as u32, l0.height as u32, texels.len() as u32);
        // run_texture places the pyramids in their own atlas (set_raw_pyramids).
        let atlas = Atlas::pack(&[plan.level_sizes()], 8192).unwrap();
        descs.push(plan.descriptor(&TextureFrame { origin: Vec3::ZERO, u_axis: Vec3::X, v_axis: Vec3::Y }, &atlas, 0));
        texels.extend(tex.levels().iter().flat_map(|l| l.texels.iter().map(|t| t.extend(1.0).to_array())));
    }
    (descs, texels)
}

/// The two texel indices and the weight of the second along one axis of `size` texels, as
/// ltc-core's bilinear computes them (clamp-to-edge).
fn taps(u: f32, size: usize) -> (usize, usize, f32) {
    let p = u.clamp(0.0, 1.0) * size as f32 - 0.5;
    let i0 = p.floor();
    let clamp = |i: f32| (i.max(0.0) as usize).min(size - 1);
    (clamp(i0), clamp(i0 + 1.0), p - i0)
}

/// The bilinear of `level` at `uv` as a sampler computes it: texels rounded by `round` (the atlas's
/// format) and weights by `weight` (the filter's precision).
fn emulated_bilinear(level: &Level, uv: Vec2, round: impl Fn(f32) -> f32, weight: impl Fn(f32) -> f32) -> Vec3 {
    let ((x0, x1, fx), (y0, y1, fy)) = (taps(uv.x, level.width), taps(uv.y, level.height));
    let t = |x: usize, y: usize| Vec3::from(level.texels[y * level.width + x].to_array().map(&round));
    let (fx, fy) = (weight(fx), weight(fy));
    let top: Vec3 = t(x0, y0) * (1.0 - fx) + t(x1, y0) * fx;
    let bottom: Vec3 = t(x0, y1) * (1.0 - fx) + t(x1, y1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The largest channel of the four texels the bilinear of `level` at `uv` blends.
fn footprint_max(level: &Level, uv: Vec2) -> f32 {
    let ((x0, x1, _), (y0, y1, _)) = (taps(uv.x, level.width), taps(uv.y, level.height));
    [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
        .iter()
        .map(|(x, y)| level.texels[y * level.width + x].max_element())
        .fold(0.0, f32::max)
}

/// LightTexture::sample's trilinear with each level's bilinear by `bilinear`, and the largest
/// texel the two levels blend (the scale of SAMPLER_PATH_TOLERANCE).
fn trilinear_with(tex: &LightTexture, uv: Vec2, lod: f32, bilinear: impl Fn(&Level, Vec2) -> Vec3) -> (Vec3, f32) {
    let levels = tex.levels();
    let lod = lod.clamp(0.0, (levels.len() - 1) as f32);
    let k0 = lod.floor() as usize;
    let k1 = (k0 + 1).min(levels.len() - 1);
    let f = lod - k0 as f32;
    let scale = footprint_max(&levels[k0], uv).max(footprint_max(&levels[k1], uv));
    let a = bilinear(&levels[k0], uv);
    if f == 0.0 || k0 == k1 {
        return (a, scale);
    }
    (a * (1.0 - f) + bilinear(&levels[k1], uv) * f, scale)
}

#[test]
fn fetch_point_lod_and_sample_match_ltc_core() {
    let Some((gpu, _lock)) = ltc_tests::gpu("fetch_point_lod_and_sample_match_ltc_core") else { return };
    // Two textures, a wide one and a tall one (their coarser levels below and beside level 0 in
    // the atlas), the second's region away from the atlas's corner; case i reads texture i % 2
    // (the sampler path computes each level's region from level 0's: ltc_atlas_level).
    let poly = ngon(Vec3::ZERO, Vec3::Z, 1.0, 7, 0.3);
    let tframe = TextureFrame::for_polygon(&poly);
    let texs: Vec<LightTexture> = [(40, 28), (28, 40)]
        .into_iter()
        .map(|(w, h)| {
            let mask = polygon_mask(&poly, &tframe, w, h);
            LightTexture::prefilter(w, h, &pattern(w, h), Some(&mask)).unwrap()
        })
        .collect();
    let (descs, texels) = upload(&texs);
    let battery = cases(2016, 6000);
    let lobes: Vec<Option<(Vec3, f32)>> = battery.iter().map(|c| lobe_f(&c.ltc, &c.local)).collect();
    let packed: Vec<TexConfCase> = battery
        .iter()
        .zip(&lobes)
        .enumerate()
        .map(|(i, (c, lobe))| {
            let mut local = [[0.0; 4]; ltc_core::MAX_VERTICES];
            for (d, v) in local.iter_mut().zip(c.local.vertices()) {
                *d = v.extend(0.0).to_array();
            }
            TexConfCase {
                local,
                inv_m: cols(c.ltc.inv_m),
                m: cols(c.ltc.m),
                frame: [
                    c.frame.origin.extend(0.0).to_array(),
                    c.frame.u_axis.extend(0.0).to_array(),
                    c.frame.v_axis.extend(0.0).to_array(),
                ],
                sample: c.sample.to_array(),
                f: lobe.map_or(Vec3::ZERO, |l| l.0).extend(0.0).to_array(),
                counts: [c.local.len as u32, (i % 2) as u32, DEFAULT_FOOTPRINT.to_bits(), 0],
            }
        })
        .collect();
    let mut lighting = LtcLighting::new(&gpu.device, &gpu.queue, ltc_core::defaults::ggx(), None).unwrap();
    let t0 = std::time::Instant::now();
    let results = run_texture(&gpu.device, &gpu.queue, &mut lighting, &packed, &descs, &texels).unwrap();
    eprintln!("texture conformance: {} cases in {:.2?}", results.len(), t0.elapsed());
    let (mut worst_inv, mut worst_at, mut worst_uv, mut worst_sigma, mut worst_lod, mut worst_sample) =
        (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
    let (mut worst_fetched, mut worst_f, mut max_drift) = (0.0f32, 0.0f32, 0.0f32);
    let (mut worst_atlas, mut worst_emulated) = (0.0f32, 0.0f32);
    let (mut valid, mut ill) = (0, 0);
    let (mut worst_quad, mut quads) = (0.0f32, 0usize);
    let mut ill_by_family: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    let mut fails = Vec::new();
    let mut fail = |i: usize, c: &Case, stage: &str, msg: String| {
        if fails.len() < 12 {
            fails.push(format!("case {i} ({}, n = {}): stage {stage}: {msg}", c.family, c.local.len));
        }
    };
    for (i, ((c, g), lobe)) in battery.iter().zip(&results).zip(&lobes).enumerate() {
        let tex = &texs[i % 2];
        // Stage inverse: glam's cofactor formula, the same operations: f32 rounding (±1 ulp of
        // FMA contraction per product) relative to the largest entry.
        let cpu_inv = c.ltc.inv_m.inverse();
        let scale = cpu_inv.abs().to_cols_array().iter().fold(0.0f32, |a, b| a.max(*b));
        for k in 0..3 {
            let d = (Vec4::from_array(g.inverse[k]).truncate() - cpu_inv.col(k)).abs().max_element() / scale;
            worst_inv = worst_inv.max(d);
            if d > 1e-5 {
                fail(i, c, "inverse", format!("column {k}: {:?} vs {}", g.inverse[k], cpu_inv.col(k)));
            }
        }
        // Stage lod of the case's σ: log₃ of a ratio, GPU log ≈ 1e-6 absolute.
        let lod = tex.lod_for_sigma(c.sample.w);
        let d = (g.lod[0] - lod).abs();
        worst_lod = worst_lod.max(d);
        if d > 1e-4 {
            fail(i, c, "lod", format!("{} vs {lod} (σ {})", g.lod[0], c.sample.w));
        }
        // Stage sample: the same bilinear/trilinear arithmetic on the same texels.
        let s = tex.sample(c.sample.truncate().truncate(), c.sample.z);
        let d = (Vec4::from_array(g.sample).truncate() - s).abs().max_element() / s.max_element().max(1e-3);
        worst_sample = worst_sample.max(d);
        if d > 1e-5 {
            fail(i, c, "sample", format!("{:?} vs {s}", g.sample));
        }
        // Stage sample through the atlas's sampler: within SAMPLER_PATH_TOLERANCE of the
        // largest texel blended (its derivation: f16 texels, 8-bit weights), measured here on
        // this adapter and on an emulated 8-bit filter (truncated weights, the worse rounding)
        // over f16 texels.
        let (_, scale) = trilinear_with(tex, c.sample.truncate().truncate(), c.sample.z, |_, _| Vec3::ZERO);
        let d = (Vec4::from_array(g.sample_atlas).truncate() - s).abs().max_element() / scale.max(1e-6);
        worst_atlas = worst_atlas.max(d);
        if d > SAMPLER_PATH_TOLERANCE {
            fail(i, c, "sample (atlas)", format!("{:?} vs {s} ({d:.2e} of the texels' max)", g.sample_atlas));
        }
        let f16 = |x: f32| half::f16::from_f32(x).to_f32();
        let (e, _) = trilinear_with(tex, c.sample.truncate().truncate(), c.sample.z, |l, uv| {
            emulated_bilinear(l, uv, f16, |w| (w * 256.0).floor() / 256.0)
        });
        worst_emulated = worst_emulated.max((e - s).abs().max_element() / scale.max(1e-6));
        // Stage fetch point.
        let cpu = fetch_point(&c.ltc, &c.local, &c.frame, DEFAULT_FOOTPRINT);
        assert_eq!(cpu.is_some(), lobe.is_some(), "case {i}: lobe_f must mirror fetch_point");
        let (Some((uv, sigma)), Some((f, big_s))) = (cpu, *lobe) else {
            if g.fetch[3] != 0.0 {
                fail(i, c, "fetch", format!("GPU {:?}, CPU None", g.fetch));
            }
            continue;
        };
        // fetch_point is its second half at the lobe's f.
        assert_eq!(fetch_at(&c.ltc, &c.local, &c.frame, f), (uv, sigma), "case {i}");
        if g.fetch[3] == 0.0 {
            fail(i, c, "fetch", format!("GPU none, CPU {uv} σ {sigma}"));
            continue;
        }
        valid += 1;
        let clamp = |v: Vec2| v.clamp(Vec2::ZERO, Vec2::ONE);
        // Stage fetch-at (the CPU's f): dot products, a division and a 3×3 product, no
        // transcendental: f32 rounding (±1 ulp of FMA contraction per operation, 4 ulp assumed)
        // propagated through the plane intersection: its sensitivity to a 4-ulp change of f.
        let at = Vec2::new(g.fetch_at[0], g.fetch_at[1]);
        let tol_at =
            1e-5 + 2.0 * uv_sensitivity(&c.ltc, &c.local, &c.frame, f, 4.0 * f32::EPSILON * f.abs().max_element());
        let d = (clamp(at) - clamp(uv)).abs().max_element();
        worst_at = worst_at.max(d / tol_at);
        if d > tol_at {
            fail(i, c, "fetch at", format!("GPU {at} vs CPU {uv} (tolerance {tol_at:.2e})"));
        }
        // Stage fetch-at of the textured convex-quad path (ltc_quad_fetch_point: the same
        // arithmetic on constant-indexed vertices), for triangles and quads: the same bound.
        if c.local.len <= 4 {
            let q = Vec2::new(g.fetch_quad[0], g.fetch_quad[1]);
            let dq = (clamp(q) - clamp(uv)).abs().max_element();
            worst_quad = worst_quad.max(dq / tol_at);
            quads += 1;
            if dq > tol_at {
                fail(i, c, "fetch at (quad path)", format!("GPU {q} vs CPU {uv} (tolerance {tol_at:.2e})"));
            }
            if (g.fetch_quad[2] - sigma).abs() / sigma.max(1e-30) > 1e-4 {
                fail(i, c, "fetch σ (quad path)", format!("{} vs {sigma}", g.fetch_quad[2]));
            }
        }
        // σ = footprint·|dist|/√area: f32 rounding of a few products.
        let ds = (g.fetch[2] - sigma).abs() / sigma.max(1e-30);
        worst_sigma = worst_sigma.max(ds);
        if ds > 1e-4 {
            fail(i, c, "fetch σ", format!("{} vs {sigma}", g.fetch[2]));
        }
        let dl = (g.lod[1] - tex.lod_for_sigma(sigma)).abs();
        if dl > 1e-4 {
            fail(i, c, "fetch lod", format!("{} vs {}", g.lod[1], tex.lod_for_sigma(sigma)));
        }
        // Stage form factor: the GPU's f within conformance.rs's bound, GPU_ATAN2·S per
        // component (every edge term carries the GPU's atan2 error).
        let gf = Vec4::from_array(g.f_gpu).truncate();
        let df = (gf - f).abs().max_element();
        worst_f = worst_f.max(df / (GPU_ATAN2 * big_s));
        if df > GPU_ATAN2 * big_s {
            fail(i, c, "form factor", format!("GPU {gf} vs CPU {f} (S {big_s})"));
        }
        // End to end = the form-factor stage ∘ the exact fetch-at stage: the GPU's uv is the
        // CPU's second half applied to the GPU's f (rounding as in fetch-at). How far that is
        // from the CPU's own uv is the fetch's conditioning, reported, not bounded: where the
        // direction runs nearly along the light's plane (tiny far lights, grazing stretched
        // lobes) an atan2-sized change of f moves the fetch far; σ is then usually large.
        let guv = Vec2::new(g.fetch[0], g.fetch[1]);
        let (via, via_sigma) = fetch_at(&c.ltc, &c.local, &c.frame, gf);
        let tol_uv =
            1e-5 + 2.0 * uv_sensitivity(&c.ltc, &c.local, &c.frame, gf, 4.0 * f32::EPSILON * gf.abs().max_element());
        let d = (clamp(guv) - clamp(via)).abs().max_element();
        worst_uv = worst_uv.max(d / tol_uv);
        if d > tol_uv {
            fail(i, c, "fetch uv", format!("GPU {guv} vs fetch_at(GPU f) {via} (tolerance {tol_uv:.2e})"));
        }
        let drift = (clamp(guv) - clamp(uv)).abs().max_element();
        if drift > 0.01 {
            ill += 1;
            *ill_by_family.entry(c.family).or_insert(0) += 1;
        }
        max_drift = max_drift.max(drift);
        // The fetched texel value: the CPU's sample where the GPU's f points, within the
        // texture's variation over the uv tolerance.
        let lod = tex.lod_for_sigma(via_sigma);
        let want = tex.sample(via, lod);
        let mut tol_v: f32 = 1e-4 * 3.0;
        for dx in [-1.0, 0.0, 1.0] {
            for dy in [-1.0, 0.0, 1.0] {
                let other = tex.sample(via + Vec2::new(dx, dy) * tol_uv, lod);
                tol_v = tol_v.max((other - want).abs().max_element() * 1.5 + 1e-4 * 3.0);
            }
        }
        let d = (Vec4::from_array(g.fetched).truncate() - want).abs().max_element();
        worst_fetched = worst_fetched.max(d / tol_v);
        if d > tol_v {
            fail(
                i,
                c,
                "fetched",
                format!("{:?} vs {want} (uv {via}, σ {via_sigma}, tolerance {tol_v:.2e})", g.fetched),
            );
        }
    }
    eprintln!(
        "texture conformance: {valid}/{} lobes see the light; max |Δ| inverse {worst_inv:.2e} (rel), lod \
         {worst_lod:.2e}, sample {worst_sample:.2e} (rel), σ {worst_sigma:.2e} (rel); fetch-at {worst_at:.2} of \
         its bound (quad path: {worst_quad:.2} over {quads} lobes); form factor {worst_f:.2} of its bound; end-to-end uv {worst_uv:.2} of its bound, fetched \
         value {worst_fetched:.2} of its bound; GPU vs CPU fetch uv: {ill} move > 0.01 (ill-conditioned), max \
         {max_drift:.2e}, by family {ill_by_family:?}",
        battery.len()
    );
    eprintln!(
        "texture conformance, sampler path: max |atlas sample − exact| = {worst_atlas:.2e} of the largest texel \
         blended (bound SAMPLER_PATH_TOLERANCE = {SAMPLER_PATH_TOLERANCE:.2e}); an emulated 8-bit filter over f16 \
         texels: {worst_emulated:.2e}"
    );
    // The derivation's bound holds for the emulation too (it is what real 8-bit filters need).
    assert!(worst_emulated <= SAMPLER_PATH_TOLERANCE, "8-bit emulation {worst_emulated:.2e}");
    assert!(worst_emulated > 1e-3, "the emulation should show 8-bit weights ({worst_emulated:.2e})");
    assert!(valid > battery.len() / 2, "most lobes should see the light ({valid})");
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn gpu_prefilter_equals_cpu_pyramid() {
    let Some((gpu, _lock)) = ltc_tests::gpu("gpu_prefilter_equals_cpu_pyramid") else { return };
    for (w, h, ngon_mask) in [(37, 20, true), (81, 64, false), (256, 256, true), (5, 1, false)] {
        let texels = pattern(w, h);
        let mask = ngon_mask.then(|| {
            let p = ngon(Vec3::ZERO, Vec3::Z, 1.0, 9, 0.2);
            polygon_mask(&p, &TextureFrame::for_polygon(&p), w, h)
        });
        let cpu = LightTexture::prefilter(w, h, &texels, mask.as_deref()).unwrap();
        let g = prefilter_on_gpu(&gpu.device, &gpu.queue, w as u32, h as u32, &texels, mask.as_deref(), 1).unwrap();
        assert_eq!(g.levels.len(), cpu.levels().len());
        let mut worst = 0.0f32;
        for (k, (gl, cl)) in g.levels.iter().zip(cpu.levels()).enumerate() {
            assert_eq!((gl.width, gl.height, gl.sigma.to_bits()), (cl.width, cl.height, cl.sigma.to_bits()));
            let scale = cl.texels.iter().fold(0.0f32, |a, t| a.max(t.max_element())).max(1e-6);
            for (i, (a, b)) in gl.texels.iter().zip(&cl.texels).enumerate() {
                let d = (*a - *b).abs().max_element() / scale;
                worst = worst.max(d);
                // The same weights summed in the same order: lavapipe gives the CPU's bits
                // (measured 0). A driver that contracts to FMA rounds differently, ±1 ulp per
                // tap, compounded over the chain of blurs (2 passes × ≤ 11 taps per level, ≤ 7
                // levels deep here): bound 2e-5 of the level's largest texel (≈ 170 ulp).
                assert!(d <= 2e-5, "{w}×{h} level {k} texel ({}, {}): GPU {a} vs CPU {b}", i % gl.width, i / gl.width);
            }
        }
        // The atlas holds the same levels: the pyramid's f32 bits, or their f16 roundings where
        // the adapter cannot filter f32 (relative ≤ 2⁻¹⁰: round toward zero is allowed, and
        // GL on llvmpipe truncates; below f16's smallest normal, 6.1e-5, subnormals are 2⁻²⁴
        // apart).
        let format = ltc_render::tables::TableFormat::for_device(&gpu.device);
        let (bound, floor) =
            if format == ltc_render::tables::TableFormat::F32 { (0.0, 0.0) } else { (1.0 / 1024.0, 2f32.powi(-24)) };
        let mut worst_atlas = 0.0f32;
        assert_eq!(g.atlas_levels.len(), g.levels.len());
        for (k, (al, gl)) in g.atlas_levels.iter().zip(&g.levels).enumerate() {
            assert_eq!((al.width, al.height), (gl.width, gl.height));
            for (i, (a, b)) in al.texels.iter().zip(&gl.texels).enumerate() {
                let excess = (*a - *b).abs() - (b.abs() * bound + Vec3::splat(floor));
                worst_atlas = worst_atlas.max((*a - *b).abs().max_element() / b.max_element().max(6.1e-5));
                assert!(
                    excess.max_element() <= 0.0,
                    "{w}×{h} level {k} texel {i}: atlas {a} vs pyramid {b} ({format:?})"
                );
            }
        }
        eprintln!(
            "prefilter {w}×{h} ({} levels, mask {ngon_mask}): max |GPU − CPU| = {worst:.2e} of the level's max, atlas \
             ({format:?}) vs pyramid {worst_atlas:.2e} relative (to ≥ 6.1e-5); GPU {:?} ms",
            g.levels.len(),
            g.gpu_ms
        );
    }
}

/// A floor lit by a textured quad (facing down, `for_quad`) and a textured tilted hexagon
/// (`for_polygon`), each with its own texture.
fn textured_scene(material: PbrMaterial, constant: Option<Vec3>) -> Scene {
    let mut s = Scene::new("textured plane");
    let floor = Mesh::floor(5.0);
    let m = s.add_mesh(floor);
    let mat = s.add_material(material);
    s.add_instance(m, mat, glam::Mat4::IDENTITY);
    let image = |w: usize, h: usize, name: &str| LightImage {
        width: w as u32,
        height: h as u32,
        texels: constant.map_or_else(|| pattern(w, h), |c| vec![c; w * h]),
        name: name.into(),
    };
    let a = s.add_light_image(image(32, 24, "stripes"));
    let b = s.add_light_image(image(27, 27, "hexagon"));
    let quad = Polygon::rectangle(Vec3::new(-0.4, 1.1, -0.3), Vec3::Z * 0.6, Vec3::X * 0.8);
    s.add_light(
        AreaLight::new(PolygonLight { polygon: quad, radiance: Vec3::new(3.0, 2.5, 2.0), two_sided: false })
            .with_texture(a),
    );
    let hex = ngon(Vec3::new(1.0, 0.6, -0.8), Vec3::new(-0.5, -0.7, 0.4).normalize(), 0.5, 6, 0.1);
    s.add_light(
        AreaLight::new(PolygonLight { polygon: hex, radiance: Vec3::new(1.5, 2.0, 3.0), two_sided: true })
            .with_texture(b),
    );
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 2.5, 3.0), Vec3::new(0.0, 0.0, -0.3), Vec3::Y, 0.9));
    s
}

const N: u32 = 48;

/// Linear output in the most precise HDR format `renderer` has, with its relative rounding
/// (`ltc_tests::linear_hdr`).
fn linear(renderer: &Renderer, diffuse: DiffuseModel) -> (RenderSettings, f32) {
    let (hdr_format, rounding) = ltc_tests::linear_hdr(renderer);
    let settings = RenderSettings {
        tonemap: Tonemap::None,
        hdr_format,
        show_lights: false,
        debug_view: DebugView::Full,
        diffuse,
        ..RenderSettings::default()
    };
    (settings, rounding)
}

fn floor_point(cam: &Camera, x: u32, y: u32) -> Option<ShadingPoint> {
    let (o, d) = cam.ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), N, N);
    if d.y >= -1e-3 {
        return None;
    }
    let p = o + d * (-o.y / d.y);
    (p.x.abs() < 4.9 && p.z.abs() < 4.9).then_some(ShadingPoint {
        position: Vec3::new(p.x, 0.0, p.z),
        normal: Vec3::Y,
        view: -d,
    })
}

#[test]
fn textured_plane_matches_shade_textured() {
    let Some((gpu, _lock)) = ltc_tests::gpu("textured_plane_matches_shade_textured") else { return };
    let material =
        PbrMaterial { base_color: Vec4::new(0.7, 0.6, 0.5, 1.0), metallic: 0.2, roughness: 0.35, ..Default::default() };
    let scene = textured_scene(material.clone(), None);
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let pyramids: Vec<(LightTexture, TextureFrame)> = scene
        .lights
        .iter()
        .map(|l| {
            let t = l.texture.unwrap();
            let im = &scene.light_images[t.image];
            let (w, h) = (im.width as usize, im.height as usize);
            let mask = polygon_mask(&l.light.polygon, &t.frame, w, h);
            (LightTexture::prefilter(w, h, &im.texels, Some(&mask)).unwrap(), t.frame)
        })
        .collect();
    let brightest = pyramids
        .iter()
        .flat_map(|(tex, _)| tex.levels().iter().flat_map(|l| l.texels.iter().map(|t| t.max_element())))
        .fold(0.0f32, f32::max);
    let cam = scene.camera.unwrap();
    let fetches = [(DiffuseModel::Lambert, LightTextureFetch::Exact), (DiffuseModel::Disney, LightTextureFetch::Exact)];
    let sampled =
        [(DiffuseModel::Lambert, LightTextureFetch::Sampler), (DiffuseModel::Disney, LightTextureFetch::Sampler)];
    for (diffuse, fetch) in fetches.into_iter().chain(sampled) {
        let (mut settings, rounding) = linear(&renderer, diffuse);
        settings.light_textures = fetch;
        let frame = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
        assert!(frame.stats.key.contains(PipelineKey::TEXTURED));
        assert_eq!(frame.stats.key.contains(PipelineKey::EXACT_LIGHT_TEXTURES), fetch == LightTextureFetch::Exact);
        let tables = Tables {
            ggx: ltc_core::defaults::ggx(),
            diffuse: (diffuse == DiffuseModel::Disney).then(ltc_core::defaults::disney_diffuse),
        };
        let (mut worst_rel, mut worst_abs, mut n, mut fails) = (0.0f32, 0.0f32, 0, Vec::new());
        for y in 0..N {
            for x in 0..N {
                let Some(p) = floor_point(&cam, x, y) else { continue };
                let cpu: Vec3 = scene
                    .lights
                    .iter()
                    .zip(&pyramids)
                    .map(|(l, (tex, f))| {
                        shade_textured(&p, &l.light, f, tex, &material.core(), tables, ShadeOptions::default()).total()
                    })
                    .sum();
                let g = frame.hdr.rgb(x, y);
                let d = (g - cpu).abs().max_element();
                // The untextured bound of render.rs (2e-4 relative + 2e-4 absolute: rasterized
                // positions, GPU atan2) plus the texture: the fetch point's uv carries the
                // GPU's form-factor error (~1e-5 uv where well conditioned) times the texture's
                // gradient (~2 per texel, 32 texels per uv): 2e-3 relative. Where the fetch is
                // ill-conditioned (grazing lobes, see the conformance test) a dim pixel may
                // fetch a neighbouring texel: 1e-3 absolute (< 0.1% of the brightest pixel).
                // Plus the HDR target's rounding. Through the atlas's sampler each lobe's fetch
                // may also differ by SAMPLER_PATH_TOLERANCE of the texels it blends, at most
                // the pyramids' largest: that times the lobes' untextured sum (`shade`).
                let sampler = if fetch == LightTextureFetch::Sampler {
                    let plain: Vec3 = scene
                        .lights
                        .iter()
                        .map(|l| shade(&p, &l.light, &material.core(), tables, ShadeOptions::default()).total())
                        .sum();
                    SAMPLER_PATH_TOLERANCE * brightest * plain.max_element()
                } else {
                    0.0
                };
                let tol = (2e-3 + rounding) * cpu.max_element() + 1e-3 + sampler;
                worst_abs = worst_abs.max(d);
                if cpu.max_element() > 1e-2 {
                    worst_rel = worst_rel.max(d / cpu.max_element());
                }
                n += 1;
                if (d > tol || d.is_nan()) && fails.len() < 10 {
                    fails.push(format!("pixel ({x}, {y}) at {:?}: gpu {g} vs shade_textured {cpu}", p.position));
                }
            }
        }
        eprintln!(
            "textured plane ({diffuse:?}, {fetch:?}): {n} pixels, max |Δ| {worst_abs:.3e}, max relative {worst_rel:.3e} (values > 1e-2)"
        );
        assert!(n > N * N / 2, "the floor should fill most of the image ({n} pixels)");
        assert!(fails.is_empty(), "{}", fails.join("\n"));
    }
}

#[test]
fn constant_texture_equals_untextured_image() {
    let Some((gpu, _lock)) = ltc_tests::gpu("constant_texture_equals_untextured_image") else { return };
    let material =
        PbrMaterial { base_color: Vec4::new(0.8, 0.7, 0.6, 1.0), metallic: 0.5, roughness: 0.5, ..Default::default() };
    let c = Vec3::new(0.4, 0.7, 1.3);
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let (settings, rounding) = linear(&renderer, DiffuseModel::Lambert);
    // The untextured twin: the same lights with radiance × c.
    let mut plain = textured_scene(material.clone(), None);
    for l in &mut plain.lights {
        l.texture = None;
        l.light.radiance *= c;
    }
    plain.light_images.clear();
    let reference = renderer.render_offscreen(&renderer.prepare(&plain).unwrap(), N, N, &settings).unwrap();
    assert!(
        !reference.stats.key.contains(PipelineKey::TEXTURED),
        "untextured scenes must not compile the textured path"
    );
    let compare = |what: &str, img: &ltc_render::HdrImage| {
        let mut worst = 0.0f32;
        for (a, b) in img.rgba.iter().zip(&reference.hdr.rgba) {
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).abs() / b[k].abs().max(1e-2));
            }
        }
        eprintln!("constant texture ({what}) vs untextured: max relative difference {worst:.3e}");
        // Normalized convolution of a constant is the constant up to f32 rounding of the
        // ratio blur(c·m)/blur(m) (a few ulp), and one product is reordered: 1e-5; each image
        // is then rounded to its HDR format (2 roundings apart at most).
        assert!(worst < 1e-5 + 2.0 * rounding, "{what}: {worst}");
    };
    // (1) constant textures uploaded at prepare.
    let constant = textured_scene(material.clone(), Some(c));
    let prepared = renderer.prepare(&constant).unwrap();
    let img = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
    assert!(img.stats.key.contains(PipelineKey::TEXTURED));
    compare("at prepare", &img.hdr);
    // (2) a patterned scene whose textures become constant through the dynamic update.
    let patterned = textured_scene(material, None);
    let prepared = renderer.prepare(&patterned).unwrap();
    assert_eq!(prepared.textured_lights(), vec![0, 1]);
    for (i, l) in patterned.lights.iter().enumerate() {
        let im = &patterned.light_images[l.texture.unwrap().image];
        renderer.update_light_texture(&prepared, i, &vec![c; im.texels.len()]).unwrap();
    }
    let img = renderer.render_offscreen(&prepared, N, N, &settings).unwrap();
    compare("dynamic update", &img.hdr);
    assert!(renderer.update_light_texture(&prepared, 0, &[c]).is_err(), "a wrong texel count is an error");
}

/// Prefilter timing for docs/BENCHMARKS.md ("Textured lights"):
/// `cargo test --release -p ltc-tests --test textured -- --ignored --nocapture prefilter_benchmark`
#[test]
#[ignore = "benchmark; run explicitly (see its doc comment)"]
fn prefilter_benchmark() {
    let Some((gpu, _lock)) = ltc_tests::gpu("prefilter_benchmark") else { return };
    for n in [256usize, 1024] {
        let texels = pattern(n, n);
        let g = prefilter_on_gpu(&gpu.device, &gpu.queue, n as u32, n as u32, &texels, None, 11).unwrap();
        let mut ms = g.gpu_ms[1..].to_vec(); // the first run warms caches
        ms.sort_by(f64::total_cmp);
        let t = std::time::Instant::now();
        let _ = LightTexture::prefilter(n, n, &texels, None).unwrap();
        let cpu_ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "| {n}² | {} | {:.2} | {:.2} | {:.2} | {cpu_ms:.1} |",
            g.levels.len(),
            ms[ms.len() / 2],
            ms[0],
            ms[ms.len() - 1]
        );
    }
}

fn textured_gltf() -> Scene {
    Scene::load_gltf(&ltc_tests::workspace_root().join("assets/scenes/textured.gltf")).unwrap()
}

/// Re-bless: `LTC_BLESS=1 cargo test -p ltc-tests --test textured golden`.
#[test]
fn golden_textured_scene() {
    let name = "textured";
    let Some((gpu, _lock)) = ltc_tests::gpu(name) else { return };
    let scene = textured_gltf();
    assert_eq!(scene.lights.iter().filter(|l| l.texture.is_some()).count(), 2, "screen and rosette are textured");
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    let frame = renderer.render_offscreen(&prepared, 192, 108, &RenderSettings::default()).unwrap();
    assert!(frame.stats.key.contains(PipelineKey::TEXTURED));
    let path = ltc_tests::golden_path(name);
    if ltc_tests::blessing() {
        ltc_render::write_png(&path, &frame.ldr).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let expected = ltc_render::read_png(&path).unwrap_or_else(|e| panic!("{e} (bless with LTC_BLESS=1)"));
    let (d, vis) = ltc_tests::diff_images(&frame.ldr, &expected, 3);
    eprintln!("golden {name}: {d:?}");
    // The tolerance of render.rs's goldens: room for another driver's rounding only.
    if !(d.over_fraction <= 0.005 && d.mean <= 0.5) {
        let actual = path.with_file_name(format!("{name}-actual.png"));
        let diff = path.with_file_name(format!("{name}-diff.png"));
        ltc_render::write_png(&actual, &frame.ldr).unwrap();
        ltc_render::write_png(&diff, &vis).unwrap();
        panic!("golden {name} differs: {d:?}; wrote {} and {}", actual.display(), diff.display());
    }
}

#[test]
fn cpu_fallback_matches_gpu_with_textured_lights() {
    let Some((gpu, _lock)) = ltc_tests::gpu("cpu_fallback_matches_gpu_with_textured_lights") else { return };
    let scene = textured_gltf();
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).unwrap();
    // Specular and diffuse views: the textured lights' light without the emissive geometry, whose
    // 8-texel checker the CPU samples without mipmaps (it aliases at this size; the full image
    // looks the same, see the golden).
    for view in [DebugView::Specular, DebugView::Diffuse] {
        let hdr_format = ltc_tests::linear_hdr(&renderer).0;
        let settings = RenderSettings { hdr_format, debug_view: view, ..RenderSettings::default() };
        let (w, h) = (96, 54);
        let g = renderer.render_offscreen(&prepared, w, h, &settings).unwrap();
        let c = ltc_render::cpu::render(&scene, w, h, &settings)
            .expect("cpu render")
            .to_ldr(settings.tonemap, settings.exposure_ev);
        let (d, _) = ltc_tests::diff_images(&g.ldr, &c, 8);
        let (lg, lc) = (ltc_tests::mean_level(&g.ldr), ltc_tests::mean_level(&c));
        eprintln!("CPU fallback vs GPU (textured scene {w}×{h}, {view:?}): {d:?}, mean levels {lg:.1} / {lc:.1}");
        // Two black renders cannot pass: the textured lights light the floor in both views.
        assert!(lg > 2.0 && lc > 2.0, "{view:?}: mean levels {lg} / {lc}");
        // As render.rs's default-scene comparison: edge pixels differ (rasterization vs ray
        // casting), 8-bit rounding.
        assert!(d.over_fraction < 0.03 && d.mean < 1.5, "{view:?}: {d:?}");
    }
}
