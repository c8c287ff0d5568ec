//! The WGSL shading-kernel benchmark: ns per evaluation (one point, one light, table lookup
//! included) of each shading path, from timestamp queries, against the paper's quad shader and a
//! point light in the same run:
//!
//! ```text
//! LP_NUM_THREADS=1 cargo bench -p ltc-render --bench kernel -- [--cases 262144] [--rounds 5] [--lights 1]
//! ```
//!
//! Cases: the points, normals, views and materials of the CPU bench scene
//! (`ltc_core::testing::scene`, 64 points) repeated with seeded jitter; the light is its tilted
//! quad (its first three vertices for the triangle row). Each round runs one pass of every
//! variant after a warm-up pass (llvmpipe compiles a pipeline at its first dispatch); a variant's
//! time is its fastest round, its ratios the medians of its per-round ratios
//! (`ltc_render::kernel_bench::standard_table`, also run by `ltc-report --gpu`). Prints a
//! Markdown table. `--lights N` lights every case by N copies of the light: the per-case work
//! (reading the case, ltc's table lookup, writing the sum) is then shared by N evaluations, as a
//! frame shares it among a pixel's lights.

use ltc_core::testing::scene;
use ltc_render::GpuContext;
use ltc_render::LtcLighting;
use ltc_render::kernel_bench::{TableRun, cases_from, standard_table};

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
    let lights = arg("--lights", 1).max(1);
    let gpu = match GpuContext::new_headless() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    let mut lighting = match LtcLighting::new(&gpu.device, &gpu.queue, ltc_core::defaults::ggx(), None) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    let cases = cases_from(&scene::points(1), &scene::materials(1), n_cases);
    let rows = match standard_table(
        &gpu.device,
        &gpu.queue,
        &mut lighting,
        &cases,
        &scene::quad_light(),
        &scene::triangle_light(),
        TableRun { rounds, lights_per_case: lights },
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    println!(
        "adapter: {}, {n_cases} cases × {lights} light(s), {rounds} interleaved rounds (GPU timestamps)\n",
        gpu.describe()
    );
    println!("| kernel | ns / evaluation | × point light | × paper | × ltc quad |\n|---|---:|---:|---:|---:|");
    for r in rows {
        println!("| {} | {:.1} | {:.2} | {:.2} | {:.2} |", r.name, r.ns, r.vs_point, r.vs_paper, r.vs_quad);
    }
}
