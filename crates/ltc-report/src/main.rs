//! Regenerates the generated part of `docs/BENCHMARKS.md` and its plots:
//! `cargo run --release -p ltc-report -- --out docs/`.

use clap::Parser;
use ltc_core::{EdgeMode, HorizonMode, LtcTable, TableBrdf};
use ltc_fit::corpus::Family;
use ltc_fit::report::Evaluated;
use ltc_fit::{FitConfig, bake};
use ltc_report::eval::{Method, errors, interpolate_loglog, ltc_options, matching_samples, prepare, stats};
use ltc_report::plots::{TimedPoint, error_by_family, error_vs_time, heatmap, pareto_front};
use ltc_report::{doc, micro};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Measure speed against error and write the report.
#[derive(Debug, Parser)]
#[command(name = "ltc-report")]
struct Args {
    /// Directory holding BENCHMARKS.md (its generated part is rewritten; plots go to `benchmarks/`).
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// Corpus cases per family.
    #[arg(long, default_value_t = 100)]
    cases: usize,
    /// Monte Carlo samples per strategy of the ground truth.
    #[arg(long, default_value_t = 1 << 18)]
    samples: usize,
    /// Minimum length of one timing pass (s).
    #[arg(long, default_value_t = DEFAULT_PASS_S)]
    pass_s: f64,
    /// Timing passes (the fastest is kept).
    #[arg(long, default_value_t = 5)]
    passes: usize,
    /// Also measure GPU frame times through ltc-render (light count × resolution).
    #[arg(long)]
    gpu: bool,
}

/// `--pass-s`'s default (the generated command line names the option only when it differs).
const DEFAULT_PASS_S: f64 = 0.25;

const MC_SAMPLES: [usize; 7] = [1, 4, 16, 64, 256, 1024, 4096];

struct Row {
    name: String,
    label: String,
    group: usize,
    ns: f64,
    lobe: (f64, f64, f64),
    rel: (f64, f64, f64),
    per_case: Vec<(f64, f64)>,
}

