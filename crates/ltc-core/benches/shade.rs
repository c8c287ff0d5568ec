//! CPU shading benches: `cargo bench -p ltc-core --bench shade`.
//!
//! Every bench evaluates a fixed, seeded set of [`POINTS`] shading points (or polygons) per
//! iteration and declares that many elements of throughput, so criterion's `time / POINTS` is the
//! cost of one evaluation with realistic branch behaviour (lights above, straddling and below the
//! horizon; views from normal to grazing; `ltc_core::testing::scene`). The same scenes are timed
//! by `ltc-report` for `docs/BENCHMARKS.md`. `paper/quad` is the paper's algorithm
//! (`ltc_core::testing::paper`); at the end the bench prints each `shade` variant's cost as a
//! ratio to it, from interleaved rounds in this run.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use ltc_core::batch::{LANES, MaterialBatch, PointBatch, QuadLight, shade_batch, shade_batch_baseline};
use ltc_core::edge::{edge_vector, edge_vector_fast, edge_vector_poly};
use ltc_core::shade::{LocalPolygon, shading_frame};
use ltc_core::testing::paper;
use ltc_core::testing::scene::{POINTS, floor_points, materials, ngon_light, points, quad_light, triangle_light};
use ltc_core::{
    EdgeMode, HorizonMode, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, clip_to_horizon, shade,
};
use std::hint::black_box;
use std::time::Instant;

fn bench_shade(c: &mut Criterion) {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let pts = points(1);
    let mats = materials(1);
    let mut g = c.benchmark_group("shade");
    g.throughput(Throughput::Elements(POINTS as u64));
    let cases = [
        ("quad_clip_poly", quad_light(), ShadeOptions::default()),
        ("quad_clip_exact", quad_light(), ShadeOptions { edge: EdgeMode::Exact, ..ShadeOptions::default() }),
        ("quad_clip_fast_edges", quad_light(), ShadeOptions { edge: EdgeMode::Fast, ..ShadeOptions::default() }),
        ("triangle_clip_poly", triangle_light(), ShadeOptions::default()),
        ("quad_sphere", quad_light(), ShadeOptions { horizon: HorizonMode::Sphere, ..ShadeOptions::default() }),
        (
            "quad_sphere_table",
            quad_light(),
            ShadeOptions { horizon: HorizonMode::SphereTable, ..ShadeOptions::default() },
        ),
        ("ngon8_clip_poly", ngon_light(8), ShadeOptions::default()),
    ];
    g.bench_function("paper_quad", |b| {
        let light = quad_light();
        b.iter(|| {
            let mut acc = Vec3::ZERO;
            for (p, m) in pts.iter().zip(&mats) {
                acc += paper::shade_quad(black_box(p), black_box(&light), m, table).total();
            }
            acc
        })
    });
    for (name, light, opts) in cases {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = Vec3::ZERO;
                for (p, m) in pts.iter().zip(&mats) {
                    acc += shade(black_box(p), black_box(&light), m, tables, opts).total();
                }
                acc
            })
        });
    }
    g.finish();
}

fn bench_batch(c: &mut Criterion) {
    let table = ltc_core::defaults::ggx();
    let mats = materials(1);
    let quad = QuadLight::try_new(&quad_light()).expect("a rectangle is a convex quad");
    let to_batches = |pts: &[ShadingPoint]| -> Vec<(PointBatch, MaterialBatch)> {
        pts.chunks(LANES).zip(mats.chunks(LANES)).map(|(p, m)| (PointBatch::new(p), MaterialBatch::new(m))).collect()
    };
    let mixed = to_batches(&points(1));
    let floor = to_batches(&floor_points(1));
    let tables = Tables { ggx: table, diffuse: None };
    let floor_pts = floor_points(1);
    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(POINTS as u64));
    // The scalar path on the floor scene, for the ratio.
    g.bench_function("scalar_floor_poly", |b| {
        let light = quad_light();
        b.iter(|| {
            let mut acc = Vec3::ZERO;
            for (p, m) in floor_pts.iter().zip(&mats) {
                acc += shade(black_box(p), &light, m, tables, ShadeOptions::default()).total();
            }
            acc
        })
    });
    for (name, edge, baseline, batches) in [
        ("quad_poly", EdgeMode::Polynomial, false, &mixed),
        ("quad_fast_edges", EdgeMode::Fast, false, &mixed),
        ("quad_poly_baseline_sse2", EdgeMode::Polynomial, true, &mixed),
        ("floor_poly", EdgeMode::Polynomial, false, &floor),
        ("floor_fast_edges", EdgeMode::Fast, false, &floor),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for (p, m) in batches {
                    let r = if baseline {
                        shade_batch_baseline(black_box(p), m, &quad, table, edge)
                    } else {
                        shade_batch(black_box(p), m, &quad, table, edge)
                    };
                    acc += r.specular.x.0[0] + r.diffuse.x.0[LANES - 1];
                }
                acc
            })
        });
    }
    g.finish();
}

