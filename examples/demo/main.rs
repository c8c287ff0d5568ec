//! The egui demo: real-time LTC polygon lights with a Monte Carlo reference.
//!
//! ```text
//! cargo run --release --example demo -- [scene.gltf]
//! cargo run --release --example demo -- --screenshot docs/demo.png [--size 1280x720] [--view ltc|ground-truth|error]
//! cargo run --release --example demo -- --compare docs/compare.png [--panel 640x480] [--passes 16]
//! ```
//!
//! `--screenshot` renders the whole UI offscreen (egui_kittest's wgpu renderer, no window or
//! display needed), writes a PNG and exits. `--compare` renders the same scene and camera three
//! times, LTC, Monte Carlo ground truth (after `--passes` passes, default 32, at ½ the panel's
//! resolution, `--reference-divisor`) and the relative error with its colour bar, each cropped to the
//! viewport (`--panel` big) with its status line, and writes them side by side into one PNG.
//! See the `ltc_demo` crate docs for the controls.

use clap::{Parser, ValueEnum};
use eframe::egui;
use ltc_demo::{DemoApp, Options, ViewMode, wgpu_setup};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum View {
    Ltc,
    GroundTruth,
    Error,
}

#[derive(Parser, Debug)]
#[command(about = "Interactive LTC polygon-light demo (eframe + wgpu)")]
struct Args {
    /// glTF scene; default: the shipped assets/scenes/default.gltf.
    scene: Option<PathBuf>,
    /// Render the UI offscreen into this PNG and exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Window / screenshot size in points, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x760")]
    size: String,
    /// Initial view.
    #[arg(long, value_enum, default_value_t = View::Ltc)]
    view: View,
    /// With --screenshot of a reference view or --compare: Monte Carlo passes to wait for
    /// (the reference stops there; default 8 for --screenshot, 32 for --compare).
    #[arg(long)]
    passes: Option<u32>,
    /// Render LTC, ground truth and error side by side into this PNG and exit.
    #[arg(long, conflicts_with = "screenshot")]
    compare: Option<PathBuf>,
    /// With --compare: the size of each of the three panels in points, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480")]
    panel: String,
    /// Reference resolution = viewport ÷ this (default: 6 interactively and for --screenshot,
    /// 2 for --compare).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16))]
    reference_divisor: Option<u32>,
}

fn parse_size(s: &str, what: &str) -> Result<egui::Vec2, String> {
    s.split_once('x')
        .and_then(|(w, h)| Some((w.parse::<f32>().ok()?, h.parse::<f32>().ok()?)))
        .filter(|(w, h)| *w >= 64.0 && *h >= 64.0)
        .map(|(w, h)| egui::vec2(w, h))
        .ok_or_else(|| format!("{what} must be WIDTHxHEIGHT, at least 64x64"))
}

fn main() -> ExitCode {
    ltc_examples::exit_code(run())
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let size = parse_size(&args.size, "--size")?;
    let (w, h) = (size.x, size.y);
    let view = match args.view {
        View::Ltc => ViewMode::Ltc,
        View::GroundTruth => ViewMode::GroundTruth,
        View::Error => ViewMode::Error,
    };
    let options = Options {
        scene: args.scene.clone(),
        view: Some(view),
        max_passes: None,
        reference_divisor: args.reference_divisor,
    };
    if let Some(out) = &args.compare {
        let panel = parse_size(&args.panel, "--panel")?;
        let options = Options { reference_divisor: Some(args.reference_divisor.unwrap_or(2)), ..options };
        return compare(out, panel, options, args.passes.unwrap_or(32));
    }
    if let Some(out) = &args.screenshot {
        let passes = args.passes.unwrap_or(8);
        return screenshot(out, size, Options { max_passes: Some(passes), ..options }, passes);
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([w, h]).with_title("ltc demo"),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration { wgpu_setup: wgpu_setup(), ..Default::default() },
        ..Default::default()
    };
    eframe::run_native("ltc demo", native, Box::new(move |cc| Ok(Box::new(DemoApp::new(cc, options)))))?;
    Ok(())
}

type DemoHarness = egui_kittest::Harness<'static, DemoApp>;

fn harness(size: egui::Vec2, options: Options) -> DemoHarness {
    egui_kittest::Harness::builder()
        .with_size(size)
        .wgpu_setup(wgpu_setup())
        .build_eframe(move |cc| DemoApp::new(cc, options))
}

