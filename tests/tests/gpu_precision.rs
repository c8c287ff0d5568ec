//! Measures the adapter's f32 transcendental precision (atan2, acos, sqrt, division), which the
//! conformance tolerances are built on (`ltc_tests::GPU_ATAN2`, `GPU_ACOS_ABS`,
//! `GPU_ARITHMETIC`), and fails if the adapter is worse than those constants allow.

use wgpu::util::DeviceExt;

const SHADER: &str = r"
@group(0) @binding(0) var<storage, read> input: array<vec2f>;
@group(0) @binding(1) var<storage, read_write> output: array<vec4f>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= arrayLength(&input)) { return; }
    let v = input[i];
    output[i] = vec4f(atan2(v.x, v.y), acos(clamp(v.y, -1.0, 1.0)), sqrt(abs(v.x)), v.y / v.x);
}
";

/// Largest error of each primitive on the adapter: atan2, sqrt and division relative (floored
/// at 1e-3 of the result's magnitude), acos absolute (as conformance.rs uses it).
pub fn measure(device: &wgpu::Device, queue: &wgpu::Queue) -> [f64; 4] {
    let n = 1 << 16;
    let mut r = ltc_core::rng::Pcg32::new(7, 3);
    let input: Vec<[f32; 2]> = (0..n)
        .map(|_| {
            let a = (r.next_f32() * std::f32::consts::TAU).sin_cos();
            let s = 10f32.powf(r.next_f32() * 6.0 - 5.0);
            [a.0 * s.max(1e-3), a.1]
        })
        .collect();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let ib = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&input),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (n * 16) as u64;
    let ob = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: ib.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: ob.as_entire_binding() },
        ],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups((n as u32).div_ceil(64), 1, 1);
    }
    let bytes = ltc_render::readback::read_buffer(device, queue, enc, &ob, size).expect("readback");
    let out: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    let mut worst = [0.0f64; 4];
    for (v, o) in input.iter().zip(&out) {
        let (x, y) = (f64::from(v[0]), f64::from(v[1]));
        let exact = [x.atan2(y), y.clamp(-1.0, 1.0).acos(), x.abs().sqrt(), y / x];
        for k in 0..4 {
            let e = exact[k];
            let scale = if k == 1 { 1.0 } else { e.abs().max(1e-3) };
            worst[k] = worst[k].max((f64::from(o[k]) - e).abs() / scale);
        }
    }
    worst
}

#[test]
fn gpu_transcendentals_are_as_accurate_as_the_tolerances_assume() {
    let Some((gpu, _lock)) = ltc_tests::gpu("gpu_precision") else { return };
    let w = measure(&gpu.device, &gpu.queue);
    eprintln!(
        "GPU f32 precision on {}: atan2 {:.2e}, acos {:.2e} (absolute), sqrt {:.2e}, division {:.2e} (max relative error)",
        gpu.describe(),
        w[0],
        w[1],
        w[2],
        w[3]
    );
    // The constants must cover 2.5× the sweep (see ltc_tests::GPU_ATAN2): an adapter 2.5× worse
    // than they assume fails here instead of in a conformance stage.
    let (atan2, acos, arith) =
        (f64::from(ltc_tests::GPU_ATAN2), f64::from(ltc_tests::GPU_ACOS_ABS), f64::from(ltc_tests::GPU_ARITHMETIC));
    assert!(w[0] * 2.5 <= atan2, "atan2 {:.2e}: GPU_ATAN2 {atan2:.1e} is less than 2.5× that", w[0]);
    assert!(w[1] * 2.5 <= acos, "acos {:.2e} absolute: GPU_ACOS_ABS {acos:.1e} is less than 2.5× that", w[1]);
    assert!(w[2] <= arith && w[3] <= arith, "sqrt {:.2e}, division {:.2e} beyond {arith:.1e}", w[2], w[3]);
}
