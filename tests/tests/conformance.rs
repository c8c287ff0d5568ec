//! The conformance kernel: the WGSL twins (`ltc.wgsl`) against ltc-core, stage by stage, on a
//! seeded battery of ordinary and hard cases, on whatever adapter is present (lavapipe in CI).
//!
//! Each stage is fed the CPU's input for that stage, so a failure names one function:
//! frame (`ltc_shading_frame`), local (`ltc_local_polygon`), clip (`ltc_clip_to_horizon`:
//! exact vertex count), form factor (`ltc_form_factor_vector`, exact and fast edges), sphere
//! (`ltc_sphere_form_factor`, analytic and table), integrate (`ltc_integrate_light`, all horizon
//! modes), and the final value end to end from world-space inputs (`ltc_prepare` +
//! `ltc_shade_light`, Lambert and Disney diffuse).
//!
//! Tolerance (see `TOL_*`): relative 1e-4 of the value where it is not tiny, absolute below
//! that. What "tiny" means per stage is stated at each constant, with why.

use glam::{Mat3, Vec3};
use ltc_core::rng::Pcg32;
use ltc_core::shade::{LocalPolygon, integrate_light, shading_frame, specular_ltc};
use ltc_core::{
    EdgeMode, HorizonMode, Ltc, LtcTable, MAX_CLIPPED_VERTICES, MAX_VERTICES, Material, Polygon, PolygonLight,
    ShadeOptions, ShadingPoint, TableBrdf, Tables, clip_to_horizon, form_factor_vector, shade, sphere_form_factor,
};
use ltc_render::LtcLighting;
use ltc_render::conformance::{ConfCase, ConfResult};
use ltc_render::gpu::GpuLight;
use ltc_render::tables::{TableFormat, round_table_f16};
use std::fmt::Write as _;

/// Relative tolerance of every stage: 1e-4 of the value.
const TOL_REL: f32 = 1e-4;
/// Plus an absolute term per stage, stated where it is used, each from the conditioning of the
/// stage in f32 on a GPU (why a value can be "tiny"):
/// * unit frame rows: `4e-7 + 8ε/|t|` (ε = f32::EPSILON, `t` = the view projected on the tangent
///   plane, which the frame normalizes);
/// * vertices: `1e-6 ×` the largest input coordinate (a subtraction and a 3×3 product);
/// * form factors and integrals: `GPU_ATAN2 × S`, with `S = Σ|edge term|/2π` the magnitude the
///   edge sum cancels down from: every edge term carries the GPU's atan2 error, so a polygon
///   whose terms nearly cancel (seen edge-on, far, or on the plane) keeps only that much
///   absolute meaning; fast edges add `4ε/(1 − x²)` per edge: near-antipodal edges have
///   θ/sin θ ≈ π/|a×(b−a)|, and the direction of that short cross product carries the rounding
///   of its inputs amplified by `1/sin θ` (±1 ulp of FMA contraction between the twins);
/// * sphere: its formula `((cos θ·acos y − x·s)·sin²σ + atan2(s, x))/π` cancels terms for small
///   σ or near the horizon; each term carries the GPU's acos/atan2 error ([`sphere_tolerance`]).
///
/// The GPU's precision constants (`GPU_ATAN2`, `GPU_ACOS_ABS`) are declared once, in
/// `ltc_tests`, where `gpu_precision.rs` checks them against the adapter.
use ltc_tests::{GPU_ACOS_ABS, GPU_ATAN2};

