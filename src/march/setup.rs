//! What a frame sets up before its first ray, the same for both backends: validated
//! inputs, the origin the tape is drawn relative to, the hit tolerance, the normal taps'
//! floor and the per-tile object lists. The GPU carries it in its configuration block
//! (`src/gpu/config.rs`, `shaders/config.wgsl`).

use glam::DVec3;

use super::{F32_RESOLUTION, FLAT_RESOLUTION, Lattice, TAP_FLOOR};
use crate::Result;
use crate::compile::{Tape, TileLists};
use crate::real::Real;
use crate::scene::{Camera, Lighting, RenderSettings, Stage};

/// One frame's view of the scene, in the coordinates its rays are traced in.
#[derive(Clone, Debug)]
pub(crate) struct FrameSetup {
    /// The origin the tape is rebased to (`Tape::origin_for` the eye).
    pub origin: DVec3,
    /// The camera relative to `origin`.
    pub camera: Camera,
    /// The settings, validated.
    pub settings: RenderSettings,
    /// The hit tolerance per unit distance: `epsilon` times the pixel cone at the view's
    /// centre, the widest of the frame's ([`FrameSetup::ray_lattice`]).
    pub cone: f64,
    /// The constant hit tolerance: `epsilon` times an orthographic pixel, at least
    /// [`FLAT_RESOLUTION`] of the farthest a contact can lie along its ray or from the
    /// origin.
    pub flat: f64,
    /// The view's axis, a unit vector: the rays' `forward` on both paths.
    pub forward: DVec3,
}

impl FrameSetup {
    /// Validates the inputs and sets the frame up for drawing `tape`.
    pub fn new(tape: &Tape, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<FrameSetup> {
        camera.validate()?;
        lighting.validate()?;
        settings.validate()?;
        // Camera-relative coordinates: points near the eye stay small numbers in f32.
        let origin = Tape::origin_for(camera.eye.as_dvec3());
        let camera = camera.relative_to(origin);
        let (cone, flat) = camera.pixel_footprint(settings.height);
        let eps = settings.epsilon as f64;
        // A perspective view's tolerance per unit distance stays above what f32 resolves,
        // and an orthographic view's above what it resolves where a contact can be: as far
        // along the ray, or from the origin, as the far side of the scene's bounding
        // sphere, or for an unbounded scene the farthest a ray reaches.
        let cone = if cone > 0.0 { (cone * eps).max(F32_RESOLUTION) } else { 0.0 };
        let flat = match flat > 0.0 {
            true => {
                let eye = camera.eye.as_dvec3();
                let diagonal = flat * (settings.width as f64).hypot(settings.height as f64);
                let reach = eye.length() + diagonal / 2.0 + settings.max_distance as f64;
                let b = tape.bounds();
                let c = b.center - origin;
                let far = if b.is_empty() { 0.0 } else { ((c - eye).length().max(c.length()) + b.radius).min(reach) };
                (flat * eps).max(FLAT_RESOLUTION * far)
            }
            false => 0.0,
        };
        let forward = camera.basis().forward;
        Ok(FrameSetup { origin, camera, settings: *settings, cone, flat, forward })
    }

    /// The frame's lattice in precision `T`: its tolerance is the widest of any ray's,
    /// which the clips and the tile lists widen their bounds by.
    pub fn lattice<T: Real>(&self) -> Lattice<T> {
        Lattice::new(T::of(self.cone), T::of(self.flat))
    }

    /// The march's lattice for the ray of unit direction `dir`. A perspective pixel at
    /// angle `theta` off the view's axis spans `cos^2 theta` of the centre's angle along
    /// the radius from the centre (and `cos theta` across it), so its cone is
    /// [`FrameSetup::cone`] times `cos^2 theta`, at least [`F32_RESOLUTION`]: at a field of
    /// view near 180° the centre's pixels span tens of units per unit distance, and
    /// the edge's a millionth of that. (`shaders/step.wgsl`, `set_lattice`, is its twin.)
    #[cfg(feature = "cpu")]
    pub fn ray_lattice<T: Real>(&self, dir: DVec3) -> Lattice<T> {
        let c = dir.dot(self.forward);
        let cone = if self.cone > 0.0 { (self.cone * c * c).max(F32_RESOLUTION) } else { 0.0 };
        Lattice::new(T::of(cone), T::of(self.flat))
    }

    /// The smallest normal tap for `tape`: [`TAP_FLOOR`] of its length scale.
    pub fn tap_floor(&self, tape: &Tape) -> f64 {
        TAP_FLOOR * tape.length_scale(self.settings.max_distance)
    }

    /// With the tile lists among the stages that run, the objects each tile's primary
    /// rays can reach, with the blocks' beams where they run too; `tape` is rebased to
    /// [`FrameSetup::origin`].
    pub fn tiles(&self, tape: &Tape) -> Result<Option<TileLists>> {
        let s = &self.settings;
        let culling = s.culling();
        culling
            .has(Stage::Tiles)
            .then(|| {
                let (size, tolerance) = ([s.width, s.height], (self.cone, self.flat));
                let far = s.max_distance as f64;
                TileLists::build_with(
                    tape,
                    &self.camera,
                    size,
                    tolerance,
                    far,
                    culling.has(Stage::Beams),
                    TileLists::MAX_ENTRIES,
                )
            })
            .transpose()
    }
}