fn sh(cmd: &str, args: &[&str]) -> String {
    std::process::Command::new(cmd)
        .args(args)
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|| "unknown".into())
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map_or_else(|_| "unknown".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn pct(x: f64) -> String {
    format!("{:.3}%", 100.0 * x)
}

fn ns(x: f64) -> String {
    if x < 100.0 {
        format!("{x:.1}")
    } else if x < 1e5 {
        format!("{x:.0}")
    } else {
        format!("{:.3e}", x)
    }
}

fn family_short(f: Family) -> &'static str {
    match f {
        Family::Ordinary => "ORDINARY",
        Family::Straddling => "STRADDLE",
        Family::Grazing => "GRAZING",
        Family::NearMirror => "MIRROR",
        Family::Huge => "HUGE",
        Family::Tiny => "TINY",
        Family::NearPlane => "NEAR PLANE",
        Family::NGon => "N-GONS",
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let t0 = Instant::now();
    let load_start = load();
    let commit = sh("git", &["rev-parse", "--short", "HEAD"]);
    let dirty = !sh("git", &["status", "--porcelain", "--untracked-files=no"]).is_empty();
    let date = sh("date", &["-u", "+%Y-%m-%d %H:%M UTC"]);
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let machine = format!("{} ({cores} logical cores)", cpu_model());

    // 1. CPU micro-benchmarks first, while nothing else of ours runs.
    eprintln!("micro-benchmarks…");
    let micro_rows = micro::run(args.pass_s, args.passes);
    let load_micro = load();

    // 2. Tables.
    eprintln!("baking 16², 32², 128²…");
    let default = ltc_core::defaults::ggx();
    let mut tables: Vec<(usize, LtcTable, f64)> = Vec::new();
    for size in [16, 32, 128] {
        let t = Instant::now();
        let b = bake(TableBrdf::Ggx, &FitConfig { size, ..FitConfig::default() }, &|_| {});
        tables.push((size, b.table, t.elapsed().as_secs_f64()));
    }
    let f16 = ltc_report::eval::round_f16(default);

    // 3. Ground truth.
    eprintln!("ground truth: {} cases × 8 families, {} samples…", args.cases, args.samples);
    let t_gt = Instant::now();
    let ev = Evaluated::new(args.cases, args.samples, 1);
    let gt_s = t_gt.elapsed().as_secs_f64();
    let cases = prepare(&ev);

    // 4. Methods.
    let mut methods: Vec<(String, String, usize, Method<'_>)> = vec![
        (
            "LTC 64², clip, polynomial edges (default)".into(),
            "LTC".into(),
            0,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::Clip, EdgeMode::Polynomial) },
        ),
        (
            "LTC 64², clip, libm atan2 edges".into(),
            "ATAN2 EDGES".into(),
            0,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::Clip, EdgeMode::Exact) },
        ),
        (
            "LTC 64², clip, fast edge fit".into(),
            "FAST EDGES".into(),
            0,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::Clip, EdgeMode::Fast) },
        ),
        (
            "LTC 64², sphere approximation (analytic)".into(),
            "SPHERE".into(),
            3,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::Sphere, EdgeMode::Polynomial) },
        ),
        (
            "LTC 64², sphere approximation (table)".into(),
            "SPHERE TABLE".into(),
            3,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::SphereTable, EdgeMode::Polynomial) },
        ),
        (
            "LTC 64², sphere table + fast edges".into(),
            "SPHERE+FAST".into(),
            3,
            Method::Ltc { table: default, options: ltc_options(HorizonMode::SphereTable, EdgeMode::Fast) },
        ),
        (
            "LTC 64² rounded to f16, clip, polynomial".into(),
            "F16".into(),
            4,
            Method::Ltc { table: &f16, options: ltc_options(HorizonMode::Clip, EdgeMode::Polynomial) },
        ),
    ];
    for (size, t, _) in &tables {
        methods.push((
            format!("LTC {size}², clip, polynomial edges"),
            format!("{size}X{size}"),
            5,
            Method::Ltc { table: t, options: ltc_options(HorizonMode::Clip, EdgeMode::Polynomial) },
        ));
    }
    methods.push(("Karis 2013 representative point".into(), "KARIS".into(), 1, Method::Karis));
    for n in MC_SAMPLES {
        methods.push((format!("Monte Carlo, MIS, {n} samples/strategy"), format!("MC {n}"), 2, Method::MonteCarlo(n)));
    }
    eprintln!("errors and timings of {} methods…", methods.len());
    let mut rows = Vec::new();
    for (name, label, group, m) in &methods {
        let per_case = errors(m, &cases);
        let lobe: Vec<f64> = per_case.iter().map(|e| e.0).collect();
        let rel: Vec<f64> = per_case.iter().map(|e| e.1).collect();
        let passes = if matches!(m, Method::MonteCarlo(n) if *n >= 1024) { 1 } else { args.passes };
        let pass_s = if matches!(m, Method::MonteCarlo(_)) { args.pass_s.min(0.1) } else { args.pass_s };
        let ns = ltc_report::eval::time_ns(m, &cases, pass_s, passes);
        eprintln!("  {name}: {ns:.1} ns, lobe p90 {}", pct(stats(&lobe).1));
        rows.push(Row {
            name: name.clone(),
            label: label.clone(),
            group: *group,
            ns,
            lobe: stats(&lobe),
            rel: stats(&rel),
            per_case,
        });
    }
    let load_end = load();

    // 5. Plots.
    let plot_dir = args.out.join("benchmarks");
    std::fs::create_dir_all(&plot_dir)?;
    let timed = |metric: fn(&Row) -> f64| -> Vec<TimedPoint> {
        rows.iter().map(|r| TimedPoint { label: r.label.clone(), ns: r.ns, error: metric(r), group: r.group }).collect()
    };
    let p90 = timed(|r| r.lobe.1);
    error_vs_time(
        &plot_dir.join("error_vs_time_p90.png"),
        "LOBE ERROR P90 AGAINST TIME",
        "LOBE ERROR P90 (LOG)",
        &p90,
        2,
    )?;
    let med = timed(|r| r.lobe.0);
    error_vs_time(
        &plot_dir.join("error_vs_time_median.png"),
        "LOBE ERROR MEDIAN AGAINST TIME",
        "LOBE ERROR MEDIAN (LOG)",
        &med,
        2,
    )?;
    let fam_names: Vec<&str> = Family::ALL.iter().map(|f| family_short(*f)).collect();
    let by_family = |r: &Row| -> Vec<f64> {
        Family::ALL
            .iter()
            .map(|f| {
                let v: Vec<f64> =
                    r.per_case.iter().zip(&cases).filter(|(_, c)| c.family == *f).map(|(e, _)| e.0).collect();
                stats(&v).1
            })
            .collect()
    };
    let fam_series: Vec<(String, Vec<f64>)> =
        ["LTC", "FAST EDGES", "SPHERE TABLE", "16X16", "KARIS", "MC 64", "MC 1024"]
            .iter()
            .filter_map(|l| rows.iter().find(|r| r.label == *l).map(|r| (r.label.clone(), by_family(r))))
            .collect();
    error_by_family(&plot_dir.join("error_by_family.png"), "LOBE ERROR P90 BY FAMILY", &fam_names, &fam_series)?;
    let grid = |r: &Row| -> Vec<Vec<Option<f64>>> {
        let (nv, nr) = (9, 8);
        let mut sum = vec![vec![(0.0, 0usize); nr]; nv];
        for (e, c) in r.per_case.iter().zip(&cases) {
            let deg = f64::from(c.cos_theta).clamp(0.0, 1.0).acos().to_degrees();
            let i = ((deg / 90.0 * nv as f64) as usize).min(nv - 1);
            let j = ((f64::from(c.roughness) * nr as f64) as usize).min(nr - 1);
            sum[i][j].0 += e.0;
            sum[i][j].1 += 1;
        }
        sum.into_iter().map(|row| row.into_iter().map(|(s, n)| (n > 0).then(|| s / n as f64)).collect()).collect()
    };
    heatmap(&plot_dir.join("heatmap_ltc.png"), "LTC 64 EXACT: MEAN LOBE ERROR", &grid(&rows[0]), 1e-5, 1e-1)?;
    if let Some(k) = rows.iter().find(|r| r.label == "KARIS") {
        heatmap(&plot_dir.join("heatmap_karis.png"), "KARIS: MEAN LOBE ERROR", &grid(k), 1e-5, 1e-1)?;
    }

    // 6. Markdown.
    let mut md = String::new();
    let cmd = format!(
        "cargo run --release -p ltc-report -- --out {} --cases {} --samples {} --passes {}{}{}",
        args.out.display(),
        args.cases,
        args.samples,
        args.passes,
        if args.pass_s != DEFAULT_PASS_S { format!(" --pass-s {}", args.pass_s) } else { String::new() },
        if args.gpu { " --gpu" } else { "" }
    );
    writeln!(md, "## CPU shading benches\n")?;
    writeln!(
        md,
        "Generated by `{cmd}` at commit `{commit}`{} on {date}, on {machine}. 1-minute load average \
         (`/proc/loadavg`): {load_start} at the start, {load_micro} after these micro-benchmarks, {load_end} \
         after the corpus timings. Timings are single-threaded, in {} interleaved rounds: each round runs one pass \
         (≥ {} s) of every row, so drift of the machine's speed slows all rows alike; *ns* is a row's fastest round \
         and *× paper* the median over rounds of its time divided by `paper/quad`'s in the same round (the paper's \
         algorithm, `ltc_core::testing::paper`, written from the paper: one table lookup, one clip in the \
         cosine's space, the fitted edge integral). The same scenes run under criterion with \
         `cargo bench -p ltc-core --bench shade`, which prints the same ratios at its end.\n",
        if dirty { " (with uncommitted changes)" } else { "" },
        args.passes,
        args.pass_s
    )?;
    writeln!(
        md,
        "Scene (`ltc_report::micro`, twin of the bench): 64 seeded points on a 4 m × 4 m floor, normals within 60° \
         of up, random views; a 1 m × 1 m light 1.5 m up tilted 30° (some points see it straddle their horizon); \
         materials dielectric or metal, roughness 0.05–0.95; the default 64² GGX table; Lambert diffuse. The \
         *floor* scene has every normal up, so the light is above every horizon.\n"
    )?;
    writeln!(md, "| bench | what | ns per evaluation | × paper |\n|---|---|---:|---:|")?;
    for r in &micro_rows {
        writeln!(md, "| `{}` | {} | {} | {:.2} |", r.name, r.what, ns(r.ns), r.ratio)?;
    }
    let get = |n: &str| micro_rows.iter().find(|r| r.name == n).map_or(f64::NAN, |r| r.ns);
    let get_ratio = |n: &str| micro_rows.iter().find(|r| r.name == n).map_or(f64::NAN, |r| r.ratio);
    let (b_mixed, b_floor, b_fast, s_mixed, s_floor) = (
        get("batch/quad_poly"),
        get("batch/floor_poly"),
        get("batch/quad_fast_edges"),
        get("shade/quad_clip_poly"),
        get("shade/floor_clip_poly"),
    );
    let (r_poly, r_fast) = (get_ratio("shade/quad_clip_poly"), get_ratio("shade/quad_clip_fast_edges"));
    let met = |r: f64, goal: f64| if r <= goal { "met" } else { "not met" };
    writeln!(
        md,
        "\n**Scalar path** (`shade`, one point × one light, the baseline target's SSE2 build): the default \
         (polynomial edges) costs {r_poly:.2}× the paper's algorithm, **goal ≤ 1.0×: {}**; with the fast edge fit \
         {r_fast:.2}×, **goal ≤ 0.7×: {}**. Both lobes' edges are integrated together in lanes \
         (`ltc_core::edge::form_factor_z_pair`: a quad's 4 + 4 edges in one pass of 8, each vertex normalized \
         once, bit for bit the scalar edges), so the edge integral is no longer what a call waits on and the fit \
         saves little over the polynomial: the rest is the frame, the light's vertices in it with the facing \
         test, the table lookup (which the paper's algorithm shares) and the clips' tests.",
        met(r_poly, 1.0),
        met(r_fast, 0.7),
    )?;
    writeln!(
        md,
        "\n**Batched path** (`ltc_core::batch::shade_batch`: 8 points × one convex quad, f32 lanes in structure \
         of arrays, {} kernel; agrees with `shade` to 1e-6 × radiance, see its tests): {} ns per point-light \
         evaluation on the bench scene ({:.1}× the scalar `shade`), {} ns on the floor scene ({:.1}×), {} ns with the \
         fast edge fit (quad bench scene). **Goal ≤ 0.25× the paper's scalar cost: {}** ({:.2}× measured).\n",
        if ltc_core::batch::uses_avx2() { "AVX2 + FMA" } else { "baseline-SSE2" },
        ns(b_mixed),
        s_mixed / b_mixed,
        ns(b_floor),
        s_floor / b_floor,
        ns(b_fast),
        if get_ratio("batch/quad_poly") <= 0.25 { "met" } else { "not met" },
        get_ratio("batch/quad_poly"),
    )?;
    md += BATCH_ANALYSIS;

    writeln!(md, "\n## Speed against error\n")?;
    writeln!(
        md,
        "Every method estimates ∫_P f_r cos θ dω (GGX, height-correlated Smith, F = 1) for the {} cases of the \
         `ltc-fit` accuracy corpus ({} per family, seed 1; `ltc_fit::report::Evaluated`), against its Monte Carlo \
         ground truth ({} MIS samples per strategy; {:.0} s on all cores). Errors as in `docs/ACCURACY.md`: \
         **lobe** = |est − gt| / directional albedo, **relative** = |est − gt| / max(gt, 1e-4). Time: single thread, \
         ns per evaluation over the whole corpus, table lookup included (the LTC rows are the specular part of \
         `shade`: lookup, clip, transform, clip, integrate). Monte Carlo uses ltc-core's f64 reference estimator \
         (`ground_truth::polygon_integral`, seeds disjoint from the ground truth's): it includes building the \
         polygon sampler (ear-clipping triangulation) per evaluation, so its cost per sample is that of a careful \
         offline estimator, not of a GPU path tracer. Tables of 16², 32², 128² are baked by `ltc_fit::bake` in this \
         run ({}); 64² is the embedded default.\n",
        cases.len(),
        args.cases,
        args.samples,
        gt_s,
        tables.iter().map(|(s, _, t)| format!("{s}²: {t:.1} s")).collect::<Vec<_>>().join(", ")
    )?;
    writeln!(
        md,
        "| method | ns / eval | lobe median | lobe p90 | lobe max | rel. median | rel. p90 | Pareto |\n|---|---:|---:|---:|---:|---:|---:|:-:|"
    )?;
    let front90: Vec<usize> = pareto_front(&p90);
    for (i, r) in rows.iter().enumerate() {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            ns(r.ns),
            pct(r.lobe.0),
            pct(r.lobe.1),
            pct(r.lobe.2),
            pct(r.rel.0),
            pct(r.rel.1),
            if front90.contains(&i) { "●" } else { "" }
        )?;
    }
    // Matching Monte Carlo.
    let mc: Vec<&Row> = rows.iter().filter(|r| r.group == 2).collect();
    let mc_time: Vec<(f64, f64)> = mc.iter().zip(MC_SAMPLES).map(|(r, n)| (n as f64, r.ns)).collect();
    let ltc = &rows[0];
    writeln!(md, "\n**How many Monte Carlo samples match LTC's error** (default LTC, first row):\n")?;
    for (what, f) in [("lobe median", 0usize), ("lobe p90", 1)] {
        let pts: Vec<(usize, f64)> =
            mc.iter().zip(MC_SAMPLES).map(|(r, n)| (n, if f == 0 { r.lobe.0 } else { r.lobe.1 })).collect();
        let target = if f == 0 { ltc.lobe.0 } else { ltc.lobe.1 };
        let (n, extrapolated) = matching_samples(&pts, target);
        let t_mc = interpolate_loglog(&mc_time, n.max(1.0));
        writeln!(
            md,
            "* {what}: LTC {} ⇒ Monte Carlo needs ≈ {:.0} samples per strategy{} ({} ns per evaluation): LTC is \
             **{:.0}× faster** at equal error (goal ≥ 100×: {}).",
            pct(target),
            n,
            if extrapolated { " (extrapolated with error ∝ N^-1/2)" } else { "" },
            ns(t_mc),
            t_mc / ltc.ns,
            if t_mc / ltc.ns >= 100.0 { "met" } else { "not met" }
        )?;
    }
    writeln!(md, "{}", PLOTS_TEXT)?;
    // Family table.
    writeln!(md, "\n### Lobe error p90 by family\n")?;
    write!(md, "| method |")?;
    for f in Family::ALL {
        write!(md, " {} |", f.name())?;
    }
    write!(md, "\n|---|")?;
    for _ in Family::ALL {
        write!(md, "---:|")?;
    }
    writeln!(md)?;
    for r in &rows {
        write!(md, "| {} |", r.name)?;
        for v in by_family(r) {
            write!(md, " {} |", pct(v))?;
        }
        writeln!(md)?;
    }
    writeln!(md, "{}", HEATMAP_TEXT)?;
    writeln!(md, "\n## GPU frame time\n")?;
    if args.gpu {
        writeln!(md, "{}", gpu_section()?)?;
    } else {
        writeln!(md, "{GPU_TEXT}")?;
    }
    writeln!(md, "\nTotal run time of the report: {:.0} s.", t0.elapsed().as_secs_f64())?;

    let path = args.out.join("BENCHMARKS.md");
    let existing = std::fs::read_to_string(&path).unwrap_or_default();
    std::fs::write(&path, doc::splice(&existing, &md))?;
    println!("wrote {} and {}", path.display(), plot_dir.display());
    Ok(())
}

