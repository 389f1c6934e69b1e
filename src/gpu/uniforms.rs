//! The per-frame uniform block: camera, tolerances and lights (`struct Frame` in
//! `shaders/trace.wgsl`).

use bytemuck::{Pod, Zeroable};

use crate::compile::Tape;
use crate::cpu::{TAP_FLOOR, lattice_step};
use crate::scene::{Camera, Lighting, Projection, RenderSettings};

/// One light, as the kernel reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// Unit direction towards the light; w is 1 if it casts shadows.
    pub direction: [f32; 4],
    /// Radiance.
    pub color: [f32; 4],
}

/// The uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    /// Eye; w is 0 for perspective, 1 for orthographic.
    pub eye: [f32; 4],
    /// Unit forward; w is tan(fov_y / 2) or half the orthographic height.
    pub forward: [f32; 4],
    /// Unit right; w is the aspect ratio.
    pub right: [f32; 4],
    /// Unit up; w is the maximum ray distance.
    pub up: [f32; 4],
    /// Pixel-cone tolerance, constant tolerance, shadow hardness, miss depth.
    pub tolerance: [f32; 4],
    /// Ambient light.
    pub ambient: [f32; 4],
    /// Miss colour.
    pub background: [f32; 4],
    /// Width, height, max steps, shadow steps.
    pub size: [u32; 4],
    /// Number of lights, and 1 if evaluation culls objects by their bounds.
    pub counts: [u32; 4],
    /// Over-relaxation factor omega; the smallest normal tap, `1e-6` of the scene's
    /// [`Tape::length_scale`](crate::compile::Tape::length_scale); the step of the
    /// march's lattice ([`LATTICE`](crate::cpu::LATTICE)).
    pub march: [f32; 4],
    /// The lights.
    pub lights: [GpuLight; Lighting::MAX_LIGHTS],
}

impl GpuFrame {
    /// Builds the block; the inputs must already be validated.
    pub fn new(camera: &Camera, lighting: &Lighting, settings: &RenderSettings, tape: &Tape) -> GpuFrame {
        let b = camera.basis();
        let v4 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
        let (kind, scale) = match camera.projection {
            Projection::Perspective { fov_y } => (0.0, ((fov_y as f64).to_radians() * 0.5).tan()),
            Projection::Orthographic { height } => (1.0, height as f64 * 0.5),
        };
        let (cone, flat) = camera.pixel_footprint(settings.height);
        let eps = settings.epsilon as f64;
        let mut lights = [GpuLight::default(); Lighting::MAX_LIGHTS];
        for (g, l) in lights.iter_mut().zip(&lighting.lights) {
            let d = l.direction.normalize();
            g.direction = [d.x, d.y, d.z, if l.shadows { 1.0 } else { 0.0 }];
            g.color = l.color.extend(0.0).to_array();
        }
        GpuFrame {
            eye: v4(camera.eye.as_dvec3(), kind),
            forward: v4(b.forward, scale),
            right: v4(b.right, settings.width as f64 / settings.height as f64),
            up: v4(b.up, settings.max_distance as f64),
            tolerance: [(cone * eps) as f32, (flat * eps) as f32, lighting.shadow_hardness, f32::INFINITY],
            ambient: lighting.ambient.extend(0.0).to_array(),
            background: lighting.background.extend(0.0).to_array(),
            size: [settings.width, settings.height, settings.max_steps, settings.shadow_steps],
            counts: [lighting.lights.len() as u32, settings.cull as u32, 0, 0],
            march: [
                settings.omega,
                (TAP_FLOOR * tape.length_scale(settings.max_distance)) as f32,
                lattice_step((cone * eps) as f32, (flat * eps) as f32),
                0.0,
            ],
            lights,
        }
    }
}
