//! The canonical modifiers, generic over precision. `shaders/modifiers.wgsl` is a
//! line-for-line translation, held to this file function by function by
//! `tests/suite/functions.rs`.

use crate::real::Real;
use crate::scene::ModifierKind;
use crate::scene::ValueForm;

/// The value of the modifier of kind `kind` over its child's value `d`, whose packed
/// parameter (the world-space radius or thickness) is `q[0]`: its [`ValueForm`]. Those
/// that move points leave the value as it is (their parameter is 0, and they are no tape
/// instruction).
#[inline(always)]
pub fn modifier<T: Real>(kind: ModifierKind, d: T, q: &[f64]) -> T {
    let c = T::of(q[0]);
    match kind.value_form() {
        Some(ValueForm::Shell) => d.abs() - c,
        Some(ValueForm::Offset) | None => d - c,
    }
}
