//! The device buffers, each with one role. The scenario's are made once per run (and
//! overwritten in place when a mission re-plans on a scenario of the same shape); the
//! population's are made for the largest population seen and reused every generation (the
//! hot loop allocates nothing).

use super::GpuError;
use super::kit::{self, Role};
use super::layout::PathResult;
use super::pack::Packed;

/// Paths per dispatch are a multiple of this, so that every binding offset is a multiple
/// of 256 bytes (the largest `min_storage_buffer_offset_alignment` wgpu allows).
pub const PATH_ALIGN: usize = 64;

/// The scenario, uploaded once.
pub struct ScenarioBuffers {
    pub params: wgpu::Buffer,
    pub vortices: wgpu::Buffer,
    pub obstacles: wgpu::Buffer,
    pub first: wgpu::Buffer,
    pub weights: wgpu::Buffer,
    /// Bound at slot 7 when no trace is asked for (bindings may not be left empty).
    pub trace_dummy: wgpu::Buffer,
    /// The gridded current (slot 8), one zero when there is none.
    pub grid: wgpu::Buffer,
    /// The segment windows (slot 9, a dynamic offset per dispatch): walk windows, then
    /// tile windows.
    pub windows: wgpu::Buffer,
}

impl ScenarioBuffers {
    pub fn new(device: &wgpu::Device, p: &Packed) -> ScenarioBuffers {
        let init = |label, contents: &[u8], role| kit::buffer_init(device, label, contents, role);
        let [params, vortices, obstacles, first, weights, grid] = contents(p);
        let windows = p.window_bytes();
        ScenarioBuffers {
            params: init("params", params, Role::Uniform),
            vortices: init("vortices", vortices, Role::Input),
            obstacles: init("obstacles", obstacles, Role::Input),
            first: init("spline_first", first, Role::Input),
            weights: init("spline_weights", weights, Role::Input),
            trace_dummy: init("trace (unused)", &[0u8; 16], Role::Work),
            grid: init("grid", grid, Role::Input),
            windows: init("windows", &windows, Role::Uniform),
        }
    }

    /// Writes another scenario's packing into these buffers where it fits their sizes;
    /// returns `false` (and writes nothing) where it does not, so the caller makes new ones.
    pub fn overwrite(&self, queue: &wgpu::Queue, p: &Packed) -> bool {
        let bufs = [
            &self.params,
            &self.vortices,
            &self.obstacles,
            &self.first,
            &self.weights,
            &self.grid,
        ];
        let windows = p.window_bytes();
        let data = contents(p);
        if bufs
            .iter()
            .zip(&data)
            .any(|(b, d)| b.size() != d.len() as u64)
            || self.windows.size() != windows.len() as u64
        {
            return false;
        }
        for (b, d) in bufs.iter().zip(data) {
            queue.write_buffer(b, 0, d);
        }
        queue.write_buffer(&self.windows, 0, &windows);
        true
    }
}

/// The bytes of params, vortices, obstacles, spline first indices, spline weights and grid.
fn contents(p: &Packed) -> [&[u8]; 6] {
    [
        bytemuck::bytes_of(&p.params),
        bytemuck::cast_slice(&p.vortices),
        bytemuck::cast_slice(&p.obstacles),
        bytemuck::cast_slice(&p.first),
        bytemuck::cast_slice(&p.weights),
        bytemuck::cast_slice(&p.grid),
    ]
}

/// A population's buffers, sized for `capacity` paths. The control points are written into
/// `upload` (mapped, host-visible) and copied to `cps` on the device, so that no generation
/// allocates staging memory; results go `results` -> `download` (MAP_READ pairs only with
/// COPY_DST, hence the separate buffer).
pub struct PopulationBuffers {
    pub upload: wgpu::Buffer,
    pub upload_mapped: bool,
    pub cps: wgpu::Buffer,
    pub results: wgpu::Buffer,
    pub download: wgpu::Buffer,
    pub capacity: usize,
}

impl PopulationBuffers {
    /// Buffers for `paths` paths of `path_bytes` control-point bytes each (rounded up to
    /// [`PATH_ALIGN`] paths), with a result per path and member of `members`, or an error
    /// when they exceed `max_buffer_size` or the device's memory.
    pub fn new(
        device: &wgpu::Device,
        paths: usize,
        path_bytes: usize,
        members: usize,
        max_buffer_size: u64,
    ) -> Result<PopulationBuffers, GpuError> {
        let cap = paths.div_ceil(PATH_ALIGN) * PATH_ALIGN;
        let cps_bytes = (cap * path_bytes) as u64;
        let res_bytes = (cap * members * std::mem::size_of::<PathResult>()) as u64;
        if let Some(&bytes) = [cps_bytes, res_bytes]
            .iter()
            .find(|&&b| b > max_buffer_size)
        {
            return Err(GpuError::TooLarge {
                paths,
                bytes,
                limit: max_buffer_size,
            });
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let make = |label, size, role, mapped| kit::buffer(device, label, size, role, mapped);
        let bufs = PopulationBuffers {
            upload: make("upload", cps_bytes, Role::Upload, true),
            upload_mapped: true,
            cps: make("control_points", cps_bytes, Role::Input, false),
            results: make("results", res_bytes, Role::Work, false),
            download: make("download", res_bytes, Role::Download, false),
            capacity: cap,
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(format!(
                "cannot allocate buffers for {paths} paths: {e}"
            )));
        }
        Ok(bufs)
    }
}
