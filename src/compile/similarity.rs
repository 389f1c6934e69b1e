//! A similarity transform in f64, composed from a root down to each node, with the
//! range of composed scales the `f32` path represents.

use glam::{DMat3, DQuat, DVec3};

use super::InverseTransform;
use crate::scene::{Bounds, NodeId};
use crate::{Result, SceneError};

/// The composed scales the `f32` path represents, 2^-63 to 2^63: the squares of a scale
/// and of its inverse stay normal `f32` numbers, as the primitives square coordinates in
/// their own frame, which a transform's inverse scale maps world coordinates to.
const SCALE_RANGE: (f64, f64) = (1.0 / (1u64 << 63) as f64, (1u64 << 63) as f64);

/// A similarity transform (rotation, uniform scale, translation) in f64.
#[derive(Clone, Copy, Debug)]
pub(super) struct Similarity {
    pub rotation: DQuat,
    pub translation: DVec3,
    pub scale: f64,
}

impl Similarity {
    pub(super) const IDENTITY: Similarity =
        Similarity { rotation: DQuat::IDENTITY, translation: DVec3::ZERO, scale: 1.0 };

    pub(super) fn then_local(&self, t: &crate::scene::Transform) -> Similarity {
        Similarity {
            rotation: (self.rotation * t.drotation()).normalize(),
            translation: self.translation + self.rotation * (t.translation.as_dvec3() * self.scale),
            scale: self.scale * t.scale as f64,
        }
    }

    /// [`Self::then_local`] for node `id`, or an error naming it where the composed
    /// scale leaves [`SCALE_RANGE`].
    pub(super) fn then_node(&self, id: NodeId, t: &crate::scene::Transform) -> Result<Similarity> {
        let world = self.then_local(t);
        let (lo, hi) = SCALE_RANGE;
        if (lo..=hi).contains(&world.scale) {
            return Ok(world);
        }
        let reason = format!(
            "composes with its ancestors' scales to {:e}, outside the {lo:e} to {hi:e} that the f32 path represents",
            world.scale
        );
        Err(SceneError::InvalidNode { node: id, field: "transform.scale".into(), reason }.into())
    }

    pub(super) fn is_identity(&self) -> bool {
        self.rotation == DQuat::IDENTITY && self.translation == DVec3::ZERO && self.scale == 1.0
    }

    /// Bounds in this frame's parent: placed by the similarity.
    pub(super) fn place(&self, b: &Bounds) -> Bounds {
        if b.is_empty() || b.is_infinite() {
            return *b;
        }
        let center = self.translation + self.rotation * (b.center * self.scale);
        Bounds { center, radius: b.radius * self.scale, stretch: b.stretch }
    }

    pub(super) fn inverse(&self) -> InverseTransform {
        let matrix = DMat3::from_quat(self.rotation).transpose() * (1.0 / self.scale);
        InverseTransform::new(matrix, -(matrix * self.translation), self.scale)
    }
}