/// GPU frame time against light count and resolution through ltc-render's timestamp queries
/// (`ltc_render::bench`, the scene of `cargo bench -p ltc-render --bench lights`).
fn gpu_section() -> Result<String, Box<dyn std::error::Error>> {
    use ltc_core::{EdgeMode, HorizonMode};
    use ltc_render::bench::{light_grid_scene, shading_ms};
    use ltc_render::{GpuContext, LightLists, RenderSettings, Renderer};
    let gpu = match GpuContext::new_headless() {
        Ok(g) => g,
        Err(e) => return Ok(format!("`--gpu` was given but no GPU adapter is available ({e}).\n\n{GPU_TEXT}")),
    };
    // The kernel bench first, on a device the renderer has not touched yet: run after the frame
    // timings, its passes read back as taking ~0 ns (not understood; see the closing note).
    let kernel = kernel_section(&gpu)?;
    let renderer = Renderer::new(&gpu.device, &gpu.queue)?;
    if !renderer.has_gpu_timing() {
        return Ok(format!("The adapter ({}) has no timestamp queries.\n\n{GPU_TEXT}", gpu.describe()));
    }
    let mut s = format!(
        "Shading-pass GPU time (median of 3 frames after a warm-up, timestamp queries) on **{}**, \
         the floor scene of `ltc_render::bench` (every light reaches every pixel). Columns: LTC quads with the \
         default path (clip + polynomial edges), with the cheap path (sphere table + fast edges), point lights (the floor).\n\n\
         | resolution | lights | LTC default (ms) | LTC cheap (ms) | point (ms) | default / point | cheap / point |\n\
         |---:|---:|---:|---:|---:|---:|---:|\n",
        gpu.describe()
    );
    let base = RenderSettings { show_lights: false, light_lists: LightLists::PerDraw, ..RenderSettings::default() };
    let exact = RenderSettings { horizon: HorizonMode::Clip, edge: EdgeMode::Polynomial, ..base };
    let cheap = RenderSettings { horizon: HorizonMode::SphereTable, edge: EdgeMode::Fast, ..base };
    for size in [256u32, 512] {
        for n in [1usize, 4, 16, 64] {
            let quads = light_grid_scene(n, false);
            let points = light_grid_scene(n, true);
            let e = shading_ms(&renderer, &quads, size, 1, 3, &exact)?.unwrap_or(f64::NAN);
            let c = shading_ms(&renderer, &quads, size, 1, 3, &cheap)?.unwrap_or(f64::NAN);
            let p = shading_ms(&renderer, &points, size, 1, 3, &base)?.unwrap_or(f64::NAN);
            s += &format!("| {size}² | {n} | {e:.1} | {c:.1} | {p:.1} | {:.1} | {:.1} |\n", e / p, c / p);
        }
    }
    s += &kernel;
    s += "\nOn a machine with a real GPU, the same command (`cargo run --release -p ltc-report -- --out docs/ --gpu`) \
          measures it there; `WGPU_BACKEND=vulkan` (or `gl`) picks the backend.\n";
    Ok(s)
}

