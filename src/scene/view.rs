//! Camera and lighting: with the render settings (`settings.rs`), everything besides the
//! geometry that a scene file carries.

use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

use super::check::{AXES, CHANNELS, FieldError, check_each, check_finite};
use crate::{Result, SceneError};

/// A field error of the camera or the lighting as a setting error, its field under `prefix`.
fn setting(prefix: &str, e: FieldError) -> crate::Error {
    SceneError::InvalidSetting { field: format!("{prefix}.{}", e.field), reason: e.reason }.into()
}

/// A colour's channel: finite and not negative (it may pass 1).
fn check_color(field: &str, v: f32) -> Result<(), FieldError> {
    if v.is_finite() && v >= 0.0 {
        return Ok(());
    }
    Err(FieldError::new(field, format!("must be finite and not negative, not {v}")))
}

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Projection {
    /// A pinhole camera.
    Perspective {
        /// Vertical field of view in degrees (not radians), in `(0, 180)`.
        fov_y_degrees: f32,
    },
    /// Parallel rays.
    Orthographic {
        /// Height of the view in world units; positive.
        height: f32,
    },
}

/// A look-at camera, with the conventions in [`docs::architecture`](crate::docs::architecture).
///
/// ```
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::Camera;
///
/// let camera = Camera::perspective_degrees(Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO, 45.0).with_up(Vec3::Z);
/// assert!(camera.validate().is_ok());
/// // The same view, its field of view in radians as glam takes angles.
/// let radians = Camera::perspective_radians(Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO, 45f32.to_radians());
/// let (a, b) = (camera.with_up(Vec3::Y).ray(3, 5, 64, 48).1, radians.ray(3, 5, 64, 48).1);
/// assert!((a - b).length() < 1e-6);
/// let plan = Camera::orthographic(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, 4.0).with_up(Vec3::Z);
/// let (origin, direction) = plan.ray(0, 0, 64, 64);
/// assert!((direction - sdfmarch::glam::DVec3::NEG_Y).length() < 1e-12);
/// assert!(origin.y == 10.0 && origin.z > 1.9); // the top row of a 4-unit-high view
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Position of the eye (the ray origin, or the centre of the orthographic view).
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// Approximate up direction.
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Projection.
    pub projection: Projection,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

/// A camera's orthonormal basis, in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct CameraBasis {
    /// Unit view direction.
    pub forward: DVec3,
    /// Unit right vector.
    pub right: DVec3,
    /// Unit up vector, orthogonal to the other two.
    pub up: DVec3,
}

/// The primary rays of one camera and image size, in f64: [`Camera::rays`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRays {
    basis: CameraBasis,
    eye: DVec3,
    size: (f64, f64),
    /// Half the image plane's height at unit distance (perspective) or in world units.
    extent: f64,
    perspective: bool,
}

impl PixelRays {
    /// The ray through the centre of pixel `(i, j)`, counted from the top left: origin
    /// and unit direction.
    pub fn ray(&self, i: u32, j: u32) -> (DVec3, DVec3) {
        let (b, (w, h), e) = (&self.basis, self.size, self.extent);
        let aspect = w / h;
        let sx = 2.0 * (i as f64 + 0.5) / w - 1.0;
        let sy = 1.0 - 2.0 * (j as f64 + 0.5) / h;
        if self.perspective {
            (self.eye, (b.forward + b.right * (sx * e * aspect) + b.up * (sy * e)).normalize())
        } else {
            (self.eye + b.right * (sx * e * aspect) + b.up * (sy * e), b.forward)
        }
    }
}

impl Camera {
    /// A pinhole camera at `eye` looking at `target`, with a vertical field of view of
    /// `fov_y_degrees` degrees, in `(0, 180)`, and `+Y` up.
    pub fn perspective_degrees(eye: Vec3, target: Vec3, fov_y_degrees: f32) -> Self {
        Camera { eye, target, up: Vec3::Y, projection: Projection::Perspective { fov_y_degrees } }
    }

