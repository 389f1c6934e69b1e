//! Node transforms: rotation, uniform scale and translation.

use glam::{DAffine3, DQuat, DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::check::{AXES, FieldError, check_each, check_finite, check_positive};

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
        check_each("transform.translation", self.translation.to_array(), AXES, check_finite)?;
        check_each("transform.rotation", self.rotation.to_array(), ["x", "y", "z", "w"], check_finite)?;
        // In f64, as the rotation is normalised: a tiny quaternion's square underflows f32.
        if self.rotation.as_dquat().length_squared() == 0.0 {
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

    /// The transform that undoes this one: `t.inverse() * t` is the identity, to `f32`
    /// rounding (it is computed in f64, from the normalised rotation).
    ///
    /// ```
    /// use sdfmarch::glam::{Quat, Vec3};
    /// use sdfmarch::scene::Transform;
    ///
    /// let t = Transform { translation: Vec3::new(1.0, 2.0, 3.0), rotation: Quat::from_rotation_y(0.5), scale: 2.0 };
    /// let back = t.inverse() * t;
    /// assert!(back.translation.length() < 1e-6 && (back.scale - 1.0).abs() < 1e-6);
    /// ```
    pub fn inverse(&self) -> Transform {
        let rotation = self.drotation().inverse();
        let scale = 1.0 / self.scale as f64;
        let translation = rotation * (-self.translation.as_dvec3() * scale);
        Transform { translation: translation.as_vec3(), rotation: rotation.as_quat(), scale: scale as f32 }
    }
}

/// `outer * inner` places a node by `inner` in a frame placed by `outer`: the transform
/// of a child of `outer`'s node in `outer`'s parent frame (`inner` applies first, as in
/// glam's affine products). Computed in f64, from the normalised rotations.
impl std::ops::Mul for Transform {
    type Output = Transform;

    fn mul(self, inner: Transform) -> Transform {
        let (outer_rotation, scale) = (self.drotation(), self.scale as f64);
        let translation = self.translation.as_dvec3() + outer_rotation * (scale * inner.translation.as_dvec3());
        Transform {
            translation: translation.as_vec3(),
            rotation: (outer_rotation * inner.drotation()).normalize().as_quat(),
            scale: (scale * inner.scale as f64) as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Products and inverses against the f64 affine maps they stand for, at a few points.
    #[test]
    fn products_and_inverses_are_the_affine_maps() {
        let a = Transform { translation: Vec3::new(1.0, -2.0, 0.5), rotation: Quat::from_rotation_x(0.7), scale: 2.5 };
        let b = Transform {
            translation: Vec3::new(-0.3, 4.0, 1.0),
            rotation: Quat::from_euler(glam::EulerRot::YXZ, 0.2, -1.1, 2.0) * 3.0,
            scale: 0.4,
        };
        for p in [DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), DVec3::new(-5.0, 0.1, 7.0)] {
            let product = (a * b).to_daffine().transform_point3(p);
            let expected = a.to_daffine().transform_point3(b.to_daffine().transform_point3(p));
            assert!((product - expected).length() < 1e-5 * (1.0 + expected.length()), "{product} against {expected}");
            for t in [a, b, a * b] {
                let back = t.inverse().to_daffine().transform_point3(t.to_daffine().transform_point3(p));
                assert!((back - p).length() < 1e-5 * (1.0 + p.length()), "{back} against {p}");
            }
        }
    }
}