/// The WGSL shading kernels against the paper's quad shader and a point light
/// (`ltc_render::kernel_bench::standard_table`, the table of `cargo bench -p ltc-render --bench kernel`).
fn kernel_section(gpu: &ltc_render::GpuContext) -> Result<String, Box<dyn std::error::Error>> {
    use ltc_core::testing::scene;
    use ltc_render::kernel_bench::{TableRun, cases_from, standard_table};
    let threads = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "unset (all cores)".into());
    let (n, rounds) = (1usize << 18, 5);
    let mut lighting = ltc_render::LtcLighting::new(&gpu.device, &gpu.queue, ltc_core::defaults::ggx(), None)?;
    let cases = cases_from(&scene::points(1), &scene::materials(1), n);
    let rows = standard_table(
        &gpu.device,
        &gpu.queue,
        &mut lighting,
        &cases,
        &scene::quad_light(),
        &scene::triangle_light(),
        TableRun { rounds, lights_per_case: 1 },
    )?;
    let mut s = format!(
        "\n### WGSL shading kernels\n\nOne compute pass per kernel over {n} stored cases (the CPU bench scene's \
         points, normals, views and materials, jittered), each lit by one light (the bench scene's quad; the \
         triangle row its first three vertices, the shape rows the disk, sphere, tube and line of \
         `ltc_render::kernel_bench::shape_lights` beside it, each compiled with only its own kind's code unless \
         the row says otherwise), table lookup included; GPU time from timestamp queries; {rounds} \
         interleaved rounds after a warm-up pass; ns = the fastest round, ratios = the median of the per-round \
         ratios. `LP_NUM_THREADS` = {threads}. The same table: \
         `LP_NUM_THREADS=1 cargo bench -p ltc-render --bench kernel`.\n\n\
         | kernel | ns / evaluation | × point light | × paper | × ltc quad |\n|---|---:|---:|---:|---:|\n"
    );
    for r in rows {
        s += &format!("| {} | {:.1} | {:.2} | {:.2} | {:.2} |\n", r.name, r.ns, r.vs_point, r.vs_paper, r.vs_quad);
    }
    Ok(s)
}

