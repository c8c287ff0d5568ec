//! Image-level accuracy of the ratio estimator (issue 15, item 4, CPU part) on a glTF scene (the
//! shipped default scene when none is given):
//!
//! ```text
//! cargo run --release -p ltc-examples --example shadow_accuracy -- [scene.gltf]
//!     [--width 240 --height 135] [--gt-samples 8192] [--spp 1,4,16] [--seed 0]
//!     [--denoise 0,1,2,3] [--accumulate 1,4] [--exr-dir DIR] [--breakdown]
//! ```
//!
//! On the CPU (`ltc_render::cpu`) except the last item, all seeded:
//! * the **ground truth**: [`cpu::render_monte_carlo`] (MIS Monte Carlo of the true BRDF with
//!   shadow rays through the scene's BVH) at `--gt-samples` samples per light per pixel, with its
//!   own standard error, and the same without shadow rays (the unshadowed ground truth);
//! * the **unshadowed LTC** image ([`cpu::render`]);
//! * the **ratio estimator** ([`cpu::render_shadowed`]) at each `--spp`;
//! * **plain Monte Carlo** ([`cpu::render_monte_carlo`]) at each `--spp`: the same number of
//!   shadow rays per light per pixel (at most; both skip samples that miss the light);
//! * the **ratio estimator on the GPU** (`RenderSettings::shadows`), undenoised (0) and with
//!   each `--denoise` count of à-trous iterations (the same samples as the CPU's, then its sums
//!   filtered), when there is an adapter; and each of these after each `--accumulate` count of
//!   still frames averaged (temporal accumulation: `Shadows::accumulate`, 1 the single frame).
//!
//! The metric is the mean relative error of the luminance, `|Y − Y_gt| / Y_gt`, over three sets
//! of pixels (defined where the table is printed, [`Masks`]). Only the GPU rows are denoised.
//! Shape lights take the same estimators with their own samplers (the ratio estimator and both
//! Monte Carlo images); point lights are analytic behind their one exact shadow ray in every
//! shadowed image; the default scene has neither.
//!
//! `--breakdown` adds where the LTC's own error on the shadowed pixels (the floor no shadow
//! estimator goes below) comes from: each light and lobe alone against its own unshadowed Monte
//! Carlo ([`floor_breakdown`]).

use clap::Parser;
use ltc_render::cpu::{self, CpuMonteCarlo, CpuShadows, MonteCarloImage};
use ltc_render::{HdrImage, RenderSettings, Scene};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(
    about = "Shadowed-image error of the ratio estimator and of plain Monte Carlo against a Monte Carlo ground truth"
)]
struct Args {
    /// glTF scene; default: the shipped assets/scenes/default.gltf.
    scene: Option<PathBuf>,
    #[arg(long, default_value_t = 240)]
    width: u32,
    #[arg(long, default_value_t = 135)]
    height: u32,
    /// Samples per polygon light per pixel of the ground truth (each of the two).
    #[arg(long, default_value_t = 8192)]
    gt_samples: usize,
    /// Samples (shadow rays) per light per pixel of the ratio estimator and of plain Monte Carlo.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 4, 16])]
    spp: Vec<usize>,
    /// Seed (the ground truths, the ratio estimator and plain Monte Carlo each derive their own).
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// A pixel is shadowed where the shadowed ground truth is below this fraction of the
    /// unshadowed one by more than `--sigmas` of their combined standard error.
    #[arg(long, default_value_t = 0.95)]
    shadow_fraction: f64,
    #[arg(long, default_value_t = 3.0)]
    sigmas: f64,
    /// Pixels darker than this fraction of the mean lit luminance are left out of the relative
    /// errors (umbrae: the relative error of a value near 0 says nothing).
    #[arg(long, default_value_t = 0.02)]
    floor: f64,
    /// Also write every image as linear OpenEXR into this folder.
    #[arg(long)]
    exr_dir: Option<PathBuf>,
    /// À-trous iteration counts of the GPU's ratio estimator, each a row (they need a GPU
    /// adapter; empty: none); 0 is the GPU's undenoised image.
    #[arg(long, value_delimiter = ',', default_values_t = [0, 1, 2, 3])]
    denoise: Vec<u32>,
    /// Still frames the GPU rows average (temporal accumulation), each a row; 1: one frame.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 4])]
    accumulate: Vec<u32>,
    /// Also break the LTC's own error on the shadowed pixels (the floor) down by light and lobe:
    /// each light alone, each lobe alone, against its own unshadowed Monte Carlo at a quarter of
    /// `--gt-samples` (two more images per light).
    #[arg(long)]
    breakdown: bool,
}

