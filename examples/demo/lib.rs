//! The interactive demo (`cargo run --release --example demo -- [scene.gltf]`): eframe with its
//! wgpu renderer; ltc-render draws the scene into an offscreen texture that egui shows in the
//! central panel (registered with egui-wgpu as a native texture), so the demo, the headless
//! example and the tests run the same [`Renderer::render`].
//!
//! * Camera: drag = orbit, right/middle drag or shift+drag = pan, scroll = zoom, double-click =
//!   back to the scene's camera.
//! * Views: LTC (GPU); Monte Carlo ground truth, accumulated progressively on the CPU at a
//!   reduced resolution ([`reference`](mod@reference)); relative error of the LTC (its Rust twin at the same
//!   points) against it, false colour with a colour bar and the mean and max.
//! * Side panel: material (roughness, metallic, base colour, F0), the demo light (size,
//!   rotation, position, colour, intensity, vertex count, one/two-sided), horizon mode, table
//!   size (bake 16²/32²/64² with `ltc_fit::bake` in a background thread) and precision (f32, or
//!   values rounded to f16), a plot of the table's channels at the current roughness, the GPU
//!   frame time (timestamp queries).
//!
//! Errors (a broken glTF, a degenerate light, a GPU validation error) are shown in the UI; none
//! panics. The offscreen target follows the panel's size and is skipped at 0×0 (minimized).

pub mod camera;
pub mod light;
pub mod pick;
pub mod reference;

use camera::OrbitCamera;
use eframe::egui;
use egui::{Color32, RichText, Sense, Vec2};
use glam::Vec3;
use light::LightParams;
use ltc_core::{EdgeMode, HorizonMode, LtcTable, ShadeOptions, TableBrdf};
use ltc_render::{FrameStats, GpuScene, HdrImage, PbrMaterial, RenderError, RenderSettings, Renderer, Scene, Tonemap};
use reference::{ErrorStats, Images, Job, Reference};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

/// Format of the offscreen target egui samples (sRGB: egui's own textures are sRGB too).
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// What the central panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewMode {
    /// The GPU's LTC image.
    Ltc,
    /// The Monte Carlo ground truth (CPU, reduced resolution, progressive).
    GroundTruth,
    /// Relative error of the LTC against the ground truth (false colour).
    Error,
}

/// The table the renderer uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableSource {
    /// ltc-core's shipped 64² GGX table.
    Shipped,
    /// Baked here at this size.
    Baked(usize),
}

/// Precision of the table's values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// As baked (f32).
    F32,
    /// Rounded through f16 (what an `Rgba16Float` texture holds).
    F16,
}

/// Start-up options.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// glTF to open (default: the shipped default scene).
    pub scene: Option<PathBuf>,
    /// Initial view.
    pub view: Option<ViewMode>,
}

/// The wgpu setup of the demo: egui-wgpu's defaults plus the optional features ltc-render
/// uses (timestamp queries for the frame time, filterable f32 for the tables).
#[must_use]
pub fn wgpu_setup() -> egui_wgpu::WgpuSetup {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| {
        let base = if adapter.get_info().backend == wgpu::Backend::Gl {
            wgpu::Limits::downlevel_webgl2_defaults()
        } else {
            wgpu::Limits::default()
        };
        let limits = base.using_resolution(adapter.limits());
        wgpu::DeviceDescriptor {
            label: Some("ltc demo"),
            required_features: adapter.features() & ltc_render::context::wanted_features(),
            required_limits: limits,
            ..Default::default()
        }
    });
    egui_wgpu::WgpuSetup::CreateNew(setup)
}

/// Everything that changes the scene handed to [`Renderer::prepare`].
#[derive(Clone, Debug, PartialEq)]
struct SceneKey {
    load: u64,
    materials: Vec<PbrMaterial>,
    light: LightParams,
    scene_lights: bool,
}

/// Everything the reference images depend on.
#[derive(Clone, Debug, PartialEq)]
struct ReferenceKey {
    scene: SceneKey,
    table: u64,
    settings: RenderSettings,
    size: (u32, u32),
}

struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    id: egui::TextureId,
}

struct GpuState {
    render_state: egui_wgpu::RenderState,
    renderer: Renderer,
    /// Table version the renderer was made with.
    table: u64,
    prepared: Option<(SceneKey, GpuScene)>,
    target: Option<Target>,
    /// What the target holds.
    rendered: Option<(SceneKey, u64, RenderSettings, (u32, u32))>,
    /// Uncaptured wgpu errors (validation, device loss), shown instead of panicking.
    errors: Arc<Mutex<Vec<String>>>,
}

struct Bake {
    size: usize,
    done: Arc<AtomicUsize>,
    result: Arc<Mutex<Option<LtcTable>>>,
    started: Instant,
}

struct ReferenceView {
    images: Arc<Images>,
    ground_truth: egui::TextureHandle,
    error: egui::TextureHandle,
    stats: ErrorStats,
}

