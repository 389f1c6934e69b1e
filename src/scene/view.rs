//! Camera, lighting and render settings: everything besides the geometry that a scene
//! file carries.

use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

use crate::{Result, SceneError};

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
        let bad = |field: &str, reason: &str| {
            Err(SceneError::InvalidSetting { field: format!("camera.{field}"), reason: reason.into() }.into())
        };
        for (field, v) in [("eye", self.eye), ("target", self.target), ("up", self.up)] {
            if !v.is_finite() {
                return bad(field, "must be finite");
            }
        }
        let forward = (self.target - self.eye).as_dvec3();
        if forward.length_squared() == 0.0 {
            return bad("target", "must differ from eye");
        }
        // Any length will do for `up`, which is normalised in f64; only its direction counts.
        let Some(up) = self.up.as_dvec3().try_normalize() else { return bad("up", "must not be zero") };
        if forward.normalize().cross(up).length_squared() < 1e-12 {
            return bad("up", "must not be parallel to the view direction");
        }
        match self.projection {
            Projection::Perspective { fov_y_degrees } if !(fov_y_degrees > 0.0 && fov_y_degrees < 180.0) => {
                bad("projection.fov_y_degrees", "must be in (0, 180) degrees")
            }
            Projection::Orthographic { height } if !(height > 0.0 && height.is_finite()) => {
                bad("projection.height", "must be positive and finite")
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

fn yes() -> bool {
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
        }
    }
}

impl Lighting {
    /// The most lights a scene may have.
    pub const MAX_LIGHTS: usize = 4;

    /// Checks the lighting, naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: String, reason: &str| Err(SceneError::InvalidSetting { field, reason: reason.into() }.into());
        if self.lights.len() > Self::MAX_LIGHTS {
            return bad("lighting.lights".into(), "has more than 4 lights");
        }
        for (i, l) in self.lights.iter().enumerate() {
            if !l.direction.is_finite() || l.direction.length_squared() == 0.0 {
                return bad(format!("lighting.lights[{i}].direction"), "must be finite and non-zero");
            }
            if !l.color.is_finite() || l.color.min_element() < 0.0 {
                return bad(format!("lighting.lights[{i}].color"), "must be finite and not negative");
            }
        }
        for (field, v) in [("ambient", self.ambient), ("background", self.background)] {
            if !v.is_finite() || v.min_element() < 0.0 {
                return bad(format!("lighting.{field}"), "must be finite and not negative");
            }
        }
        if !(self.shadow_hardness > 0.0 && self.shadow_hardness.is_finite()) {
            return bad("lighting.shadow_hardness".into(), "must be positive and finite");
        }
        Ok(())
    }
}

/// Image size and sphere-tracing quality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Most sphere-tracing steps per ray.
    #[serde(default = "default_steps")]
    pub max_steps: u32,
    /// Hit tolerance as a fraction of the pixel footprint at the hit distance
    /// (a pixel-cone epsilon): a ray stops when `d < epsilon * pixel_size(t)`.
    #[serde(default = "default_epsilon")]
    pub epsilon: f32,
    /// Furthest distance a ray travels in an unbounded scene (one with a plane).
    #[serde(default = "default_max_distance")]
    pub max_distance: f32,
    /// Most steps of each shadow ray; 0 turns shadows off.
    #[serde(default = "default_shadow_steps")]
    pub shadow_steps: u32,
    /// Whether evaluation skips objects whose bounds prove them no nearer than what it
    /// has (the picture is the same either way; `false` is for comparison).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub cull: bool,
    /// With `cull`, which of its stages run; all of them by default. Each can be turned
    /// off alone, to measure what it buys.
    #[serde(default, skip_serializing_if = "Stages::is_all")]
    pub stages: Stages,
    /// Whether hits are shaded. With `false`, a depth-only render: no normals, materials,
    /// shadows or shading are computed, and the colour is the background.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub shading: bool,
    /// The largest over-relaxation factor of sphere tracing, in `[1, 2)`: steps are `w`
    /// times the plain step, where `w` is at most `omega` and set per step from how fast
    /// `d` falls, with a fallback to the plain step when a long one may have passed a
    /// surface (Keinert et al.). `1` is plain sphere tracing.
    #[serde(default = "default_omega")]
    pub omega: f32,
}

/// The factor that takes the fewest steps (`docs/performance.md`, "Over-relaxation").
fn default_omega() -> f32 {
    1.8
}

fn is_true(v: &bool) -> bool {
    *v
}

fn default_steps() -> u32 {
    256
}

/// The quality sweep's recommendation (`docs/quality.md`, "The default").
fn default_epsilon() -> f32 {
    0.125
}
fn default_max_distance() -> f32 {
    100.0
}
fn default_shadow_steps() -> u32 {
    48
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            max_steps: default_steps(),
            epsilon: default_epsilon(),
            max_distance: default_max_distance(),
            shadow_steps: default_shadow_steps(),
            cull: true,
            stages: Stages::ALL,
            shading: true,
            omega: default_omega(),
        }
    }
}

