//! Field checks: each names the field it rejects and says why.

/// A field that failed validation, before it is attached to a node or material (which
/// [`SceneError`](crate::SceneError) then names).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct FieldError {
    /// The field, such as `radius`.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl FieldError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        FieldError { field: field.into(), reason: reason.into() }
    }
}

pub(crate) fn check_finite(field: &str, v: f32) -> Result<(), FieldError> {
    if v.is_finite() {
        return Ok(());
    }
    Err(FieldError::new(field, format!("must be finite, within f32's range of ±{:e}, not {v}", f32::MAX)))
}

pub(crate) fn check_non_negative(field: &str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if v < 0.0 {
        return Err(FieldError::new(field, format!("must not be negative, not {v}")));
    }
    check_normal(field, v, "0 or at least")
}

pub(crate) fn check_positive(field: &str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if v <= 0.0 {
        return Err(FieldError::new(field, format!("must be positive, not {v}")));
    }
    check_normal(field, v, "at least")
}

/// A size of 0 (where the caller allows it) or at least the smallest normal `f32`: below
/// it, `f32` arithmetic loses its precision (and flushes to 0 on many GPUs). `allowed`
/// says what is, before the bound.
fn check_normal(field: &str, v: f32, allowed: &str) -> Result<(), FieldError> {
    if v == 0.0 || v >= f32::MIN_POSITIVE {
        return Ok(());
    }
    Err(FieldError::new(
        field,
        format!("must be {allowed} {:e}, the smallest normal f32, not {v:e}", f32::MIN_POSITIVE),
    ))
}

pub(crate) fn check_unit(field: &str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(FieldError::new(field, format!("must be in [0, 1], not {v}"))) }
}

/// The names of a point's or a direction's components, and of a colour's.
pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];
pub(crate) const CHANNELS: [&str; 3] = ["r", "g", "b"];

/// `check` on each component of `v`, naming the one it rejects `field.x` (with `names`):
/// the name is made only for an error, as every node's transform is checked.
pub(crate) fn check_each<const N: usize>(
    field: &str,
    v: [f32; N],
    names: [&str; N],
    check: impl Fn(&str, f32) -> Result<(), FieldError>,
) -> Result<(), FieldError> {
    names
        .into_iter()
        .zip(v)
        .try_for_each(|(name, c)| check(field, c).map_err(|e| FieldError { field: format!("{field}.{name}"), ..e }))
}
