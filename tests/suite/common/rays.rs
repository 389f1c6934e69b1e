//! Primary rays and hit tolerances built from `docs/architecture.md`'s conventions, in f64,
//! independently of `Camera::ray` and `Camera::pixel_footprint`.

use glam::{DVec3, Vec3};
use sdfmarch::scene::{Bounds, Camera, Projection};

/// The camera of `docs/architecture.md`'s conventions, in f64.
pub struct Rays {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    projection: Projection,
    w: u32,
    h: u32,
}

impl Rays {
    pub fn new(cam: &Camera, w: u32, h: u32) -> Self {
        let v = |v: Vec3| DVec3::new(v.x as f64, v.y as f64, v.z as f64);
        let eye = v(cam.eye);
        let forward = (v(cam.target) - eye).normalize();
        let right = forward.cross(v(cam.up)).normalize();
        let up = right.cross(forward);
        Rays { eye, forward, right, up, projection: cam.projection, w, h }
    }

    /// Pixel `(i, j)` from the top left: origin and unit direction through its centre.
    pub fn ray(&self, i: u32, j: u32) -> (DVec3, DVec3) {
        let (w, h) = (self.w as f64, self.h as f64);
        let sx = 2.0 * (i as f64 + 0.5) / w - 1.0;
        let sy = 1.0 - 2.0 * (j as f64 + 0.5) / h;
        match self.projection {
            Projection::Perspective { fov_y_degrees } => {
                let tan = (fov_y_degrees as f64 / 2.0).to_radians().tan();
                let (x, y) = (sx * tan * w / h, sy * tan);
                (self.eye, (self.forward + self.right * x + self.up * y).normalize())
            }
            Projection::Orthographic { height } => {
                let half = height as f64 / 2.0;
                let (x, y) = (sx * half * w / h, sy * half);
                (self.eye + self.right * x + self.up * y, self.forward)
            }
            other => unimplemented!("no reference rays for {other:?}"),
        }
    }

    /// `epsilon` times the pixel footprint at distance `t` along the ray of direction `d`:
    /// a perspective pixel's is `t` times the centre pixel's angle, `2 tan(fov_y / 2) / H`,
    /// times `cos^2` of the ray's angle to the view's axis; an orthographic pixel's is its
    /// height.
    pub fn tol(&self, epsilon: f64, t: f64, d: DVec3) -> f64 {
        match self.projection {
            Projection::Perspective { fov_y_degrees } => {
                let c = d.dot(self.forward);
                epsilon * 2.0 * (fov_y_degrees as f64 / 2.0).to_radians().tan() / self.h as f64 * c * c * t
            }
            Projection::Orthographic { height } => epsilon * height as f64 / self.h as f64,
            other => unimplemented!("no reference footprint for {other:?}"),
        }
    }

    /// An orthographic tolerance's floor (`docs/march.md`): `4 * 2^-24` of the farthest a
    /// contact can lie along its ray or from the origin, the far side of the scene's
    /// bounding sphere `bounds`, or, unbounded, the eye's distance, half the view's
    /// diagonal and `max_distance` together; 0 for a perspective view. The origin is the
    /// world's: the tests' eyes are within the distance past which the renderers rebase.
    pub fn flat_floor(&self, bounds: Bounds, max_distance: f64) -> f64 {
        let Projection::Orthographic { height } = self.projection else { return 0.0 };
        let diagonal = height as f64 / self.h as f64 * (self.w as f64).hypot(self.h as f64);
        let reach = self.eye.length() + diagonal / 2.0 + max_distance;
        let far = (bounds.center - self.eye).length().max(bounds.center.length()) + bounds.radius;
        4.0 / (1u64 << 24) as f64 * far.min(reach)
    }
}