/// The demo application.
pub struct DemoApp {
    scene_path: PathBuf,
    path_input: String,
    base: Scene,
    load: u64,
    materials: Vec<PbrMaterial>,
    /// `None` = edit all materials.
    material: Option<usize>,
    scene_lights: bool,
    light: LightParams,
    light_images: Vec<ltc_render::scene::LightImage>,
    scene_error: Option<String>,
    prepare_error: Option<String>,
    orbit: OrbitCamera,
    home: OrbitCamera,
    settings: RenderSettings,
    view: ViewMode,
    error_range: f32,
    reference_divisor: u32,
    continuous: bool,
    /// Offscreen resolution relative to the panel's pixels (software adapters are slow).
    render_scale: f32,
    table_source: TableSource,
    bake_size: usize,
    bake_samples: usize,
    precision: Precision,
    baked: Option<Arc<LtcTable>>,
    table: Arc<LtcTable>,
    table_version: u64,
    bake: Option<Bake>,
    gpu: Option<GpuState>,
    gpu_error: Option<String>,
    stats: Option<FrameStats>,
    viewport_px: (u32, u32),
    reference: Reference,
    reference_key: Option<ReferenceKey>,
    reference_view: Option<ReferenceView>,
}

impl DemoApp {
    /// Creates the app from eframe's creation context (its wgpu device, if any).
    #[must_use]
    pub fn new(cc: &eframe::CreationContext<'_>, options: Options) -> Self {
        let ctx = cc.egui_ctx.clone();
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        // Leave a core to the UI and to lavapipe, which renders on the CPU too.
        let reference = Reference::new(threads.saturating_sub(1).max(1), Box::new(move || ctx.request_repaint()));
        let (gpu, gpu_error) = match &cc.wgpu_render_state {
            Some(rs) => match GpuState::new(rs.clone(), ltc_core::defaults::ggx(), 0) {
                Ok(g) => (Some(g), None),
                Err(e) => (None, Some(format!("GPU renderer unavailable: {e}"))),
            },
            None => (None, Some("eframe has no wgpu render state (not running on the wgpu renderer)".to_owned())),
        };
        let default_orbit = OrbitCamera::from_camera(&Scene::default().camera_or_default(), Vec3::ZERO);
        let mut app = Self {
            scene_path: PathBuf::new(),
            path_input: String::new(),
            base: Scene::new("(none)"),
            load: 0,
            materials: Vec::new(),
            material: None,
            scene_lights: true,
            light: LightParams::new(Vec3::new(0.0, 2.0, 0.0), 1.0),
            light_images: light::light_images(),
            scene_error: None,
            prepare_error: None,
            orbit: default_orbit,
            home: default_orbit,
            settings: RenderSettings { gpu_timing: true, ..RenderSettings::default() },
            view: options.view.unwrap_or(ViewMode::Ltc),
            error_range: 0.1,
            reference_divisor: 6,
            continuous: false,
            render_scale: 1.0,
            table_source: TableSource::Shipped,
            bake_size: 32,
            bake_samples: 512,
            precision: Precision::F32,
            baked: None,
            table: Arc::new(ltc_core::defaults::ggx().clone()),
            table_version: 0,
            bake: None,
            gpu,
            gpu_error,
            stats: None,
            viewport_px: (0, 0),
            reference,
            reference_key: None,
            reference_view: None,
        };
        let default = ltc_examples::default_scene_path();
        let path = options.scene.unwrap_or_else(|| default.clone());
        if let Err(e) = app.load(&path) {
            // Show the error and fall back to the default scene (unless that was the one).
            app.scene_error = Some(e.clone());
            if path != default && app.load(&default).is_ok() {
                app.scene_error = Some(format!("{e}\n(showing the default scene instead)"));
            }
            app.path_input = path.display().to_string();
        }
        app
    }

