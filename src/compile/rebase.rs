//! Drawing a tape relative to an origin far from the world's: the rebased tape keeps f32
//! precision near the camera however far the scene is from the world origin.

use glam::{DMat3, DVec3};

use super::domain::DomainOp;
use super::{Instr, InverseTransform, Tape};
use crate::scene::PrimitiveKind;

impl Tape {
    /// Past this distance of the eye from the world origin, renderers draw the tape
    /// rebased to the eye ([`Tape::origin_for`]).
    pub(crate) const REBASE_DISTANCE: f64 = 1024.0;

    /// The origin a renderer rebases the tape to for an eye at `eye`: the eye itself once
    /// it is farther than [`Tape::REBASE_DISTANCE`] from the world origin (f32 spacing
    /// there is over 6e-5), else the world origin, so that scenes near it draw exactly
    /// as compiled.
    pub(crate) fn origin_for(eye: DVec3) -> DVec3 {
        if eye.length() > Self::REBASE_DISTANCE { eye } else { DVec3::ZERO }
    }

    /// This tape in coordinates relative to `origin`: the result evaluated at `p` is this
    /// tape evaluated at `origin + p`. Renderers draw a tape rebased to the camera's eye
    /// far from the world origin ([`Tape::origin_for`], with
    /// [`Camera::relative_to`](crate::scene::Camera::relative_to)), so that the
    /// f32 points near the camera are small numbers and keep their precision however far
    /// the scene is from the world origin.
    ///
    /// The offsets are folded in f64 here: each transform's offset gains `matrix * origin`
    /// (for a transform after modifiers that move points, the first step of its chain
    /// does instead, or, for an elongation, its slab's bounds), untransformed primitives and warps get a shared translation, prune spheres
    /// move, and every plane, a world plane since the compile unless such a modifier is
    /// above it, gets `dot(n, origin)` on its offset. Bounds,
    /// the instructions' too, move by `-origin`. The instruction stream, its opcodes and
    /// the stack depth are unchanged.
    pub(crate) fn rebased(&self, origin: DVec3) -> Tape {
        let mut tape = self.clone();
        if origin == DVec3::ZERO {
            return tape;
        }
        for t in tape.transforms.iter_mut().filter(|t| t.domain.is_none()) {
            t.offset += t.matrix * origin;
        }
        // Each chain is stored whole, its first step after another's last. A first step
        // that elongates moves its slab's bounds by the frame point of the origin instead
        // of its own point, which stays small near the origin.
        let mut first = true;
        for stage in &mut tape.domains {
            if first {
                stage.to_frame.offset += stage.to_frame.matrix * origin;
                if stage.op == DomainOp::Elongate {
                    let at = std::mem::take(&mut stage.to_frame.offset).to_array();
                    let q = &self.params[stage.param as usize..];
                    stage.param = tape.params.len() as u32;
                    let (lo, hi) = ((0..3).map(|a| q[a] - at[a]), (0..3).map(|a| q[4 + a] - at[a]));
                    tape.params.extend(lo.chain([0.0]).chain(hi).chain([0.0]));
                }
            }
            first = stage.last;
        }
        let mut shift = None;
        for ins in &mut tape.instrs {
            // A primitive and a warp read the point in their frame.
            let reads_point = match ins {
                Instr::Primitive { .. } => true,
                Instr::Modifier { kind, .. } => kind.is_warp(),
                _ => false,
            };
            match ins {
                Instr::Primitive { kind: PrimitiveKind::Plane, param, transform: None, .. } => {
                    // The compile folds the frame of every plane without a transform into
                    // a world plane.
                    let q = &self.params[*param as usize..];
                    let (n, c) = (DVec3::new(q[0], q[1], q[2]), q[3]);
                    *param = tape.params.len() as u32;
                    tape.params.extend([n.x, n.y, n.z, c + n.dot(origin)]);
                }
                Instr::Prune { param, .. } => {
                    // The proxy's sphere is in world space: move its centre.
                    let at = *param as usize;
                    for (c, o) in tape.params[at..at + 3].iter_mut().zip(origin.to_array()) {
                        *c -= o;
                    }
                }
                Instr::Primitive { transform: transform @ None, .. }
                | Instr::Modifier { transform: transform @ None, .. }
                    if reads_point =>
                {
                    *transform = Some(*shift.get_or_insert_with(|| {
                        tape.transforms.push(InverseTransform::new(DMat3::IDENTITY, origin, 1.0));
                        tape.transforms.len() as u32 - 1
                    }));
                }
                _ => {}
            }
        }
        tape.features.transforms = tape.instrs.iter().any(|i| {
            matches!(i, Instr::Primitive { transform: Some(_), .. } | Instr::Modifier { transform: Some(_), .. })
        });
        tape.bounds.center -= origin;
        for o in &mut tape.objects {
            o.bounds.center -= origin;
        }
        for b in &mut tape.instr_bounds {
            b.center -= origin;
        }
        tape.bvh.rebased(origin);
        tape
    }
}
