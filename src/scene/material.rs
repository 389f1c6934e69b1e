//! Surface materials.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::check::{CHANNELS, FieldError, check_each, check_unit};

/// A surface material, carried through blends: hard blends keep the nearer operand's,
/// smooth blends mix both by the blend weight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Base colour, linear RGB in `[0, 1]`.
    pub albedo: Vec3,
    /// Perceptual roughness in `[0, 1]`.
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    /// Metalness in `[0, 1]`.
    #[serde(default)]
    pub metalness: f32,
}

fn default_roughness() -> f32 {
    0.5
}

impl Material {
    /// A dielectric material of the given albedo and roughness 0.5.
    pub fn new(albedo: Vec3) -> Self {
        Material { albedo, roughness: default_roughness(), metalness: 0.0 }
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_each("albedo", self.albedo.to_array(), CHANNELS, check_unit)?;
        check_unit("roughness", self.roughness)?;
        check_unit("metalness", self.metalness)
    }
}
