//! A complete wgpu program, as wgpu's own "hello compute" example writes
//! it, run on wgsim. The one line that differs from a program for a real
//! GPU is the instance:
//!
//! ```text
//! let instance = wgpu::Instance::new(&wgpu::InstanceDescriptor::default());
//! ```
//!
//! becomes `let instance = wgsim_wgpu::instance();`.
//!
//! Run it with `cargo run -p wgsim-wgpu --example collatz -- 1 7 27`.

use wgpu::util::DeviceExt;

const SHADER: &str = r#"
@group(0) @binding(0) var<storage, read_write> v_indices: array<u32>;

// The number of steps of the Collatz sequence from n to 1 (or 0xffffffff
// on overflow).
fn collatz_iterations(n_base: u32) -> u32 {
    var n = n_base;
    var i = 0u;
    loop {
        if n <= 1u {
            break;
        }
        if n % 2u == 0u {
            n = n / 2u;
        } else {
            // Overflow: 3n + 1 would not fit.
            if n >= 1431655765u {
                return 4294967295u;
            }
            n = 3u * n + 1u;
        }
        i = i + 1u;
    }
    return i;
}

@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) global_id: vec3<u32>) {
    v_indices[global_id.x] = collatz_iterations(v_indices[global_id.x]);
}
"#;

fn main() {
    let numbers: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap_or_else(|_| panic!("`{a}` is not a u32")))
        .collect();
    let numbers = if numbers.is_empty() {
        vec![1, 2, 3, 4, 27]
    } else {
        numbers
    };
    let steps = pollster::block_on(run(&numbers));
    for (n, s) in numbers.iter().zip(steps) {
        println!("{n}: {s} steps");
    }
}

pub async fn run(numbers: &[u32]) -> Vec<u32> {
    // The one changed line.
    let instance = wgsim_wgpu::instance();
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions::default())
        .await
        .expect("an adapter");
    eprintln!("running on {}", adapter.get_info().name);
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor::default())
        .await
        .expect("a device");

    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("collatz.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let bytes: Vec<u8> = numbers.iter().flat_map(|n| n.to_le_bytes()).collect();
    let storage = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("numbers"),
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
    });
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("staging"),
        size: bytes.len() as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("collatz"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: storage.as_entire_binding(),
        }],
    });

    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(numbers.len() as u32, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&storage, 0, &staging, 0, bytes.len() as u64);
    queue.submit([encoder.finish()]);

    let (tx, rx) = std::sync::mpsc::channel();
    staging
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |r| tx.send(r).unwrap());
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    rx.recv().unwrap().expect("mapping the staging buffer");
    let view = staging.slice(..).get_mapped_range().expect("the range");
    let steps = view
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    drop(view);
    staging.unmap();
    steps
}