/// The stages of culling and pruning (`docs/architecture.md`, "The kernel", explains
/// each), each of which can be turned off alone where [`RenderSettings::cull`] is on. Every
/// combination draws the same picture, to the march's tolerance: the stages only leave
/// out what cannot change it. In a scene file, `settings.stages` lists the fields to
/// change, as in `"stages": { "beams": false }`.
///
/// ```
/// use sdfmarch::scene::{RenderSettings, Stages};
///
/// // Everything but the beams, to measure what they buy.
/// let settings = RenderSettings { stages: Stages { beams: false, ..Stages::ALL }, ..RenderSettings::default() };
/// assert!(settings.culling().tiles && !settings.culling().beams);
/// // Without the tile lists there is nothing to clip to and no beam.
/// let settings = RenderSettings { stages: Stages { tiles: false, ..Stages::ALL }, ..settings };
/// assert!(!settings.culling().clip && !settings.culling().beams && settings.culling().objects);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stages {
    /// Frustum culling and per-tile object lists: a primary ray visits only the objects
    /// its tile can see.
    pub tiles: bool,
    /// Ray clipping to the listed objects' bounds (needs `tiles`).
    pub clip: bool,
    /// Object culling: an object whose bounding sphere is no nearer than the minimum so
    /// far is skipped, and past 64 objects the walk of their hierarchy.
    pub objects: bool,
    /// Prune instructions: a blend's operand that its bounds prove cannot change the
    /// value is jumped over.
    pub prunes: bool,
    /// Regions: each object's tape pruned per cell of space, and over a tile's list
    /// (with `tiles`) the cells' bounds, on which a primary ray steps.
    pub regions: bool,
    /// Beams: each block of pixels starts and ends its rays where its beams did (needs
    /// `tiles`).
    pub beams: bool,
}

impl Stages {
    /// Every stage: the default.
    pub const ALL: Stages = Stages { tiles: true, clip: true, objects: true, prunes: true, regions: true, beams: true };
    /// No stage: what `cull: false` runs.
    pub const NONE: Stages =
        Stages { tiles: false, clip: false, objects: false, prunes: false, regions: false, beams: false };

    /// Whether every stage is on.
    pub fn is_all(&self) -> bool {
        *self == Stages::ALL
    }

    /// Whether any stage is on.
    pub fn any(&self) -> bool {
        *self != Stages::NONE
    }

    /// Each stage with its name, in the order of [`Stages::bits`].
    pub fn named(&self) -> [(&'static str, bool); 6] {
        [
            ("tiles", self.tiles),
            ("clip", self.clip),
            ("objects", self.objects),
            ("prunes", self.prunes),
            ("regions", self.regions),
            ("beams", self.beams),
        ]
    }

    /// These stages with the one called `stage` (a name of [`Stages::named`]) set to
    /// `on`; `None` for a name that is no stage's.
    ///
    /// ```
    /// use sdfmarch::scene::Stages;
    ///
    /// assert_eq!(Stages::ALL.with("beams", false), Some(Stages { beams: false, ..Stages::ALL }));
    /// assert_eq!(Stages::ALL.with("bvh", false), None);
    /// ```
    pub fn with(mut self, stage: &str, on: bool) -> Option<Stages> {
        let flag = match stage {
            "tiles" => &mut self.tiles,
            "clip" => &mut self.clip,
            "objects" => &mut self.objects,
            "prunes" => &mut self.prunes,
            "regions" => &mut self.regions,
            "beams" => &mut self.beams,
            _ => return None,
        };
        *flag = on;
        Some(self)
    }

    /// One bit per stage, bit `k` for the `k`-th of [`Stages::named`]: what the kernel
    /// reads (`STAGE_*` in its generated prelude).
    pub fn bits(&self) -> u32 {
        self.named().iter().enumerate().map(|(k, &(_, on))| (on as u32) << k).sum()
    }
}

impl Default for Stages {
    fn default() -> Self {
        Stages::ALL
    }
}

impl RenderSettings {
    /// The stages that run: none without [`RenderSettings::cull`], else
    /// [`RenderSettings::stages`] less those whose stage they need is off (clipping and
    /// beams need the tile lists).
    pub fn culling(&self) -> Stages {
        if !self.cull {
            return Stages::NONE;
        }
        let s = self.stages;
        Stages { clip: s.clip && s.tiles, beams: s.beams && s.tiles, ..s }
    }

    /// The largest width or height accepted.
    pub const MAX_SIZE: u32 = 16384;
    /// The most pixels accepted.
    pub const MAX_PIXELS: u64 = 1 << 26;
    /// The most steps accepted.
    pub const MAX_STEPS: u32 = 1 << 16;
    /// The largest `max_distance` accepted: the squares of coordinates up to it stay
    /// finite in `f32`, with room for a scene's own extent.
    pub const MAX_DISTANCE: f32 = 1e18;

    /// Checks the settings, naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: String| {
            Err(SceneError::InvalidSetting { field: format!("settings.{field}"), reason }.into())
        };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > Self::MAX_SIZE {
                return bad(field, format!("must be in 1..={}, not {v}", Self::MAX_SIZE));
            }
        }
        let pixels = self.width as u64 * self.height as u64;
        if pixels > Self::MAX_PIXELS {
            return bad("width", format!("x height is {pixels} pixels, over the limit of {}", Self::MAX_PIXELS));
        }
        if self.max_steps == 0 || self.max_steps > Self::MAX_STEPS {
            return bad("max_steps", format!("must be in 1..={}, not {}", Self::MAX_STEPS, self.max_steps));
        }
        if self.shadow_steps > Self::MAX_STEPS {
            return bad("shadow_steps", format!("must be at most {}", Self::MAX_STEPS));
        }
        if !(self.epsilon > 0.0 && self.epsilon.is_finite()) {
            return bad("epsilon", format!("must be positive and finite, not {}", self.epsilon));
        }
        if !(1.0..2.0).contains(&self.omega) {
            return bad("omega", format!("must be in [1, 2), not {}", self.omega));
        }
        if !(self.max_distance > 0.0 && self.max_distance.is_finite()) {
            return bad("max_distance", format!("must be positive and finite, not {}", self.max_distance));
        }
        if self.max_distance > Self::MAX_DISTANCE {
            let reason = format!(
                "must be at most {:e}, which keeps f32 squares of distances finite with room to spare, not {:e}",
                Self::MAX_DISTANCE,
                self.max_distance
            );
            return bad("max_distance", reason);
        }
        Ok(())
    }
}
