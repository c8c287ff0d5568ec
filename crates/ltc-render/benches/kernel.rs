//! The WGSL shading-kernel benchmark: ns per evaluation (one point, one light, table lookup
//! included) of each shading path, from timestamp queries, against the paper's quad shader and a
//! point light in the same run:
//!
//! ```text
//! LP_NUM_THREADS=1 cargo bench -p ltc-render --bench kernel -- [--cases 262144] [--rounds 5]
//! ```
//!
//! Cases: the points, normals, views and materials of the CPU bench scene
//! (`ltc_core::testing::scene`, 64 points) repeated with seeded jitter; the light is its tilted
//! quad (and the quad's first three vertices for the triangle rows). Each round runs one pass of
//! every variant after a warm-up pass (llvmpipe compiles a pipeline at its first dispatch); a
//! variant's time is its fastest round, its ratios the medians of its per-round ratios. Prints a
//! Markdown table (the one in docs/BENCHMARKS.md).

use glam::Vec3;
use ltc_core::rng::Pcg32;
use ltc_core::testing::scene;
use ltc_core::{EdgeMode, HorizonMode};
use ltc_render::GpuContext;
use ltc_render::kernel_bench::{BenchCase, KernelBench, KernelVariant};
use ltc_render::tables::TableTextures;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let n_cases = arg("--cases", 1 << 18);
    let rounds = arg("--rounds", 5).max(1);
    let gpu = match GpuContext::new_headless() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    let tables = TableTextures::new(&gpu.device, &gpu.queue, ltc_core::defaults::ggx(), None);
    let (pts, mats) = (scene::points(1), scene::materials(1));
    let mut r = Pcg32::new(5, 9);
    let cases: Vec<BenchCase> = (0..n_cases)
        .map(|i| {
            let (p, m) = (&pts[i % pts.len()], &mats[i % mats.len()]);
            let jitter = Vec3::new(r.next_f64() as f32 - 0.5, 0.0, r.next_f64() as f32 - 0.5) * 0.1;
            let q = p.position + jitter;
            BenchCase {
                position: [q.x, q.y, q.z, 0.0],
                normal: [p.normal.x, p.normal.y, p.normal.z, 0.0],
                view: [p.view.x, p.view.y, p.view.z, m.roughness],
                base_color: [m.base_color.x, m.base_color.y, m.base_color.z, m.metallic],
            }
        })
        .collect();
    let clip = HorizonMode::Clip;
    let rows: Vec<(&str, KernelVariant, bool)> = vec![
        ("point light (GGX + Lambert)", KernelVariant::Point, false),
        ("paper's quad shader (`paper.wgsl`)", KernelVariant::Paper, false),
        (
            "ltc convex-quad path, clip, polynomial edges (default)",
            KernelVariant::ConvexQuad(clip, EdgeMode::Polynomial),
            false,
        ),
        ("ltc convex-quad path, clip, atan2 edges", KernelVariant::ConvexQuad(clip, EdgeMode::Exact), false),
        ("ltc convex-quad path, clip, fast edges", KernelVariant::ConvexQuad(clip, EdgeMode::Fast), false),
        (
            "ltc convex-quad path, sphere table + fast edges",
            KernelVariant::ConvexQuad(HorizonMode::SphereTable, EdgeMode::Fast),
            false,
        ),
        (
            "ltc general path (`ltc_shade_light`), clip, polynomial",
            KernelVariant::General(clip, EdgeMode::Polynomial),
            false,
        ),
        ("ltc convex-quad path, triangle, polynomial", KernelVariant::ConvexQuad(clip, EdgeMode::Polynomial), true),
    ];
    let quad = scene::quad_light();
    let tri = scene::triangle_light();
    let make = |lt: &ltc_core::PolygonLight, vs: &[KernelVariant]| {
        KernelBench::new(&gpu.device, &gpu.queue, &tables, &cases, lt, vs)
    };
    let quad_variants: Vec<KernelVariant> = rows.iter().filter(|r| !r.2).map(|r| r.1).collect();
    let tri_variants: Vec<KernelVariant> = rows.iter().filter(|r| r.2).map(|r| r.1).collect();
    let (qb, tb) = match (make(&quad, &quad_variants), make(&tri, &tri_variants)) {
        (Ok(q), Ok(t)) => (q, t),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    let time = |b: &KernelBench, i: usize| b.time(&gpu.device, &gpu.queue, &tables, i).unwrap_or(f64::NAN);
    // Warm-up: every pipeline's first dispatch compiles it on llvmpipe.
    for i in 0..quad_variants.len() {
        time(&qb, i);
    }
    for i in 0..tri_variants.len() {
        time(&tb, i);
    }
    let mut ns = vec![Vec::new(); rows.len()];
    for _ in 0..rounds {
        let (mut qi, mut ti) = (0, 0);
        for (k, row) in rows.iter().enumerate() {
            let t = if row.2 {
                ti += 1;
                time(&tb, ti - 1)
            } else {
                qi += 1;
                time(&qb, qi - 1)
            };
            ns[k].push(t);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!("adapter: {}, {n_cases} cases, {rounds} interleaved rounds (GPU timestamps)\n", gpu.describe());
    println!("| kernel | ns / evaluation | × point light | × paper |\n|---|---:|---:|---:|");
    for (k, (name, _, _)) in rows.iter().enumerate() {
        let best = ns[k].iter().copied().fold(f64::INFINITY, f64::min);
        let vs_point = median(ns[k].iter().zip(&ns[0]).map(|(a, b)| a / b).collect());
        let vs_paper = median(ns[k].iter().zip(&ns[1]).map(|(a, b)| a / b).collect());
        println!("| {name} | {best:.1} | {vs_point:.2} | {vs_paper:.2} |");
    }
}