/// Steps the UI until the Monte Carlo reference has `passes` passes (5 minutes at most).
fn wait_for_passes(harness: &mut DemoHarness, passes: u32) -> Result<(), Box<dyn std::error::Error>> {
    let start = std::time::Instant::now();
    while harness.state().reference_images().is_none_or(|i| i.passes < passes) {
        if start.elapsed().as_secs() > 300 {
            return Err("the Monte Carlo reference did not finish in 5 minutes".into());
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
        harness.step();
    }
    harness.run_steps(2);
    Ok(())
}

/// The UI as egui draws it, as an image.
fn render(harness: &mut DemoHarness) -> Result<ltc_render::Image, Box<dyn std::error::Error>> {
    let image = harness.render()?;
    let (width, height) = image.dimensions();
    Ok(ltc_render::Image { width, height, rgba8: image.into_raw() })
}

fn screenshot(
    out: &std::path::Path,
    size: egui::Vec2,
    options: Options,
    passes: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    let view = options.view;
    let mut harness = harness(size, options);
    harness.run_steps(4);
    if view != Some(ViewMode::Ltc) {
        wait_for_passes(&mut harness, passes)?;
    }
    let img = render(&mut harness)?;
    ltc_render::write_png(out, &img)?;
    println!("wrote {} ({}×{})", out.display(), img.width, img.height);
    if let Some(s) = harness.state().frame_stats() {
        println!("last frame: {:?}", s.gpu);
    }
    Ok(())
}

/// LTC, ground truth and error of the same scene and camera, each the viewport of a UI
/// screenshot (`panel` points) with its status line, side by side.
fn compare(
    out: &std::path::Path,
    panel: egui::Vec2,
    options: Options,
    passes: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    let t = std::time::Instant::now();
    let options = Options { view: Some(ViewMode::Ltc), max_passes: Some(passes), ..options };
    let mut harness = harness(panel + egui::vec2(400.0, 0.0), options);
    harness.run_steps(2);
    // Size the window so that the viewport (beside the side panel) is `panel`.
    let side = harness.state().viewport_rect().left();
    harness.set_size(egui::vec2(side + panel.x, panel.y));
    harness.run_steps(3);
    let ppp = harness.ctx.pixels_per_point();
    let mut panels = Vec::new();
    for view in [ViewMode::Ltc, ViewMode::GroundTruth, ViewMode::Error] {
        harness.state_mut().set_view(view);
        harness.run_steps(2);
        if view != ViewMode::Ltc {
            wait_for_passes(&mut harness, passes)?;
        }
        let shot = render(&mut harness)?;
        let r = harness.state().viewport_rect();
        let x0 = ((r.left() * ppp).round().max(0.0) as u32).min(shot.width);
        let y0 = ((r.top() * ppp).round().max(0.0) as u32).min(shot.height);
        let x1 = ((r.right() * ppp).round() as u32).clamp(x0, shot.width);
        let y1 = ((r.bottom() * ppp).round() as u32).clamp(y0, shot.height);
        let rgba8 = (y0..y1)
            .flat_map(|y| {
                let row = (y * shot.width) as usize * 4;
                shot.rgba8[row + x0 as usize * 4..row + x1 as usize * 4].to_vec()
            })
            .collect();
        panels.push(ltc_render::Image { width: x1 - x0, height: y1 - y0, rgba8 });
        println!("{view:?}: {}×{} after {:.1} s", x1 - x0, y1 - y0, t.elapsed().as_secs_f64());
    }
    let gap = 4u32;
    let height = panels.iter().map(|p| p.height).max().unwrap_or(0);
    let width = panels.iter().map(|p| p.width).sum::<u32>() + gap * (panels.len() as u32 - 1);
    let mut rgba8 = [24u8, 24, 24, 255].repeat((width * height) as usize);
    let mut x = 0;
    for p in &panels {
        for y in 0..p.height {
            let src = (y * p.width) as usize * 4;
            let dst = ((y * width + x) as usize) * 4;
            rgba8[dst..dst + p.width as usize * 4].copy_from_slice(&p.rgba8[src..src + p.width as usize * 4]);
        }
        x += p.width + gap;
    }
    let img = ltc_render::Image { width, height, rgba8 };
    ltc_render::write_png(out, &img)?;
    println!("wrote {} ({width}×{height}) in {:.1} s", out.display(), t.elapsed().as_secs_f64());
    if let Some(e) = harness.state().error_stats() {
        println!("relative error: mean {:.2}%, max {:.1}% over {} px", 100.0 * e.mean, 100.0 * e.max, e.pixels);
    }
    Ok(())
}