    /// [`Camera::perspective_degrees`] with the field of view in radians, as glam takes
    /// angles: `fov_y_radians` in `(0, pi)`.
    pub fn perspective_radians(eye: Vec3, target: Vec3, fov_y_radians: f32) -> Self {
        Camera::perspective_degrees(eye, target, fov_y_radians.to_degrees())
    }

    /// A camera with parallel rays along `target - eye`, centred on `eye`, showing `height`
    /// world units vertically, with `+Y` up.
    pub fn orthographic(eye: Vec3, target: Vec3, height: f32) -> Self {
        Camera { eye, target, up: Vec3::Y, projection: Projection::Orthographic { height } }
    }

    /// The same camera with `up` as its approximate up direction; it must not be parallel
    /// to the view direction.
    pub fn with_up(self, up: Vec3) -> Self {
        Camera { up, ..self }
    }

    /// Checks the camera, naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Err(setting("camera", FieldError::new(field, reason)));
        for (field, v) in [("eye", self.eye), ("target", self.target), ("up", self.up)] {
            check_each(field, v.to_array(), AXES, check_finite).map_err(|e| setting("camera", e))?;
        }
        let forward = (self.target - self.eye).as_dvec3();
        if forward.length_squared() == 0.0 {
            return bad("target", "must differ from eye".into());
        }
        // Any length will do for `up`, which is normalised in f64; only its direction counts.
        let Some(up) = self.up.as_dvec3().try_normalize() else { return bad("up", "must not be zero".into()) };
        if forward.normalize().cross(up).length_squared() < 1e-12 {
            return bad("up", "must not be parallel to the view direction".into());
        }
        match self.projection {
            Projection::Perspective { fov_y_degrees } if !(fov_y_degrees > 0.0 && fov_y_degrees < 180.0) => {
                bad("projection.fov_y_degrees", format!("must be in (0, 180) degrees, not {fov_y_degrees}"))
            }
            Projection::Orthographic { height } if !(height > 0.0 && height.is_finite()) => {
                bad("projection.height", format!("must be positive and finite, not {height}"))
            }
            _ => Ok(()),
        }
    }

    /// The same view with `origin` subtracted from the eye and the target, in f64: the
    /// camera for a tape rebased to `origin` (`Tape::rebased`). With `origin` the eye,
    /// the new eye is exactly zero.
    pub(crate) fn relative_to(&self, origin: DVec3) -> Camera {
        let rel = |v: Vec3| (v.as_dvec3() - origin).as_vec3();
        Camera { eye: rel(self.eye), target: rel(self.target), ..*self }
    }

    /// The orthonormal basis: `forward = normalize(target - eye)`,
    /// `right = normalize(cross(forward, up))`, `up' = cross(right, forward)`.
    pub fn basis(&self) -> CameraBasis {
        let forward = (self.target - self.eye).as_dvec3().normalize();
        let right = forward.cross(self.up.as_dvec3()).normalize();
        CameraBasis { forward, right, up: right.cross(forward) }
    }

    /// The ray through the centre of pixel `(i, j)` (counted from the top left) of a
    /// `width` x `height` image: origin and unit direction. [`Camera::rays`] gives the
    /// same rays with the basis worked out once.
    pub fn ray(&self, i: u32, j: u32, width: u32, height: u32) -> (DVec3, DVec3) {
        self.rays(width, height).ray(i, j)
    }

    /// The rays of a `width` x `height` image, [`PixelRays::ray`] for each pixel.
    pub fn rays(&self, width: u32, height: u32) -> PixelRays {
        let extent = match self.projection {
            Projection::Perspective { fov_y_degrees } => ((fov_y_degrees as f64).to_radians() * 0.5).tan(),
            Projection::Orthographic { height: h } => h as f64 * 0.5,
        };
        PixelRays {
            basis: self.basis(),
            eye: self.eye.as_dvec3(),
            size: (width as f64, height as f64),
            extent,
            perspective: matches!(self.projection, Projection::Perspective { .. }),
        }
    }

    /// The angular (perspective) or linear (orthographic) size of one pixel: the
    /// hit tolerance at distance `t` is `epsilon * (cone * t + width)`, with this
    /// returning `(cone, width)`.
    pub fn pixel_footprint(&self, height: u32) -> (f64, f64) {
        match self.projection {
            Projection::Perspective { fov_y_degrees } => {
                (2.0 * ((fov_y_degrees as f64).to_radians() * 0.5).tan() / height as f64, 0.0)
            }
            Projection::Orthographic { height: h } => (0.0, h as f64 / height as f64),
        }
    }
}

