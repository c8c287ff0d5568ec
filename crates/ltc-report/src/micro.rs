//! CPU shading micro-benchmarks on the bench scene of `ltc_core::testing::scene` (the scene the
//! criterion benches of `cargo bench -p ltc-core --bench shade` use), timed here with `Instant`
//! in **interleaved rounds**: each round runs one pass of every variant, so a machine whose
//! speed drifts during the run slows all of them alike; each variant's ratio to the paper's
//! algorithm (`ltc_core::testing::paper`) is the median of its per-round ratios, its time the
//! fastest round.

use glam::Vec3;
use ltc_core::batch::{LANES, MaterialBatch, PointBatch, QuadLight, shade_batch, shade_batch_baseline};
use ltc_core::edge::{edge_vector, edge_vector_fast, edge_vector_poly};
use ltc_core::shade::{LocalPolygon, shading_frame};
use ltc_core::testing::paper;
pub use ltc_core::testing::scene::{POINTS, floor_points, materials, ngon_light, points, quad_light, triangle_light};
use ltc_core::{EdgeMode, HorizonMode, PolygonLight, ShadeOptions, ShadingPoint, Tables, clip_to_horizon, shade};
use std::hint::black_box;
use std::time::Instant;

/// Repetitions of `f` that take at least `min_pass_s`.
fn calibrate(min_pass_s: f64, f: &mut impl FnMut() -> f32) -> usize {
    let mut reps = 1usize;
    while pass(reps, f) < min_pass_s && reps < 1 << 26 {
        reps *= 2;
    }
    reps
}

fn pass(reps: usize, f: &mut impl FnMut() -> f32) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        black_box(f());
    }
    t.elapsed().as_secs_f64()
}

/// One row of the CPU table.
#[derive(Clone, Debug)]
pub struct Row {
    /// Bench name (criterion's id).
    pub name: &'static str,
    /// What it measures.
    pub what: &'static str,
    /// ns per evaluation (fastest round).
    pub ns: f64,
    /// Median over rounds of this row's time / the paper baseline's time in the same round.
    pub ratio: f64,
}

type Variant<'a> = (&'static str, &'static str, Box<dyn FnMut() -> f32 + 'a>);

/// `shade` over a point set with one light and options.
fn scalar<'a>(pts: &'a [ShadingPoint], light: PolygonLight, opts: ShadeOptions) -> Box<dyn FnMut() -> f32 + 'a> {
    let table = ltc_core::defaults::ggx();
    let mats = materials(1);
    Box::new(move || {
        let mut acc = 0.0;
        for (p, m) in pts.iter().zip(&mats) {
            acc += shade(black_box(p), black_box(&light), m, Tables { ggx: table, diffuse: None }, opts).total().x;
        }
        acc
    })
}

/// The paper's algorithm over a point set.
fn paper_on<'a>(pts: &'a [ShadingPoint], light: PolygonLight) -> Box<dyn FnMut() -> f32 + 'a> {
    let table = ltc_core::defaults::ggx();
    let mats = materials(1);
    Box::new(move || {
        let mut acc = 0.0;
        for (p, m) in pts.iter().zip(&mats) {
            acc += paper::shade_quad(black_box(p), black_box(&light), m, table).total().x;
        }
        acc
    })
}

/// `shade_batch` over batches of the point set.
fn batched<'a>(b: &'a [(PointBatch, MaterialBatch)], edge: EdgeMode, baseline: bool) -> Box<dyn FnMut() -> f32 + 'a> {
    let table = ltc_core::defaults::ggx();
    let quad = QuadLight::try_new(&quad_light()).expect("a rectangle is a convex quad");
    Box::new(move || {
        let mut acc = 0.0;
        for (p, m) in b {
            let r = if baseline {
                shade_batch_baseline(black_box(p), m, &quad, table, edge)
            } else {
                shade_batch(black_box(p), m, &quad, table, edge)
            };
            acc += r.specular.x.0[0] + r.diffuse.x.0[LANES - 1];
        }
        acc
    })
}

