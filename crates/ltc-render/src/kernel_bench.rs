//! Bench support: the WGSL shading-kernel benchmark (`shaders/kernel_bench.wgsl` after
//! `ltc.wgsl` and `shaders/paper.wgsl`). One compute pass shades `cases.len()` stored points,
//! each lit by the one light of the light buffer, through one [`KernelVariant`]; its GPU time comes
//! from timestamp queries. `cargo bench -p ltc-render --bench kernel` interleaves the variants in
//! rounds and prints each as a ratio to the paper's quad shader and to a point light.

use crate::gpu::GpuLight;
use crate::lighting::LtcLighting;
use crate::timing::GpuTimer;
use crate::{LightTextureFetch, PipelineKey, RenderError};
use bytemuck::{Pod, Zeroable};
use ltc_core::{EdgeMode, HorizonMode};
use wgpu::util::DeviceExt;

/// `paper.wgsl`: the paper's quad shader (bench baseline; twin of `ltc_core::testing::paper`).
pub const PAPER_WGSL: &str = include_str!("../shaders/paper.wgsl");
/// `kernel_bench.wgsl`: the benchmark kernel.
pub const KERNEL_BENCH_WGSL: &str = include_str!("../shaders/kernel_bench.wgsl");

/// The composed benchmark source: `ltc.wgsl + paper.wgsl + kernel_bench.wgsl`, the general
/// path's polygon buffers at the 4-vertex class (as the renderer composes them for quads).
#[must_use]
pub fn source() -> String {
    source_for(4)
}

/// [`source`] with the general path's buffers of the class of `max_vertices`.
#[must_use]
pub fn source_for(max_vertices: usize) -> String {
    crate::shaders::compose_for(&format!("{PAPER_WGSL}\n{KERNEL_BENCH_WGSL}"), max_vertices)
}

/// Cases for the bench: `points` and `materials` (zipped, cycled) repeated to `n` with seeded
/// jitter of the positions (±5 cm in the floor plane), so that no two cases are equal.
#[must_use]
pub fn cases_from(points: &[ltc_core::ShadingPoint], materials: &[ltc_core::Material], n: usize) -> Vec<BenchCase> {
    let mut r = ltc_core::rng::Pcg32::new(5, 9);
    (0..n)
        .map(|i| {
            let (p, m) = (&points[i % points.len()], &materials[i % materials.len()]);
            let jitter = glam::Vec3::new(r.next_f64() as f32 - 0.5, 0.0, r.next_f64() as f32 - 0.5) * 0.1;
            let q = p.position + jitter;
            BenchCase {
                position: [q.x, q.y, q.z, 0.0],
                normal: [p.normal.x, p.normal.y, p.normal.z, 0.0],
                view: [p.view.x, p.view.y, p.view.z, m.roughness],
                base_color: [m.base_color.x, m.base_color.y, m.base_color.z, m.metallic],
            }
        })
        .collect()
}

/// One row of [`standard_table`].
#[derive(Clone, Debug)]
pub struct KernelRow {
    /// What it evaluates.
    pub name: &'static str,
    /// ns per evaluation (fastest round).
    pub ns: f64,
    /// Median over rounds of the ratio to the point light in the same round.
    pub vs_point: f64,
    /// Median over rounds of the ratio to the paper's shader in the same round.
    pub vs_paper: f64,
    /// Median over rounds of the ratio to ltc's default convex-quad path on the quad in the same
    /// round (what a shape light's cost is measured against).
    pub vs_quad: f64,
}

/// How [`standard_table`] runs.
#[derive(Clone, Copy, Debug)]
pub struct TableRun {
    /// Interleaved rounds after the warm-up pass.
    pub rounds: usize,
    /// Copies of each row's light lighting every case (see [`standard_table`]).
    pub lights_per_case: usize,
}