fn rand_unit(r: &mut Pcg32) -> Vec3 {
    loop {
        let v = Vec3::new(r.next_f32() * 2.0 - 1.0, r.next_f32() * 2.0 - 1.0, r.next_f32() * 2.0 - 1.0);
        let l = v.length();
        if l > 1e-3 && l <= 1.0 {
            return v / l;
        }
    }
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// One generated case before packing.
#[derive(Clone, Debug)]
struct Input {
    family: &'static str,
    light: PolygonLight,
    point: ShadingPoint,
    material: Material,
    horizon: HorizonMode,
    edge: EdgeMode,
    /// A shape light (`light` is then its outline, for the failure report).
    shape: Option<ltc_render::AreaLight>,
}

/// A regular n-gon (counter-clockwise about `normal`) of circumradius `radius`.
fn ngon(center: Vec3, normal: Vec3, radius: f32, n: usize, twist: f32) -> Vec<Vec3> {
    let (a, b) = normal.any_orthonormal_pair();
    let b = if a.cross(b).dot(normal) < 0.0 { -b } else { b };
    (0..n)
        .map(|i| {
            let phi = twist + std::f32::consts::TAU * i as f32 / n as f32;
            center + radius * (phi.cos() * a + phi.sin() * b)
        })
        .collect()
}

fn view_at(n: Vec3, theta: f32, r: &mut Pcg32) -> Vec3 {
    let (t, _) = n.any_orthonormal_pair();
    let rot = Mat3::from_axis_angle(n, r.next_f32() * std::f32::consts::TAU);
    (n * theta.cos() + rot * t * theta.sin()).normalize()
}

fn generate(count: usize, seed: u64) -> Vec<Input> {
    let mut r = Pcg32::new(seed, 11);
    let mut out = Vec::with_capacity(count);
    let families = [
        "ordinary",
        "straddling",
        "grazing",
        "view=normal",
        "near vertex",
        "on plane",
        "huge",
        "tiny",
        "collinear/duplicate",
        "back-facing",
        "16-gon",
    ];
    let mut i = 0;
    while out.len() < count {
        let family = families[i % families.len()];
        i += 1;
        let p = Vec3::new(r.next_f32() * 4.0 - 2.0, r.next_f32() * 2.0 - 1.0, r.next_f32() * 4.0 - 2.0);
        let n = rand_unit(&mut r);
        let mut theta = r.next_f32() * 1.4;
        let mut roughness = lerp(0.01, 1.0, r.next_f32());
        let mut two_sided = r.next_u32().is_multiple_of(4);
        let mut count_v = 3 + (r.next_u32() % 6) as usize;
        let mut dist = lerp(0.5, 4.0, r.next_f32());
        let mut radius = lerp(0.1, 1.5, r.next_f32());
        // Light direction above the surface, facing the point.
        let mut dir = (n + 0.9 * rand_unit(&mut r)).normalize_or_zero();
        if dir.dot(n) < 0.05 {
            dir = n;
        }
        let mut verts: Option<Vec<Vec3>> = None;
        match family {
            "straddling" => {
                // Centre near the horizon: 1..n−1 vertices below it.
                let t = n.any_orthonormal_vector();
                dir = (t + n * lerp(-0.3, 0.3, r.next_f32())).normalize();
                count_v = 3 + (r.next_u32() % 14) as usize;
                radius = lerp(0.5, 2.5, r.next_f32()) * dist * 0.5;
            }
            "grazing" => theta = lerp(1.4, 89.9f32.to_radians(), r.next_f32()),
            "view=normal" => theta = 0.0,
            "near vertex" => dist = 1e-3,
            "huge" => {
                dist = lerp(1.0, 100.0, r.next_f32());
                radius = 1e4;
            }
            "tiny" => radius = lerp(1e-4, 1e-3, r.next_f32()),
            "16-gon" => count_v = 16,
            _ => {}
        }
        let center = p + dir * dist;
        let light_normal = -dir; // facing the point
        let mut v = verts.take().unwrap_or_else(|| ngon(center, light_normal, radius, count_v, r.next_f32()));
        match family {
            "near vertex" => {
                // Move a vertex to 1e-4 from the shading point (still planar: shift the whole
                // polygon so that vertex lands there).
                let off = p + dir * 1e-4 - v[0];
                for x in &mut v {
                    *x += off;
                }
            }
            "on plane" => {
                // The point lies on the light's plane.
                let off = p - (v[0] + v[1] + v[2]) / 3.0 + (v[1] - v[0]) * 2.0;
                for x in &mut v {
                    *x += off;
                }
            }
            "collinear/duplicate" => {
                // Insert a duplicate vertex and a midpoint (collinear) vertex.
                let mid = 0.5 * (v[0] + v[1]);
                v.insert(1, mid);
                let d = v[2];
                v.insert(2, d);
            }
            "back-facing" => {
                v.reverse();
                two_sided = r.next_u32().is_multiple_of(2);
            }
            _ => {}
        }
        if family == "grazing" || family == "ordinary" {
            roughness = if r.next_u32().is_multiple_of(3) { 0.01 } else { roughness };
        }
        let Ok(polygon) = Polygon::try_new(&v) else { continue };
        let view = view_at(n, theta, &mut r);
        let horizon = [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable][(r.next_u32() % 3) as usize];
        let edge = [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast][(r.next_u32() % 3) as usize];
        out.push(Input {
            family,
            light: PolygonLight {
                polygon,
                radiance: Vec3::new(1.0, 0.5, 2.0) * lerp(0.5, 5.0, r.next_f32()),
                two_sided,
            },
            point: ShadingPoint { position: p, normal: n, view },
            material: Material {
                base_color: Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()),
                metallic: if r.next_u32().is_multiple_of(2) { 0.0 } else { r.next_f32() },
                roughness,
                dielectric_f0: 0.04,
            },
            horizon,
            edge,
            shape: None,
        });
    }
    out
}

fn v4(v: Vec3) -> [f32; 4] {
    [v.x, v.y, v.z, 0.0]
}

fn pack(inp: &Input, table: &LtcTable) -> ConfCase {
    let (to_local, cos) = shading_frame(inp.point.normal, inp.point.view);
    let local = LocalPolygon::new(&inp.light.polygon, inp.point.position, to_local);
    let (ltc, _) = specular_ltc(table, inp.material.roughness.clamp(0.0, 1.0), cos);
    let mut transformed = [[0.0; 4]; MAX_VERTICES];
    let mut tv = Vec::new();
    for (k, v) in local.vertices().iter().enumerate() {
        let t = ltc.inv_m * *v;
        transformed[k] = v4(t);
        tv.push(t);
    }
    let clipped = clip_to_horizon(&tv);
    let mut cl = [[0.0; 4]; MAX_CLIPPED_VERTICES];
    for (k, v) in clipped.vertices().iter().enumerate() {
        cl[k] = v4(*v);
    }
    let mut lv = [[0.0; 4]; MAX_VERTICES];
    for (k, v) in local.vertices().iter().enumerate() {
        lv[k] = v4(*v);
    }
    let f = local.facing * ltc.form_factor_vector(local.vertices(), EdgeMode::Exact);
    let rows = to_local.transpose(); // columns of the transpose = rows of to_local
    ConfCase {
        light: GpuLight::new(&inp.light, None),
        transformed,
        clipped: cl,
        local: lv,
        inv_m: [v4(ltc.inv_m.x_axis), v4(ltc.inv_m.y_axis), v4(ltc.inv_m.z_axis)],
        frame: [v4(rows.x_axis), v4(rows.y_axis), v4(rows.z_axis)],
        position: v4(inp.point.position),
        normal: v4(inp.point.normal),
        view: v4(inp.point.view),
        f: v4(f),
        base_color: [
            inp.material.base_color.x,
            inp.material.base_color.y,
            inp.material.base_color.z,
            inp.material.metallic,
        ],
        params: [inp.material.roughness, inp.material.dielectric_f0, local.facing, 0.0],
        counts: [
            local.len as u32,
            clipped.len() as u32,
            match inp.horizon {
                HorizonMode::Clip => 0,
                HorizonMode::Sphere => 1,
                HorizonMode::SphereTable => 2,
            },
            // LTC_EDGE_*: ltc_core::EdgeMode's order.
            match inp.edge {
                EdgeMode::Polynomial => 0,
                EdgeMode::Exact => 1,
                EdgeMode::Fast => 2,
            },
        ],
        ellipse: [[0.0; 4]; 3],
    }
}