const BATCH_ANALYSIS: &str = "\
What one batch of 8 does (`crates/ltc-core/src/batch.rs`): the shading frame; the light's 4 vertices in the local \
frame, the nearest one and the facing test; one table lookup; then the clip-free branch (4 + 4 edge integrals on \
vertices normalized once) where no lit lane needs a clip (the floor scene), else the general one (two branch-free \
clips, 4 → 5 and 5 → 6 segments, and 5 + 6 edge integrals with both endpoints normalized); Fresnel and output. \
What made it fast, each step measured as the median ratio of the interleaved rounds that `cargo bench -p ltc-core \
--bench shade` prints at its end (2-core AMD EPYC, Zen 3, 2026-12-17), starting from 0.37×: reciprocal square \
roots from `rsqrtps` with one Newton step (≤ 4e-7 relative) instead of a square root and a divide per \
normalization, and `vgatherdps` for the lookup: 0.33×; an AVX2 + FMA build with fused dot and cross products, \
polynomial and `M⁻¹`: 0.28×; a uniform branch that skips `1/sin θ` when no lane's edge is obtuse: 0.23–0.25×; the \
lookup as 4 runs of 8 floats per lane (the two texels of a row are contiguous), blended per lane and transposed, \
instead of 24 gathers that took a quarter of the kernel under `perf`: 0.18×. The AVX2 kernel is now ≈ 2500 \
instructions (both branches; `perf annotate`; was ≈ 3800), 41 of them square roots, estimates or divides (was \
85), ≈ 620 loads and stores of the stack (was ≈ 960): the segment arrays do not fit 16 ymm registers. An AVX-512 \
build (16 lanes, 32 registers) is the next step if a CPU that has it needs more.\n";