/// The standard table of the kernel bench (`cargo bench -p ltc-render --bench kernel`,
/// `ltc-report --gpu`): point light, the paper's shader and ltc's paths on `quad`, ltc's
/// convex-quad path on `triangle`, and the shape path on a disk of the quad's area in its plane,
/// a sphere, a tube and a line at its centre and the disk straddling the cases' horizon
/// ([`shape_lights`]), each with only its kind's code compiled in, and the disk again with all
/// four kinds' code (a scene with every kind) and with the ellipses' too; the disk's
/// area-preserving octagon through the general path ([`octagon_light`], what the true disk
/// replaces); `run.rounds` interleaved rounds after a warm-up
/// pass of each. Each case is lit by `run.lights_per_case` copies of its row's light: with 1, the
/// per-case work (reading the case, ltc's table lookup, writing the sum) is in every evaluation;
/// with more it is shared among them, as a frame shares it among a pixel's lights.
///
/// # Errors
/// As [`KernelBench::new`] and [`KernelBench::time`].
pub fn standard_table(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    lighting: &mut LtcLighting,
    cases: &[BenchCase],
    quad: &ltc_core::PolygonLight,
    triangle: &ltc_core::PolygonLight,
    run: TableRun,
) -> Result<Vec<KernelRow>, RenderError> {
    let TableRun { rounds, lights_per_case } = run;
    let clip = HorizonMode::Clip;
    let poly = EdgeMode::Polynomial;
    // (name, variant, light: 0 quad, 1 triangle, 2.. the shapes of `shape_lights`)
    let (sampler, exact) = (LightTextureFetch::Sampler, LightTextureFetch::Exact);
    let rows: [(&'static str, KernelVariant, usize); 20] = [
        ("point light (GGX + Lambert)", KernelVariant::Point, 0),
        ("paper's quad shader (`paper.wgsl`)", KernelVariant::Paper, 0),
        ("ltc convex-quad path, clip, polynomial edges (default)", KernelVariant::ConvexQuad(clip, poly), 0),
        ("ltc convex-quad path, clip, atan2 edges", KernelVariant::ConvexQuad(clip, EdgeMode::Exact), 0),
        ("ltc convex-quad path, clip, fast edges", KernelVariant::ConvexQuad(clip, EdgeMode::Fast), 0),
        (
            "ltc convex-quad path, sphere table + fast edges",
            KernelVariant::ConvexQuad(HorizonMode::SphereTable, EdgeMode::Fast),
            0,
        ),
        ("ltc general path, clip, polynomial, buffers 9/6", KernelVariant::General(clip, poly), 0),
        ("ltc general path, clip, polynomial, buffers 36/24", KernelVariant::General16(clip, poly), 0),
        ("ltc convex-quad path on the triangle, clip, polynomial", KernelVariant::ConvexQuad(clip, poly), 1),
        ("ltc shape path: disk of the quad's area, clip", KernelVariant::Shape(clip, poly, ShapeKinds::One), 2),
        ("ltc shape path: sphere, clip", KernelVariant::Shape(clip, poly, ShapeKinds::One), 3),
        ("ltc shape path: tube, clip, polynomial", KernelVariant::Shape(clip, poly, ShapeKinds::One), 4),
        ("ltc shape path: line, clip, polynomial", KernelVariant::Shape(clip, poly, ShapeKinds::One), 5),
        ("ltc shape path: disk straddling the horizon, clip", KernelVariant::Shape(clip, poly, ShapeKinds::One), 6),
        ("ltc shape path: disk, all four kinds compiled in", KernelVariant::Shape(clip, poly, ShapeKinds::All), 2),
        (
            "ltc shape path: disk, all four kinds and ellipses compiled in",
            KernelVariant::Shape(clip, poly, ShapeKinds::AllAndEllipses),
            2,
        ),
        ("ltc general path: the disk's area-preserving octagon, buffers for 8", KernelVariant::General8(clip, poly), 8),
        (
            "ltc textured quad, convex-quad path, atlas sampler (default)",
            KernelVariant::TexturedQuad(clip, poly, sampler),
            7,
        ),
        ("ltc textured quad, convex-quad path, exact bilinear", KernelVariant::TexturedQuad(clip, poly, exact), 7),
        ("ltc textured quad, general path, exact bilinear", KernelVariant::TexturedGeneral(clip, poly, exact), 7),
    ];
    let [disk, sphere, tube, line, straddling] = shape_lights(quad);
    // The textured quad: the layer holds its pyramid (texture 0), read by the textured kernels.
    let (textured, image) = textured_light(quad);
    lighting.update_lights(queue, std::slice::from_ref(&textured), &[image])?;
    let lights = [
        crate::AreaLight::new(*quad),
        crate::AreaLight::new(*triangle),
        disk,
        sphere,
        tube,
        line,
        straddling,
        textured,
        octagon_light(quad),
    ];
    let benches: Vec<(KernelBench, usize)> = rows
        .iter()
        .map(|(_, v, l)| {
            Ok((KernelBench::new(device, queue, lighting, cases, &lights[*l], lights_per_case, &[*v])?, 0))
        })
        .collect::<Result<_, RenderError>>()?;
    for (b, i) in &benches {
        b.time(device, queue, lighting, *i)?; // warm-up: llvmpipe compiles at the first dispatch
    }
    let mut ns = vec![Vec::with_capacity(rounds); rows.len()];
    for _ in 0..rounds.max(1) {
        for (k, (b, i)) in benches.iter().enumerate() {
            ns[k].push(b.time(device, queue, lighting, *i)?);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(rows
        .iter()
        .enumerate()
        .map(|(k, (name, _, _))| KernelRow {
            name,
            ns: ns[k].iter().copied().fold(f64::INFINITY, f64::min),
            vs_point: median(ns[k].iter().zip(&ns[0]).map(|(a, b)| a / b).collect()),
            vs_paper: median(ns[k].iter().zip(&ns[1]).map(|(a, b)| a / b).collect()),
            vs_quad: median(ns[k].iter().zip(&ns[2]).map(|(a, b)| a / b).collect()),
        })
        .collect())
}

/// The bench's textured light: `quad` with a 64×36 HDR test pattern (smooth gradients and a
/// checker of 4-texel squares, 0.05–2.0), its texture 0.
#[must_use]
pub fn textured_light(quad: &ltc_core::PolygonLight) -> (crate::AreaLight, crate::LightImage) {
    let (w, h) = (64u32, 36u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            let check = if ((i % w) / 4 + (i / w) / 4) % 2 == 0 { 1.0 } else { 0.25 };
            glam::Vec3::new(0.05 + 1.95 * x, 0.05 + 1.95 * y, 1.0) * check
        })
        .collect();
    let image = crate::LightImage { width: w, height: h, texels, name: "kernel bench pattern".into() };
    (crate::AreaLight::new(*quad).with_texture(0), image)
}

/// The area-preserving octagon ([`crate::scene::disk_polygon`]) of the disk of `quad`'s area in
/// its plane ([`shape_lights`]' first): the polygon the true disk replaces, through the general
/// path.
#[must_use]
pub fn octagon_light(quad: &ltc_core::PolygonLight) -> crate::AreaLight {
    let v = quad.polygon.vertices();
    let c = v.iter().copied().sum::<glam::Vec3>() / v.len() as f32;
    // π r² = the quad's area.
    let r = (quad.polygon.area() / std::f32::consts::PI).sqrt();
    let polygon = ltc_core::Polygon::new(&crate::scene::disk_polygon(c, quad.polygon.normal(), r, 8));
    crate::AreaLight::new(ltc_core::PolygonLight { polygon, ..*quad })
}

/// The bench's shape lights beside `quad` (a rectangle): the disk of its area in its plane, a
/// sphere of radius 0.25 m, a tube (radius 5 cm) and a line (radius 1 cm) along its first edge
/// direction, all at its centre with its radiance; and the disk moved down along its plane's
/// second axis until its centre is at the height of the cases' floor (y = 0), so that it
/// straddles the horizon of every point (its visible-part polygon).
#[must_use]
pub fn shape_lights(quad: &ltc_core::PolygonLight) -> [crate::AreaLight; 5] {
    use ltc_core::{Disk, Line, Shape, ShapeLight, Sphere, Tube};
    let v = quad.polygon.vertices();
    let c = v.iter().copied().sum::<glam::Vec3>() / v.len() as f32;
    let (ex, ey) = (0.5 * (v[1] - v[0]), 0.5 * (v[3] - v[0]));
    // π·r_u·r_v = the quad's area 4·|ex|·|ey|: both half-axes scaled by 2/√π.
    let k = 2.0 / std::f32::consts::PI.sqrt();
    let light = |shape| crate::AreaLight::from_shape(ShapeLight { shape, radiance: quad.radiance, two_sided: false });
    [
        light(Shape::Disk(Disk::new(c, ex * k, ey * k))),
        light(Shape::Sphere(Sphere::new(c, 0.25))),
        light(Shape::Tube(Tube::new(c - ex, c + ex, 0.05))),
        light(Shape::Line(Line::new(c - ex, c + ex, 0.01))),
        light(Shape::Disk(Disk::new(c - ey * (c.y / ey.y), ex * k, ey * k))),
    ]
}

/// One stored case. WGSL twin: `BenchCase`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct BenchCase {
    /// Position (xyz).
    pub position: [f32; 4],
    /// Unit normal (xyz).
    pub normal: [f32; 4],
    /// Unit view (xyz), roughness (w).
    pub view: [f32; 4],
    /// Base colour (xyz), metallic (w).
    pub base_color: [f32; 4],
}

/// What one pass evaluates per case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelVariant {
    /// A point light at the light's centre (GGX + Lambert, analytic).
    Point,
    /// The paper's quad shader (`paper.wgsl`).
    Paper,
    /// ltc's convex-quad path (`ltc_shade_convex_quad`).
    ConvexQuad(HorizonMode, EdgeMode),
    /// ltc's general path (`ltc_shade_light`), the light by value with the polygon buffers of the
    /// 4-vertex class (capacities 9/6, as the renderer composes them for quads).
    General(HorizonMode, EdgeMode),
    /// The general path with the full-size buffers of the 16-vertex class (36/24): what the
    /// buffer capacity alone costs.
    General16(HorizonMode, EdgeMode),
    /// The general path with the buffers of the 8-vertex class (5..=8 vertices: an octagon).
    General8(HorizonMode, EdgeMode),
    /// The shape path (`ltc_shade_shape`, shapes.wgsl) for a disk, sphere, line or tube light,
    /// with the code of the kinds [`ShapeKinds`] compiled in.
    Shape(HorizonMode, EdgeMode, ShapeKinds),
    /// A textured convex quad through its register-resident path (`ltc_shade_textured_quad`),
    /// its pyramid read as given.
    TexturedQuad(HorizonMode, EdgeMode, LightTextureFetch),
    /// A textured light through the general path (`ltc_shade_textured_light`).
    TexturedGeneral(HorizonMode, EdgeMode, LightTextureFetch),
}

