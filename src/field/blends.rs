//! The canonical blend kernels, generic over precision. `shaders/blends.wgsl` is a
//! line-for-line translation, held to this file function by function by
//! `tests/suite/functions.rs`.

use crate::real::Real;
use crate::scene::{BlendOp, SmoothKernel};

/// Smooth minimum in Quilez's normalised form: returns the distance and the weight of `a`
/// in `[0, 1]` (used to mix materials). `k = 0` is exactly `min`, with no division:
/// the polynomial kernels only divide once `|a - b|` is inside their support, which is
/// then positive.
pub fn smooth_min<T: Real>(a: T, b: T, k: T, kernel: SmoothKernel) -> (T, T) {
    let x = (a - b).abs();
    let hard = (a.min(b), if a <= b { T::ONE } else { T::ZERO });
    match kernel {
        SmoothKernel::Quadratic | SmoothKernel::Cubic => {
            let (scale, inv) = match kernel {
                SmoothKernel::Quadratic => (T::of(4.0), T::of(0.25)),
                _ => (T::of(6.0), T::of(1.0 / 6.0)),
            };
            let s = k * scale;
            if x >= s {
                return hard;
            }
            let h = (s - x) / s;
            let hp = if kernel == SmoothKernel::Quadratic { h * h } else { h * h * h };
            // The farther operand's weight is hp / 2 (Quilez's mix factor): 1/2 where
            // a = b, falling to 0 at the edge of the support.
            let far = hp * T::of(0.5);
            (a.min(b) - hp * s * inv, if a < b { T::ONE - far } else { far })
        }
        SmoothKernel::Exponential => {
            if k <= T::ZERO {
                return hard;
            }
            let d = a.min(b) - k * (T::ONE + (-x / k).exp2()).log2();
            (d, T::ONE / (T::ONE + ((a - b) / k).exp2()))
        }
    }
}

/// Applies a blend to operand distances `a` and `b` with world-space `k`: the distance and
/// the weight of `a`'s material.
pub fn blend<T: Real>(op: BlendOp, kernel: SmoothKernel, k: T, a: T, b: T) -> (T, T) {
    let pick = |c: bool| if c { T::ONE } else { T::ZERO };
    match op {
        BlendOp::Union => (a.min(b), pick(a <= b)),
        BlendOp::Intersection => (a.max(b), pick(a >= b)),
        BlendOp::Subtraction => (a.max(-b), pick(a >= -b)),
        BlendOp::Xor => (a.min(b).max(-a.max(b)), pick(a.abs() <= b.abs())),
        BlendOp::SmoothUnion => smooth_min(a, b, k, kernel),
        BlendOp::SmoothIntersection => {
            let (d, w) = smooth_min(-a, -b, k, kernel);
            (-d, w)
        }
        BlendOp::SmoothSubtraction => {
            let (d, w) = smooth_min(-a, b, k, kernel);
            (-d, w)
        }
    }
}