fn main() -> ExitCode {
    ltc_examples::exit_code(run())
}

/// Rec. 709 luminance weights.
const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

fn luminance(c: &[f32; 4]) -> f64 {
    (0..3).map(|k| LUMA[k] * f64::from(c[k])).sum()
}

/// A bound on the luminance's standard error from the channels' (`Σ w_k σ_k`, exact when the
/// channels are fully correlated — one sample feeds all three — and an upper bound otherwise).
fn luminance_sigma(s: &[f32; 4]) -> f64 {
    (0..3).map(|k| LUMA[k] * f64::from(s[k])).sum()
}

/// The pixel sets of the metric.
struct Masks {
    /// The pixel shows a surface lit by some polygon light (the unshadowed ground truth has a
    /// non-zero standard error: not the background, not a light polygon seen directly), not an
    /// emissive surface (a light's own mesh, such as the textured screen: its emission is the
    /// material's texture, trilinear on the GPU, the finest level on the CPU — not shading), and
    /// the shadowed ground truth is above the floor.
    lit: Vec<bool>,
    /// Lit, and the shadowed ground truth is below `shadow_fraction` × the unshadowed one by
    /// more than `sigmas` combined standard errors.
    shadowed: Vec<bool>,
    /// A surface whose unshadowed ground truth is above the floor but whose shadowed one is not
    /// (umbrae: counted, left out of the relative errors).
    dark: Vec<bool>,
    /// The floor (absolute luminance).
    floor: f64,
}

impl Masks {
    fn new(gt: &MonteCarloImage, gt_free: &MonteCarloImage, emissive: &[bool], args: &Args) -> Self {
        let n = gt.image.rgba.len();
        let surface: Vec<bool> =
            gt_free.std_error.rgba.iter().zip(emissive).map(|(s, e)| luminance_sigma(s) > 0.0 && !e).collect();
        let lum_free: Vec<f64> = gt_free.image.rgba.iter().map(luminance).collect();
        let lum: Vec<f64> = gt.image.rgba.iter().map(luminance).collect();
        let count = surface.iter().filter(|s| **s).count().max(1);
        let mean = (0..n).filter(|&i| surface[i]).map(|i| lum_free[i]).sum::<f64>() / count as f64;
        let floor = args.floor * mean;
        let lit: Vec<bool> = (0..n).map(|i| surface[i] && lum[i] > floor).collect();
        let shadowed = (0..n)
            .map(|i| {
                let (s, s_free) = (luminance_sigma(&gt.std_error.rgba[i]), luminance_sigma(&gt_free.std_error.rgba[i]));
                let sigma = (s * s + (args.shadow_fraction * s_free).powi(2)).sqrt();
                lit[i] && lum[i] < args.shadow_fraction * lum_free[i] - args.sigmas * sigma
            })
            .collect();
        let dark = (0..n).map(|i| surface[i] && lum_free[i] > floor && lum[i] <= floor).collect();
        Self { lit, shadowed, dark, floor }
    }

    /// The three sets of the table: shadowed, lit but not shadowed, all lit.
    fn sets(&self) -> [Vec<bool>; 3] {
        let unshadowed = self.lit.iter().zip(&self.shadowed).map(|(l, s)| *l && !*s).collect();
        [self.shadowed.clone(), unshadowed, self.lit.clone()]
    }
}

