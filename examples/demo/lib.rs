//! The interactive demo (`cargo run --release --example demo -- [scene.gltf]`): eframe with its
//! wgpu renderer; ltc-render draws the scene into an offscreen texture that egui shows in the
//! central panel (registered with egui-wgpu as a native texture), so the demo, the headless
//! example and the tests run the same [`Renderer::render`].
//!
//! * Camera: drag = orbit, right/middle drag or shift+drag = pan, scroll = zoom, double-click =
//!   back to the scene's camera.
//! * Lights: a click on a light's polygon (one of the scene's, or the demo light) selects it: it
//!   is outlined, and the side panel and the status line name it. Dragging a light moves it in
//!   the horizontal plane (world XZ) through the point grabbed, which stays under the pointer;
//!   ctrl+drag (⌘ on macOS) moves it vertically instead (switchable mid-drag); shift+drag
//!   still pans. A light made from emissive geometry moves with its mesh; a textured light's
//!   texture moves with it. The light must be visible to be picked (a light behind geometry is
//!   not), and drawn: emissive geometry always is, `EXT_lights_area` lights and the demo light
//!   with "draw light polygons". The side panel's "reset position" puts it back. Picking uses
//!   [`ltc_render::Camera::ray`] and [`pick::ray_polygon`].
//! * Views: LTC (GPU); Monte Carlo ground truth, accumulated progressively on the CPU at a
//!   reduced resolution ([`reference`](mod@reference)); relative error of the LTC (its Rust twin at the same
//!   points) against it, false colour with a colour bar and the mean and max.
//! * Side panel: material (it opens on the scene's first material; its roughness and metallic
//!   factors, and where a metallic-roughness texture multiplies them, the range of the
//!   effective values; "all materials" shows "mixed" and the range where they differ, and a
//!   slider moved there sets every material), the demo light (size,
//!   rotation, position, colour, intensity, vertex count, one/two-sided), horizon mode, table
//!   size (bake 16²/32²/64² with `ltc_fit::bake` in a background thread) and precision (f32, or
//!   values rounded to f16), a plot of the table's channels at the current roughness, the frame
//!   time with the resolution and the light count (GPU timestamp queries where the adapter has
//!   them, else the CPU side of the frame), as in every view's status line.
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
use glam::{Mat4, Vec3};
use light::LightParams;
use ltc_core::{EdgeMode, HorizonMode, LtcTable, ShadeOptions, TableBrdf};
use ltc_render::bvh::Bvh;
use ltc_render::{
    AreaLight, Camera, FrameStats, GpuScene, HdrImage, PbrMaterial, RenderError, RenderSettings, Renderer, Scene,
    Tonemap,
};
use pick::LightId;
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
    /// Monte Carlo passes after which the reference stops (default: [`reference::MAX_PASSES`]).
    pub max_passes: Option<u32>,
    /// Reference resolution divisor (the panel's pixels ÷ this; default 6).
    pub reference_divisor: Option<u32>,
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
    /// Translation of each [`Emitter`] (moved in the viewport).
    offsets: Vec<Vec3>,
}

impl SceneKey {
    /// Whether `other` differs from this key only in where things are (light drags): then
    /// `Renderer::update` moves them in the prepared scene instead of a new `prepare`.
    fn same_but_positions(&self, other: &Self) -> bool {
        let mut a = self.light;
        a.position = other.light.position;
        self.load == other.load
            && self.materials == other.materials
            && self.scene_lights == other.scene_lights
            && self.offsets.len() == other.offsets.len()
            && a == other.light
    }
}

/// What moves together when a scene light is dragged: one `EXT_lights_area` light, or every
/// light made from one emissive instance together with that instance (its geometry draws the
/// light, so it must follow).
#[derive(Clone, Debug, PartialEq)]
struct Emitter {
    lights: Vec<usize>,
    instance: Option<usize>,
}

/// A light being dragged: the constraint in use and where it started.
#[derive(Clone, Copy, Debug)]
struct Grab {
    light: LightId,
    /// Along world Y (ctrl+drag), else in the horizontal plane.
    vertical: bool,
    /// The grabbed point when this constraint started (the light's position was `start`).
    anchor: Vec3,
    /// What the constraint gave for the pointer at that moment.
    base: Vec3,
    start: Vec3,
}

