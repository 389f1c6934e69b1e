//! Binary blend operations: hard and smooth booleans.

use serde::{Deserialize, Serialize};

use super::FieldError;

/// How two child distances `a` and `b` combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlendOp {
    /// `min(a, b)`: inside either.
    Union,
    /// `max(a, b)`: inside both.
    Intersection,
    /// `a` minus `b`, `max(a, -b)`: inside `a` and outside `b`.
    Subtraction,
    /// Inside exactly one of `a` and `b`: `max(min(a, b), -max(a, b))`.
    Xor,
    /// Union with a fillet of thickness `k`.
    SmoothUnion,
    /// Intersection with a fillet of thickness `k`.
    SmoothIntersection,
    /// `a` minus `b`, with a fillet of thickness `k`.
    SmoothSubtraction,
}

impl BlendOp {
    /// Every operation, in the order of their opcodes.
    pub const ALL: &[BlendOp] = &[
        BlendOp::Union,
        BlendOp::Intersection,
        BlendOp::Subtraction,
        BlendOp::Xor,
        BlendOp::SmoothUnion,
        BlendOp::SmoothIntersection,
        BlendOp::SmoothSubtraction,
    ];

    /// The snake-case name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            BlendOp::Union => "union",
            BlendOp::Intersection => "intersection",
            BlendOp::Subtraction => "subtraction",
            BlendOp::Xor => "xor",
            BlendOp::SmoothUnion => "smooth_union",
            BlendOp::SmoothIntersection => "smooth_intersection",
            BlendOp::SmoothSubtraction => "smooth_subtraction",
        }
    }

    /// Whether the operation reads its blend radius `k`.
    pub fn is_smooth(self) -> bool {
        matches!(self, BlendOp::SmoothUnion | BlendOp::SmoothIntersection | BlendOp::SmoothSubtraction)
    }

    /// Whether swapping `a` and `b` leaves the distance unchanged.
    pub fn is_commutative(self) -> bool {
        !matches!(self, BlendOp::Subtraction | BlendOp::SmoothSubtraction)
    }
}

/// The smooth-minimum kernel of a smooth blend, in Quilez's normalised form: `k` is the
/// blend thickness in world units whatever the kernel, and `k = 0` is the hard operation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SmoothKernel {
    /// Quadratic polynomial, support `4k`. The default.
    #[default]
    Quadratic,
    /// Cubic polynomial, support `6k`; C2 continuous.
    Cubic,
    /// Exponential (log-sum-exp); infinite support, so it never prunes.
    Exponential,
}

impl SmoothKernel {
    /// Every kernel, in the order of their codes.
    pub const ALL: &[SmoothKernel] = &[SmoothKernel::Quadratic, SmoothKernel::Cubic, SmoothKernel::Exponential];

    /// The snake-case name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            SmoothKernel::Quadratic => "quadratic",
            SmoothKernel::Cubic => "cubic",
            SmoothKernel::Exponential => "exponential",
        }
    }
}

/// A blend node's operation and its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blend {
    /// The operation.
    pub op: BlendOp,
    /// Blend thickness in the node's local units; ignored by hard operations.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub k: f32,
    /// Smooth-minimum kernel; ignored by hard operations.
    #[serde(default, skip_serializing_if = "is_default_kernel")]
    pub kernel: SmoothKernel,
}

fn is_zero(k: &f32) -> bool {
    *k == 0.0 && k.is_sign_positive()
}

fn is_default_kernel(k: &SmoothKernel) -> bool {
    *k == SmoothKernel::default()
}

impl Blend {
    /// A hard operation (`k = 0`).
    pub fn hard(op: BlendOp) -> Self {
        Blend { op, k: 0.0, kernel: SmoothKernel::default() }
    }

    /// A smooth operation with the default (quadratic) kernel.
    pub fn smooth(op: BlendOp, k: f32) -> Self {
        Blend { op, k, kernel: SmoothKernel::default() }
    }

    /// The same blend with another kernel.
    pub fn with_kernel(self, kernel: SmoothKernel) -> Self {
        Blend { kernel, ..self }
    }

    /// Checks `k`, naming the field if it is bad.
    pub fn validate(&self) -> Result<(), FieldError> {
        super::check_non_negative("k", self.k)
    }
}