    /// Loads a glTF scene; on failure the current scene stays and the error is returned (and
    /// shown in the UI).
    ///
    /// # Errors
    /// The loader's message.
    pub fn load(&mut self, path: &Path) -> Result<(), String> {
        match Scene::load_gltf(path) {
            Ok(scene) => {
                self.scene_error = None;
                self.scene_path = path.to_owned();
                self.path_input = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()).display().to_string();
                self.materials = scene.materials.clone();
                self.material = None;
                let (lo, hi) = scene.bounds();
                let c = 0.5 * (lo + hi);
                let size = (hi - lo).length().max(1e-3);
                self.home = OrbitCamera::from_camera(&scene.camera_or_default(), c);
                self.orbit = self.home;
                // The demo light: at the back of the scene, tilted 60° towards the viewer, so
                // that glossy floors reflect it towards the default camera.
                let e = hi - lo;
                let position = Vec3::new(c.x - 0.12 * e.x, lo.y + 0.35 * e.y, lo.z + 0.2 * e.z);
                self.light = LightParams {
                    enabled: self.light.enabled,
                    pitch: -60.0,
                    ..LightParams::new(position, 0.08 * size)
                };
                self.base = scene;
                self.load += 1;
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.scene_error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// The scene as currently loaded (before the demo's edits).
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.base
    }

    /// The error shown for the last scene load, if it failed.
    #[must_use]
    pub fn scene_error(&self) -> Option<&str> {
        self.scene_error.as_deref()
    }

    /// Statistics of the last GPU frame.
    #[must_use]
    pub fn frame_stats(&self) -> Option<&FrameStats> {
        self.stats.as_ref()
    }

    /// The viewport's size in pixels.
    #[must_use]
    pub fn viewport_px(&self) -> (u32, u32) {
        self.viewport_px
    }

    /// The roughness of the first edited material.
    #[must_use]
    pub fn roughness(&self) -> Option<f32> {
        self.materials.get(self.material.unwrap_or(0)).map(|m| m.roughness)
    }

    /// Sets the view mode.
    pub fn set_view(&mut self, view: ViewMode) {
        self.view = view;
    }

    /// The reference images, once the first pass is done.
    #[must_use]
    pub fn reference_images(&self) -> Option<Arc<Images>> {
        self.reference_view.as_ref().map(|r| Arc::clone(&r.images))
    }

    /// Relative-error statistics of the reference view.
    #[must_use]
    pub fn error_stats(&self) -> Option<ErrorStats> {
        self.reference_view.as_ref().map(|r| r.stats)
    }

    /// Reads back the viewport's last frame: the displayed sRGB pixels and the linear HDR
    /// radiance.
    ///
    /// # Errors
    /// When nothing was rendered yet, or readback fails.
    pub fn read_viewport(&self) -> Result<(ltc_render::Image, HdrImage), String> {
        let gpu = self.gpu.as_ref().ok_or("no GPU")?;
        let target = gpu.target.as_ref().ok_or("nothing rendered yet")?;
        let (device, queue) = (&gpu.render_state.device, &gpu.render_state.queue);
        let (w, h) = (target.texture.width(), target.texture.height());
        let rgba8 = ltc_render::readback::read_texture(device, queue, &target.texture, 4).map_err(|e| e.to_string())?;
        let hdr = gpu.renderer.hdr_texture().ok_or("no HDR target")?;
        let rgba = match hdr.format() {
            wgpu::TextureFormat::Rgba32Float => {
                let b = ltc_render::readback::read_texture(device, queue, &hdr, 16).map_err(|e| e.to_string())?;
                b.chunks_exact(16)
                    .map(|p| {
                        std::array::from_fn(|k| {
                            f32::from_le_bytes([p[4 * k], p[4 * k + 1], p[4 * k + 2], p[4 * k + 3]])
                        })
                    })
                    .collect()
            }
            _ => {
                let b = ltc_render::readback::read_texture(device, queue, &hdr, 8).map_err(|e| e.to_string())?;
                b.chunks_exact(8)
                    .map(|p| {
                        std::array::from_fn(|k| {
                            half::f16::from_bits(u16::from_le_bytes([p[2 * k], p[2 * k + 1]])).to_f32()
                        })
                    })
                    .collect()
            }
        };
        Ok((ltc_render::Image { width: w, height: h, rgba8 }, HdrImage { width: w, height: h, rgba }))
    }

    fn scene_key(&self) -> SceneKey {
        SceneKey {
            load: self.load,
            materials: self.materials.clone(),
            light: self.light,
            scene_lights: self.scene_lights,
        }
    }

    fn build_scene(&self) -> Result<Scene, String> {
        let mut s = self.base.clone();
        s.materials.clone_from(&self.materials);
        if !self.scene_lights {
            s.lights.clear();
        }
        if self.light.enabled {
            let mut light = self.light.area_light().map_err(|e| format!("demo light: {e}"))?;
            if let Some(image) = self.light.textured.then(|| self.light_images.get(self.light.texture)).flatten() {
                let index = s.add_light_image(image.clone());
                light = light.with_texture(index);
            }
            s.add_light(light);
        }
        Ok(s)
    }

    fn render_settings(&self) -> RenderSettings {
        RenderSettings { camera: Some(self.orbit.camera()), ..self.settings }
    }

    fn set_table(&mut self) {
        let base = match (self.table_source, &self.baked) {
            (TableSource::Baked(_), Some(t)) => Arc::clone(t),
            _ => Arc::new(ltc_core::defaults::ggx().clone()),
        };
        self.table = match self.precision {
            Precision::F32 => base,
            Precision::F16 => Arc::new(ltc_render::tables::round_table_f16(&base)),
        };
        self.table_version += 1;
    }

    fn poll_bake(&mut self, ctx: &egui::Context) {
        let Some(b) = &self.bake else { return };
        let done = b.result.lock().unwrap_or_else(PoisonError::into_inner).take();
        match done {
            Some(t) => {
                self.table_source = TableSource::Baked(b.size);
                self.baked = Some(Arc::new(t));
                self.bake = None;
                self.set_table();
            }
            None => ctx.request_repaint_after(std::time::Duration::from_millis(100)),
        }
    }

    fn start_bake(&mut self) {
        let size = self.bake_size;
        let cfg = ltc_fit::FitConfig { size, samples: self.bake_samples, max_iterations: 300, ..Default::default() };
        let done = Arc::new(AtomicUsize::new(0));
        let result = Arc::new(Mutex::new(None));
        let (d, r) = (Arc::clone(&done), Arc::clone(&result));
        let spawned = std::thread::Builder::new().name("ltc-demo bake".into()).spawn(move || {
            let baked = ltc_fit::bake(TableBrdf::Ggx, &cfg, &|n| {
                d.fetch_add(n, Ordering::Relaxed);
            });
            *r.lock().unwrap_or_else(PoisonError::into_inner) = Some(baked.table);
        });
        if spawned.is_ok() {
            self.bake = Some(Bake { size, done, result, started: Instant::now() });
        }
    }

    /// Renders the LTC view into the offscreen target if anything changed; returns its id.
    fn render_gpu(&mut self, size: (u32, u32)) -> Option<egui::TextureId> {
        let key = self.scene_key();
        let settings = self.render_settings();
        let table_version = self.table_version;
        let needs_scene = self.gpu.as_ref()?.prepared.as_ref().is_none_or(|(k, _)| *k != key)
            || self.gpu.as_ref()?.table != table_version;
        let scene = if needs_scene { Some(self.build_scene()) } else { None };
        let table = Arc::clone(&self.table);
        let continuous = self.continuous;
        let gpu = self.gpu.as_mut()?;
        if gpu.table != table_version {
            match Renderer::with_tables(
                &gpu.render_state.device,
                &gpu.render_state.queue,
                &table,
                Some(ltc_core::defaults::disney_diffuse()),
            ) {
                Ok(r) => gpu.renderer = r,
                Err(e) => self.prepare_error = Some(e.to_string()),
            }
            gpu.table = table_version;
            gpu.prepared = None;
            gpu.rendered = None;
        }
        match scene {
            Some(Ok(scene)) => match gpu.renderer.prepare(&scene) {
                Ok(p) => {
                    gpu.prepared = Some((key.clone(), p));
                    self.prepare_error = None;
                }
                Err(e) => self.prepare_error = Some(e.to_string()),
            },
            Some(Err(e)) => self.prepare_error = Some(e),
            None => {}
        }
        let max = gpu.render_state.device.limits().max_texture_dimension_2d;
        let size = (size.0.min(max), size.1.min(max));
        if size.0 == 0 || size.1 == 0 {
            return None; // minimized or collapsed: keep the old target, draw nothing
        }
        gpu.ensure_target(size);
        let target = gpu.target.as_ref()?;
        let (prepared_key, prepared) = gpu.prepared.as_ref()?;
        let state = (prepared_key.clone(), table_version, settings, size);
        if continuous || gpu.rendered.as_ref() != Some(&state) {
            match gpu.renderer.render(prepared, &target.view, &settings) {
                Ok(stats) => {
                    self.stats = Some(stats);
                    gpu.rendered = Some(state);
                }
                Err(e) => self.prepare_error = Some(e.to_string()),
            }
        }
        Some(target.id)
    }

    fn update_reference(&mut self, ctx: &egui::Context, size: (u32, u32)) {
        if self.view == ViewMode::Ltc {
            self.reference.pause();
            self.reference_key = None;
            return;
        }
        let d = self.reference_divisor.max(1);
        let size = (size.0.div_ceil(d).max(1), size.1.div_ceil(d).max(1));
        let key =
            ReferenceKey { scene: self.scene_key(), table: self.table_version, settings: self.render_settings(), size };
        if self.reference_key.as_ref() != Some(&key) {
            if let Ok(scene) = self.build_scene() {
                self.reference.submit(Job {
                    scene: Arc::new(scene),
                    camera: self.orbit.camera(),
                    width: size.0,
                    height: size.1,
                    options: ShadeOptions { horizon: self.settings.horizon, edge: self.settings.edge },
                    table: Arc::clone(&self.table),
                    show_lights: self.settings.show_lights,
                    background: self.settings.background,
                });
                self.reference_view = None;
            }
            self.reference_key = Some(key);
        }
        let Some(images) = self.reference.images() else { return };
        let stale = self.reference_view.as_ref().is_none_or(|v| !Arc::ptr_eq(&v.images, &images));
        if !stale {
            return;
        }
        let to_color = |img: &ltc_render::Image| {
            egui::ColorImage::from_rgba_unmultiplied([img.width as usize, img.height as usize], &img.rgba8)
        };
        let gt = to_color(&images.hdr(true).to_ldr(self.settings.tonemap, self.settings.exposure_ev));
        let (errors, stats) = images.relative_error();
        let range = self.error_range.max(1e-6);
        let mut rgba = Vec::with_capacity(errors.len() * 4);
        for e in &errors {
            let c = e.map_or([40, 40, 40], |e| reference::false_color(e / range));
            rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
        let err = egui::ColorImage::from_rgba_unmultiplied([images.width as usize, images.height as usize], &rgba);
        let opts = egui::TextureOptions::LINEAR;
        match &mut self.reference_view {
            Some(v) => {
                v.ground_truth.set(gt, opts);
                v.error.set(err, egui::TextureOptions::NEAREST);
                v.images = images;
                v.stats = stats;
            }
            None => {
                self.reference_view = Some(ReferenceView {
                    ground_truth: ctx.load_texture("ltc ground truth", gt, opts),
                    error: ctx.load_texture("ltc error", err, egui::TextureOptions::NEAREST),
                    images,
                    stats,
                });
            }
        }
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.max_rect();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.camera_input(ui, &response, rect.height());
        let ppp = ui.ctx().pixels_per_point();
        let k = ppp * self.render_scale;
        let size = ((rect.width() * k).round().max(0.0) as u32, (rect.height() * k).round().max(0.0) as u32);
        self.viewport_px = size;
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::BLACK);
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        let ltc = self.render_gpu(size);
        self.update_reference(ui.ctx(), size);
        match self.view {
            ViewMode::Ltc => {
                if let Some(id) = ltc {
                    painter.image(id, rect, uv, Color32::WHITE);
                }
            }
            ViewMode::GroundTruth | ViewMode::Error => {
                if let Some(v) = &self.reference_view {
                    let tex = if self.view == ViewMode::GroundTruth { &v.ground_truth } else { &v.error };
                    painter.image(tex.id(), rect, uv, Color32::WHITE);
                } else {
                    painter.text(
                        rect.center(),
                        egui::Align2::CENTER_CENTER,
                        "tracing…",
                        egui::FontId::proportional(16.0),
                        Color32::GRAY,
                    );
                }
                if self.view == ViewMode::Error {
                    self.color_bar(&painter, rect);
                }
            }
        }
        let mut lines = vec![self.status_line()];
        lines.extend(self.scene_error.iter().map(|e| format!("scene: {e}")));
        lines.extend(self.prepare_error.iter().map(|e| format!("render: {e}")));
        lines.extend(self.gpu_error.iter().cloned());
        if let Some(gpu) = &self.gpu {
            lines
                .extend(gpu.errors.lock().unwrap_or_else(PoisonError::into_inner).iter().map(|e| format!("wgpu: {e}")));
        }
        let mut pos = rect.left_top() + Vec2::new(8.0, 6.0);
        for (i, l) in lines.iter().enumerate() {
            let color = if i == 0 { Color32::from_gray(230) } else { Color32::from_rgb(255, 110, 100) };
            let galley = painter.layout(l.clone(), egui::FontId::monospace(12.0), color, rect.width() - 16.0);
            let r = egui::Rect::from_min_size(pos, galley.size()).expand(3.0);
            painter.rect_filled(r, 3.0, Color32::from_black_alpha(160));
            pos.y += galley.size().y + 8.0;
            painter.galley(r.min + Vec2::splat(3.0), galley, color);
        }
    }

    fn status_line(&self) -> String {
        match self.view {
            ViewMode::Ltc => {
                let (w, h) = self.viewport_px;
                let gpu = self.stats.as_ref().and_then(|s| s.gpu.as_ref()).map_or_else(
                    || "GPU time n/a".to_owned(),
                    |g| {
                        format!(
                            "GPU {:.2} ms (shading {:.2}, tone map {:.2})",
                            g.total_ms(),
                            g.shading_ms,
                            g.tonemap_ms
                        )
                    },
                );
                let lights = self.stats.as_ref().map_or(0, |s| s.lights);
                format!("LTC · {w}×{h} · {lights} lights · {gpu}")
            }
            ViewMode::GroundTruth | ViewMode::Error => match &self.reference_view {
                Some(v) => {
                    let i = &v.images;
                    let head = if self.view == ViewMode::GroundTruth { "Monte Carlo" } else { "LTC vs Monte Carlo" };
                    let mut s = format!(
                        "{head} · {}×{} · {} samples/pixel/light ({} passes, {:.0} ms/pass)",
                        i.width,
                        i.height,
                        i.samples(),
                        i.passes,
                        i.pass_ms
                    );
                    if self.view == ViewMode::Error {
                        s += &format!(
                            "\nrelative error: mean {:.2}%, max {:.1}% over {} px{}",
                            100.0 * v.stats.mean,
                            100.0 * v.stats.max,
                            v.stats.pixels,
                            v.stats.noise.map_or(String::new(), |n| format!(" · MC noise ±{:.2}%", 100.0 * n))
                        );
                    }
                    s
                }
                None => "Monte Carlo: tracing…".to_owned(),
            },
        }
    }

    fn color_bar(&self, painter: &egui::Painter, rect: egui::Rect) {
        let bar = egui::Rect::from_min_size(rect.right_bottom() - Vec2::new(280.0, 46.0), Vec2::new(256.0, 14.0));
        painter.rect_filled(
            bar.expand2(Vec2::new(8.0, 24.0)).translate(Vec2::new(0.0, 8.0)),
            4.0,
            Color32::from_black_alpha(170),
        );
        let n = 64;
        for k in 0..n {
            let x0 = bar.left() + bar.width() * k as f32 / n as f32;
            let x1 = bar.left() + bar.width() * (k + 1) as f32 / n as f32;
            let c = reference::false_color((k as f32 + 0.5) / n as f32);
            painter.rect_filled(
                egui::Rect::from_min_max(egui::pos2(x0, bar.top()), egui::pos2(x1 + 0.5, bar.bottom())),
                0.0,
                Color32::from_rgb(c[0], c[1], c[2]),
            );
        }
        for (f, align) in
            [(0.0, egui::Align2::LEFT_TOP), (0.5, egui::Align2::CENTER_TOP), (1.0, egui::Align2::RIGHT_TOP)]
        {
            let label = format!("{:.1}%", 100.0 * self.error_range * f);
            let p = egui::pos2(bar.left() + bar.width() * f, bar.bottom() + 3.0);
            painter.text(p, align, label, egui::FontId::proportional(12.0), Color32::WHITE);
        }
        painter.text(
            bar.left_top() - Vec2::new(0.0, 3.0),
            egui::Align2::LEFT_BOTTOM,
            "|LTC − MC| / MC (luminance); grey: unlit or < 1% of mean",
            egui::FontId::proportional(11.0),
            Color32::LIGHT_GRAY,
        );
    }

    fn camera_input(&mut self, ui: &egui::Ui, response: &egui::Response, height: f32) {
        let d = response.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if response.dragged_by(egui::PointerButton::Primary) && !shift {
            self.orbit.orbit(d.x, d.y);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary) && shift)
        {
            self.orbit.pan(d.x, d.y, height);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y + 40.0 * (i.zoom_delta() - 1.0));
            if scroll != 0.0 {
                self.orbit.zoom(scroll / 40.0);
            }
        }
        if response.double_clicked() {
            self.orbit = self.home;
        }
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("ltc demo");
        ui.label(RichText::new("Linearly Transformed Cosines (Heitz et al. 2016)").small());
        ui.separator();
        self.scene_section(ui);
        egui::CollapsingHeader::new("View").default_open(true).show(ui, |ui| self.view_section(ui));
        egui::CollapsingHeader::new("Material").default_open(true).show(ui, |ui| self.material_section(ui));
        egui::CollapsingHeader::new("Light").default_open(true).show(ui, |ui| self.light_section(ui));
        egui::CollapsingHeader::new("Table").default_open(true).show(ui, |ui| self.table_section(ui));
    }

    fn scene_section(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let edit =
                ui.add(egui::TextEdit::singleline(&mut self.path_input).desired_width(200.0).hint_text("scene.gltf"));
            let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui.button("open").clicked() || enter {
                let p = PathBuf::from(self.path_input.trim());
                let _ = self.load(&p);
            }
        });
        let s = &self.base;
        ui.label(format!(
            "{}: {} instances, {} materials, {} lights",
            s.name,
            s.instances.len(),
            s.materials.len(),
            s.lights.len()
        ));
        if let Some(e) = &self.scene_error {
            ui.colored_label(Color32::from_rgb(255, 110, 100), e);
        }
    }

    fn view_section(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.view, ViewMode::Ltc, "LTC");
            ui.selectable_value(&mut self.view, ViewMode::GroundTruth, "ground truth");
            ui.selectable_value(&mut self.view, ViewMode::Error, "error");
        });
        if self.view != ViewMode::Ltc {
            ui.add(egui::Slider::new(&mut self.reference_divisor, 2..=16).text("reference ÷"));
            if self.view == ViewMode::Error {
                let mut pct = self.error_range * 100.0;
                if ui.add(egui::Slider::new(&mut pct, 0.5..=100.0).logarithmic(true).text("colour range %")).changed() {
                    self.error_range = pct / 100.0;
                    self.reference_view = None; // recolour
                    self.reference_key = None;
                }
            }
        }
        egui::ComboBox::from_label("horizon").selected_text(horizon_name(self.settings.horizon)).show_ui(ui, |ui| {
            for h in [HorizonMode::Clip, HorizonMode::Sphere, HorizonMode::SphereTable] {
                ui.selectable_value(&mut self.settings.horizon, h, horizon_name(h));
            }
        });
        let edge_name = |e: EdgeMode| match e {
            EdgeMode::Polynomial => "polynomial (default)",
            EdgeMode::Exact => "exact (atan2)",
            EdgeMode::Fast => "fast (cubic fit)",
        };
        egui::ComboBox::from_label("edges").selected_text(edge_name(self.settings.edge)).show_ui(ui, |ui| {
            for e in [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast] {
                ui.selectable_value(&mut self.settings.edge, e, edge_name(e));
            }
        });
        ui.add(egui::Slider::new(&mut self.settings.exposure_ev, -6.0..=6.0).text("exposure EV"));
        egui::ComboBox::from_label("tone map").selected_text(format!("{:?}", self.settings.tonemap)).show_ui(
            ui,
            |ui| {
                for t in [Tonemap::Aces, Tonemap::Reinhard, Tonemap::None] {
                    ui.selectable_value(&mut self.settings.tonemap, t, format!("{t:?}"));
                }
            },
        );
        ui.add(egui::Slider::new(&mut self.render_scale, 0.25..=1.0).text("resolution scale"));
        ui.checkbox(&mut self.settings.show_lights, "draw light polygons");
        ui.checkbox(&mut self.continuous, "render every frame (for timing)");
        let timing = self.gpu.as_ref().is_some_and(|g| g.renderer.has_gpu_timing());
        ui.add_enabled(timing, egui::Checkbox::new(&mut self.settings.gpu_timing, "GPU timestamps"))
            .on_disabled_hover_text("the adapter has no timestamp queries");
        if let Some(s) = &self.stats {
            let t = s.gpu.as_ref().map_or_else(|| "n/a".to_owned(), |g| format!("{:.2} ms", g.total_ms()));
            ui.label(format!("GPU frame {t} · CPU {:.2} ms · {} draws", s.cpu_ms, s.draws));
        }
        if self.continuous {
            ui.ctx().request_repaint();
        }
    }

    fn material_section(&mut self, ui: &mut egui::Ui) {
        if self.materials.is_empty() {
            ui.label("the scene has no materials");
            return;
        }
        let name = |m: Option<usize>, mats: &[PbrMaterial]| match m {
            None => "all materials".to_owned(),
            Some(i) => format!("{i}: {}", mats[i].name),
        };
        egui::ComboBox::from_label("edit").selected_text(name(self.material, &self.materials)).show_ui(ui, |ui| {
            ui.selectable_value(&mut self.material, None, name(None, &self.materials));
            for i in 0..self.materials.len() {
                ui.selectable_value(&mut self.material, Some(i), name(Some(i), &self.materials));
            }
        });
        let index = self.material.unwrap_or(0).min(self.materials.len() - 1);
        let before = self.materials[index].clone();
        let mut m = before.clone();
        ui.add(egui::Slider::new(&mut m.roughness, 0.0..=1.0).text("roughness"));
        ui.add(egui::Slider::new(&mut m.metallic, 0.0..=1.0).text("metallic"));
        let mut rgb = [m.base_color.x, m.base_color.y, m.base_color.z];
        ui.horizontal(|ui| {
            ui.color_edit_button_rgb(&mut rgb);
            ui.label("base colour (linear)");
        });
        m.base_color = glam::Vec4::new(rgb[0], rgb[1], rgb[2], m.base_color.w);
        ui.add(egui::Slider::new(&mut m.dielectric_f0, 0.0..=0.2).text("dielectric F0"));
        if m.metallic_roughness_texture.is_some() {
            ui.label(RichText::new("× its metallic-roughness texture").small());
        }
        if m != before {
            // Apply only the fields that changed, to one or all materials.
            let targets: Vec<usize> = match self.material {
                Some(i) => vec![i],
                None => (0..self.materials.len()).collect(),
            };
            for i in targets {
                let t = &mut self.materials[i];
                if m.roughness != before.roughness {
                    t.roughness = m.roughness;
                }
                if m.metallic != before.metallic {
                    t.metallic = m.metallic;
                }
                if m.base_color != before.base_color {
                    t.base_color = m.base_color;
                }
                if m.dielectric_f0 != before.dielectric_f0 {
                    t.dielectric_f0 = m.dielectric_f0;
                }
            }
        }
    }

    fn light_section(&mut self, ui: &mut egui::Ui) {
        ui.checkbox(&mut self.scene_lights, format!("the scene's {} lights", self.base.lights.len()));
        ui.checkbox(&mut self.light.enabled, "demo light");
        let l = &mut self.light;
        ui.add_enabled_ui(l.enabled, |ui| {
            ui.add(egui::Slider::new(&mut l.vertices, 3..=ltc_core::MAX_VERTICES).text("vertices (4 = rectangle)"));
            ui.add(egui::Slider::new(&mut l.width, 0.01..=5.0).logarithmic(true).text("width"));
            ui.add(egui::Slider::new(&mut l.height, 0.01..=5.0).logarithmic(true).text("height"));
            ui.add(egui::Slider::new(&mut l.yaw, -180.0..=180.0).text("yaw °"));
            ui.add(egui::Slider::new(&mut l.pitch, -180.0..=180.0).text("pitch °"));
            ui.add(egui::Slider::new(&mut l.roll, -180.0..=180.0).text("roll °"));
            ui.horizontal(|ui| {
                ui.label("position");
                for (name, c) in [("x", &mut l.position.x), ("y", &mut l.position.y), ("z", &mut l.position.z)] {
                    let label = ui.label(name);
                    ui.add(egui::DragValue::new(c).speed(0.01).max_decimals(2)).labelled_by(label.id);
                }
            });
            ui.horizontal(|ui| {
                ui.color_edit_button_rgb(&mut l.color);
                ui.label("colour (linear)");
            });
            ui.add(egui::Slider::new(&mut l.intensity, 0.0..=100.0).logarithmic(true).text("intensity"));
            ui.checkbox(&mut l.two_sided, "two-sided");
            ui.checkbox(&mut l.textured, "textured")
                .on_hover_text("radiance × a light texture, prefiltered (Heitz et al. 2016 §5.3)");
            let images = &self.light_images;
            let name = |i: usize| images.get(i).map_or("—", |im| im.name.as_str());
            ui.add_enabled_ui(l.textured, |ui| {
                egui::ComboBox::from_label("light texture").selected_text(name(l.texture)).show_ui(ui, |ui| {
                    for i in 0..images.len() {
                        ui.selectable_value(&mut l.texture, i, name(i));
                    }
                });
            });
        });
        if let Err(e) = self.light.area_light() {
            ui.colored_label(Color32::from_rgb(255, 110, 100), format!("demo light: {e}"));
        }
    }

    fn table_section(&mut self, ui: &mut egui::Ui) {
        let current = match self.table_source {
            TableSource::Shipped => "shipped 64² (ltc-core default)".to_owned(),
            TableSource::Baked(n) => format!("baked here, {n}²"),
        };
        ui.label(format!("GGX table: {current}"));
        let mut source = self.table_source;
        ui.horizontal(|ui| {
            ui.selectable_value(&mut source, TableSource::Shipped, "shipped");
            if let Some(t) = &self.baked {
                ui.selectable_value(&mut source, TableSource::Baked(t.size()), format!("baked {}²", t.size()));
            }
        });
        if source != self.table_source {
            self.table_source = source;
            self.set_table();
        }
        match &self.bake {
            Some(b) => {
                let total = b.size * b.size;
                let done = b.done.load(Ordering::Relaxed).min(total);
                ui.add(egui::ProgressBar::new(done as f32 / total as f32).text(format!(
                    "baking {}²: {done}/{total} cells, {:.0} s",
                    b.size,
                    b.started.elapsed().as_secs_f64()
                )));
            }
            None => {
                ui.horizontal(|ui| {
                    egui::ComboBox::from_label("bake").selected_text(format!("{}²", self.bake_size)).show_ui(
                        ui,
                        |ui| {
                            for n in [16, 32, 64] {
                                ui.selectable_value(&mut self.bake_size, n, format!("{n}²"));
                            }
                        },
                    );
                    ui.add(egui::Slider::new(&mut self.bake_samples, 32..=1024).logarithmic(true).text("samples"));
                });
                if ui.button("bake (ltc_fit::bake, background thread)").clicked() {
                    self.start_bake();
                }
            }
        }
        let before = self.precision;
        ui.horizontal(|ui| {
            ui.label("values");
            ui.radio_value(&mut self.precision, Precision::F32, "f32");
            ui.radio_value(&mut self.precision, Precision::F16, "rounded to f16");
        });
        if before != self.precision {
            self.set_table();
        }
        if let Some(g) = &self.gpu {
            ui.label(RichText::new(format!("GPU texture format: {:?}", g.renderer.tables().format())).small());
        }
        self.table_plot(ui);
    }

    fn table_plot(&self, ui: &mut egui::Ui) {
        let r = self.roughness().unwrap_or(0.5);
        ui.label(format!("table channels at roughness {r:.2} over cos θ"));
        let n = 96;
        let samples: Vec<(f64, ltc_core::table::TableSample)> = (0..=n)
            .map(|i| {
                let c = i as f32 / n as f32;
                (f64::from(c), self.table.sample(r, c))
            })
            .collect();
        let channel = |name: &str, f: &dyn Fn(&ltc_core::table::TableSample) -> f32| {
            let pts: Vec<[f64; 2]> = samples.iter().map(|(c, s)| [*c, f64::from(f(s))]).collect();
            egui_plot::Line::new(name.to_owned(), egui_plot::PlotPoints::from(pts))
        };
        egui_plot::Plot::new("table plot")
            .height(170.0)
            .legend(egui_plot::Legend::default())
            .allow_scroll(false)
            .allow_drag(false)
            .allow_zoom(false)
            .show(ui, |p| {
                p.line(channel("m00", &|s| s.inv[0]));
                p.line(channel("m20", &|s| s.inv[1]));
                p.line(channel("m02", &|s| s.inv[2]));
                p.line(channel("m22", &|s| s.inv[3]));
                p.line(channel("norm", &|s| s.norm));
                p.line(channel("fresnel", &|s| s.fresnel));
            });
    }
}

