//! Bounding proxies: the prune instruction in front of a blend's second operand, and the
//! parameters that prove the operand cannot change the blend.

use crate::scene::{Blend, BlendOp, Bounds, SmoothKernel};

/// A subtree needs at least this many instructions to get a prune
/// ([`Instr::Prune`](super::Instr::Prune)) in front of it: below that, the proxy costs
/// about as much as the subtree.
pub const MIN_PRUNED_LEN: usize = 3;

/// A bounding proxy. Its parameters are eight values at the prune instruction's `param`,
/// in the lanes of [`PruneLane`]. With `top` the value on the stack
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

/// The lanes of a prune's eight parameters: `center.xyz` from [`PruneLane::Center`], then
/// the sphere's radius, `1 / stretch`, `margin` and `sign`; the eighth is 0. The CPU reads
/// them by these names, and the kernel by the constants the prelude generates from them
/// (`PRUNE_CENTER`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PruneLane {
    /// The bounding sphere's centre, three lanes from here.
    Center = 0,
    /// The bounding sphere's radius.
    Radius = 3,
    /// `1 / stretch` of the operand's bound.
    InvStretch = 4,
    /// [`Prune::margin`].
    Margin = 5,
    /// [`Prune::sign`].
    Sign = 6,
}

impl PruneLane {
    /// Every lane, with the name of its WGSL constant.
    pub(crate) const ALL: [(PruneLane, &'static str); 5] = [
        (PruneLane::Center, "PRUNE_CENTER"),
        (PruneLane::Radius, "PRUNE_RADIUS"),
        (PruneLane::InvStretch, "PRUNE_INV_STRETCH"),
        (PruneLane::Margin, "PRUNE_MARGIN"),
        (PruneLane::Sign, "PRUNE_SIGN"),
    ];

    /// Its index among the eight.
    pub(crate) const fn at(self) -> usize {
        self as usize
    }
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
        let mut out = [0.0; 8];
        let c = self.bounds.center;
        out[PruneLane::Center.at()..][..3].copy_from_slice(&[c.x, c.y, c.z]);
        out[PruneLane::Radius.at()] = self.bounds.radius;
        out[PruneLane::InvStretch.at()] = 1.0 / self.bounds.stretch;
        out[PruneLane::Margin.at()] = self.margin;
        out[PruneLane::Sign.at()] = self.sign;
        out
    }
}
