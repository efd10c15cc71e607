//! Finding an adapter and opening a device on it: which adapters count as hardware (for
//! `--backend auto`), the order they are preferred in, and the callbacks that tell a lost
//! or failed device from a working one.

use std::sync::{Arc, Mutex};

use super::GpuError;

/// What `asdplan devices` shows of an adapter.
#[derive(Debug, Clone)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub hardware: bool,
}

/// Which adapters [`super::GpuEvaluator::new`] may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Any adapter, software ones (lavapipe) included: `--backend gpu`, and the tests.
    Any,
    /// Hardware only: `--backend auto`.
    Hardware,
}

pub fn is_hardware(t: wgpu::DeviceType) -> bool {
    matches!(
        t,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    )
}

fn preference(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    // Vulkan, Metal, DX12: the backends with compute shaders; GL would only add noise.
    desc.backends = wgpu::Backends::PRIMARY;
    wgpu::Instance::new(desc)
}

fn adapters(instance: &wgpu::Instance) -> Vec<wgpu::Adapter> {
    let mut list = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
    list.sort_by_key(|a| preference(a.get_info().device_type));
    list
}

/// Every adapter, best first, and the index `auto` would pick (a hardware one), if any.
pub fn list_adapters() -> (Vec<AdapterSummary>, Option<usize>) {
    let list: Vec<AdapterSummary> = adapters(&instance())
        .iter()
        .map(|a| {
            let i = a.get_info();
            AdapterSummary {
                name: i.name.clone(),
                backend: format!("{:?}", i.backend),
                device_type: format!("{:?}", i.device_type),
                hardware: is_hardware(i.device_type),
            }
        })
        .collect();
    let auto = list.iter().position(|a| a.hardware);
    (list, auto)
}

/// Whether the device is still usable: set by wgpu's callbacks, read before and after each
/// generation so that a lost device is an error, not a wrong result.
#[derive(Clone, Default)]
pub struct Health {
    lost: Arc<Mutex<Option<String>>>,
    /// The first uncaptured error's message: the evaluator's next call fails with it.
    failed: Arc<Mutex<Option<String>>>,
}

impl Health {
    pub fn check(&self) -> Result<(), GpuError> {
        if let Some(msg) = self.lost.lock().unwrap_or_else(|e| e.into_inner()).clone() {
            return Err(GpuError::Lost(msg));
        }
        if let Some(msg) = self
            .failed
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
        {
            return Err(GpuError::Device(format!(
                "an earlier GPU operation failed: {msg}"
            )));
        }
        Ok(())
    }
}

/// Polls `device` until it is idle (at most `timeout`), then takes a buffer-map callback's
/// answer from `rx`: a lost device, a timeout or a failed map is an error naming `what`.
pub fn wait_for_map(
    device: &wgpu::Device,
    health: &Health,
    what: &str,
    timeout: std::time::Duration,
    rx: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
) -> Result<(), GpuError> {
    let polled = device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: Some(timeout),
    });
    if let Err(e) = polled {
        health.check()?;
        return Err(match e {
            wgpu::PollError::Timeout => GpuError::Timeout(timeout),
            other => GpuError::Device(other.to_string()),
        });
    }
    match rx.recv_timeout(std::time::Duration::from_secs(1)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(GpuError::Device(format!("{what}: {e}"))),
        Err(_) => Err(GpuError::Timeout(timeout)),
    }
}

/// An open device on the best adapter `choice` allows.
pub struct Opened {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub health: Health,
}

/// Opens a device with the adapter's own limits (large populations want its largest
/// bindings), after checking that it runs compute shaders.
pub fn open(choice: AdapterChoice) -> Result<Opened, GpuError> {
    let instance = instance();
    let adapter = adapters(&instance)
        .into_iter()
        .find(|a| choice == AdapterChoice::Any || is_hardware(a.get_info().device_type))
        .ok_or(match choice {
            AdapterChoice::Any => GpuError::NoAdapter,
            AdapterChoice::Hardware => GpuError::NoHardwareAdapter,
        })?;
    let info = adapter.get_info();
    if !adapter
        .get_downlevel_capabilities()
        .flags
        .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
    {
        return Err(GpuError::NoCompute(info.name));
    }
    let limits = adapter.limits();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("asdplan"),
        required_features: wgpu::Features::empty(),
        required_limits: limits.clone(),
        ..Default::default()
    }))
    .map_err(|e| GpuError::RequestDevice {
        adapter: info.name.clone(),
        message: e.to_string(),
    })?;
    let health = Health::default();
    let lost = health.lost.clone();
    device.set_device_lost_callback(move |reason, msg| {
        *lost.lock().unwrap_or_else(|e| e.into_inner()) = Some(format!("{reason:?}: {msg}"));
    });
    let failed = health.failed.clone();
    device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
        failed
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_or_insert_with(|| e.to_string());
    }));
    Ok(Opened {
        device,
        queue,
        info,
        limits,
        health,
    })
}