/// Mean and median of `|Y − Y_ref| / Y_ref` over `mask`.
fn relative_error(image: &HdrImage, reference: &HdrImage, mask: &[bool]) -> (f64, f64) {
    let mut e: Vec<f64> = image
        .rgba
        .iter()
        .zip(&reference.rgba)
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|((a, r), _)| (luminance(a) - luminance(r)).abs() / luminance(r))
        .collect();
    if e.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    e.sort_by(f64::total_cmp);
    (e.iter().sum::<f64>() / e.len() as f64, e[e.len() / 2])
}

/// Mean relative standard error `σ_Y / Y` of a Monte Carlo image over `mask`.
fn relative_sigma(mc: &MonteCarloImage, mask: &[bool]) -> f64 {
    let (sum, n) = mc
        .image
        .rgba
        .iter()
        .zip(&mc.std_error.rgba)
        .zip(mask)
        .filter(|(_, m)| **m)
        .fold((0.0, 0), |(s, n), ((c, e), _)| (s + luminance_sigma(e) / luminance(c), n + 1));
    sum / f64::from(n.max(1))
}

fn pct(x: f64) -> String {
    format!("{:.2}%", 100.0 * x)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let args = Args::parse();
    ltc_examples::check_size(args.width, args.height)?;
    if args.spp.is_empty() || args.spp.contains(&0) || args.gt_samples == 0 {
        return Err("--spp and --gt-samples must be positive".into());
    }
    if let Some(dir) = &args.exr_dir {
        std::fs::create_dir_all(dir)?;
    }
    let path = args.scene.clone().unwrap_or_else(ltc_examples::default_scene_path);
    let scene = Scene::load_gltf(&path)?;
    let shapes = scene.lights.iter().filter(|l| l.shape.is_some()).count();
    let textured = scene.lights.iter().filter(|l| l.texture.is_some()).count();
    println!(
        "{}: {} polygon lights ({textured} textured), {shapes} shape lights, {} point lights; {}×{}, {} hardware threads",
        path.display(),
        scene.lights.len() - shapes,
        scene.point_lights.len(),
        args.width,
        args.height,
        std::thread::available_parallelism().map_or(1, usize::from)
    );
    if !scene.point_lights.is_empty() {
        println!("note: point lights are analytic with exact hard shadows in every image below");
    }
    let settings = RenderSettings::default();
    let (w, h) = (args.width, args.height);
    let write = |name: &str, image: &HdrImage| -> Result<(), Box<dyn std::error::Error>> {
        if let Some(dir) = &args.exr_dir {
            ltc_render::write_exr(&dir.join(format!("{name}.exr")), image)?;
        }
        Ok(())
    };
    let timed = |what: &str, f: &mut dyn FnMut() -> Result<(), ltc_render::RenderError>| {
        let t = Instant::now();
        let r = f();
        let s = t.elapsed().as_secs_f64();
        println!("{what}: {s:.1} s");
        r.map(|()| s)
    };

    let gt_settings = CpuMonteCarlo { samples: args.gt_samples, seed: args.seed, visibility: true };
    let mut gt = None;
    timed(&format!("ground truth, shadowed ({} samples/light/pixel)", args.gt_samples), &mut || {
        gt = Some(cpu::render_monte_carlo(&scene, w, h, &settings, &gt_settings)?);
        Ok(())
    })?;
    let mut gt_free = None;
    // Another seed: the two ground truths' noise is independent.
    let free_settings = CpuMonteCarlo { seed: args.seed.wrapping_add(1), visibility: false, ..gt_settings };
    timed("ground truth, unshadowed", &mut || {
        gt_free = Some(cpu::render_monte_carlo(&scene, w, h, &settings, &free_settings)?);
        Ok(())
    })?;
    let (gt, gt_free) = (gt.expect("rendered"), gt_free.expect("rendered"));
    write("ground_truth", &gt.image)?;
    write("ground_truth_unshadowed", &gt_free.image)?;
    let mut ltc = None;
    let ltc_s = timed("LTC, unshadowed", &mut || {
        ltc = Some(cpu::render(&scene, w, h, &settings)?);
        Ok(())
    })?;
    let ltc = ltc.expect("rendered");
    write("ltc", &ltc)?;
    let mut ratio = Vec::new();
    let mut plain = Vec::new();
    for &n in &args.spp {
        let mut im = None;
        let s = timed(&format!("ratio estimator, {n} spp"), &mut || {
            im = Some(cpu::render_shadowed(
                &scene,
                w,
                h,
                &settings,
                &CpuShadows { samples: n, seed: args.seed, frames: 1, denoise: 0 },
            )?);
            Ok(())
        })?;
        let im = im.expect("rendered");
        write(&format!("ratio_{n}spp"), &im)?;
        ratio.push((n, im, s));
        let mut im = None;
        let mc = CpuMonteCarlo { samples: n, seed: args.seed.wrapping_add(2), visibility: true };
        let s = timed(&format!("plain Monte Carlo, {n} spp"), &mut || {
            im = Some(cpu::render_monte_carlo(&scene, w, h, &settings, &mc)?);
            Ok(())
        })?;
        let im = im.expect("rendered").image;
        write(&format!("monte_carlo_{n}spp"), &im)?;
        plain.push((n, im, s));
    }

    // The GPU's denoised ratio estimator (Shadows::denoise), same samples per light and pixel.
    let mut denoised = Vec::new();
    let gpu = if args.denoise.is_empty() { None } else { ltc_render::GpuContext::new_headless().ok() };
    match gpu.as_ref().map(|g| ltc_render::Renderer::new(&g.device, &g.queue)) {
        Some(Ok(renderer)) => {
            let mut prepared = renderer.prepare(&scene)?;
            renderer.prepare_shadows(&mut prepared, &scene)?;
            let f32_ok = renderer.supports_hdr_format(ltc_render::HdrFormat::F32);
            let hdr_format = if f32_ok { ltc_render::HdrFormat::F32 } else { ltc_render::HdrFormat::F16 };
            for &n in &args.spp {
                // Undenoised first: the GPU's image against the CPU's (rasterized against
                // ray-traced pixels) before the filter changes anything.
                for &denoise in &args.denoise {
                    for &frames in &args.accumulate {
                        let frames = frames.max(1);
                        let shadows = ltc_render::Shadows {
                            samples_per_pixel: n as u32,
                            denoise,
                            seed: args.seed,
                            accumulate: frames,
                        };
                        let st = RenderSettings { hdr_format, shadows: Some(shadows), ..settings };
                        let mut im = None;
                        // A first run compiles the pipelines: time the second (all its frames).
                        for _ in 0..frames {
                            renderer.render_offscreen(&prepared, w, h, &st)?;
                        }
                        renderer.reset_shadow_history();
                        let what = format!(
                            "ratio estimator on the GPU, {n} spp, {denoise} à-trous iterations, {frames} frames"
                        );
                        let s = timed(&what, &mut || {
                            for _ in 1..frames {
                                renderer.render_offscreen(&prepared, w, h, &st)?;
                            }
                            let f = renderer.render_offscreen(&prepared, w, h, &st)?;
                            if f.stats.shadow_frames != frames {
                                // A device without the estimate pass does not accumulate.
                                return Err(ltc_render::RenderError::Settings(format!(
                                    "the GPU averaged {} frames, not {frames}: no accumulation on this device",
                                    f.stats.shadow_frames
                                )));
                            }
                            im = Some(f.hdr);
                            Ok(())
                        })?;
                        let im = im.expect("rendered");
                        let suffix = if frames > 1 { format!("_{frames}frames") } else { String::new() };
                        write(&format!("ratio_{n}spp_gpu_denoise{denoise}{suffix}"), &im)?;
                        denoised.push((n, denoise, frames, im, s));
                    }
                }
            }
            if let Some(g) = &gpu {
                println!("GPU: {}", g.describe());
            }
        }
        Some(Err(e)) => println!("no GPU rows: {e}"),
        None => println!("no GPU rows: no adapter (or no --denoise)"),
    }

    // The material the primary ray hits, per pixel: emissive surfaces are left out of the metric,
    // and the shadowed pixels are broken down by material below.
    let pixels = (w * h) as usize;
    let bvh = ltc_render::bvh::Bvh::new(&scene);
    let camera = settings.camera.unwrap_or_else(|| scene.camera_or_default());
    let material: Vec<Option<usize>> = (0..pixels)
        .map(|i| {
            let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
            let (o, d) = camera.ray(glam::Vec2::new(x, y), w, h);
            bvh.intersect(o, d).map(|hit| bvh.triangles()[hit.triangle].material)
        })
        .collect();
    let emissive: Vec<bool> =
        material.iter().map(|m| m.is_some_and(|m| scene.materials[m].emissive != glam::Vec3::ZERO)).collect();
    let masks = Masks::new(&gt, &gt_free, &emissive, &args);
    let sets = masks.sets();
    let count = |m: &[bool]| m.iter().filter(|x| **x).count();
    let surface = gt_free.std_error.rgba.iter().filter(|s| luminance_sigma(s) > 0.0).count();
    println!();
    println!(
        "Pixels: {pixels}; lit by a polygon light {surface}, {} of them emissive (left out); lit above the floor (Y > {:.4}, {} of the mean lit Y) {}; \
         shadowed {} ({:.1}% of the lit); lit but not shadowed {}; umbra (unshadowed above the floor, shadowed below) {}.",
        (0..pixels).filter(|&i| emissive[i] && luminance_sigma(&gt_free.std_error.rgba[i]) > 0.0).count(),
        masks.floor,
        pct(args.floor),
        count(&masks.lit),
        count(&masks.shadowed),
        100.0 * count(&masks.shadowed) as f64 / count(&masks.lit).max(1) as f64,
        count(&sets[1]),
        count(&masks.dark)
    );
    let depth = {
        let (s, n) = (0..pixels).filter(|&i| masks.shadowed[i]).fold((0.0, 0), |(s, n), i| {
            (s + 1.0 - luminance(&gt.image.rgba[i]) / luminance(&gt_free.image.rgba[i]), n + 1)
        });
        s / f64::from(n.max(1))
    };
    println!("Mean shadow depth over the shadowed pixels (1 − Y_gt / Y_gt,unshadowed): {}.", pct(depth));
    println!();
    println!(
        "Shadowed: lit, and Y_gt < {} · Y_gt,unshadowed − {}σ (σ: both ground truths' standard errors combined). \
         Error: mean (median) of |Y − Y_gt| / Y_gt, luminance Y; only the GPU rows are denoised.",
        args.shadow_fraction, args.sigmas
    );
    println!();
    println!(
        "| image | shadow rays / light / pixel | shadowed pixels | lit, unshadowed pixels | all lit pixels | time |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    let row = |name: &str, rays: String, errs: [(f64, f64); 3], secs: Option<f64>| {
        let e = errs.map(|(m, med)| format!("{} ({})", pct(m), pct(med)));
        let t = secs.map_or("—".to_owned(), |s| format!("{s:.1} s"));
        println!("| {name} | {rays} | {} | {} | {} | {t} |", e[0], e[1], e[2]);
    };
    let errs = |im: &HdrImage, reference: &HdrImage| -> [(f64, f64); 3] {
        std::array::from_fn(|k| relative_error(im, reference, &sets[k]))
    };
    let sig: [f64; 3] = std::array::from_fn(|k| relative_sigma(&gt, &sets[k]));
    println!(
        "| ground truth's own σ_Y / Y (mean) | {} | {} | {} | {} | — |",
        args.gt_samples,
        pct(sig[0]),
        pct(sig[1]),
        pct(sig[2])
    );
    row("LTC unshadowed vs unshadowed ground truth (the floor)", "0".into(), errs(&ltc, &gt_free.image), Some(ltc_s));
    row("LTC unshadowed vs shadowed ground truth", "0".into(), errs(&ltc, &gt.image), Some(ltc_s));
    for ((n, r, rs), (_, p, ps)) in ratio.iter().zip(&plain) {
        row(&format!("ratio estimator, {n} spp"), format!("≤ {n}"), errs(r, &gt.image), Some(*rs));
        row(&format!("plain Monte Carlo, {n} spp"), format!("≤ {n}"), errs(p, &gt.image), Some(*ps));
        for (_, k, f, d, ds) in denoised.iter().filter(|(m, ..)| m == n) {
            let (name, rays) = if *f > 1 {
                (
                    format!("ratio estimator on the GPU, {n} spp, {k} à-trous iterations, {f} still frames"),
                    format!("≤ {n} × {f}"),
                )
            } else {
                (format!("ratio estimator on the GPU, {n} spp, {k} à-trous iterations"), format!("≤ {n}"))
            };
            row(&name, rays, errs(d, &gt.image), Some(*ds));
        }
    }
    println!();
    for ((n, r, _), (_, p, _)) in ratio.iter().zip(&plain) {
        let (er, ep) = (relative_error(r, &gt.image, &sets[0]).0, relative_error(p, &gt.image, &sets[0]).0);
        let (ur, up) = (relative_error(r, &gt.image, &sets[1]).0, relative_error(p, &gt.image, &sets[1]).0);
        println!(
            "{n} spp: plain Monte Carlo / ratio estimator mean error = {:.2}× on shadowed pixels, {:.2}× on lit unshadowed ones",
            ep / er,
            up / ur
        );
        for (_, k, f, d, _) in denoised.iter().filter(|(m, ..)| m == n) {
            let ed = relative_error(d, &gt.image, &sets[0]).0;
            // Plain Monte Carlo with as many rays as the frames together, where it was run.
            let Some((_, p_equal, _)) = plain.iter().find(|(m, ..)| *m == *n * *f as usize) else { continue };
            let ep = relative_error(p_equal, &gt.image, &sets[0]).0;
            println!(
                "{} rays: plain Monte Carlo / ratio estimator on the GPU ({n} spp × {f} frames, {k} à-trous iterations): {:.2}× on shadowed pixels",
                *n * *f as usize,
                ep / ed
            );
        }
    }
    // Where the error is: the shadowed pixels by the material the primary ray hits, and the ratio
    // estimator's visible fraction against the true one (which takes the LTC's own error out).
    let last = ratio.len() - 1;
    let (n_last, ratio_last, plain_last) = (ratio[last].0, &ratio[last].1, &plain[last].1);
    println!();
    println!(
        "Shadowed pixels by material (mean relative error; the ratio estimator and plain Monte Carlo at {n_last} spp):"
    );
    println!();
    println!("| material | shadowed pixels | LTC floor | ratio estimator | plain Monte Carlo |");
    println!("|---|---:|---:|---:|---:|");
    for (m, mat) in scene.materials.iter().enumerate() {
        let mask: Vec<bool> = (0..pixels).map(|i| masks.shadowed[i] && material[i] == Some(m)).collect();
        if count(&mask) > 0 {
            println!(
                "| {} | {} | {} | {} | {} |",
                mat.name,
                count(&mask),
                pct(relative_error(&ltc, &gt_free.image, &mask).0),
                pct(relative_error(ratio_last, &gt.image, &mask).0),
                pct(relative_error(plain_last, &gt.image, &mask).0)
            );
        }
    }
    println!();
    let shadowed: Vec<usize> = (0..pixels).filter(|&i| masks.shadowed[i]).collect();
    for (n, r, _) in &ratio {
        let e = shadowed
            .iter()
            .map(|&i| {
                let est = luminance(&r.rgba[i]) / luminance(&ltc.rgba[i]);
                let truth = luminance(&gt.image.rgba[i]) / luminance(&gt_free.image.rgba[i]);
                (est - truth).abs()
            })
            .sum::<f64>()
            / shadowed.len().max(1) as f64;
        println!(
            "{n} spp: ratio estimator's visible fraction Y_ratio / Y_LTC against Y_gt / Y_gt,unshadowed, mean |Δ| over the shadowed pixels: {e:.4}"
        );
    }
    if args.breakdown {
        floor_breakdown(&scene, &settings, &args, &shadowed, &ltc, &gt_free.image)?;
    }
    println!("Total {:.1} s.", start.elapsed().as_secs_f64());
    Ok(())
}