/// Runs every micro-benchmark: `rounds` interleaved rounds, each pass of each variant ≥
/// `min_pass_s`. The first row is the paper baseline on the bench scene.
#[must_use]
pub fn run(min_pass_s: f64, rounds: usize) -> Vec<Row> {
    let (pts, floor) = (points(1), floor_points(1));
    let mats = materials(1);
    let to_batches = |p: &[ShadingPoint]| -> Vec<(PointBatch, MaterialBatch)> {
        p.chunks(LANES).zip(mats.chunks(LANES)).map(|(p, m)| (PointBatch::new(p), MaterialBatch::new(m))).collect()
    };
    let (mixed_b, floor_b) = (to_batches(&pts), to_batches(&floor));
    let poly = ShadeOptions::default();
    let exact = ShadeOptions { edge: EdgeMode::Exact, ..poly };
    let fast = ShadeOptions { edge: EdgeMode::Fast, ..poly };
    let sphere = ShadeOptions { horizon: HorizonMode::Sphere, ..poly };
    let sphere_table = ShadeOptions { horizon: HorizonMode::SphereTable, ..poly };
    let sphere_table_fast = ShadeOptions { horizon: HorizonMode::SphereTable, edge: EdgeMode::Fast };
    let light = quad_light();
    let locals: Vec<LocalPolygon> = points(2)
        .iter()
        .map(|p| LocalPolygon::new(&light.polygon, p.position, shading_frame(p.normal, p.view).0))
        .collect();
    let pairs: Vec<(Vec3, Vec3)> =
        locals.iter().map(|l| (l.vertices()[0].normalize(), l.vertices()[1].normalize())).collect();
    let (locals, pairs) = (&locals, &pairs);
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "paper/quad",
            "the paper's algorithm (`ltc_core::testing::paper`): quad, one clip in the cosine's space, fitted edges, GGX table + Fresnel + Lambert",
            paper_on(&pts, light),
        ),
        (
            "shade/quad_clip_poly",
            "`shade`, quad, GGX table + Fresnel + Lambert, clip, polynomial edges (the default)",
            scalar(&pts, light, poly),
        ),
        (
            "shade/quad_clip_exact",
            "same, libm atan2 edges (`EdgeMode::Exact`, the reference)",
            scalar(&pts, light, exact),
        ),
        ("shade/quad_clip_fast_edges", "same, fast edge fit", scalar(&pts, light, fast)),
        ("shade/quad_sphere", "same, `HorizonMode::Sphere` (no clipping)", scalar(&pts, light, sphere)),
        ("shade/quad_sphere_table", "same, `HorizonMode::SphereTable`", scalar(&pts, light, sphere_table)),
        ("shade/quad_sphere_table_fast", "same, `SphereTable` + fast edges", scalar(&pts, light, sphere_table_fast)),
        (
            "shade/triangle_clip_poly",
            "`shade`, triangle (the quad's first 3 vertices), default options",
            scalar(&pts, triangle_light(), poly),
        ),
        ("shade/ngon8_clip_poly", "`shade`, regular 8-gon, default options", scalar(&pts, ngon_light(8), poly)),
        (
            "paper/quad_floor",
            "the paper's algorithm on the floor scene (light above every horizon)",
            paper_on(&floor, light),
        ),
        ("shade/floor_clip_poly", "`shade` on the floor scene, default options", scalar(&floor, light, poly)),
        (
            "batch/quad_poly",
            "`shade_batch`, 8 points × quad, bench scene, polynomial edges",
            batched(&mixed_b, EdgeMode::Polynomial, false),
        ),
        ("batch/quad_fast_edges", "same, fast edge fit", batched(&mixed_b, EdgeMode::Fast, false)),
        (
            "batch/quad_poly_baseline_sse2",
            "same kernel built for the baseline target (SSE2), polynomial edges",
            batched(&mixed_b, EdgeMode::Polynomial, true),
        ),
        (
            "batch/floor_poly",
            "`shade_batch`, floor scene (clip-free branches), polynomial edges",
            batched(&floor_b, EdgeMode::Polynomial, false),
        ),
        (
            "parts/clip_to_horizon_quad",
            "`clip_to_horizon` of a quad in the local frame",
            Box::new(move || {
                locals.iter().map(|l| clip_to_horizon(black_box(l.vertices())).len()).sum::<usize>() as f32
            }),
        ),
        (
            "parts/edge_vector",
            "one libm edge integral (`edge_vector`)",
            Box::new(move || {
                pairs.iter().fold(Vec3::ZERO, |a, (x, y)| a + edge_vector(black_box(*x), black_box(*y))).z
            }),
        ),
        (
            "parts/edge_vector_poly",
            "one polynomial edge integral (`edge_vector_poly`)",
            Box::new(move || {
                pairs.iter().fold(Vec3::ZERO, |a, (x, y)| a + edge_vector_poly(black_box(*x), black_box(*y))).z
            }),
        ),
        (
            "parts/edge_vector_fast",
            "one fast edge integral (`edge_vector_fast`)",
            Box::new(move || {
                pairs.iter().fold(Vec3::ZERO, |a, (x, y)| a + edge_vector_fast(black_box(*x), black_box(*y))).z
            }),
        ),
    ];
    let reps: Vec<usize> = variants.iter_mut().map(|(_, _, f)| calibrate(min_pass_s, f)).collect();
    let mut ns = vec![Vec::with_capacity(rounds); variants.len()];
    for _ in 0..rounds.max(1) {
        for (i, (_, _, f)) in variants.iter_mut().enumerate() {
            ns[i].push(pass(reps[i], f) * 1e9 / (reps[i] * POINTS) as f64);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    variants
        .iter()
        .enumerate()
        .map(|(i, (name, what, _))| Row {
            name,
            what,
            ns: ns[i].iter().copied().fold(f64::INFINITY, f64::min),
            ratio: median(ns[i].iter().zip(&ns[0]).map(|(a, b)| a / b).collect()),
        })
        .collect()
}
