//! Render settings: image size, sphere-tracing quality, and which culling stages run.

use serde::{Deserialize, Serialize};

use super::stages::{Stage, Stages};
use super::view::yes;
use crate::{Result, SceneError};

/// Image size and sphere-tracing quality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Most sphere-tracing steps per ray.
    #[serde(default = "default_steps")]
    pub max_steps: u32,
    /// Hit tolerance as a fraction of the pixel footprint at the hit distance
    /// (a pixel-cone epsilon): a ray stops when `d < epsilon * pixel_size(t)`.
    #[serde(default = "default_epsilon")]
    pub epsilon: f32,
    /// Furthest distance a ray travels in an unbounded scene (one with a plane).
    #[serde(default = "default_max_distance")]
    pub max_distance: f32,
    /// Most steps of each shadow ray; 0 turns shadows off.
    #[serde(default = "default_shadow_steps")]
    pub shadow_steps: u32,
    /// Samples of each hit's ambient occlusion, along its normal out to
    /// [`Lighting::ao_reach`](super::Lighting::ao_reach); 0, the default, turns it off
    /// (`docs/architecture.md`, Ambient occlusion).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ao_samples: u32,
    /// Whether evaluation skips objects whose bounds prove them no nearer than what it
    /// has (the picture is the same either way; `false` is for comparison).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub cull: bool,
    /// With `cull`, which of its stages run; all of them by default. Each can be turned
    /// off alone, to measure what it buys.
    #[serde(default, skip_serializing_if = "Stages::is_all")]
    pub stages: Stages,
    /// Whether hits are shaded. With `false`, a depth-only render: no normals, materials,
    /// shadows or shading are computed, and the colour is the background.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub shading: bool,
    /// The largest over-relaxation factor of sphere tracing, in `[1, 2)`: steps are `w`
    /// times the plain step, where `w` is at most `omega` and set per step from how fast
    /// `d` falls, with a fallback to the plain step when a long one may have passed a
    /// surface (Keinert et al.). `1` is plain sphere tracing.
    #[serde(default = "default_omega")]
    pub omega: f32,
    /// Whether each hit is settled on its surface, to within `1e-6` of its distance over
    /// the incidence cosine; a ray that crosses a surface at grazing incidence (cosines
    /// under 0.3) may keep its contact instead, within one hit tolerance over the cosine
    /// (1.5% of the hits of two spheres at 64², fewer on flat faces). With
    /// `false`, a hit's depth is its contact, the first point of the march's lattice where
    /// the pixel cone touches a surface ([`march`](crate::docs::march), "The contact"): within
    /// about one hit tolerance of the surface, for two to four evaluations a hit fewer.
    /// The same pixels hit either way.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub refine: bool,
}

/// The factor that takes the fewest steps (`docs/performance.md`, "Over-relaxation").
fn default_omega() -> f32 {
    1.8
}

fn is_true(v: &bool) -> bool {
    *v
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

fn default_steps() -> u32 {
    256
}

/// The quality sweep's recommendation (`docs/quality.md`, "The default").
fn default_epsilon() -> f32 {
    0.125
}
fn default_max_distance() -> f32 {
    100.0
}
fn default_shadow_steps() -> u32 {
    48
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            max_steps: default_steps(),
            epsilon: default_epsilon(),
            max_distance: default_max_distance(),
            shadow_steps: default_shadow_steps(),
            ao_samples: 0,
            cull: true,
            stages: Stages::ALL,
            shading: true,
            omega: default_omega(),
            refine: true,
        }
    }
}

impl RenderSettings {
    /// The stages that run: none without [`RenderSettings::cull`], else
    /// [`RenderSettings::stages`] less those whose stage they need is off (clipping and
    /// beams need the tile lists).
    pub fn culling(&self) -> Stages {
        if !self.cull {
            return Stages::NONE;
        }
        let s = self.stages;
        let tiles = s.has(Stage::Tiles);
        s.with(Stage::Clip, s.has(Stage::Clip) && tiles).with(Stage::Beams, s.has(Stage::Beams) && tiles)
    }

    /// The largest width or height accepted; the GPU draws an image past the device's
    /// texture size in regions (`gpu::Renderer::render`).
    pub const MAX_SIZE: u32 = 1 << 16;
    /// The most pixels accepted.
    pub const MAX_PIXELS: u64 = 1 << 26;
    /// The most steps accepted.
    pub const MAX_STEPS: u32 = 1 << 16;
    /// The most ambient-occlusion samples accepted.
    pub const MAX_AO_SAMPLES: u32 = 64;
    /// The largest `epsilon` accepted, in pixels: a tolerance wider than that draws hits
    /// where no surface is near, not the scene's surfaces.
    pub const MAX_EPSILON: f32 = 16.0;
    /// The largest `max_distance` accepted: the squares of coordinates up to it stay
    /// finite in `f32`, with room for a scene's own extent.
    pub const MAX_DISTANCE: f32 = 1e18;

    /// Checks the settings, naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: String| {
            Err(SceneError::InvalidSetting { field: format!("settings.{field}"), reason }.into())
        };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > Self::MAX_SIZE {
                return bad(field, format!("must be in 1..={}, not {v}", Self::MAX_SIZE));
            }
        }
        let pixels = self.width as u64 * self.height as u64;
        if pixels > Self::MAX_PIXELS {
            let reason = format!(
                "and height make {} x {} = {pixels} pixels, more than the {} a frame may have",
                self.width,
                self.height,
                Self::MAX_PIXELS
            );
            return bad("width", reason);
        }
        if self.max_steps == 0 || self.max_steps > Self::MAX_STEPS {
            return bad("max_steps", format!("must be in 1..={}, not {}", Self::MAX_STEPS, self.max_steps));
        }
        if self.shadow_steps > Self::MAX_STEPS {
            return bad("shadow_steps", format!("must be at most {}, not {}", Self::MAX_STEPS, self.shadow_steps));
        }
        if self.ao_samples > Self::MAX_AO_SAMPLES {
            let reason = format!("must be at most {}, not {}", Self::MAX_AO_SAMPLES, self.ao_samples);
            return bad("ao_samples", reason);
        }
        if !(self.epsilon > 0.0 && self.epsilon <= Self::MAX_EPSILON) {
            return bad("epsilon", format!("must be in (0, {}], not {}", Self::MAX_EPSILON, self.epsilon));
        }
        if !(1.0..2.0).contains(&self.omega) {
            return bad("omega", format!("must be in [1, 2), not {}", self.omega));
        }
        if !(self.max_distance > 0.0 && self.max_distance.is_finite()) {
            return bad("max_distance", format!("must be positive and finite, not {}", self.max_distance));
        }
        if self.max_distance > Self::MAX_DISTANCE {
            let reason = format!(
                "must be at most {:e}, which keeps f32 squares of distances finite with room to spare, not {:e}",
                Self::MAX_DISTANCE,
                self.max_distance
            );
            return bad("max_distance", reason);
        }
        Ok(())
    }
}