/// Min and max of a metallic-roughness texture's G (roughness) and B (metallic) channels, in
/// 0..=1 (the texture is linear, glTF 2.0 §3.9.2).
#[derive(Clone, Copy, Debug, PartialEq)]
struct ChannelRange {
    roughness: (f32, f32),
    metallic: (f32, f32),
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
    /// Per material: the range of its metallic-roughness texture, if it has one.
    mr_ranges: Vec<Option<ChannelRange>>,
    scene_lights: bool,
    emitters: Vec<Emitter>,
    /// Scene light → its emitter.
    emitter_of: Vec<usize>,
    /// Per emitter: its translation.
    offsets: Vec<Vec3>,
    selected: Option<LightId>,
    hovered: Option<LightId>,
    grab: Option<Grab>,
    /// The scene's triangles, for picking (what hides a light), with the key they were built for.
    pick_bvh: Option<(SceneKey, Bvh)>,
    viewport_rect: egui::Rect,
    max_passes: u32,
    /// Lights of the scene the reference traces.
    reference_lights: usize,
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
    /// Shadow rays per pixel per light when shadows are on (`settings.shadows`).
    shadow_spp: u32,
    /// The shadow denoiser's à-trous iterations (0: none).
    shadow_denoise: u32,
    /// Still frames the shadows average at most (temporal accumulation; 1: none).
    shadow_accumulate: u32,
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
            mr_ranges: Vec::new(),
            scene_lights: true,
            emitters: Vec::new(),
            emitter_of: Vec::new(),
            offsets: Vec::new(),
            selected: None,
            hovered: None,
            grab: None,
            pick_bvh: None,
            viewport_rect: egui::Rect::NOTHING,
            max_passes: options.max_passes.unwrap_or(reference::MAX_PASSES),
            reference_lights: 0,
            light: LightParams::new(Vec3::new(0.0, 2.0, 0.0), 1.0),
            light_images: light::light_images(),
            scene_error: None,
            prepare_error: None,
            orbit: default_orbit,
            home: default_orbit,
            settings: RenderSettings { gpu_timing: true, ..RenderSettings::default() },
            view: options.view.unwrap_or(ViewMode::Ltc),
            error_range: 0.1,
            reference_divisor: options.reference_divisor.unwrap_or(6).clamp(1, 16),
            continuous: false,
            render_scale: 1.0,
            shadow_spp: 4,
            shadow_denoise: 3,
            shadow_accumulate: 64,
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
                // The first material, named, with its own values: not "all materials" showing
                // material 0's factors as if they were everyone's.
                self.material = (!scene.materials.is_empty()).then_some(0);
                self.mr_ranges = scene
                    .materials
                    .iter()
                    .map(|m| m.metallic_roughness_texture.and_then(|t| scene.textures.get(t)).and_then(channel_range))
                    .collect();
                (self.emitters, self.emitter_of) = emitters(&scene);
                self.offsets = vec![Vec3::ZERO; self.emitters.len()];
                self.selected = None;
                self.hovered = None;
                self.grab = None;
                self.pick_bvh = None;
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

    /// The roughness factor of the material being edited (material 0 when editing all).
    #[must_use]
    pub fn roughness(&self) -> Option<f32> {
        self.materials.get(self.material.unwrap_or(0)).map(|m| m.roughness)
    }

    /// The material the panel edits (`None` = all of them).
    #[must_use]
    pub fn selected_material(&self) -> Option<usize> {
        self.material
    }

    /// Chooses the material the panel edits (`None` = all of them; an index past the last is
    /// ignored).
    pub fn set_selected_material(&mut self, material: Option<usize>) {
        if material.is_none_or(|i| i < self.materials.len()) {
            self.material = material;
        }
    }

    /// The materials as edited.
    #[must_use]
    pub fn materials(&self) -> &[PbrMaterial] {
        &self.materials
    }

    /// The light picked in the viewport, if any.
    #[must_use]
    pub fn selected_light(&self) -> Option<LightId> {
        self.selected
    }

    /// The camera the viewport renders with.
    #[must_use]
    pub fn camera(&self) -> Camera {
        self.orbit.camera()
    }

    /// The viewport's rectangle in points (where the image is drawn; pointer events there
    /// orbit the camera or move lights).
    #[must_use]
    pub fn viewport_rect(&self) -> egui::Rect {
        self.viewport_rect
    }

    /// The scene as rendered: the loaded one with the material edits, the moved lights (and
    /// their emissive geometry) and the demo light (last, when enabled).
    ///
    /// # Errors
    /// When the demo light is degenerate, or a moved light lost its polygon to rounding.
    pub fn rendered_scene(&self) -> Result<Scene, String> {
        self.build_scene()
    }

    /// A light's name as the UI shows it.
    #[must_use]
    pub fn light_name(&self, id: LightId) -> String {
        match id {
            LightId::Demo => "demo light".to_owned(),
            LightId::Scene(i) => match self.base.lights.get(i) {
                Some(l) if !l.name.is_empty() => l.name.clone(),
                _ => format!("light {i}"),
            },
        }
    }

    /// The light under a pointer position (points), nearest first; `None` when the nearest
    /// polygon is hidden by geometry, or nothing drawn is there. See the crate docs for what
    /// can be picked.
    pub fn pick(&mut self, pos: egui::Pos2) -> Option<LightId> {
        let (o, d) = self.pointer_ray(pos)?;
        let lights = self.pickable_lights();
        let (id, t) = pick::nearest(o, d, lights.iter().map(|(id, l)| (*id, &l.light.polygon)))?;
        let key = self.scene_key();
        if self.pick_bvh.as_ref().is_none_or(|(k, _)| *k != key) {
            let scene = self.build_scene().ok()?;
            self.pick_bvh = Some((key, Bvh::new(&scene)));
        }
        let bvh = &self.pick_bvh.as_ref()?.1;
        // Emissive geometry is coplanar with its own light: a tie is the light's.
        let hidden = bvh.occluded(o, d, t * (1.0 - 1e-4) - 1e-5);
        (!hidden).then_some(id)
    }