/// A light at infinity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalLight {
    /// Direction towards the light; any non-zero length.
    pub direction: Vec3,
    /// Linear RGB radiance.
    pub color: Vec3,
    /// Whether it casts (soft) shadows.
    #[serde(default = "yes")]
    pub shadows: bool,
}

impl DirectionalLight {
    /// The unit direction towards the light, normalised in `f64`, where no `f32` length
    /// overflows or underflows.
    pub fn unit_direction(&self) -> glam::DVec3 {
        self.direction.as_dvec3().normalize()
    }
}

/// `true`, for serde's defaults (`settings.rs` uses it too).
pub(super) fn yes() -> bool {
    true
}

/// How the scene is lit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lighting {
    /// Up to [`Lighting::MAX_LIGHTS`] directional lights.
    pub lights: Vec<DirectionalLight>,
    /// Linear RGB ambient (sky) light.
    pub ambient: Vec3,
    /// Linear RGB colour of rays that miss.
    pub background: Vec3,
    /// Penumbra sharpness of soft shadows: larger is harder.
    #[serde(default = "default_softness")]
    pub shadow_hardness: f32,
    /// How far along a hit's normal its ambient occlusion looks, in world units, where
    /// [`RenderSettings::ao_samples`](super::RenderSettings::ao_samples) turns it on.
    #[serde(default = "default_ao_reach")]
    pub ao_reach: f32,
}

fn default_ao_reach() -> f32 {
    0.25
}

fn default_softness() -> f32 {
    16.0
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            lights: vec![DirectionalLight {
                direction: Vec3::new(0.6, 0.8, 0.4),
                color: Vec3::new(1.3, 1.25, 1.15),
                shadows: true,
            }],
            ambient: Vec3::new(0.3, 0.33, 0.4),
            background: Vec3::new(0.55, 0.65, 0.8),
            shadow_hardness: default_softness(),
            ao_reach: default_ao_reach(),
        }
    }
}

impl Lighting {
    /// The most lights a scene may have.
    pub const MAX_LIGHTS: usize = 4;

    /// Checks the lighting, naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: String, reason: String| Err(setting("lighting", FieldError::new(field, reason)));
        if self.lights.len() > Self::MAX_LIGHTS {
            let reason =
                format!("has {} lights, more than the {} a scene may have", self.lights.len(), Self::MAX_LIGHTS);
            return bad("lights".into(), reason);
        }
        for (i, l) in self.lights.iter().enumerate() {
            let field = format!("lights[{i}].direction");
            check_each(&field, l.direction.to_array(), AXES, check_finite).map_err(|e| setting("lighting", e))?;
            if l.direction.as_dvec3().length_squared() == 0.0 {
                return bad(field, "must not be zero".into());
            }
            check_each(&format!("lights[{i}].color"), l.color.to_array(), CHANNELS, check_color)
                .map_err(|e| setting("lighting", e))?;
        }
        for (field, v) in [("ambient", self.ambient), ("background", self.background)] {
            check_each(field, v.to_array(), CHANNELS, check_color).map_err(|e| setting("lighting", e))?;
        }
        let hardness = self.shadow_hardness;
        if !(hardness > 0.0 && hardness.is_finite()) {
            return bad("shadow_hardness".into(), format!("must be positive and finite, not {hardness}"));
        }
        let reach = self.ao_reach;
        if !(reach > 0.0 && reach.is_finite()) {
            return bad("ao_reach".into(), format!("must be positive and finite, not {reach}"));
        }
        Ok(())
    }
}
