//! The dispatch's configuration block: camera, tolerances, lights and settings (`struct
//! Config` in `shaders/config.wgsl`, the WGSL twin), read from a storage buffer.

use bytemuck::{Pod, Zeroable};

use crate::compile::Tape;
use crate::march::FrameSetup;
use crate::scene::{Lighting, Projection};

/// One light, as the kernel reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuLight {
    /// Unit direction towards the light.
    pub direction: [f32; 3],
    /// 1 if the light casts shadows, else 0.
    pub shadows: u32,
    /// Radiance.
    pub color: [f32; 3],
    pub _pad: u32,
}

/// The configuration block; each field is described in `shaders/config.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuConfig {
    pub eye: [f32; 3],
    pub orthographic: u32,
    pub forward: [f32; 3],
    pub view_scale: f32,
    pub right: [f32; 3],
    pub aspect: f32,
    pub up: [f32; 3],
    pub max_distance: f32,
    pub ambient: [f32; 3],
    pub shadow_hardness: f32,
    pub background: [f32; 3],
    pub miss_depth: f32,
    pub cone: f32,
    pub flat: f32,
    pub lattice_step: f32,
    pub omega: f32,
    pub tap_floor: f32,
    pub stages: u32,
    pub light_count: u32,
    pub width: u32,
    pub height: u32,
    pub max_steps: u32,
    pub shadow_steps: u32,
    pub refine: u32,
    pub ao_samples: u32,
    pub ao_reach: f32,
    pub origin: [u32; 2],
    pub target_size: [u32; 2],
    /// WGSL aligns `lights` to 16 bytes.
    pub _pad: [u32; 2],
    pub lights: [GpuLight; Lighting::MAX_LIGHTS],
}

impl GpuConfig {
    /// The block for a frame set up by `setup`, drawing `tape` (rebased to its origin),
    /// into targets of `target_size` that hold the image from pixel `origin` on.
    pub fn new(
        setup: &FrameSetup,
        lighting: &Lighting,
        tape: &Tape,
        origin: [u32; 2],
        target_size: [u32; 2],
    ) -> GpuConfig {
        let (camera, settings) = (&setup.camera, &setup.settings);
        let b = camera.basis();
        let v3 = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let (orthographic, view_scale) = match camera.projection {
            Projection::Perspective { fov_y_degrees } => (0, ((fov_y_degrees as f64).to_radians() * 0.5).tan()),
            Projection::Orthographic { height } => (1, height as f64 * 0.5),
        };
        let mut lights = [GpuLight::default(); Lighting::MAX_LIGHTS];
        for (g, l) in lights.iter_mut().zip(&lighting.lights) {
            g.direction = l.unit_direction().as_vec3().to_array();
            g.shadows = l.shadows as u32;
            g.color = l.color.to_array();
        }
        GpuConfig {
            eye: v3(camera.eye.as_dvec3()),
            orthographic,
            forward: v3(setup.forward),
            view_scale: view_scale as f32,
            right: v3(b.right),
            aspect: (settings.width as f64 / settings.height as f64) as f32,
            up: v3(b.up),
            max_distance: settings.max_distance,
            ambient: lighting.ambient.to_array(),
            shadow_hardness: lighting.shadow_hardness,
            background: lighting.background.to_array(),
            miss_depth: f32::INFINITY,
            cone: setup.cone as f32,
            flat: setup.flat as f32,
            lattice_step: setup.lattice::<f32>().step,
            omega: settings.omega,
            tap_floor: setup.tap_floor(tape) as f32,
            stages: settings.culling().bits(),
            light_count: lighting.lights.len() as u32,
            width: settings.width,
            height: settings.height,
            max_steps: settings.max_steps,
            shadow_steps: settings.shadow_steps,
            refine: settings.refine as u32,
            ao_samples: settings.ao_samples,
            ao_reach: lighting.ao_reach,
            origin,
            target_size,
            _pad: [0; 2],
            lights,
        }
    }
}
