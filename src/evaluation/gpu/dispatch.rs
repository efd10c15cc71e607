//! One generation on the device: the control points go into the upload buffer, one
//! command buffer copies them to the device, dispatches one workgroup per path (several
//! dispatches when a population exceeds what one storage binding may hold), copies the
//! results to the download buffer, and the host waits, with a timeout, to read them.

use std::time::{Duration, Instant};

use super::buffers::PopulationBuffers;
use super::kit;
use super::layout::{self, PathResult};
use super::pack::write_relative;
use super::pipeline;
use super::{GpuError, GpuEvaluator};

/// How long one generation may take before the device is presumed hung.
pub const TIMEOUT: Duration = Duration::from_secs(300);

/// One dispatch's bind group and its paths.
pub struct DispatchChunk {
    bind_group: wgpu::BindGroup,
    paths: usize,
}

impl GpuEvaluator {
    /// Grows the population buffers to hold `paths` paths; they are never shrunk.
    fn ensure_capacity(&mut self, paths: usize) -> Result<(), GpuError> {
        if self.pop.as_ref().is_some_and(|p| paths <= p.capacity) {
            return Ok(());
        }
        self.pop = Some(PopulationBuffers::new(
            &self.device,
            paths,
            self.path_bytes(),
            self.members,
            self.max_buffer_size,
        )?);
        self.chunks.clear();
        self.chunks_for = 0;
        Ok(())
    }

    /// The population buffers, after [`GpuEvaluator::ensure_capacity`].
    fn population(&self) -> Result<&PopulationBuffers, GpuError> {
        self.pop
            .as_ref()
            .ok_or_else(|| GpuError::Device("no population buffers were made".into()))
    }

    /// Bind groups covering `paths` paths, one per dispatch.
    fn prepare_chunks(
        &mut self,
        paths: usize,
        trace: Option<&wgpu::Buffer>,
    ) -> Result<(), GpuError> {
        if self.chunks_for == paths && trace.is_none() && !self.chunks.is_empty() {
            return Ok(());
        }
        let pop = self.population()?;
        let sc = &self.scene;
        let path_bytes = self.path_bytes() as u64;
        let result_bytes = (self.members * std::mem::size_of::<PathResult>()) as u64;
        let mut chunks = Vec::new();
        let mut first = 0;
        while first < paths {
            let n = (paths - first).min(self.max_paths_per_dispatch);
            let part = |buf, stride| kit::range(buf, first as u64 * stride, n as u64 * stride);
            let whole = wgpu::Buffer::as_entire_binding;
            // In binding order: 0 params, 1 vortices, 2 obstacles, 3-4 spline table, 5 control
            // points, 6 results, 7 trace, 8 grid, 9 the segment window.
            let bind_group = kit::bind_group(
                &self.device,
                "evaluate",
                &self.pipelines.bind_layout,
                vec![
                    whole(&sc.params),
                    whole(&sc.vortices),
                    whole(&sc.obstacles),
                    whole(&sc.first),
                    whole(&sc.weights),
                    part(&pop.cps, path_bytes),
                    part(&pop.results, result_bytes),
                    whole(trace.unwrap_or(&sc.trace_dummy)),
                    whole(&sc.grid),
                    kit::range(&sc.windows, 0, 16),
                ],
            );
            chunks.push(DispatchChunk {
                bind_group,
                paths: n,
            });
            first += n;
        }
        self.chunks = chunks;
        self.chunks_for = if trace.is_some() { 0 } else { paths };
        Ok(())
    }

