//! "Bring your own pipeline": a minimal wgpu renderer that is not ltc-render — its own mesh,
//! vertex buffer, uniform, depth buffer, pipeline and WGSL — lit by ltc's area lights through
//! [`LtcLighting`]. The `byo_pipeline` example renders it; `tests/tests/byo_pipeline.rs`
//! compares it with ltc-render's [`ltc_render::Renderer`] on the same scene ([`scene`]).
//!
//! The integration is the five lines marked `// ltc:` below (make the layer, give it lights,
//! compose its WGSL, put its layout in the pipeline layout, bind its group) and, in [`SHADER`],
//! the material and the `ltc_shade_lights` call (2 lines of WGSL); everything else is what any
//! wgpu app has already. The app creates no ltc resource beyond the layer, records nothing of
//! ltc's in its encoder but the bind group, and owns its target, depth buffer and submission.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec2, Vec3};
use ltc_core::{Polygon, PolygonLight};
use ltc_render::scene::LightImage;
use ltc_render::{AreaLight, Camera, HdrImage, LtcLighting, Mesh, PbrMaterial, RenderError, Scene};
use wgpu::util::DeviceExt;

/// The app's shader: its own vertex stage and uniform (group 0); ltc's lighting in group 1.
pub const SHADER: &str = r"
struct View { view_proj: mat4x4f, eye: vec4f, base_color: vec4f, params: vec4f }
@group(0) @binding(0) var<uniform> view: View;

struct VsOut { @builtin(position) clip: vec4f, @location(0) world: vec3f, @location(1) normal: vec3f }

@vertex
fn vs_main(@location(0) position: vec3f, @location(1) normal: vec3f) -> VsOut {
    return VsOut(view.view_proj * vec4f(position, 1.0), position, normal);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4f {
    let n = normalize(in.normal);
    let m = LtcMaterial(view.base_color.rgb, view.params.x, view.params.y, 0.04);
    let s = ltc_shade_lights(in.world, n, normalize(view.eye.xyz - in.world), m);
    return vec4f(s.specular + s.diffuse, 1.0);
}
";

/// The app's uniform.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ViewUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    base_color: [f32; 4],
    /// metallic, roughness, 0, 0.
    params: [f32; 4],
}

/// One vertex: position, normal.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
}

/// The scene both renderers draw: a floor and a sphere of one material, lit by a quad (the
/// convex-quad path), a pentagon (the general path) and a textured quad (the textured path).
#[must_use]
pub fn scene() -> Scene {
    let mut s = Scene::new("bring your own pipeline");
    let mut floor = Mesh::floor(4.0);
    // A UV sphere of radius 0.5 at (0.9, 0.5, -0.3), merged into the same mesh.
    let (rings, segs) = (16u32, 24u32);
    let base = floor.positions.len() as u32;
    for r in 0..=rings {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        for k in 0..=segs {
            let ph = std::f32::consts::TAU * k as f32 / segs as f32;
            let n = Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin());
            floor.positions.push(Vec3::new(0.9, 0.5, -0.3) + 0.5 * n);
            floor.normals.push(n);
            floor.uvs.push(Vec2::ZERO);
        }
    }
    for r in 0..rings {
        for k in 0..segs {
            let a = base + r * (segs + 1) + k;
            let b = a + segs + 1;
            floor.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    let mesh = s.add_mesh(floor);
    let material = s.add_material(PbrMaterial::new(Vec3::new(0.7, 0.7, 0.72), 0.0, 0.3));
    s.add_instance(mesh, material, Mat4::IDENTITY);
    let light = |polygon: Polygon, radiance: Vec3| AreaLight::new(PolygonLight { polygon, radiance, two_sided: false });
    // A quad facing down, a pentagon and a textured "screen" facing +z (towards the camera).
    s.add_light(light(
        Polygon::rectangle(Vec3::new(-1.0, 1.6, 0.2), Vec3::X * 0.6, Vec3::Z * 0.4),
        Vec3::new(5.0, 4.6, 4.0),
    ));
    let pentagon: Vec<Vec3> = (0..5)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / 5.0;
            Vec3::new(1.8 + 0.45 * a.cos(), 0.9 + 0.45 * a.sin(), -1.6)
        })
        .collect();
    s.add_light(light(Polygon::new(&pentagon), Vec3::new(1.0, 2.5, 6.0)));
    let screen = Polygon::rectangle(Vec3::new(-0.6, 0.8, -1.8), Vec3::X * 0.8, Vec3::Y * 0.45);
    let image =
        s.add_light_image(LightImage {
            width: 32,
            height: 32,
            texels: (0..32 * 32)
                .map(|i| {
                    if (i % 32 / 8 + i / 32 / 8) % 2 == 0 { Vec3::new(4.0, 1.0, 0.5) } else { Vec3::new(0.5, 2.0, 4.0) }
                })
                .collect(),
            name: "checker".into(),
        });
    s.add_light(light(screen, Vec3::ONE).with_texture(image));
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 1.8, 4.0), Vec3::new(0.2, 0.4, -0.6), Vec3::Y, 0.8));
    s
}

