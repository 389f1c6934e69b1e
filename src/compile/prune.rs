//! Bounding proxies: the prune instruction in front of a blend's second operand, and the
//! parameters that prove the operand cannot change the blend.

use crate::scene::{Blend, BlendOp, Bounds, SmoothKernel};

/// A subtree needs at least this many instructions to get a prune
/// ([`Instr::Prune`](super::Instr::Prune)) in front of it: below that, the proxy costs
/// about as much as the subtree.
pub const MIN_PRUNED_LEN: usize = 3;

/// A bounding proxy. Its parameters are eight values at the prune instruction's `param`:
/// `center.xyz, radius, 1 / stretch, margin, sign, 0`. With `top` the value on the stack
/// and `lb` the sphere's lower bound of the operand at `p`, the prune fires when
/// `lb > sign * top + margin`: then the blend returns `top` exactly, with its material.
///
/// - Union (`sign = 1`): the operand is at least `lb`, above `top`.
/// - Subtraction of the operand (`sign = -1`): its negation is at most `-lb`, below `top`.
/// - Their smooth forms with a polynomial kernel: the same, `margin` beyond the kernel's
///   support, where the smooth blend is exactly the hard one (Lipschitz pruning's
///   compact-support argument).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prune {
    /// The operand's world bounding sphere.
    pub bounds: Bounds,
    /// How far beyond `top` the operand must be.
    pub margin: f64,
    /// 1 for a union, -1 for a subtraction of the operand.
    pub sign: f64,
}

impl Prune {
    /// The prune for blending `blend` with an operand bounded by `bounds` evaluated second,
    /// or `None` where no bound can prove the blend equal to the first operand: an
    /// intersection, xor, an exponential kernel, the first operand of a subtraction, or an
    /// unbounded operand.
    pub fn for_blend(blend: &Blend, k_world: f64, second_is_b: bool, bounds: Bounds) -> Option<Prune> {
        if bounds.is_infinite() || bounds.is_empty() {
            return None;
        }
        let support = match (blend.op.is_smooth(), blend.kernel) {
            (false, _) => 0.0,
            (true, SmoothKernel::Quadratic) => 4.0 * k_world,
            (true, SmoothKernel::Cubic) => 6.0 * k_world,
            (true, SmoothKernel::Exponential) => return None,
        };
        let sign = match blend.op {
            BlendOp::Union | BlendOp::SmoothUnion => 1.0,
            BlendOp::Subtraction | BlendOp::SmoothSubtraction if second_is_b => -1.0,
            _ => return None,
        };
        Some(Prune { bounds, margin: support, sign })
    }

    /// The packed parameters.
    pub fn params(&self) -> [f64; 8] {
        let c = self.bounds.center;
        [c.x, c.y, c.z, self.bounds.radius, 1.0 / self.bounds.stretch, self.margin, self.sign, 0.0]
    }
}
