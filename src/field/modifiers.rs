//! The canonical modifiers, generic over precision. `shaders/modifiers.wgsl` is a
//! line-for-line translation, held to this file function by function by
//! `tests/suite/functions.rs`.

use crate::field::domains::turn;
use crate::real::{Real, V3, v2, v3};
use crate::scene::ModifierKind;
use crate::scene::ValueForm;

/// The value of the modifier of kind `kind` over its child's value `d`, with its packed
/// parameters `q` (a rounding's or an onion's world-space radius or thickness in `q[0]`,
/// a warp's in [`warp`]): its [`ValueForm`]. `at` gives the point in the modifier's frame
/// and that frame's world scale, which only the warps read. Those that move points alone
/// leave the value as it is (they are no tape instruction).
#[inline(always)]
pub fn modifier<T: Real>(kind: ModifierKind, d: T, q: &[f64], at: impl FnOnce() -> (V3<T>, T)) -> T {
    match kind.value_form() {
        Some(ValueForm::Shell) => d.abs() - T::of(q[0]),
        Some(ValueForm::Offset) | None => d - T::of(q[0]),
        Some(ValueForm::Warp) => {
            let (p, s) = at();
            warp(kind, d, q, p, s)
        }
    }
}

/// A warp's value over its child's world value `d`, at the point `p` of the modifier's
/// frame, whose world scale is `s`: in the frame's units, the child's value divided by
/// the warp's stretch on the way to the surface, and at least the distance to the
/// warp's bounding sphere (centre `q[4..7]`, radius `q[7]`, in the frame), times `s`
/// (`docs/architecture.md`, Warps).
///
/// A twist's or a bend's parameters are its rate's size `k` in `q[0]`: its turn stretches
/// space by at most `a = 1 + k r` at the distance `r` from its axis, and `r` grows by at
/// most the distance travelled, so a child's value `v` is at most `a t + k t^2 / 2` at
/// the distance `t` from the surface, and the surface is at least
/// `2 |v| / (a + sqrt(a^2 + 2 k |v|))` away. A displacement's are its amplitude `q[0]`,
/// frequency `q[1]` and `1 / (1 + amplitude frequency)` in `q[2]`: the term's slope is at
/// most `amplitude frequency` (the product of three sines has a gradient of length at
/// most its frequency).
#[inline(always)]
fn warp<T: Real>(kind: ModifierKind, d: T, q: &[f64], p: V3<T>, s: T) -> T {
    let v = d / s;
    let bound = match kind {
        ModifierKind::Displace => (v + T::of(q[0]) * wave(p, T::of(q[1]))) * T::of(q[2]),
        _ => {
            let r = if kind == ModifierKind::Twist { v2(p.x, p.z).length() } else { v2(p.x, p.y).length() };
            let k = T::of(q[0]);
            let a = T::ONE + k * r;
            // Past 1e30 the bound is the sphere's, and `2 k |v|` stays finite.
            let m = v.abs().min(T::of(1e30));
            let far = (m + m) / (a + (a * a + (k + k) * m).sqrt());
            if v < T::ZERO { -far } else { far }
        }
    };
    let c = v3(T::of(q[4]), T::of(q[5]), T::of(q[6]));
    bound.max((p - c).length() - T::of(q[7])) * s
}

/// `sin(f x) sin(f y) sin(f z)`, each angle within half a turn of 0.
#[inline(always)]
fn wave<T: Real>(p: V3<T>, f: T) -> T {
    turn(f * p.x).0 * turn(f * p.y).0 * turn(f * p.z).0
}