fn horizon_name(h: HorizonMode) -> &'static str {
    match h {
        HorizonMode::Clip => "exact clip",
        HorizonMode::Sphere => "sphere (analytic)",
        HorizonMode::SphereTable => "sphere (table)",
    }
}

impl GpuState {
    fn new(render_state: egui_wgpu::RenderState, table: &LtcTable, version: u64) -> Result<Self, RenderError> {
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&errors);
        render_state.device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut v = sink.lock().unwrap_or_else(PoisonError::into_inner);
            if v.len() < 8 {
                v.push(e.to_string());
            }
        }));
        let renderer = Renderer::with_tables(
            &render_state.device,
            &render_state.queue,
            table,
            Some(ltc_core::defaults::disney_diffuse()),
        )?;
        Ok(Self { render_state, renderer, table: version, prepared: None, target: None, rendered: None, errors })
    }

    fn ensure_target(&mut self, size: (u32, u32)) {
        if self.target.as_ref().is_some_and(|t| (t.texture.width(), t.texture.height()) == size) {
            return;
        }
        let texture = self.render_state.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ltc demo viewport"),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let mut egui_renderer = self.render_state.renderer.write();
        let device = &self.render_state.device;
        let id = match &self.target {
            Some(old) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(device, &view, wgpu::FilterMode::Linear, old.id);
                old.id
            }
            None => egui_renderer.register_native_texture(device, &view, wgpu::FilterMode::Linear),
        };
        drop(egui_renderer);
        if let Some(old) = self.target.take() {
            old.texture.destroy();
        }
        self.target = Some(Target { texture, view, id });
        self.rendered = None;
    }
}

impl eframe::App for DemoApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.poll_bake(ui.ctx());
        egui::Panel::left("controls").resizable(true).default_size(320.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
        });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
    }
}