    /// The primary ray through a pointer position (points) of the viewport.
    fn pointer_ray(&self, pos: egui::Pos2) -> Option<(Vec3, Vec3)> {
        let (w, h) = self.viewport_px;
        let r = self.viewport_rect;
        if w == 0 || h == 0 || !r.is_positive() {
            return None;
        }
        let px = glam::Vec2::new((pos.x - r.min.x) / r.width() * w as f32, (pos.y - r.min.y) / r.height() * h as f32);
        Some(self.orbit.camera().ray(px, w, h))
    }

    /// The lights as rendered that the viewport can pick: drawn ones (emissive geometry draws
    /// itself; the others need "draw light polygons").
    fn pickable_lights(&self) -> Vec<(LightId, AreaLight)> {
        let mut out = Vec::new();
        if self.scene_lights {
            for (i, l) in self.base.lights.iter().enumerate() {
                if !l.visible || self.settings.show_lights {
                    let off = self.emitter_of.get(i).and_then(|&g| self.offsets.get(g)).copied().unwrap_or(Vec3::ZERO);
                    if let Ok(moved) = pick::translated(l, off) {
                        out.push((LightId::Scene(i), moved));
                    }
                }
            }
        }
        if self.light.enabled
            && self.settings.show_lights
            && let Ok(l) = self.light.area_light()
        {
            out.push((LightId::Demo, l));
        }
        out
    }

    /// Where a light is: the demo light's centre, or a scene light's translation.
    fn light_position(&self, id: LightId) -> Vec3 {
        match id {
            LightId::Demo => self.light.position,
            LightId::Scene(i) => {
                self.emitter_of.get(i).and_then(|&g| self.offsets.get(g)).copied().unwrap_or(Vec3::ZERO)
            }
        }
    }

    fn set_light_position(&mut self, id: LightId, p: Vec3) {
        match id {
            LightId::Demo => self.light.position = p,
            LightId::Scene(i) => {
                if let Some(o) = self.emitter_of.get(i).and_then(|&g| self.offsets.get_mut(g)) {
                    *o = p;
                }
            }
        }
    }

