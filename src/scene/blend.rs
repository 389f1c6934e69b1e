//! Binary blend operations: hard and smooth booleans.

use serde::{Deserialize, Serialize};

use super::FieldError;

/// The largest blend thickness `k`, in a node's frame and in world units: the kernels'
/// supports, up to six times `k`, stay finite in `f32` with room to spare.
pub(crate) const MAX_K: f32 = f32::MAX / 8.0;

/// How two child distances `a` and `b` combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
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

    /// Whether the operation has a blend thickness `k` and a kernel.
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
#[non_exhaustive]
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
    /// `op` with blend thickness `k`: positive for a smooth operation (0 makes it hard), and
    /// 0 for a hard one, which has no thickness (validation rejects any other `k`). The
    /// kernel is the default, quadratic one. For a fixed operation the named constructors
    /// ([`Blend::union`], [`Blend::smooth_union`], ...) read better.
    pub fn new(op: BlendOp, k: f32) -> Self {
        Blend { op, k, kernel: SmoothKernel::default() }
    }

    /// `min(a, b)`: inside either.
    pub fn union() -> Self {
        Blend::new(BlendOp::Union, 0.0)
    }

    /// `max(a, b)`: inside both.
    pub fn intersection() -> Self {
        Blend::new(BlendOp::Intersection, 0.0)
    }

    /// `a` minus `b`: inside `a` and outside `b`.
    pub fn subtraction() -> Self {
        Blend::new(BlendOp::Subtraction, 0.0)
    }

    /// Inside exactly one of `a` and `b`.
    pub fn xor() -> Self {
        Blend::new(BlendOp::Xor, 0.0)
    }

    /// Union with a fillet of thickness `k`, with the quadratic kernel: where the two
    /// distances are equal the surface moves out by `k`, and the blend reaches as far as
    /// the distances are `4k` apart (`6k` with [`SmoothKernel::Cubic`], everywhere with
    /// [`SmoothKernel::Exponential`]; [`Blend::with_kernel`]). So `k` of a tenth of the
    /// shapes' size draws a fillet where they meet, and `k` near their size one blob.
    pub fn smooth_union(k: f32) -> Self {
        Blend::new(BlendOp::SmoothUnion, k)
    }

    /// Intersection with a fillet of thickness `k`, with the quadratic kernel: the reach
    /// of [`Blend::smooth_union`]'s, `4k`.
    pub fn smooth_intersection(k: f32) -> Self {
        Blend::new(BlendOp::SmoothIntersection, k)
    }

    /// `a` minus `b`, with a fillet of thickness `k`, with the quadratic kernel: the reach
    /// of [`Blend::smooth_union`]'s, `4k`.
    pub fn smooth_subtraction(k: f32) -> Self {
        Blend::new(BlendOp::SmoothSubtraction, k)
    }

    /// The same smooth blend with another kernel (a hard blend has none: validation
    /// rejects any but the default).
    pub fn with_kernel(self, kernel: SmoothKernel) -> Self {
        Blend { kernel, ..self }
    }

    /// Checks `k` and `kernel`, naming the field if one is bad: `k` is finite and not
    /// negative, and a hard operation has neither a thickness nor a kernel of its own.
    pub fn validate(&self) -> Result<(), FieldError> {
        super::check_non_negative("k", self.k)?;
        if self.k > MAX_K {
            return Err(FieldError::new(
                "k",
                format!("must be at most {MAX_K:e}, where the f32 kernels overflow, not {:e}", self.k),
            ));
        }
        if !self.op.is_smooth() {
            let only =
                |field| Err(FieldError::new(field, format!("is only for smooth operations, not `{}`", self.op.name())));
            if self.k != 0.0 {
                return only("k");
            }
            if self.kernel != SmoothKernel::default() {
                return only("kernel");
            }
        }
        Ok(())
    }
}