const PLOTS_TEXT: &str = "
### Plots

Plots have no system font: ltc-report draws its own 5×7 bitmap capitals (`ltc_report::canvas`), so they render \
identically on any machine. Colours: blue = LTC 64² (exact and fast edges), orange = Karis, green = Monte Carlo \
(joined in order of sample count), pink = sphere approximation, yellow-orange = f16 table, sky blue = other table \
sizes. The broad grey line joins the Pareto front (no other method is both faster and more accurate).

![Lobe error p90 against time, log–log](benchmarks/error_vs_time_p90.png)

*Lobe error p90 (y, log) against ns per evaluation (x, log), every method of the table.*

![Lobe error median against time, log–log](benchmarks/error_vs_time_median.png)

*The same with the median lobe error.*

![Lobe error p90 by family](benchmarks/error_by_family.png)

*Lobe error p90 (y, log) of selected methods in each corpus family (x).*";

const HEATMAP_TEXT: &str = "
### Error over view angle × roughness

Mean lobe error of the corpus cases in each cell of 10° of view angle (x) × 0.125 of roughness (y), log colour \
scale from 0.001% (dark) to 10% (yellow); grey cells hold no case (the corpus samples view angles up to 70° \
except in the grazing family, 80°–89.9°).

![Heat map, LTC](benchmarks/heatmap_ltc.png)

![Heat map, Karis](benchmarks/heatmap_karis.png)";

const GPU_TEXT: &str = "\
GPU frame time against light count and resolution: `cargo run --release -p ltc-report -- --out docs/ --gpu` \
adds a table measured with the renderer's timestamp queries (`ltc_render::bench`); the *Renderer* section of \
this file has the light-count sweep of `cargo bench -p ltc-render --bench lights`. On a machine with a real \
GPU, run the same commands there.";