    /// The moved light's polygon as rendered.
    fn light_polygon(&self, id: LightId) -> Option<ltc_core::Polygon> {
        match id {
            LightId::Demo => self.light.area_light().ok().map(|l| l.light.polygon),
            LightId::Scene(i) => {
                let l = self.base.lights.get(i)?;
                pick::translated(l, self.light_position(id)).ok().map(|l| l.light.polygon)
            }
        }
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
            offsets: self.offsets.clone(),
        }
    }

    fn build_scene(&self) -> Result<Scene, String> {
        let mut s = self.base.clone();
        s.materials.clone_from(&self.materials);
        for (e, &off) in self.emitters.iter().zip(&self.offsets) {
            if off == Vec3::ZERO {
                continue;
            }
            for &i in &e.lights {
                let name = self.light_name(LightId::Scene(i));
                s.lights[i] =
                    pick::translated(&s.lights[i], off).map_err(|err| format!("moved light {name}: {err}"))?;
            }
            if let Some(inst) = e.instance.and_then(|k| s.instances.get_mut(k)) {
                inst.transform = Mat4::from_translation(off) * inst.transform;
            }
        }
        if !self.scene_lights {
            s.lights.clear();
        }
        if self.light.enabled {
            let mut light = self.light.area_light().map_err(|e| format!("demo light: {e}"))?;
            let textured = self.light.textured && light.shape.is_none();
            if let Some(image) = textured.then(|| self.light_images.get(self.light.texture)).flatten() {
                let index = s.add_light_image(image.clone());
                light = light.with_texture(index);
            }
            s.add_light(light);
        }
        Ok(s)
    }

    /// Whether still shadows are converging over frames (temporal accumulation not yet full):
    /// the view renders again, frame after frame.
    fn shadows_accumulating(&self) -> bool {
        self.settings.shadows.is_some_and(|s| {
            self.stats.as_ref().is_some_and(|st| st.shadow_frames > 0 && st.shadow_frames < s.accumulate)
        })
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
        // Shadows need the scene's BVH in the prepared scene, made from the scene itself.
        let needs_bvh =
            settings.shadows.is_some() && self.gpu.as_ref()?.prepared.as_ref().is_some_and(|(_, p)| !p.has_shadows());
        let needs_scene = self.gpu.as_ref()?.prepared.as_ref().is_none_or(|(k, _)| *k != key)
            || self.gpu.as_ref()?.table != table_version
            || needs_bvh;
        let scene = if needs_scene { Some(self.build_scene()) } else { None };
        let table = Arc::clone(&self.table);
        let continuous = self.continuous || self.shadows_accumulating();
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
        match &scene {
            Some(Ok(scene)) => {
                // A drag moves lights and instances: update the prepared scene in place (no mesh,
                // material or pyramid upload); anything else prepares it again.
                let moved = match &mut gpu.prepared {
                    Some((k, p)) if k.same_but_positions(&key) => {
                        gpu.renderer.update(p, scene).is_ok().then(|| *k = key.clone()).is_some()
                    }
                    _ => false,
                };
                if moved {
                    self.prepare_error = None;
                } else {
                    match gpu.renderer.prepare(scene) {
                        Ok(p) => {
                            gpu.prepared = Some((key.clone(), p));
                            self.prepare_error = None;
                        }
                        Err(e) => self.prepare_error = Some(e.to_string()),
                    }
                }
            }
            Some(Err(e)) => self.prepare_error = Some(e.clone()),
            None => {}
        }
        if let (Some(Ok(scene)), Some((_, p))) = (&scene, &mut gpu.prepared)
            && settings.shadows.is_some()
            && !p.has_shadows()
            && let Err(e) = gpu.renderer.prepare_shadows(p, scene)
        {
            self.prepare_error = Some(e.to_string());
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
                self.reference_lights = scene.lights.len();
                self.reference.submit(Job {
                    scene: Arc::new(scene),
                    camera: self.orbit.camera(),
                    width: size.0,
                    height: size.1,
                    options: ShadeOptions { horizon: self.settings.horizon, edge: self.settings.edge },
                    table: Arc::clone(&self.table),
                    show_lights: self.settings.show_lights,
                    background: self.settings.background,
                    max_passes: self.max_passes,
                    // The key holds `settings.shadows`: toggling shadows restarts the accumulation.
                    shadows: self.settings.shadows.is_some(),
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
        let ppp = ui.ctx().pixels_per_point();
        let k = ppp * self.render_scale;
        let size = ((rect.width() * k).round().max(0.0) as u32, (rect.height() * k).round().max(0.0) as u32);
        self.viewport_px = size;
        self.viewport_rect = rect;
        self.pointer_input(ui, &response, rect.height());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::BLACK);
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        let ltc = self.render_gpu(size);
        if self.shadows_accumulating() {
            ui.ctx().request_repaint();
        }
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
        self.draw_light_outlines(&painter, rect);
        if response.hovered() {
            let hint = "drag a light: move it in XZ · ctrl+drag: up/down · drag elsewhere: orbit · \
                        shift/right drag: pan · scroll: zoom · double-click: reset view";
            let galley = painter.layout(
                hint.to_owned(),
                egui::FontId::proportional(11.0),
                Color32::from_gray(200),
                rect.width() - 16.0,
            );
            let at = egui::pos2(rect.left() + 8.0, rect.bottom() - 8.0 - galley.size().y);
            painter.rect_filled(
                egui::Rect::from_min_size(at, galley.size()).expand(3.0),
                3.0,
                Color32::from_black_alpha(150),
            );
            painter.galley(at, galley, Color32::from_gray(200));
        }
        let mut lines = vec![self.status_line()];
        if let Some(id) = self.selected {
            lines[0] += &format!("\nselected: {}", self.light_name(id));
        }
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
            let text = drawable(ui.ctx(), &egui::FontFamily::Monospace, l);
            let galley = painter.layout(text, egui::FontId::monospace(12.0), color, rect.width() - 16.0);
            let r = egui::Rect::from_min_size(pos, galley.size()).expand(3.0);
            painter.rect_filled(r, 3.0, Color32::from_black_alpha(160));
            pos.y += galley.size().y + 8.0;
            painter.galley(r.min + Vec2::splat(3.0), galley, color);
        }
    }

    /// The LTC frame: resolution, lights, and its time (GPU timestamps, else the CPU side).
    fn frame_summary(&self) -> String {
        let (w, h) = self.viewport_px;
        let Some(s) = &self.stats else { return format!("{w}×{h} · no frame yet") };
        let time = match &s.gpu {
            Some(g) => format!(
                "GPU {:.2} ms (shading {:.2}, tone map {:.2}) · CPU {:.2} ms",
                g.total_ms(),
                g.shading_ms,
                g.tonemap_ms,
                s.cpu_ms
            ),
            None => format!("CPU {:.2} ms (no GPU timestamps)", s.cpu_ms),
        };
        format!("{w}×{h} · {} lights · {time}", s.lights)
    }

    fn status_line(&self) -> String {
        match self.view {
            ViewMode::Ltc => format!("LTC · {}", self.frame_summary()),
            ViewMode::GroundTruth | ViewMode::Error => {
                let head = match &self.reference_view {
                    Some(v) => {
                        let i = &v.images;
                        let what =
                            if self.view == ViewMode::GroundTruth { "Monte Carlo" } else { "LTC vs Monte Carlo" };
                        let lights = self.reference_lights;
                        let mut s = format!(
                            "{what} · {}×{} · {lights} lights · {} samples/pixel/light ({} passes, {:.0} ms/pass)",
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
                };
                format!("{head}\nLTC frame {}", self.frame_summary())
            }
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

    /// Pointer input of the viewport: picking and dragging lights, else the camera.
    fn pointer_input(&mut self, ui: &egui::Ui, response: &egui::Response, height: f32) {
        let (pressed, down, origin, latest, mods) = ui.input(|i| {
            (
                i.pointer.primary_pressed(),
                i.pointer.primary_down(),
                i.pointer.press_origin(),
                i.pointer.latest_pos(),
                i.modifiers,
            )
        });
        let vertical = mods.command || mods.ctrl;
        if pressed && response.hovered() && !mods.shift {
            self.grab = None;
            if let Some(p) = origin
                && let Some(id) = self.pick(p)
            {
                self.selected = Some(id);
                self.grab = self.start_grab(id, p, vertical);
            }
        }
        if let Some(g) = self.grab {
            // Also on the release frame: the release's position is the drag's last.
            if let Some(p) = latest {
                self.drag_light(g, p, vertical);
            }
            if !down {
                self.grab = None;
            }
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
            return;
        }
        if response.clicked() && origin.is_some_and(|p| self.pick(p).is_none()) {
            self.selected = None; // a click on nothing
        }
        self.hovered = None;
        if response.hovered()
            && !down
            && let Some(p) = latest
        {
            self.hovered = self.pick(p);
            if self.hovered.is_some() {
                ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
            }
        }
        self.camera_input(ui, response, height);
    }

    /// Starts dragging `id` grabbed at the pointer position `p`.
    fn start_grab(&self, id: LightId, p: egui::Pos2, vertical: bool) -> Option<Grab> {
        let (o, d) = self.pointer_ray(p)?;
        let polygon = self.light_polygon(id)?;
        let t = pick::ray_polygon(o, d, &polygon)?;
        let anchor = o + t * d;
        let start = self.light_position(id);
        let base = Self::constrained(o, d, anchor, vertical)?;
        Some(Grab { light: id, vertical, anchor, base, start })
    }

    /// The point a constraint gives for a pointer ray: on the horizontal plane through
    /// `anchor`, or on the vertical line through it.
    fn constrained(o: Vec3, d: Vec3, anchor: Vec3, vertical: bool) -> Option<Vec3> {
        if vertical {
            pick::ray_vertical_line(o, d, anchor).map(|y| Vec3::new(anchor.x, y, anchor.z))
        } else {
            pick::ray_horizontal_plane(o, d, anchor.y)
        }
    }

    /// Moves the grabbed light so that the grabbed point follows the pointer at `p`.
    fn drag_light(&mut self, g: Grab, p: egui::Pos2, vertical: bool) {
        let Some((o, d)) = self.pointer_ray(p) else { return };
        let mut g = g;
        if vertical != g.vertical {
            // Ctrl went down or up mid-drag: carry on from here with the other constraint.
            let moved = self.light_position(g.light) - g.start;
            let anchor = g.anchor + moved;
            match Self::constrained(o, d, anchor, vertical) {
                Some(base) => {
                    g = Grab { light: g.light, vertical, anchor, base, start: self.light_position(g.light) };
                    self.grab = Some(g);
                }
                None => return,
            }
        }
        // Grazing rays are ignored, and a move is bounded by a few scene sizes (a ray close
        // to the plane's horizon would fling the light away).
        let Some(q) = Self::constrained(o, d, g.anchor, g.vertical) else { return };
        let (lo, hi) = self.base.bounds();
        let limit = 4.0 * (hi - lo).length().max(1.0);
        let delta = (q - g.base).clamp_length_max(limit);
        self.set_light_position(g.light, g.start + delta);
    }

    /// Outlines the selected light (and, thinner, the one under the pointer).
    fn draw_light_outlines(&self, painter: &egui::Painter, rect: egui::Rect) {
        let (w, h) = self.viewport_px;
        if w == 0 || h == 0 {
            return;
        }
        let vp = self.orbit.camera().view_proj(w as f32 / h as f32);
        let outline = |id: LightId, stroke: egui::Stroke| {
            let Some(polygon) = self.light_polygon(id) else { return };
            let mut pts = Vec::with_capacity(polygon.len());
            for v in polygon.vertices() {
                let c = vp * v.extend(1.0);
                if c.w <= 1e-4 {
                    return; // a vertex behind the eye: no outline rather than a wrong one
                }
                let n = c.truncate() / c.w;
                pts.push(egui::pos2(
                    rect.min.x + 0.5 * (n.x + 1.0) * rect.width(),
                    rect.min.y + 0.5 * (1.0 - n.y) * rect.height(),
                ));
            }
            painter.add(egui::Shape::closed_line(pts.clone(), egui::Stroke::new(stroke.width + 2.0, Color32::BLACK)));
            painter.add(egui::Shape::closed_line(pts, stroke));
        };
        if let Some(id) = self.hovered.filter(|h| Some(*h) != self.selected) {
            outline(id, egui::Stroke::new(1.0, Color32::from_gray(220)));
        }
        if let Some(id) = self.selected {
            outline(id, egui::Stroke::new(2.0, Color32::from_rgb(255, 200, 40)));
        }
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
        let p = &egui::FontFamily::Proportional;
        ui.label(format!(
            "{}: {} instances, {} materials, {} lights",
            drawable(ui.ctx(), p, &s.name),
            s.instances.len(),
            s.materials.len(),
            s.lights.len()
        ));
        if let Some(e) = &self.scene_error {
            ui.colored_label(Color32::from_rgb(255, 110, 100), drawable(ui.ctx(), p, e));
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
        let mut shadows = self.settings.shadows.is_some();
        ui.horizontal(|ui| {
            ui.checkbox(&mut shadows, "area-light shadows").on_hover_text(
                "the ratio estimator (Heitz et al. 2018) with shadow rays through the scene's BVH, for convex \
                 polygon and shape lights (hard shadows for point lights), its sums denoised by an à-trous \
                 filter and averaged over still frames",
            );
            ui.add_enabled(
                shadows,
                egui::Slider::new(&mut self.shadow_spp, 1..=64).logarithmic(true).text("rays / pixel / light"),
            );
        });
        ui.add_enabled(
            shadows,
            egui::Slider::new(&mut self.shadow_denoise, 0..=ltc_render::Shadows::MAX_DENOISE)
                .text("denoiser iterations"),
        );
        ui.horizontal(|ui| {
            ui.add_enabled(
                shadows,
                egui::Slider::new(&mut self.shadow_accumulate, 1..=256).logarithmic(true).text("still frames averaged"),
            )
            .on_hover_text("temporal accumulation: while nothing moves, each frame's shadow rays join the mean");
            if shadows && let Some(s) = &self.stats {
                ui.label(format!("{} so far", s.shadow_frames));
            }
        });
        self.settings.shadows = shadows.then_some(ltc_render::Shadows {
            samples_per_pixel: self.shadow_spp,
            denoise: self.shadow_denoise,
            seed: 0,
            accumulate: self.shadow_accumulate,
        });
        let mut ratio = self.settings.debug_view == ltc_render::DebugView::ShadowRatio;
        ui.add_enabled(shadows, egui::Checkbox::new(&mut ratio, "show the visible fraction"))
            .on_hover_text("shadowed over unshadowed reflected light: 0 in umbrae, 1 where nothing is shadowed");
        self.settings.debug_view =
            if ratio && shadows { ltc_render::DebugView::ShadowRatio } else { ltc_render::DebugView::Full };
        if shadows && self.view != ViewMode::Ltc {
            ui.label("ground truth and error: shadowed too (polygon and shape lights)").on_hover_text(
                "the ground truth traces a shadow ray per sample; the LTC twin is shade() × the ratio \
                 estimator's visible fraction, its sums averaged over the passes. Both shadow polygon and \
                 shape lights (disks, spheres, lines, tubes), so the error view compares two shadowed \
                 images, as the GPU's LTC view is (point lights are in neither reference view)",
            );
        }
        ui.checkbox(&mut self.continuous, "render every frame (for timing)");
        let timing = self.gpu.as_ref().is_some_and(|g| g.renderer.has_gpu_timing());
        ui.add_enabled(timing, egui::Checkbox::new(&mut self.settings.gpu_timing, "GPU timestamps"))
            .on_disabled_hover_text("the adapter has no timestamp queries");
        if let Some(s) = &self.stats {
            let (w, h) = self.viewport_px;
            let t = s.gpu.as_ref().map_or_else(|| "n/a".to_owned(), |g| format!("{:.2} ms", g.total_ms()));
            ui.label(format!(
                "frame {w}×{h} · {} lights · GPU {t} · CPU {:.2} ms · {} draws",
                s.lights, s.cpu_ms, s.draws
            ));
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
        let ctx = ui.ctx().clone();
        let name = |m: Option<usize>, mats: &[PbrMaterial]| match m {
            None => format!("all materials ({})", mats.len()),
            Some(i) => format!("{i}: {}", drawable(&ctx, &egui::FontFamily::Proportional, &mats[i].name)),
        };
        // Long glTF names are shortened in the button (the list shows them whole), which would
        // otherwise squeeze the label into a column of letters.
        let full = name(self.material, &self.materials);
        let short =
            if full.chars().count() > 34 { format!("{}…", full.chars().take(33).collect::<String>()) } else { full };
        egui::ComboBox::from_label("edit").selected_text(short).show_ui(ui, |ui| {
            ui.selectable_value(&mut self.material, None, name(None, &self.materials));
            for i in 0..self.materials.len() {
                ui.selectable_value(&mut self.material, Some(i), name(Some(i), &self.materials));
            }
        });
        let targets: Vec<usize> = match self.material {
            Some(i) if i < self.materials.len() => vec![i],
            _ => (0..self.materials.len()).collect(),
        };
        let values =
            |f: &dyn Fn(&PbrMaterial) -> f32| -> Vec<f32> { targets.iter().map(|&i| f(&self.materials[i])).collect() };
        let roughness = factor_slider(ui, "roughness", &values(&|m| m.roughness), 0.0..=1.0);
        let metallic = factor_slider(ui, "metallic", &values(&|m| m.metallic), 0.0..=1.0);
        let f0 = factor_slider(ui, "dielectric F0", &values(&|m| m.dielectric_f0), 0.0..=0.2);
        // Base colour: the common one, or the mean where they differ (and say so).
        let colors: Vec<glam::Vec4> = targets.iter().map(|&i| self.materials[i].base_color).collect();
        let mean = colors.iter().copied().sum::<glam::Vec4>() / colors.len() as f32;
        let mixed_color = colors.iter().any(|c| *c != colors[0]);
        let shown = if mixed_color { mean } else { colors[0] };
        let mut rgb = [shown.x, shown.y, shown.z];
        let color = ui
            .horizontal(|ui| {
                let changed = ui.color_edit_button_rgb(&mut rgb).changed();
                ui.label(if mixed_color { "base colour (linear; mixed, mean shown)" } else { "base colour (linear)" });
                changed
            })
            .inner;
        for &i in &targets {
            let m = &mut self.materials[i];
            if let Some(v) = roughness {
                m.roughness = v;
            }
            if let Some(v) = metallic {
                m.metallic = v;
            }
            if let Some(v) = f0 {
                m.dielectric_f0 = v;
            }
            if color {
                m.base_color = glam::Vec4::new(rgb[0], rgb[1], rgb[2], m.base_color.w);
            }
        }
        // What the shading sees: factor × texture where there is one (glTF 2.0 §3.9.2).
        let textured: Vec<usize> = targets.iter().copied().filter(|&i| self.mr_ranges[i].is_some()).collect();
        let effective = |f: &EffectiveRange<'_>| {
            let ranges: Vec<(f32, f32)> = targets.iter().map(|&i| f(&self.materials[i], self.mr_ranges[i])).collect();
            let lo = ranges.iter().map(|r| r.0).fold(f32::INFINITY, f32::min);
            let hi = ranges.iter().map(|r| r.1).fold(f32::NEG_INFINITY, f32::max);
            range_text((lo, hi))
        };
        let scaled = |f: f32, (lo, hi): (f32, f32)| ((f * lo).clamp(0.0, 1.0), (f * hi).clamp(0.0, 1.0));
        let rough = effective(&|m, r| r.map_or((m.roughness, m.roughness), |r| scaled(m.roughness, r.roughness)));
        let metal = effective(&|m, r| r.map_or((m.metallic, m.metallic), |r| scaled(m.metallic, r.metallic)));
        let note = if textured.is_empty() {
            (targets.len() > 1)
                .then(|| format!("roughness {rough} · metallic {metal} over {} materials", targets.len()))
        } else if targets.len() == 1 {
            Some(format!(
                "factors × its metallic-roughness texture (G = roughness, B = metallic):\n\
                 effective roughness {rough} · metallic {metal}"
            ))
        } else {
            Some(format!(
                "effective roughness {rough} · metallic {metal} over {} materials ({} with a \
                 metallic-roughness texture, which the factors multiply)",
                targets.len(),
                textured.len()
            ))
        };
        if let Some(n) = note {
            ui.label(RichText::new(n).small());
        }
    }

    fn light_section(&mut self, ui: &mut egui::Ui) {
        match self.selected {
            Some(id) => {
                let name = drawable(ui.ctx(), &egui::FontFamily::Proportional, &self.light_name(id));
                ui.label(RichText::new(format!("selected: {name}")).strong());
                let p = self.light_position(id);
                let what = if id == LightId::Demo { "centre" } else { "moved by" };
                ui.label(RichText::new(format!("{what} ({:.2}, {:.2}, {:.2})", p.x, p.y, p.z)).small());
                ui.horizontal(|ui| {
                    if id != LightId::Demo && ui.button("reset position").clicked() {
                        self.set_light_position(id, Vec3::ZERO);
                    }
                    if ui.button("deselect").clicked() {
                        self.selected = None;
                    }
                });
            }
            None => {
                ui.label(RichText::new("click a light in the viewport to select it").small());
            }
        }
        ui.label(RichText::new("drag a light: move it in XZ · ctrl+drag: up/down").small());
        ui.checkbox(&mut self.scene_lights, format!("the scene's {} lights", self.base.lights.len()));
        ui.checkbox(&mut self.light.enabled, "demo light");
        let l = &mut self.light;
        ui.add_enabled_ui(l.enabled, |ui| {
            egui::ComboBox::from_label("shape").selected_text(l.shape.name()).show_ui(ui, |ui| {
                for s in crate::light::LightShape::ALL {
                    ui.selectable_value(&mut l.shape, s, s.name());
                }
            });
            let polygon = l.shape == crate::light::LightShape::Polygon;
            ui.add_enabled(
                polygon,
                egui::Slider::new(&mut l.vertices, 3..=ltc_core::MAX_VERTICES).text("vertices (4 = rectangle)"),
            );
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
            ui.add_enabled(polygon, egui::Checkbox::new(&mut l.textured, "textured"))
                .on_hover_text("radiance × a light texture, prefiltered (Heitz et al. 2016 §5.3); polygons only");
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

/// The emitters of a scene (see [`Emitter`]) and each light's emitter. A light made from
/// emissive geometry is found by making the instance's lights again with the loader's
/// [`ltc_render::gltf_scene::emissive_lights`] and matching polygons exactly (the same f32
/// computation gives the same vertices).
fn emitters(scene: &Scene) -> (Vec<Emitter>, Vec<usize>) {
    let mut owner: Vec<Option<usize>> = vec![None; scene.lights.len()];
    for (k, inst) in scene.instances.iter().enumerate() {
        let (Some(mat), Some(mesh)) = (scene.materials.get(inst.material), scene.meshes.get(inst.mesh)) else {
            continue;
        };
        if mat.emissive.max_element() <= 0.0 || mat.emissive.is_nan() {
            continue;
        }
        for pl in ltc_render::gltf_scene::emissive_lights(mesh, inst.transform, mat.emissive, mat.double_sided) {
            let found = scene
                .lights
                .iter()
                .enumerate()
                .position(|(i, l)| owner[i].is_none() && !l.visible && l.light.polygon == pl.polygon);
            if let Some(i) = found {
                owner[i] = Some(k);
            }
        }
    }
    let mut emitters: Vec<Emitter> = Vec::new();
    let mut of_instance = std::collections::HashMap::new();
    let emitter_of = owner
        .iter()
        .map(|o| match o {
            Some(k) => *of_instance.entry(*k).or_insert_with(|| {
                emitters.push(Emitter { lights: Vec::new(), instance: Some(*k) });
                emitters.len() - 1
            }),
            None => {
                emitters.push(Emitter { lights: Vec::new(), instance: None });
                emitters.len() - 1
            }
        })
        .collect::<Vec<usize>>();
    for (i, &e) in emitter_of.iter().enumerate() {
        emitters[e].lights.push(i);
    }
    (emitters, emitter_of)
}

/// A material's effective range of one factor, given its texture's channel ranges.
type EffectiveRange<'a> = dyn Fn(&PbrMaterial, Option<ChannelRange>) -> (f32, f32) + 'a;

/// The G and B ranges of a metallic-roughness texture (`None` if it has no pixels).
fn channel_range(t: &ltc_render::Texture) -> Option<ChannelRange> {
    let mut r = (u8::MAX, u8::MIN);
    let mut m = (u8::MAX, u8::MIN);
    for p in t.rgba8.chunks_exact(4) {
        r = (r.0.min(p[1]), r.1.max(p[1]));
        m = (m.0.min(p[2]), m.1.max(p[2]));
    }
    let unit = |(lo, hi): (u8, u8)| (f32::from(lo) / 255.0, f32::from(hi) / 255.0);
    (r.0 <= r.1).then(|| ChannelRange { roughness: unit(r), metallic: unit(m) })
}

/// A factor slider over one or many materials' values: shows the common value, or "mixed" (at
/// their mean) when they differ; returns the new value when it was moved.
fn factor_slider(ui: &mut egui::Ui, label: &str, values: &[f32], range: std::ops::RangeInclusive<f32>) -> Option<f32> {
    let (lo, hi) = min_max(values.iter().copied())?;
    let mixed = hi > lo;
    let shown = if mixed { values.iter().sum::<f32>() / values.len() as f32 } else { lo };
    let mut v = shown;
    let slider = egui::Slider::new(&mut v, range).text(label).custom_formatter(move |x, _| {
        if mixed && (x as f32 - shown).abs() < 1e-6 { "mixed".to_owned() } else { format!("{x:.3}") }
    });
    let changed = ui.add(slider).changed() && v != shown;
    changed.then_some(v)
}

fn min_max(values: impl Iterator<Item = f32>) -> Option<(f32, f32)> {
    values.fold(None, |acc, v| Some(acc.map_or((v, v), |(lo, hi): (f32, f32)| (lo.min(v), hi.max(v)))))
}

fn range_text((lo, hi): (f32, f32)) -> String {
    if hi - lo < 5e-4 { format!("{lo:.3}") } else { format!("{lo:.3}–{hi:.3}") }
}

/// `s` with the characters the UI's fonts cannot draw replaced (names and messages come from
/// glTF files: egui would draw tofu, or panic under egui_kittest's test policy).
fn drawable(ctx: &egui::Context, family: &egui::FontFamily, s: &str) -> String {
    let font = egui::FontId::new(12.0, family.clone());
    ctx.fonts_mut(|f| {
        if f.has_glyphs(&font, s) {
            return s.to_owned();
        }
        let mut out = String::with_capacity(s.len());
        for c in s.chars() {
            if c.is_control() || f.has_glyph(&font, c) {
                out.push(c);
            } else {
                out.push_str(match c {
                    '→' | '⇒' => "->",
                    '←' | '⇐' => "<-",
                    '↔' => "<->",
                    '—' | '–' | '−' => "-",
                    '…' => "...",
                    _ => "?",
                });
            }
        }
        out
    })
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