/// The light in the local frames of the points (what `clip_to_horizon` and the edges see).
fn local_quads() -> Vec<LocalPolygon> {
    let light = quad_light();
    points(2)
        .iter()
        .map(|p| {
            let (m, _) = shading_frame(p.normal, p.view);
            LocalPolygon::new(&light.polygon, p.position, m)
        })
        .collect()
}

fn bench_parts(c: &mut Criterion) {
    let locals = local_quads();
    let mut g = c.benchmark_group("parts");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("clip_to_horizon_quad", |b| {
        b.iter(|| locals.iter().map(|l| clip_to_horizon(black_box(l.vertices())).len()).sum::<usize>())
    });
    // Edge pairs: consecutive normalized vertices of the local quads.
    let pairs: Vec<(Vec3, Vec3)> =
        locals.iter().map(|l| (l.vertices()[0].normalize(), l.vertices()[1].normalize())).collect();
    g.bench_function("edge_vector", |b| {
        b.iter(|| pairs.iter().fold(Vec3::ZERO, |acc, (a, e)| acc + edge_vector(black_box(*a), black_box(*e))))
    });
    g.bench_function("edge_vector_poly", |b| {
        b.iter(|| pairs.iter().fold(Vec3::ZERO, |acc, (a, e)| acc + edge_vector_poly(black_box(*a), black_box(*e))))
    });
    g.bench_function("edge_vector_fast", |b| {
        b.iter(|| pairs.iter().fold(Vec3::ZERO, |acc, (a, e)| acc + edge_vector_fast(black_box(*a), black_box(*e))))
    });
    g.bench_function("local_polygon_and_frame", |b| {
        let light = quad_light();
        let pts = points(2);
        b.iter_batched(
            || (),
            |()| {
                pts.iter()
                    .map(|p| {
                        let (m, _) = shading_frame(p.normal, p.view);
                        LocalPolygon::new(&light.polygon, p.position, m).facing
                    })
                    .sum::<f32>()
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

/// A named evaluation of [`POINTS`] points.
type Variant<'a> = (&'static str, Box<dyn Fn() -> f32 + 'a>);
/// A shape-light variant of the ratio rounds: its name, the index of the quad it is a ratio to
/// (the quad on the same points), one pass.
type ShapeVariant<'a> = (String, usize, Box<dyn Fn() -> f32 + 'a>);

/// Each variant's cost as a ratio to the paper's algorithm, from rounds that interleave them
/// (one pass of each per round, the median ratio over rounds: robust to a machine whose speed
/// drifts during the run). Printed, not asserted.
fn paper_ratios(_: &mut Criterion) {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let (pts, mats) = (points(1), materials(1));
    let light = quad_light();
    let quad = QuadLight::try_new(&light).expect("a rectangle is a convex quad");
    let batches: Vec<(PointBatch, MaterialBatch)> =
        pts.chunks(LANES).zip(mats.chunks(LANES)).map(|(p, m)| (PointBatch::new(p), MaterialBatch::new(m))).collect();
    let (pts, mats, light) = (&pts, &mats, &light);
    let scalar = |opts: ShadeOptions| {
        move || pts.iter().zip(mats).map(|(p, m)| shade(black_box(p), light, m, tables, opts).total().x).sum::<f32>()
    };
    let floor = floor_points(1);
    let floor = &floor;
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "paper_quad",
            Box::new(|| {
                pts.iter().zip(mats).map(|(p, m)| paper::shade_quad(black_box(p), light, m, table).total().x).sum()
            }),
        ),
        ("shade/quad_clip_poly", Box::new(scalar(ShadeOptions::default()))),
        (
            "paper_quad (floor)",
            Box::new(|| {
                floor.iter().zip(mats).map(|(p, m)| paper::shade_quad(black_box(p), light, m, table).total().x).sum()
            }),
        ),
        (
            "shade/quad_clip_poly (floor)",
            Box::new(|| {
                floor
                    .iter()
                    .zip(mats)
                    .map(|(p, m)| shade(black_box(p), light, m, tables, ShadeOptions::default()).total().x)
                    .sum()
            }),
        ),
        ("shade/quad_clip_exact", Box::new(scalar(ShadeOptions { edge: EdgeMode::Exact, ..ShadeOptions::default() }))),
        (
            "shade/quad_clip_fast_edges",
            Box::new(scalar(ShadeOptions { edge: EdgeMode::Fast, ..ShadeOptions::default() })),
        ),
        (
            "shade/quad_sphere_table",
            Box::new(scalar(ShadeOptions { horizon: HorizonMode::SphereTable, ..ShadeOptions::default() })),
        ),
        (
            "batch/quad_poly",
            Box::new(|| {
                batches
                    .iter()
                    .map(|(p, m)| shade_batch(black_box(p), m, &quad, table, EdgeMode::Polynomial).specular.x.0[0])
                    .sum()
            }),
        ),
    ];
    let reps = 2000;
    let rounds = 15;
    let mut ns = vec![Vec::new(); variants.len()];
    for _ in 0..rounds {
        for (i, (_, f)) in variants.iter_mut().enumerate() {
            let t = Instant::now();
            for _ in 0..reps {
                black_box(f());
            }
            ns[i].push(t.elapsed().as_secs_f64() * 1e9 / (reps * POINTS) as f64);
        }
    }
    println!(
        "
ratio to the paper's algorithm (median over {rounds} interleaved rounds, same run):"
    );
    for (i, (name, _)) in variants.iter().enumerate() {
        let mut r: Vec<f64> = ns[i].iter().zip(&ns[0]).map(|(a, b)| a / b).collect();
        r.sort_by(f64::total_cmp);
        let mut t = ns[i].clone();
        t.sort_by(f64::total_cmp);
        println!("  {name:<28} {:>7.1} ns  {:>5.2}× paper", t[rounds / 2], r[rounds / 2]);
    }
}

/// Disk, sphere, line and tube lights (`ltc_core::shapes`) of about the quad light's size and
/// place, on the same points, against `shade` of the quad: `cargo bench -p ltc-core --bench shade
/// -- shapes/`. Prints each one's median ns and ratio to the quad from interleaved rounds, on
/// these points and again on `floor_points` (every light above both horizons: no shape takes
/// its straddling path there).
fn bench_shapes(c: &mut Criterion) {
    use ltc_core::{Disk, Line, Shape, ShapeLight, Sphere, Tube, shade_shape};
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let (pts, mats) = (points(1), materials(1));
    let quad = quad_light();
    let centre = quad.polygon.centroid();
    let normal = quad.polygon.normal();
    // The quad's area and place: a disk of the same area, a sphere and tube of similar extent.
    let r = (quad.polygon.area() / std::f32::consts::PI).sqrt();
    let (t, b) = ltc_core::numerics::orthonormal_basis(normal);
    let shapes = [
        ("disk", Shape::Disk(Disk::circle(centre, normal, r))),
        // The same area as an ellipse of aspect 2 (its Lambert lobe takes the cone, not the
        // circle's closed form).
        (
            "ellipse",
            Shape::Disk(Disk::new(centre, r * std::f32::consts::SQRT_2 * t, r * std::f32::consts::FRAC_1_SQRT_2 * b)),
        ),
        ("sphere", Shape::Sphere(Sphere::new(centre, 0.5 * r))),
        ("line", Shape::Line(Line::new(centre - r * t, centre + r * t, 0.05))),
        ("tube", Shape::Tube(Tube::new(centre - r * t, centre + r * t, 0.2 * r))),
    ];
    // ltc-render's area-preserving octagon for the same disk (`scene::disk_polygon`), through
    // `shade`: what the true disk replaces.
    let octagon = {
        let (u, v) = ltc_core::numerics::orthonormal_basis(normal);
        let rr = r * (std::f32::consts::TAU / (8.0 * (std::f32::consts::TAU / 8.0).sin())).sqrt();
        let vs: Vec<_> = (0..8)
            .map(|i| {
                let phi = std::f32::consts::TAU * i as f32 / 8.0;
                centre + rr * (phi.cos() * u + phi.sin() * v)
            })
            .collect();
        PolygonLight { polygon: Polygon::new(&vs), radiance: quad.radiance, two_sided: false }
    };
    let opts = ShadeOptions::default();
    let mut g = c.benchmark_group("shapes");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("quad", |b| {
        b.iter(|| {
            pts.iter().zip(&mats).map(|(p, m)| shade(black_box(p), &quad, m, tables, opts).total().x).sum::<f32>()
        })
    });
    g.bench_function("octagon", |b| {
        b.iter(|| {
            pts.iter().zip(&mats).map(|(p, m)| shade(black_box(p), &octagon, m, tables, opts).total().x).sum::<f32>()
        })
    });
    for (name, shape) in shapes {
        let light = ShapeLight { shape, radiance: quad.radiance, two_sided: false };
        g.bench_function(name, |b| {
            b.iter(|| {
                pts.iter()
                    .zip(&mats)
                    .map(|(p, m)| shade_shape(black_box(p), &light, m, tables, opts).total().x)
                    .sum::<f32>()
            })
        });
    }
    g.finish();
    // Ratios from interleaved rounds (robust to a machine whose speed drifts): on the bench
    // points (some lights straddle a horizon) and on the floor points (every light above both),
    // each to the quad on the same points.
    let floor = floor_points(1);
    let mut variants: Vec<ShapeVariant<'_>> = Vec::new();
    for (set, pts) in [("", &pts), (" (floor)", &floor)] {
        let base = variants.len();
        let (quad, octagon, mats) = (&quad, &octagon, &mats);
        variants.push((
            format!("quad{set}"),
            base,
            Box::new(move || {
                pts.iter().zip(mats).map(|(p, m)| shade(black_box(p), quad, m, tables, opts).total().x).sum()
            }),
        ));
        variants.push((
            format!("octagon{set}"),
            base,
            Box::new(move || {
                pts.iter().zip(mats).map(|(p, m)| shade(black_box(p), octagon, m, tables, opts).total().x).sum()
            }),
        ));
        for (name, shape) in shapes {
            let light = ShapeLight { shape, radiance: quad.radiance, two_sided: false };
            variants.push((
                format!("{name}{set}"),
                base,
                Box::new(move || {
                    pts.iter()
                        .zip(mats)
                        .map(|(p, m)| shade_shape(black_box(p), &light, m, tables, opts).total().x)
                        .sum()
                }),
            ));
        }
    }
    let (reps, rounds) = (1000, 11);
    let mut ns = vec![Vec::new(); variants.len()];
    for _ in 0..rounds {
        for (i, (_, _, f)) in variants.iter_mut().enumerate() {
            let t = Instant::now();
            for _ in 0..reps {
                black_box(f());
            }
            ns[i].push(t.elapsed().as_secs_f64() * 1e9 / (reps * POINTS) as f64);
        }
    }
    println!("\nshape lights, ratio to shade/quad on the same points (median over {rounds} interleaved rounds):");
    for (i, (name, base, _)) in variants.iter().enumerate() {
        let mut r: Vec<f64> = ns[i].iter().zip(&ns[*base]).map(|(a, b)| a / b).collect();
        r.sort_by(f64::total_cmp);
        let mut t = ns[i].clone();
        t.sort_by(f64::total_cmp);
        println!("  {name:<16} {:>7.1} ns  {:>5.2}× quad", t[rounds / 2], r[rounds / 2]);
    }
}

criterion_group!(benches, bench_shade, bench_batch, bench_parts, paper_ratios, bench_shapes);
criterion_main!(benches);