/// `--breakdown`: the LTC's unshadowed error on the `shadowed` pixels by light and lobe. Each
/// light alone (no point lights), each lobe alone (`DebugView::Specular`, `DebugView::Diffuse`),
/// the LTC image against an unshadowed Monte Carlo of the same light and lobe; every term is
/// relative to the pixel's whole unshadowed ground truth `free`, so the rows' signed means add
/// up to the whole `ltc` image's against `free` (printed beside their sum: they differ by the
/// Monte Carlo images' noise), and a row's absolute mean bounds what it adds to the floor's
/// mean error (rows of opposite signs partly cancel in a pixel).
fn floor_breakdown(
    scene: &Scene,
    settings: &RenderSettings,
    args: &Args,
    shadowed: &[usize],
    ltc: &HdrImage,
    free: &HdrImage,
) -> Result<(), Box<dyn std::error::Error>> {
    let t = Instant::now();
    let samples = (args.gt_samples / 4).max(1);
    let (w, h) = (args.width, args.height);
    let n = shadowed.len().max(1) as f64;
    let mean = |f: &dyn Fn(usize) -> f64| shadowed.iter().map(|&i| f(i) / luminance(&free.rgba[i])).sum::<f64>() / n;
    println!();
    println!(
        "The LTC's own error on the {} shadowed pixels by light and lobe (each against its own unshadowed Monte Carlo, \
         {samples} samples per pixel; every term over the pixel's whole unshadowed ground truth Y_gt,unshadowed):",
        shadowed.len()
    );
    println!();
    println!(
        "| light | lobe | share of Y_gt,unshadowed | mean \\|Y_LTC − Y_MC\\| / Y_gt,unshadowed | mean (Y_LTC − Y_MC) / Y_gt,unshadowed | Monte Carlo's σ_Y / Y_gt,unshadowed |"
    );
    println!("|---|---|---:|---:|---:|---:|");
    let mut total = 0.0;
    for (li, light) in scene.lights.iter().enumerate() {
        let alone = Scene { lights: vec![light.clone()], point_lights: Vec::new(), ..scene.clone() };
        for (lobe, view) in [("specular", ltc_render::DebugView::Specular), ("diffuse", ltc_render::DebugView::Diffuse)]
        {
            let s = RenderSettings { debug_view: view, ..*settings };
            let ltc = cpu::render(&alone, w, h, &s)?;
            let seed = args.seed.wrapping_add(2 + li as u32);
            let mc = cpu::render_monte_carlo(&alone, w, h, &s, &CpuMonteCarlo { samples, seed, visibility: false })?;
            let d = |i: usize| luminance(&ltc.rgba[i]) - luminance(&mc.image.rgba[i]);
            let signed = mean(&|i| d(i));
            total += signed;
            println!(
                "| {} | {lobe} | {} | {} | {:+.2}% | {} |",
                light.name,
                pct(mean(&|i| luminance(&mc.image.rgba[i]))),
                pct(mean(&|i| d(i).abs())),
                100.0 * signed,
                pct(mean(&|i| luminance_sigma(&mc.std_error.rgba[i])))
            );
        }
    }
    let whole = mean(&|i| luminance(&ltc.rgba[i]) - luminance(&free.rgba[i]));
    println!(
        "| all | both | — | — | {:+.2}% (the whole LTC image against the unshadowed ground truth: {:+.2}%) | — |",
        100.0 * total,
        100.0 * whole
    );
    println!("Breakdown: {:.1} s.", t.elapsed().as_secs_f64());
    Ok(())
}