    /// Writes the control points of `cps.len() / (dims m)` paths, relative to S and in f32, into
    /// the upload buffer (mapping it again if the last generation unmapped it), converting
    /// in parallel straight into the mapped memory.
    pub(super) fn upload(&mut self, cps: &[f64]) -> Result<(), GpuError> {
        let paths = cps.len() / (self.dims * self.m.max(1));
        self.health.check()?;
        self.ensure_capacity(paths.max(1))?;
        if !self.population()?.upload_mapped {
            let (tx, rx) = std::sync::mpsc::channel();
            self.population()?
                .upload
                .map_async(wgpu::MapMode::Write, .., move |r| {
                    let _ = tx.send(r);
                });
            self.wait("mapping the upload buffer", rx)?;
        }
        let upload = &self.population()?.upload;
        let bytes = (cps.len() * 4) as u64;
        if bytes > 0 {
            let mut view = upload
                .get_mapped_range_mut(..bytes)
                .map_err(|e| GpuError::Device(e.to_string()))?;
            write_relative(view.slice(..), cps, self.start, self.dims);
        }
        upload.unmap();
        if let Some(p) = &mut self.pop {
            p.upload_mapped = false;
        }
        Ok(())
    }

    /// Polls until the device is idle, then takes the map callback's answer from `rx`.
    pub(super) fn wait(
        &self,
        what: &str,
        rx: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    ) -> Result<(), GpuError> {
        super::adapter::wait_for_map(&self.device, &self.health, what, TIMEOUT, rx)
    }

    /// Runs the shader over the `paths` paths [`GpuEvaluator::upload`] wrote, and hands
    /// their results (each path's members side by side), still in the mapped download
    /// buffer, to `read`.
    pub(super) fn run(
        &mut self,
        paths: usize,
        trace: Option<&wgpu::Buffer>,
        read: impl FnOnce(&[PathResult]),
    ) -> Result<(), GpuError> {
        self.health.check()?;
        self.ensure_capacity(paths)?;
        self.prepare_chunks(paths, trace)?;
        // An invocation per path or a workgroup per path (`per_path`), specialised to the
        // scenario (and to the trace's debug mode).
        let per_path = self.per_path();
        let mut params = self.params;
        params.debug = u32::from(trace.is_some());
        let pipeline = self
            .pipelines
            .get(&self.device, pipeline::Kind::of(&params, per_path));
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pop = self.population()?;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("evaluate"),
            });
        let cps_bytes = (paths * self.m * 4 * self.dims) as u64;
        if cps_bytes > 0 {
            encoder.copy_buffer_to_buffer(&pop.upload, 0, &pop.cps, 0, cps_bytes);
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("evaluate"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            // Window by window (`budget`: lavapipe's loop limit), each path's state carried
            // in its result from one window's dispatch to the next.
            let (first_window, windows) = if per_path {
                (0, self.windows.walk)
            } else {
                (self.windows.walk, self.windows.tile)
            };
            for w in first_window..first_window + windows {
                let offset = (w as u64 * layout::WINDOW_STRIDE) as u32;
                for chunk in &self.chunks {
                    // One invocation (or workgroup) per path and member.
                    let items = (chunk.paths * self.members) as u32;
                    let groups = if per_path {
                        items.div_ceil(layout::WALK_WORKGROUP_SIZE)
                    } else {
                        items
                    };
                    // On a 2-D grid: x holds at most max_workgroups.
                    let x = groups.clamp(1, self.max_workgroups);
                    let y = groups.div_ceil(x);
                    pass.set_bind_group(0, &chunk.bind_group, &[offset]);
                    pass.dispatch_workgroups(x, y, 1);
                }
            }
        }
        let bytes = (paths * self.members * std::mem::size_of::<PathResult>()) as u64;
        encoder.copy_buffer_to_buffer(&pop.results, 0, &pop.download, 0, bytes);
        let submitted = Instant::now();
        self.queue.submit([encoder.finish()]);
        let mut device_s = 0.0;
        let waited = kit::read_back(
            &self.device,
            &self.health,
            &pop.download,
            bytes,
            "reading results back",
            TIMEOUT,
            |view| {
                device_s = submitted.elapsed().as_secs_f64();
                read(bytemuck::cast_slice::<u8, PathResult>(view));
            },
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(e.to_string()));
        }
        waited?;
        self.device_s = device_s;
        self.health.check()
    }
}