/// The shape kinds a [`KernelVariant::Shape`] pipeline compiles in (`LTC_PATH_DISKS` ..
/// `LTC_PATH_TUBES`, and `LTC_PATH_ELLIPSES` for a disk that is not a circle, as the
/// renderer's pipeline key does for a scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKinds {
    /// The kind of the bench's light only (a scene with one kind of shape light).
    One,
    /// All four (a scene with every kind; ellipses as the bench's light needs).
    All,
    /// All four and the ellipses' code (a scene with every kind and a disk that is not a
    /// circle: `LTC_PATH_ELLIPSES`).
    AllAndEllipses,
}

impl KernelVariant {
    fn constants(self, light_shape: Option<u32>, ellipse: bool) -> Vec<(&'static str, f64)> {
        let (variant, horizon, edge) = match self {
            Self::Point => (0.0, HorizonMode::Clip, EdgeMode::Polynomial),
            Self::Paper => (1.0, HorizonMode::Clip, EdgeMode::Polynomial),
            Self::ConvexQuad(h, e) => (2.0, h, e),
            Self::General(h, e) | Self::General8(h, e) | Self::General16(h, e) => (3.0, h, e),
            Self::Shape(h, e, _) => (4.0, h, e),
            Self::TexturedQuad(h, e, _) => (5.0, h, e),
            Self::TexturedGeneral(h, e, _) => (6.0, h, e),
        };
        let key = PipelineKey::from_horizon(horizon) | PipelineKey::from_edge(edge);
        let mut c: Vec<(&'static str, f64)> = key
            .constants(0)
            .into_iter()
            .filter(|(name, _)| *name == "LTC_HORIZON" || *name == "LTC_EDGE")
            .map(|(name, v)| (if name == "LTC_HORIZON" { "BENCH_HORIZON" } else { "BENCH_EDGE" }, v))
            .collect();
        c.push(("BENCH_VARIANT", variant));
        if let Self::TexturedQuad(.., f) | Self::TexturedGeneral(.., f) = self {
            c.push(("BENCH_SAMPLER", if f == LightTextureFetch::Sampler { 1.0 } else { 0.0 }));
        }
        if let (Self::Shape(_, _, kinds), Some(kind)) = (self, light_shape) {
            let paths = match kinds {
                ShapeKinds::One => crate::gpu::shape_path(kind) | if ellipse { crate::gpu::PATH_ELLIPSES } else { 0 },
                ShapeKinds::All => crate::gpu::PATH_SHAPES | if ellipse { crate::gpu::PATH_ELLIPSES } else { 0 },
                ShapeKinds::AllAndEllipses => crate::gpu::PATH_SHAPES | crate::gpu::PATH_ELLIPSES,
            };
            c.push(("BENCH_PATHS", f64::from(paths)));
        }
        c
    }
}

/// The benchmark: one pipeline per variant over fixed case and light buffers.
pub struct KernelBench {
    pipelines: Vec<(KernelVariant, wgpu::ComputePipeline)>,
    bind: wgpu::BindGroup,
    cases: u32,
    lights: u32,
    timer: GpuTimer,
}

impl KernelBench {
    /// Builds the pipelines of `variants` over `cases` and `copies` copies of `light` (one module:
    /// a [`KernelVariant::General16`] among them sizes every general-path variant's buffers at 16).
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] without timestamp queries.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lighting: &LtcLighting,
        cases: &[BenchCase],
        light: &crate::AreaLight,
        copies: usize,
        variants: &[KernelVariant],
    ) -> Result<Self, RenderError> {
        crate::error::captured(device, "the kernel bench pipelines", || {
            let timer = GpuTimer::new(device, queue).ok_or_else(|| RenderError::Unsupported {
                what: "timestamp queries (TIMESTAMP_QUERY)".into(),
                backend: format!("{:?}", device.adapter_info().backend),
            })?;
            let capacity = variants
                .iter()
                .map(|v| match v {
                    KernelVariant::General16(..) | KernelVariant::Shape(..) => 16,
                    KernelVariant::General8(..) => 8,
                    _ => 4,
                })
                .max()
                .unwrap_or(4);
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("ltc kernel bench"),
                source: wgpu::ShaderSource::Wgsl(source_for(capacity).into()),
            });
            let cs = wgpu::ShaderStages::COMPUTE;
            let io_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("ltc kernel bench io"),
                entries: &[
                    crate::bindings::storage_entry(0, cs, true),
                    crate::bindings::storage_entry(1, cs, true),
                    crate::bindings::storage_entry(2, cs, false),
                ],
            });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("ltc kernel bench"),
                bind_group_layouts: &[Some(lighting.bind_group_layout()), Some(&io_layout)],
                immediate_size: 0,
            });
            let pipelines = variants
                .iter()
                .map(|v| {
                    let ellipse = light.shape.as_ref().is_some_and(crate::gpu::needs_ellipses);
                    let constants = v.constants(crate::gpu::GpuLight::for_area(light).shape_kind(), ellipse);
                    let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some("ltc kernel bench"),
                        layout: Some(&layout),
                        module: &module,
                        entry_point: Some("bench"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &constants,
                            ..Default::default()
                        },
                        cache: None,
                    });
                    (*v, p)
                })
                .collect();
            let buf = |label: &str, bytes: &[u8], usage| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage,
                })
            };
            let case_buf = buf("ltc kernel bench cases", bytemuck::cast_slice(cases), wgpu::BufferUsages::STORAGE);
            let mut packed = GpuLight::for_area(light);
            if light.texture.is_some() {
                // The layer's texture 0 (standard_table puts the light's pyramid there).
                packed.flags |= crate::gpu::LIGHT_TEXTURED;
                packed.texture = 0;
            }
            let copies = copies.max(1);
            let light_buf =
                buf("ltc kernel bench light", bytemuck::cast_slice(&vec![packed; copies]), wgpu::BufferUsages::STORAGE);
            let out = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ltc kernel bench out"),
                size: (cases.len() * 16) as u64,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            });
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ltc kernel bench io"),
                layout: &io_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: case_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: light_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
                ],
            });
            Ok(Self { pipelines, bind, cases: cases.len() as u32, lights: copies as u32, timer })
        })?
    }

    /// GPU time of one pass of variant `i` (in the order given to [`KernelBench::new`]), in ns per
    /// evaluation (case × light).
    ///
    /// # Errors
    /// [`RenderError::Poll`] or [`RenderError::Map`] if the timestamps cannot be read back.
    pub fn time(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lighting: &LtcLighting,
        i: usize,
    ) -> Result<f64, RenderError> {
        crate::error::captured(device, "a kernel bench pass", || {
            let mut enc =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc kernel bench") });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("ltc kernel bench"),
                    timestamp_writes: Some(self.timer.compute_writes(0)),
                });
                pass.set_pipeline(&self.pipelines[i].1);
                pass.set_bind_group(0, lighting.bind_group(), &[]);
                pass.set_bind_group(1, &self.bind, &[]);
                pass.dispatch_workgroups(self.cases.div_ceil(64), 1, 1);
            }
            self.timer.resolve(&mut enc);
            queue.submit([enc.finish()]);
            let ms = self.timer.read_pass_ms(device, 0)?;
            Ok(ms * 1e6 / (f64::from(self.cases) * f64::from(self.lights)))
        })?
    }

    /// The variants, in order.
    #[must_use]
    pub fn variants(&self) -> Vec<KernelVariant> {
        self.pipelines.iter().map(|(v, _)| *v).collect()
    }
}