/// Per-stage statistics and failures.
#[derive(Default)]
struct Report {
    /// stage, checks, worst relative error where not tiny, worst |Δ|/tolerance, its case.
    stages: Vec<(&'static str, usize, f32, f32, usize)>,
    failures: Vec<String>,
    checked: usize,
}

impl Report {
    fn note(&mut self, stage: &'static str, rel: Option<f32>, ratio: f32, case: usize) {
        self.checked += 1;
        let idx = match self.stages.iter().position(|w| w.0 == stage) {
            Some(i) => i,
            None => {
                self.stages.push((stage, 0, 0.0, 0.0, 0));
                self.stages.len() - 1
            }
        };
        let w = &mut self.stages[idx];
        w.1 += 1;
        if let Some(r) = rel {
            w.2 = w.2.max(r);
        }
        if ratio > w.3 {
            w.3 = ratio;
            w.4 = case;
        }
    }

    /// Passes iff `|gpu − cpu| ≤ TOL_REL·|cpu| + abs` (component-wise magnitude for vectors).
    fn vector(&mut self, stage: &'static str, case: usize, inp: &Input, gpu: Vec3, cpu: Vec3, abs: f32) {
        let d = (gpu - cpu).length();
        let mag = cpu.length();
        let tol = TOL_REL * mag + abs;
        // Reported: the relative error of values above 1e-3 (informative; the pass criterion is
        // the tolerance).
        let rel = (mag > 1e-3).then(|| d / mag);
        let ratio = if tol > 0.0 {
            d / tol
        } else if d == 0.0 {
            0.0
        } else {
            f32::INFINITY
        };
        self.note(stage, rel, ratio, case);
        if d > tol || d.is_nan() || !gpu.is_finite() {
            self.fail(stage, case, inp, &format!("gpu {gpu} vs cpu {cpu} (|Δ| = {d:e}, tolerance {tol:e})"));
        }
    }

    fn scalar(&mut self, stage: &'static str, case: usize, inp: &Input, gpu: f32, cpu: f32, abs: f32) {
        self.vector(stage, case, inp, Vec3::new(gpu, 0.0, 0.0), Vec3::new(cpu, 0.0, 0.0), abs);
    }