/// Renders `scene` (its first instance's mesh and material, its lights and camera) at
/// `width × height` with this module's own pipeline and a new [`LtcLighting`]; linear radiance.
///
/// # Errors
/// The layer's [`RenderError`]s, or a readback failure.
pub fn render(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    width: u32,
    height: u32,
) -> Result<HdrImage, RenderError> {
    let mut lighting = LtcLighting::new(device, queue, ltc_core::defaults::ggx(), None)?; // ltc: the layer
    lighting.update_lights(queue, &scene.lights, &scene.light_images)?; // ltc: its lights
    render_with(device, queue, &lighting, scene, width, height)
}

/// [`render`] with a layer the caller keeps (and updates between frames); the scene's lights
/// are not read here, `lighting`'s are used.
///
/// # Errors
/// As [`render`].
pub fn render_with(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    lighting: &LtcLighting,
    scene: &Scene,
    width: u32,
    height: u32,
) -> Result<HdrImage, RenderError> {
    let source = format!("{}\n{SHADER}", lighting.shader_source(1)); // ltc: its WGSL, in group 1

    let inst = scene.instances[0];
    let (mesh, mat) = (&scene.meshes[inst.mesh], &scene.materials[inst.material]);
    let vertices: Vec<Vertex> = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| Vertex { position: p.to_array(), normal: n.to_array() })
        .collect();
    let vbuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("byo vertices"),
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let ibuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("byo indices"),
        contents: bytemuck::cast_slice(&mesh.indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let camera = scene.camera_or_default();
    let uniform = ViewUniform {
        view_proj: camera.view_proj(width as f32 / height as f32).to_cols_array_2d(),
        eye: camera.position().extend(1.0).to_array(),
        base_color: mat.base_color.to_array(),
        params: [mat.metallic, mat.roughness, 0.0, 0.0],
    };
    let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("byo view"),
        contents: bytemuck::bytes_of(&uniform),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("byo view"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let view_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("byo view"),
        layout: &view_layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() }],
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("byo"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("byo"),
        bind_group_layouts: &[Some(&view_layout), Some(lighting.bind_group_layout())], // ltc: its layout
        immediate_size: 0,
    });
    let format = wgpu::TextureFormat::Rgba16Float;
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("byo"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            })],
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        primitive: wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        multiview_mask: None,
        cache: None,
    });
    let target = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("byo target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = target(format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = target(wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (color_view, depth_view) = (color.create_view(&Default::default()), depth.create_view(&Default::default()));
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("byo frame") });
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("byo"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &view_group, &[]);
        pass.set_bind_group(1, lighting.bind_group(), &[]); // ltc: its group
        pass.set_vertex_buffer(0, vbuf.slice(..));
        pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.indices.len() as u32, 0, 0..1);
    }
    queue.submit([enc.finish()]);
    let bytes = ltc_render::readback::read_texture(device, queue, &color, 8)?;
    let halves: &[u16] = bytemuck::cast_slice(&bytes);
    let rgba = halves
        .chunks_exact(4)
        .map(|c| {
            let f = |i: usize| half::f16::from_bits(c[i]).to_f32();
            [f(0), f(1), f(2), f(3)]
        })
        .collect();
    Ok(HdrImage { width, height, rgba })
}
