//! Cross-crate tests for ltc (GPU, golden images): shared helpers.
//!
//! GPU policy: with `LTC_REQUIRE_GPU=1` a missing adapter fails the test; without it a GPU test
//! prints a `SKIPPED` line to stderr and returns.

use ltc_render::{GpuContext, Image};
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

/// Whether `LTC_REQUIRE_GPU=1` is set.
#[must_use]
pub fn gpu_required() -> bool {
    std::env::var("LTC_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// The shared headless device with a lock that serializes GPU tests of one test binary, or
/// `None` (after a loud SKIPPED line) when there is no adapter. (Two threads blocking in
/// `device.poll` on one lavapipe device at once were measured to stall for ~2 minutes.)
///
/// # Panics
/// When there is no adapter and [`gpu_required`].
#[must_use]
pub fn gpu(test: &str) -> Option<(&'static GpuContext, MutexGuard<'static, ()>)> {
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    static LOCK: Mutex<()> = Mutex::new(());
    match CTX.get_or_init(|| GpuContext::new_headless().map_err(|e| e.to_string())) {
        Ok(c) => {
            // CI's second pass names its backend: make sure that is the one under test.
            if let Ok(wanted) = std::env::var("WGPU_BACKEND") {
                let got = format!("{:?}", c.adapter_info.backend).to_ascii_lowercase();
                assert!(
                    wanted.split(',').any(|w| got.starts_with(w.trim().to_ascii_lowercase().as_str())),
                    "{test}: WGPU_BACKEND={wanted} but the adapter is {}",
                    c.describe()
                );
            }
            Some((c, LOCK.lock().unwrap_or_else(std::sync::PoisonError::into_inner)))
        }
        Err(e) => {
            assert!(!gpu_required(), "{test}: LTC_REQUIRE_GPU=1 but no GPU adapter: {e}");
            // Written to the process's stderr directly: libtest captures `eprintln!` of passing
            // tests, and a skip must be visible in a normal `cargo test` run.
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED {test}: no GPU adapter ({e}); set LTC_REQUIRE_GPU=1 to make this a failure"
            );
            None
        }
    }
}

/// `LTC_BLESS=1`: (re)write golden images instead of comparing.
#[must_use]
pub fn blessing() -> bool {
    std::env::var("LTC_BLESS").is_ok_and(|v| v == "1")
}

/// `tests/goldens/<name>.png`.
#[must_use]
pub fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("goldens").join(format!("{name}.png"))
}

/// The workspace root.
#[must_use]
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().map(PathBuf::from).unwrap_or_default()
}

/// Differences between two 8-bit images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageDiff {
    /// Largest per-channel difference, in 8-bit levels.
    pub max: u8,
    /// Mean absolute per-channel difference (RGB), in levels.
    pub mean: f64,
    /// Fraction of pixels whose largest channel difference exceeds `threshold`.
    pub over_fraction: f64,
}

/// Compares RGB channels; `threshold` in levels for [`ImageDiff::over_fraction`]. Also returns a
/// diff visualization (|a − b| × 16, alpha 255).
///
/// # Panics
/// If the sizes differ.
#[must_use]
pub fn diff_images(a: &Image, b: &Image, threshold: u8) -> (ImageDiff, Image) {
    assert_eq!((a.width, a.height), (b.width, b.height), "image sizes differ");
    let mut max = 0u8;
    let mut sum = 0u64;
    let mut over = 0usize;
    let mut vis = Vec::with_capacity(a.rgba8.len());
    for (pa, pb) in a.rgba8.chunks_exact(4).zip(b.rgba8.chunks_exact(4)) {
        let mut m = 0u8;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            m = m.max(d);
            sum += u64::from(d);
            vis.push(d.saturating_mul(16));
        }
        vis.push(255);
        max = max.max(m);
        if m > threshold {
            over += 1;
        }
    }
    let px = (a.width * a.height) as usize;
    (
        ImageDiff { max, mean: sum as f64 / (3 * px) as f64, over_fraction: over as f64 / px as f64 },
        Image { width: a.width, height: a.height, rgba8: vis },
    )
}

/// The most precise HDR target `renderer` can render to, with the relative rounding a value
/// read back from it carries: `Rgba32Float` (2⁻²⁴) where renderable, else `Rgba16Float`
/// (round to nearest with an 11-bit significand: 2⁻¹¹) — wgpu's GL backend on llvmpipe has no
/// float32 colour targets. Tests add `rounding × value` to their tolerances.
#[must_use]
pub fn linear_hdr(renderer: &ltc_render::Renderer) -> (ltc_render::HdrFormat, f32) {
    use ltc_render::HdrFormat;
    if renderer.supports_hdr_format(HdrFormat::F32) {
        (HdrFormat::F32, 2f32.powi(-24))
    } else {
        (HdrFormat::F16, 2f32.powi(-11))
    }
}

/// Mean of the RGB channels of an 8-bit image, in levels: tests that compare two renders check
/// it too, so two black (or two blank) images cannot pass.
#[must_use]
pub fn mean_level(image: &Image) -> f64 {
    let sum: u64 = image.rgba8.chunks_exact(4).map(|p| u64::from(p[0]) + u64::from(p[1]) + u64::from(p[2])).sum();
    sum as f64 / (3 * (image.rgba8.len() / 4).max(1)) as f64
}

/// The GPU's atan2, as a relative error, that the conformance tolerances assume. Vulkan allows
/// far worse (4096 ulp for atan); `gpu_precision.rs` measures the adapter on a sweep (lavapipe:
/// 2.1e-5) and fails unless this is ≥ 2.5× the sweep, because the conformance stages reach ~2×
/// the sweep in corners it misses (near-vertex and horizon cases).
pub const GPU_ATAN2: f32 = 6e-5;
/// The GPU's acos, as an absolute error (radians), that the conformance tolerances assume; same
/// policy as [`GPU_ATAN2`]. llvmpipe's acos is a polynomial approximation: its sweep error is
/// 1.56e-4 absolute (worst near |y| = 0.3, 8e-5 relative there; Vulkan and GL alike). Before it
/// was measured absolutely, a relative check floored at 1e-3 let an assumed 2e-6 stand.
pub const GPU_ACOS_ABS: f32 = 4e-4;
/// The GPU's sqrt and division, relative, assumed by the 8ε terms of the conformance
/// tolerances (lavapipe sweep: 6e-8).
pub const GPU_ARITHMETIC: f32 = 4.0 * f32::EPSILON;

/// A device with `limits` on the adapter the tests use (wgpu lets a device ask for less than its
/// adapter has, so a lower tier is simulated on the same driver).
///
/// # Panics
/// If the adapter or device cannot be had (the shared device exists, so they can).
pub fn device_with(limits: wgpu::Limits) -> (wgpu::Device, wgpu::Queue) {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).unwrap();
    let required_limits = limits.using_resolution(adapter.limits());
    // The same optional features as the shared device (f32 tables where filterable).
    let required_features = adapter.features() & ltc_render::context::wanted_features();
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits,
        required_features,
        ..Default::default()
    }))
    .unwrap()
}