    fn fail(&mut self, stage: &str, case: usize, inp: &Input, what: &str) {
        if self.failures.len() < 12 {
            let mut s = String::new();
            let _ = write!(
                s,
                "case {case} [{}] stage `{stage}`: {what}\n    point {:?}\n    light {:?} two_sided={}\n    material {:?} horizon {:?} edge {:?}",
                inp.family,
                inp.point,
                inp.light.polygon.vertices(),
                inp.light.two_sided,
                inp.material,
                inp.horizon,
                inp.edge
            );
            self.failures.push(s);
        } else if self.failures.len() == 12 {
            self.failures.push("... (more failures)".into());
        }
    }
}

/// The absolute tolerance of a form factor of polygon `v` (see [`GPU_ATAN2`]).
fn ff_tolerance(v: &[Vec3], fast: bool) -> f32 {
    let n = v.len();
    if n < 3 {
        return 0.0;
    }
    let eps = f32::EPSILON;
    (0..n)
        .map(|i| {
            let a = v[i].normalize_or_zero();
            let b = v[(i + 1) % n].normalize_or_zero();
            let term = ltc_core::edge::edge_vector(a, b).length();
            let x = a.dot(b);
            let cond = if fast && x <= 0.0 { 4.0 * eps / (1.0 - x * x).max(1e-7) } else { 0.0 };
            term * (GPU_ATAN2 + cond)
        })
        .sum::<f32>()
        * ltc_core::edge::INV_TWO_PI
}

/// Absolute tolerance of the horizon-clipped sphere of `f` (the terms of
/// `ltc_core::edge::sphere_form_factor_polar`, each with the GPU's error).
fn sphere_tolerance(f: Vec3) -> f32 {
    let len = f.length();
    if len.is_nan() || len <= 0.0 {
        return 0.0;
    }
    let (c, sin2) = ((f.z / len).clamp(-1.0, 1.0), len.min(1.0));
    if c >= sin2.sqrt() || c <= -sin2.sqrt() {
        return 4.0 * f32::EPSILON * sin2;
    }
    let x = (1.0 / sin2 - 1.0).max(0.0).sqrt();
    let st = (1.0 - c * c).max(0.0).sqrt();
    let y = (-x * c / st).clamp(-1.0, 1.0);
    let sv = st * (1.0 - y * y).max(0.0).sqrt();
    let t1 = (c * y.acos() * sin2).abs();
    let t2 = (x * sv * sin2).abs();
    let t3 = sv.atan2(x).abs();
    // acos carries an absolute error (GPU_ACOS_ABS) scaled by its factor c·sin²σ; atan2 a
    // relative one; every term the f32 rounding of its products.
    (GPU_ACOS_ABS * c.abs() * sin2 + GPU_ATAN2 * t3 + 8.0 * f32::EPSILON * (t1 + t2 + t3)) * std::f32::consts::FRAC_1_PI
}

/// How much the sphere factor (analytic, or through `table`'s sphere channel) moves when its
/// input moves by `delta` in any axis direction: propagates the input's own error (and the
/// f32 rounding of the input, `4ε|f|`), which the formula amplifies near |f| = 1 and near
/// the horizon. Plus the formula's own GPU error for the analytic one.
fn sphere_budget(f: Vec3, input_error: f32, table: Option<&LtcTable>) -> f32 {
    let g = |x: Vec3| table.map_or_else(|| sphere_form_factor(x), |t| t.sphere_form_factor(x));
    let delta = input_error + 4.0 * f32::EPSILON * f.length();
    let base = g(f);
    let sens = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
        .iter()
        .map(|d| (g(f + *d * delta) - base).abs())
        .fold(0.0, f32::max);
    sens + if table.is_some() { 4e-7 } else { sphere_tolerance(f) }
}

/// The polygons `integrate_light` (clip mode) actually sums: the light clipped at the surface's
/// horizon (diffuse, identity LTC) and that polygon transformed by `M⁻¹` and clipped again.
fn integrated(local: &[Vec3], inv_m: Mat3) -> (Vec<Vec3>, Vec<Vec3>) {
    let above: Vec<Vec3> = clip_to_horizon(local).vertices().to_vec();
    let t: Vec<Vec3> = above.iter().map(|v| inv_m * *v).collect();
    (above, clip_to_horizon(&t).vertices().to_vec())
}

/// Can the GPU's facing differ from the CPU's for this case? Both compute `side = −n·nearest`
/// within `B = 3ε·Σ|n_i·nearest_i|` of the exact value and call it 0 within `B`
/// (`shade::facing_from_nearest`, `ltc_facing`), so their answers can differ only where the
/// CPU's `|side| ≤ 3B` — with arithmetic that differs in the last bits (FMA contraction on GL).
fn facing_ambiguous(inp: &Input) -> bool {
    let p = inp.point.position;
    let nearest = inp
        .light
        .polygon
        .vertices()
        .iter()
        .map(|v| *v - p)
        .min_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .unwrap_or(Vec3::ZERO);
    let n = inp.light.polygon.normal();
    let bound = 3.0 * f32::EPSILON * n.abs().dot(nearest.abs());
    n.dot(nearest).abs() <= 3.0 * bound
}

/// How far `shade` moves when the tangent frame of a view within 1e-4 rad of the normal turns
/// about the normal (views 1e-5 rad off the normal in 32 directions, finer than the lobe's
/// variation with the tangent, which is smooth and of period π): (specular, diffuse).
fn tangent_spread(inp: &Input, cpu: &ltc_core::Shaded, tables: Tables<'_>, opts: ShadeOptions) -> (f32, f32) {
    let n = inp.point.normal;
    let (b1, b2) = ltc_core::numerics::orthonormal_basis(n);
    let (mut s, mut d) = (0.0f32, 0.0f32);
    for j in 0..32 {
        let phi = j as f32 * std::f32::consts::TAU / 32.0;
        let view = (n + 1e-5 * (b1 * phi.cos() + b2 * phi.sin())).normalize();
        let p = ShadingPoint { view, ..inp.point };
        let turned = shade(&p, &inp.light, &inp.material, tables, opts);
        s = s.max((turned.specular - cpu.specular).length());
        d = d.max((turned.diffuse - cpu.diffuse).length());
    }
    (s, d)
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn check(inputs: &[Input], results: &[ConfResult], ggx: &LtcTable, disney_table: &LtcTable, label: &str) {
    let eps = f32::EPSILON;
    let mut rep = Report::default();
    for (k, (inp, res)) in inputs.iter().zip(results).enumerate() {
        let case = pack(inp, ggx);
        // Stage: frame (skipped where the view is within 1e-4 rad of the normal: T1 is then an
        // arbitrary tangent on either side and only the isotropic result is defined).
        let (to_local, cos) = shading_frame(inp.point.normal, inp.point.view);
        let t = inp.point.view - inp.point.normal * inp.point.normal.dot(inp.point.view);
        let tlen = t.length();
        if tlen > 1e-4 {
            for r in 0..3 {
                rep.vector("frame", k, inp, v3(res.frame[r]), to_local.row(r), 4e-7 + 8.0 * eps / tlen);
            }
        }
        rep.scalar("frame cosθ", k, inp, res.frame[0][3], cos, 4e-7);
        // Stage: local polygon (with the CPU's frame).
        let local = LocalPolygon::new(&inp.light.polygon, inp.point.position, to_local);
        rep.checked += 1;
        if res.facing[0] != local.facing && !facing_ambiguous(inp) {
            rep.fail("local facing", k, inp, &format!("gpu {} vs cpu {}", res.facing[0], local.facing));
        }
        let scale = inp
            .light
            .polygon
            .vertices()
            .iter()
            .map(|v| v.abs().max_element())
            .fold(inp.point.position.abs().max_element(), f32::max);
        for (j, v) in local.vertices().iter().enumerate() {
            rep.vector("local vertex", k, inp, v3(res.local[j]), *v, 1e-6 * scale);
        }
        // Stage: clip (exact count).
        rep.checked += 1;
        if res.clip_count[0] != case.counts[1] {
            rep.fail("clip count", k, inp, &format!("gpu {} vs cpu {}", res.clip_count[0], case.counts[1]));
        }
        let tv: Vec<Vec3> = case.transformed[..case.counts[0] as usize].iter().map(|v| v3(*v)).collect();
        let tscale = tv.iter().map(|v| v.abs().max_element()).fold(0.0, f32::max);
        for j in 0..(case.counts[1].min(res.clip_count[0]) as usize) {
            rep.vector("clip vertex", k, inp, v3(res.clipped[j]), v3(case.clipped[j]), 1e-6 * tscale);
        }
        // Stage: form factor of the CPU's clipped polygon.
        let cv: Vec<Vec3> = case.clipped[..case.counts[1] as usize].iter().map(|v| v3(*v)).collect();
        let fe = form_factor_vector(&cv, EdgeMode::Exact);
        let ff = form_factor_vector(&cv, EdgeMode::Fast);
        rep.vector("form factor (exact)", k, inp, v3(res.ff_exact), fe, ff_tolerance(&cv, false));
        rep.vector("form factor (fast)", k, inp, v3(res.ff_fast), ff, ff_tolerance(&cv, true));
        // The polynomial's own error (≤ 2.6e-7 relative, ltc-core's edge tests) is below the
        // adapter's atan2 error that `ff_tolerance` budgets, and both twins evaluate the same one.
        let fp = form_factor_vector(&cv, EdgeMode::Polynomial);
        rep.vector("form factor (polynomial)", k, inp, v3(res.ff_poly), fp, ff_tolerance(&cv, false));
        // Stage: unclipped transformed form factor and sphere.
        let lv: Vec<Vec3> = local.vertices().to_vec();
        let (ltc, _) = specular_ltc(ggx, inp.material.roughness.clamp(0.0, 1.0), cos);
        let fu = ltc.form_factor_vector(&lv, EdgeMode::Exact);
        let frob = |m: Mat3| (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt();
        let kappa = frob(ltc.inv_m) * frob(ltc.inv_m.inverse());
        rep.vector("form factor (unclipped, M⁻¹P)", k, inp, v3(res.ff_unclipped), fu, ff_tolerance(&tv, false));
        let f = v3(case.f);
        rep.scalar("sphere", k, inp, res.sphere[0], sphere_form_factor(f), sphere_budget(f, 0.0, None));
        rep.scalar(
            "sphere (table)",
            k,
            inp,
            res.sphere[1],
            ggx.sphere_form_factor(f),
            sphere_budget(f, 0.0, Some(ggx)),
        );
        // Stage: integrate_light, all horizon modes, from the CPU's local polygon.
        let modes = [
            (HorizonMode::Clip, EdgeMode::Exact, "integrate (clip, exact)"),
            (HorizonMode::Clip, EdgeMode::Fast, "integrate (clip, fast)"),
            (HorizonMode::Sphere, EdgeMode::Exact, "integrate (sphere)"),
            (HorizonMode::SphereTable, EdgeMode::Exact, "integrate (sphere table)"),
        ];
        for (m, (horizon, edge, stage)) in modes.iter().enumerate() {
            let opts = ShadeOptions { horizon: *horizon, edge: *edge };
            let cpu = integrate_light(&ltc, &local, inp.light.two_sided, opts, Some(ggx));
            let abs = match horizon {
                // The GPU transforms and clips itself here: vertex directions after M⁻¹ carry
                // f32 rounding amplified by M⁻¹'s condition number κ.
                HorizonMode::Clip => {
                    let p = integrated(&lv, ltc.inv_m).1;
                    ff_tolerance(&p, *edge == EdgeMode::Fast) + 8.0 * eps * kappa * ff_tolerance(&p, false) / GPU_ATAN2
                }
                HorizonMode::Sphere => sphere_budget(f, ff_tolerance(&tv, false), None),
                HorizonMode::SphereTable => sphere_budget(f, ff_tolerance(&tv, false), Some(ggx)),
            };
            rep.scalar(stage, k, inp, res.integrate[m], cpu, abs);
        }
        // End to end (the GPU's own frame, lookups and local polygon).
        let opts = ShadeOptions { horizon: inp.horizon, edge: inp.edge };
        let radiance = inp.light.radiance.max_element();
        let convex_quad = ltc_render::gpu::is_convex_quad(&inp.light.polygon);
        for (disney, (spec, diff), stage) in [
            (false, (res.specular, res.diffuse), "shade (Lambert)"),
            (true, (res.specular_disney, res.diffuse_disney), "shade (Disney)"),
            (false, (res.specular_quad, res.diffuse_quad), "shade (convex quad, Lambert)"),
            (true, (res.specular_quad_disney, res.diffuse_quad_disney), "shade (convex quad, Disney)"),
        ] {
            // The convex-quad path runs only for the lights it is for (zero otherwise); the same
            // budget applies: it clips by segments instead of vertices, the same polygon.
            if stage.starts_with("shade (convex quad") && !convex_quad {
                continue;
            }
            let tables = Tables { ggx, diffuse: disney.then_some(disney_table) };
            let cpu = shade(&inp.point, &inp.light, &inp.material, tables, opts);
            let fast = inp.edge == EdgeMode::Fast;
            let (d_poly, s_poly) = integrated(&lv, ltc.inv_m);
            let (dl, sl) = match inp.horizon {
                HorizonMode::Clip => (
                    ff_tolerance(&d_poly, fast),
                    ff_tolerance(&s_poly, fast) + 8.0 * eps * kappa * ff_tolerance(&s_poly, false) / GPU_ATAN2,
                ),
                HorizonMode::Sphere | HorizonMode::SphereTable => {
                    let table = (inp.horizon == HorizonMode::SphereTable).then_some(ggx);
                    let fd = local.facing * form_factor_vector(&lv, inp.edge);
                    let fs = local.facing * ltc.form_factor_vector(&lv, inp.edge);
                    (
                        sphere_budget(fd, ff_tolerance(&lv, fast), table),
                        sphere_budget(fs, ff_tolerance(&tv, fast), table),
                    )
                }
            };
            // The GPU computes its own frame here: its rotation error (8ε/|t|) turns the lobe.
            let frame = if tlen > 1e-4 { 8.0 * eps / tlen } else { 0.0 };
            // Within 1e-4 rad of the normal the tangent is rounding noise (a GPU that contracts
            // or reorders the projection — GL's llvmpipe — picks another one than the CPU), and
            // the fitted lobe is only nearly isotropic there: the CPU's spread over tangents
            // rotated about the normal is part of the budget.
            let (spec_turn, diff_turn) = if tlen > 1e-4 { (0.0, 0.0) } else { tangent_spread(inp, &cpu, tables, opts) };
            // With Disney diffuse the diffuse lobe has its own M⁻¹; the identity polygon bounds it
            // only roughly, so its tolerance uses the larger of the two.
            let dl = if disney { dl.max(sl) } else { dl };
            let spec_abs = radiance * sl + frame * cpu.specular.length() + spec_turn;
            let diff_abs = radiance * dl + frame * cpu.diffuse.length() + diff_turn;
            rep.vector(stage, k, inp, v3(spec), cpu.specular, spec_abs);
            rep.vector(stage, k, inp, v3(diff), cpu.diffuse, diff_abs);
        }
    }
    eprintln!("conformance [{label}]: {} cases, {} checks", inputs.len(), rep.checked);
    eprintln!("  {:<32} {:>7} {:>12} {:>10}  worst case", "stage", "checks", "rel (>1e-3)", "max Δ/tol");
    for (stage, n, rel, ratio, case) in &rep.stages {
        eprintln!("  {stage:<32} {n:>7} {rel:>12.3e} {ratio:>10.3}  {case} ({})", inputs[*case].family);
    }
    assert!(rep.failures.is_empty(), "conformance [{label}] failed:\n{}", rep.failures.join("\n"));
}

/// A smooth, non-trivial table (not a fit: only for exercising the lookup path with values that
/// vary like a real table's — large m00 at low roughness, off-diagonals growing with the view
/// angle and vanishing at normal incidence, norm and Fresnel varying).
fn synthetic_table(brdf: TableBrdf) -> LtcTable {
    let n = 64;
    let mut t = LtcTable::identity(brdf, n);
    let (inv, mag) = t.planes_mut();
    for tt in 0..n {
        for a in 0..n {
            let u = a as f32 / (n - 1) as f32;
            let v = tt as f32 / (n - 1) as f32;
            let alpha = (u * u).max(1e-3);
            let c = tt * n + a;
            inv[c] = [
                1.0 / (alpha + 0.02),
                -0.6 * v * v * (1.0 - u),
                0.4 * v * v,
                1.0 / (alpha + 0.02) * (0.5 + 0.5 * (1.0 - v)),
            ];
            mag[c][0] = 1.0 - 0.4 * v * u;
            mag[c][1] = 0.05 + 0.3 * v * v * v;
        }
    }
    t.revalidate().expect("finite synthetic table");
    t
}

fn run(label: &str, ggx: &LtcTable, disney: &LtcTable, count: usize, seed: u64) {
    let Some((gpu, _lock)) = ltc_tests::gpu("conformance") else { return };
    let inputs = generate(count, seed);
    // The kernel binds the layer's group, as every ltc-render shader does.
    let lighting = LtcLighting::new(&gpu.device, &gpu.queue, ggx, Some(disney)).expect("lighting layer");
    let tables = lighting.tables();
    // Without filterable f32 (GL, many mobile GPUs) the tables are Rgba16Float: the CPU twin
    // then shades with the same f16-rounded values, so the comparison stays one of arithmetic.
    let rounded = (tables.format() == TableFormat::F16).then(|| (round_table_f16(ggx), round_table_f16(disney)));
    let (ggx, disney) = rounded.as_ref().map_or((ggx, disney), |(g, d)| (g, d));
    let cases: Vec<ConfCase> = inputs.iter().map(|i| pack(i, ggx)).collect();
    let start = std::time::Instant::now();
    let results =
        ltc_render::conformance::run(&gpu.device, &gpu.queue, &lighting, &cases).expect("conformance kernel ran");
    eprintln!(
        "conformance [{label}]: GPU ({}) ran {} cases in {:.2} s, tables {:?}",
        gpu.describe(),
        cases.len(),
        start.elapsed().as_secs_f64(),
        tables.format()
    );
    check(&inputs, &results, ggx, disney, label);
}

#[test]
fn conformance_default_tables() {
    let n = std::env::var("LTC_CONFORMANCE_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(11_000);
    run("default tables", ltc_core::defaults::ggx(), ltc_core::defaults::disney_diffuse(), n, 1);
}

#[test]
fn conformance_synthetic_tables() {
    run("synthetic tables", &synthetic_table(TableBrdf::Ggx), &synthetic_table(TableBrdf::DisneyDiffuse), 11_000, 2);
}

/// Shape lights (`ltc_shade_shape`, shapes.wgsl) against `ltc_core::shade_shape`: the cone stage
/// (`ltc_ellipse_form_factor` and its z, fed the CPU's local ellipse of each disk) and end to end
/// from world-space inputs, Lambert and Disney, every horizon mode; disks (ellipses, one- and
/// two-sided), spheres, lines and tubes placed above, across and below the surface's horizon,
/// near and far, at ordinary and grazing views; then 400 circular disks seen from 0.005–0.2
/// radii off a point of their rim (most straddle the horizon there: the visible part's hardest
/// cases, where its section's f32 steps matter most).
#[test]
fn conformance_shape_lights() {
    use ltc_core::{Disk, Line, Shape, ShapeLight, Sphere, Tube, shade_shape};
    let Some((gpu, _lock)) = ltc_tests::gpu("conformance_shape_lights") else { return };
    let (ggx, disney) = (ltc_core::defaults::ggx(), ltc_core::defaults::disney_diffuse());
    let lighting = LtcLighting::new(&gpu.device, &gpu.queue, ggx, Some(disney)).expect("lighting layer");
    let rounded =
        (lighting.tables().format() == TableFormat::F16).then(|| (round_table_f16(ggx), round_table_f16(disney)));
    let (ggx, disney_table) = rounded.as_ref().map_or((ggx, disney), |(g, d)| (g, d));
    let mut r = Pcg32::new(13, 17);
    let mut inputs = Vec::new();
    let mut cases = Vec::new();
    for k in 0..4400 {
        let rim = k >= 4000;
        let normal = if k % 3 == 0 { Vec3::Y } else { rand_unit(&mut r) };
        let grazing = k % 5 == 4;
        let theta = if grazing { lerp(1.4, 1.56, r.next_f32()) } else { lerp(0.01, 1.3, r.next_f32()) };
        let point = ShadingPoint { position: Vec3::ZERO, normal, view: view_at(normal, theta, &mut r) };
        // Above (mostly), across or below the surface's horizon, 0.3–3 m away.
        let dir = (rand_unit(&mut r) + normal * lerp(-0.3, 1.2, r.next_f32())).normalize_or(normal);
        let centre = dir * lerp(0.3, 3.0, r.next_f32());
        let size = lerp(0.05, 1.0, r.next_f32());
        let shape = match k % 4 {
            _ if rim => {
                let axis = rand_unit(&mut r);
                let (a, b) = axis.any_orthonormal_pair();
                let phi = std::f32::consts::TAU * r.next_f32();
                let off = lerp(0.005, 0.2, r.next_f32()) * size * rand_unit(&mut r);
                Shape::Disk(Disk::circle(-(size * (phi.cos() * a + phi.sin() * b) + off), axis, size))
            }
            // Every other disk a circle (the Lambert lobe's closed form), the others ellipses.
            0 if k % 8 == 4 => Shape::Disk(Disk::circle(centre, rand_unit(&mut r), size)),
            0 => Shape::Disk(Disk::new(centre, rand_unit(&mut r) * size, {
                let (a, _) = dir.any_orthonormal_pair();
                (a + 0.5 * rand_unit(&mut r)).normalize() * size * lerp(0.3, 1.0, r.next_f32())
            })),
            1 => Shape::Sphere(Sphere::new(centre, size * 0.5)),
            2 => Shape::Line(Line::new(centre, centre + rand_unit(&mut r) * size * 2.0, 0.01)),
            _ => Shape::Tube(Tube::new(centre, centre + rand_unit(&mut r) * size * 2.0, size * 0.1)),
        };
        // A disk whose axes came out (nearly) parallel is not a disk: skip it.
        if let Shape::Disk(d) = shape
            && !(d.normal().is_finite() && d.area() > 1e-4)
        {
            continue;
        }
        let light = ltc_render::AreaLight::from_shape(ShapeLight {
            shape,
            radiance: Vec3::new(1.0, 0.6, 0.3) * lerp(0.5, 4.0, r.next_f32()),
            two_sided: k % 8 == 0 || k % 24 == 4,
        });
        let material = Material {
            base_color: Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()),
            metallic: if k % 2 == 0 { 0.0 } else { r.next_f32() },
            roughness: lerp(0.02, 1.0, r.next_f32()),
            dielectric_f0: 0.04,
        };
        let horizon = [HorizonMode::Clip, HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable]
            [k % 4 / 2 * 2 + k % 2];
        let edge = if k % 7 == 3 { EdgeMode::Exact } else { EdgeMode::Polynomial };
        let inp = Input {
            family: if rim {
                "shape, next to the rim"
            } else if grazing {
                "shape, grazing"
            } else {
                "shape"
            },
            light: light.light,
            point,
            material,
            horizon,
            edge,
            shape: Some(light.clone()),
        };
        let mut case = pack(&inp, ggx);
        case.light = GpuLight::for_area(&light);
        if let Shape::Disk(d) = shape {
            let (to_local, _) = shading_frame(point.normal, point.view);
            let c = to_local * (d.center() - point.position);
            case.ellipse = [v4(c), v4(to_local * d.axis_u()), v4(to_local * d.axis_v())];
        }
        inputs.push(inp);
        cases.push(case);
    }
    let results =
        ltc_render::conformance::run(&gpu.device, &gpu.queue, &lighting, &cases).expect("conformance kernel ran");
    let mut rep = Report::default();
    for (k, ((inp, case), res)) in inputs.iter().zip(&cases).zip(&results).enumerate() {
        let area = inp.shape.as_ref().expect("shape case");
        let light = area.shape_light().expect("shape light");
        if let Some(Shape::Disk(_)) = area.shape {
            // Stage cone: the same f32 steps on both sides (cubic root by the same polynomial
            // start and one Newton step); the GPU's sqrt/division are correctly rounded or
            // within 1 ulp on the adapters we test, so 1e-4 relative plus 1e-6 absolute (an
            // ellipse seen nearly edge-on is ill-conditioned: its form factor is ~0 there).
            let (c, u, v) = (v3(case.ellipse[0]), v3(case.ellipse[1]), v3(case.ellipse[2]));
            rep.vector(
                "cone (form factor)",
                k,
                inp,
                v3(res.ellipse_ff),
                ltc_core::shapes::ellipse_form_factor(c, u, v),
                1e-6,
            );
            // Its z only where it is meant: for an ellipse wholly above z = 0 (a straddling one
            // takes its visible part, the stage below; there the adjugate's z is ill-conditioned
            // and used by nothing: GL's llvmpipe differed by 2e-3 relative on one such case).
            let above = c.z > 0.0 && c.z * c.z > u.z * u.z + v.z * v.z;
            if above {
                rep.scalar(
                    "cone (z)",
                    k,
                    inp,
                    res.ellipse_ff[3],
                    ltc_core::shapes::ellipse_form_factor_z(c, u, v),
                    1e-6,
                );
            }
            // Stage circle: the closed form of a circle's Lambert integral (the same f32 steps on
            // both sides, three square roots and two divisions), where it is meant: a circle
            // wholly above z = 0; and the Lambert dispatch (circle or cone) for every ellipse
            // above. Tolerance as the cone's.
            if above {
                if ltc_core::shapes::is_circle(u, v) {
                    let circle = ltc_core::shapes::circle_form_factor_z(c, u, v);
                    rep.scalar("circle (z)", k, inp, res.circle_ff[0], circle, 1e-6);
                }
                rep.scalar(
                    "Lambert ellipse (circle or cone)",
                    k,
                    inp,
                    res.circle_ff[1],
                    ltc_core::shapes::lambert_ellipse(c, u, v),
                    1e-6,
                );
            }
            // Stage visible part (an ellipse straddling z = 0): the CPU's 16-gons, built in the
            // cosine space of the case's M⁻¹ (about the mapped horizon) and in its own, each
            // integrated with the cosine's clip (Ltc::IDENTITY.integrate); the GPU generates the
            // same vertices one by one (its sin/cos/acos a few ulps off libm's) and clips by
            // segments: the polygon budget of the polygon stages (ff_tolerance).
            let straddles = c.z * c.z <= u.z * u.z + v.z * v.z || c.z <= 0.0;
            let (_, cos) = shading_frame(inp.point.normal, inp.point.view);
            let (ltc, _) = specular_ltc(ggx, inp.material.roughness.clamp(0.0, 1.0), cos);
            if straddles
                && let (Some(tv), Some(poly)) = (
                    ltc_core::shapes::visible_ellipse_polygon(ltc.inv_m, c, u, v),
                    ltc_core::shapes::visible_ellipse_polygon(Mat3::IDENTITY, c, u, v),
                )
            {
                rep.checked += 1;
                if res.ellipse_visible[3] != 1.0 {
                    rep.fail("visible part", k, inp, "the GPU found no visible part");
                }
                let x = Ltc::IDENTITY.integrate(&tv, inp.edge).max(0.0);
                let y = Ltc::IDENTITY.integrate(&poly, inp.edge).max(0.0);
                rep.scalar("visible part (lobe, clip)", k, inp, res.ellipse_visible[0], x, ff_tolerance(&tv, false));
                rep.scalar("visible part (identity)", k, inp, res.ellipse_visible[1], y, ff_tolerance(&poly, false));
            }
            // Stage straddling circle: Lambert's exact part of a straddling circle, the same f32
            // steps on both sides (its closed-form section, three elementary integrals and the
            // horizon's azimuth); the GPU's atan2/log a few ulps off libm's, on terms up to ~π
            // that partly cancel: 2e-5 absolute.
            if straddles && ltc_core::shapes::is_circle(u, v) {
                let f = ltc_core::shapes::straddling_circle_lambert(c, u, v);
                rep.scalar("straddling circle (Lambert)", k, inp, res.circle_ff[2], f, 2e-5);
            }
        }
        let opts = ShadeOptions { horizon: inp.horizon, edge: inp.edge };
        let radiance = light.radiance.max_element();
        for (disney, (spec, diff), stage) in [
            (false, (res.specular_shape, res.diffuse_shape), "shape (Lambert)"),
            (true, (res.specular_shape_disney, res.diffuse_shape_disney), "shape (Disney)"),
        ] {
            let tables = Tables { ggx, diffuse: disney.then_some(disney_table) };
            let cpu = shade_shape(&inp.point, &light, &inp.material, tables, opts);
            // The GPU's own frame and table lookup, its acos/sin/cos/atan2 (visible-part
            // polygons, cap arcs) a few ulps off libm's, and at an ellipse's horizon test the two
            // sides may take the other method (the exact cone, the 16-gon of its visible part),
            // which differ by the 16-gon's approximation: 2e-3 relative (the bound of
            // tests/render.rs's per-pixel shape test) plus 1e-5 of the radiance (measured worst:
            // 0.35 of this bound, lavapipe and GL, on a disk seen from next to its rim).
            let tol = |v: Vec3| 2e-3 * v.length() + 1e-5 * radiance;
            rep.vector(stage, k, inp, v3(spec), cpu.specular, tol(cpu.specular));
            rep.vector(stage, k, inp, v3(diff), cpu.diffuse, tol(cpu.diffuse));
            if !disney && area.shape.is_some_and(|s| !ltc_render::gpu::needs_ellipses(&s)) {
                // A scene without ellipses compiles only the circle's closed forms for the
                // Lambert lobe (no is_circle test): the same answer for every disk it admits
                // (Disk::is_circle), channels summed (|sum| ≤ √3·|v|).
                let sum = cpu.diffuse.x + cpu.diffuse.y + cpu.diffuse.z;
                rep.scalar("shape (Lambert, circles only)", k, inp, diff[3], sum, 3.0f32.sqrt() * tol(cpu.diffuse));
            }
        }
    }
    eprintln!("conformance [shape lights]: {} cases, {} checks", inputs.len(), rep.checked);
    eprintln!("  {:<32} {:>7} {:>12} {:>10}  worst case", "stage", "checks", "rel (>1e-3)", "max Δ/tol");
    for (stage, n, rel, ratio, case) in &rep.stages {
        eprintln!("  {stage:<32} {n:>7} {rel:>12.3e} {ratio:>10.3}  {case} ({})", inputs[*case].family);
    }
    assert!(rep.failures.is_empty(), "conformance [shape lights] failed:\n{}", rep.failures.join("\n"));
}
