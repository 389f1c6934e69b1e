//! Node transforms: rotation, uniform scale and translation.

use glam::{DAffine3, DQuat, DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::check::{FieldError, check_positive};

/// Places a node in its parent's frame: `p_parent = translation + scale * rotation * p_local`.
///
/// Distances are rescaled by `scale`, which is uniform so that exact distances stay exact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    /// Translation.
    #[serde(default, skip_serializing_if = "is_zero_vec")]
    pub translation: Vec3,
    /// Rotation as a quaternion `[x, y, z, w]`; any non-zero length, normalised on compile.
    #[serde(default, skip_serializing_if = "is_identity_quat")]
    pub rotation: Quat,
    /// Uniform scale; positive.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: f32,
}

fn one() -> f32 {
    1.0
}
fn is_one(v: &f32) -> bool {
    *v == 1.0
}
fn is_zero_vec(v: &Vec3) -> bool {
    *v == Vec3::ZERO
}
fn is_identity_quat(q: &Quat) -> bool {
    *q == Quat::IDENTITY
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// No movement.
    pub const IDENTITY: Transform = Transform { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: 1.0 };

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Transform { translation, ..Self::IDENTITY }
    }

    /// A pure rotation.
    pub fn from_rotation(rotation: Quat) -> Self {
        Transform { rotation, ..Self::IDENTITY }
    }

    /// A pure uniform scale.
    pub fn from_scale(scale: f32) -> Self {
        Transform { scale, ..Self::IDENTITY }
    }

    /// Whether this is exactly the identity.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// Checks every field, naming the first bad one (prefixed `transform.`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if !self.translation.is_finite() {
            return Err(FieldError::new("transform.translation", "must be finite"));
        }
        if !self.rotation.is_finite() {
            return Err(FieldError::new("transform.rotation", "must be finite"));
        }
        if self.rotation.length_squared() == 0.0 {
            return Err(FieldError::new("transform.rotation", "has zero length"));
        }
        check_positive("transform.scale", self.scale)
    }

    /// This transform in f64, with its rotation normalised.
    pub fn to_daffine(&self) -> DAffine3 {
        let q = self.rotation.as_dquat().normalize();
        DAffine3::from_scale_rotation_translation(DVec3::splat(self.scale as f64), q, self.translation.as_dvec3())
    }

    /// The rotation, normalised, in f64.
    pub fn drotation(&self) -> DQuat {
        self.rotation.as_dquat().normalize()
    }
}
