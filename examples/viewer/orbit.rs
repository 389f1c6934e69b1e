//! The viewer's camera: an orbit around a target, panned and zoomed, in perspective or
//! orthographic projection.

use sdfmarch::glam::Vec3;
use sdfmarch::scene::{Bounds, Camera, Projection, RenderSettings};

/// An orbit: the eye at `distance` from `target`, at `yaw` about +y and `pitch` above the
/// horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    /// Vertical field of view of the perspective projection, in degrees.
    pub fov_degrees: f32,
    pub orthographic: bool,
    /// The camera's up direction, as the file has it.
    pub up: Vec3,
    /// The width over the height of the image the camera was framed for, where known, and
    /// of the panel that shows it ([`Orbit::fov`]).
    pub image: Option<f32>,
    pub panel: f32,
}

/// The steepest pitch, short of the pole where the look-at basis turns over.
pub const MAX_PITCH: f32 = 1.55;

impl Orbit {
    /// The orbit that sees what `camera` sees.
    pub fn from_camera(camera: &Camera) -> Orbit {
        let offset = camera.eye - camera.target;
        let distance = offset.length().max(1e-3);
        let (fov_degrees, orthographic) = match camera.projection {
            Projection::Perspective { fov_y_degrees } => (fov_y_degrees, false),
            Projection::Orthographic { height } => (fov_for(height, distance), true),
            _ => (45.0, false),
        };
        Orbit {
            target: camera.target,
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin().clamp(-MAX_PITCH, MAX_PITCH),
            distance,
            fov_degrees,
            orthographic,
            up: camera.up,
            image: None,
            panel: 1.0,
        }
    }

    /// The vertical field of view the panel shows, in degrees: `fov_degrees`, widened
    /// where the panel (`panel`, width over height) is narrower than the image the camera
    /// was framed for (`image`), so that the panel shows that image's whole width, as a
    /// camera whose sensor fits the wider of its sides does; a wider panel shows the
    /// image's whole height.
    pub fn fov(&self) -> f32 {
        match self.image {
            Some(image) if self.panel > 0.0 && self.panel < image => {
                let half = (self.fov_degrees.to_radians() * 0.5).tan() * image / self.panel;
                (2.0 * half.atan()).to_degrees().clamp(1.0, 170.0)
            }
            _ => self.fov_degrees,
        }
    }

    /// The orbit that sees what `camera` sees in the image of `settings`' size, in any
    /// panel ([`Orbit::fov`]).
    pub fn of_file(camera: &Camera, settings: &RenderSettings) -> Orbit {
        Orbit { image: Some(settings.width as f32 / settings.height as f32), ..Orbit::from_camera(camera) }
    }

    /// The camera of this orbit in its panel ([`Orbit::fov`]). An orthographic view shows
    /// the height a perspective one shows at the target.
    pub fn camera(&self) -> Camera {
        self.camera_of(self.fov())
    }

    /// The camera of this orbit for the image it was framed for, as a file keeps it.
    pub fn file_camera(&self) -> Camera {
        self.camera_of(self.fov_degrees)
    }

    fn camera_of(&self, fov: f32) -> Camera {
        let eye = self.target + self.distance * self.direction();
        if self.orthographic {
            Camera::orthographic(eye, self.target, self.view_height(fov)).with_up(self.up)
        } else {
            Camera::perspective_degrees(eye, self.target, fov).with_up(self.up)
        }
    }

    /// The height of the view at the target, in world units, for the field of view `fov`.
    fn view_height(&self, fov: f32) -> f32 {
        2.0 * self.distance * (fov.to_radians() * 0.5).tan()
    }

    /// From the target towards the eye.
    fn direction(&self) -> Vec3 {
        Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), self.yaw.cos() * self.pitch.cos())
    }

    /// Turns the view by a drag of `dx`, `dy` points in a view `width` points wide: a drag
    /// across the whole width turns half a turn, whatever the panel's size.
    pub fn rotate(&mut self, dx: f32, dy: f32, width: f32) {
        let per_point = std::f32::consts::PI / width.max(1.0);
        self.yaw -= dx * per_point;
        self.pitch = (self.pitch + dy * per_point).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves the target in the view plane by a drag of `dx`, `dy` points over a view
    /// `height` points high, so that the point under the cursor follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let basis = self.camera().basis();
        let world_per_point = self.view_height(self.fov()) / height.max(1.0);
        let (right, up) = (basis.right.as_vec3(), basis.up.as_vec3());
        self.target += (-dx * right + dy * up) * world_per_point;
    }

    /// Zooms by `factor` (above 1 moves in).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(1e-3, 1e6);
        }
    }

    /// Frames `spheres` (bounding spheres; unbounded and empty ones are left out) in a
    /// view `aspect` (width over height) wide, keeping the direction of view: aimed at
    /// the centre of their union, from the nearest distance at which every one of them
    /// lies inside the view, with [`MARGIN`] to spare. Each side of the view gives each
    /// sphere a least distance in closed form, since the sphere's distance from that side
    /// grows linearly as the eye backs away; so the spheres of a wide row fill the view's
    /// width, where their one bounding sphere would leave most of it empty. Nothing to
    /// frame leaves the orbit as it is.
    pub fn frame(&mut self, spheres: &[Bounds], aspect: f32) {
        let spheres: Vec<&Bounds> = spheres.iter().filter(|b| !b.is_infinite() && !b.is_empty()).collect();
        let all = spheres.iter().fold(Bounds::EMPTY, |acc, b| acc.union(b));
        if all.is_empty() {
            return;
        }
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect as f64 } else { 1.0 };
        let tv = (self.fov().to_radians() as f64 * 0.5).tan();
        let th = tv * aspect;
        let f = -self.direction().as_dvec3();
        let basis = self.camera().basis();
        let (r, u) = (basis.right, basis.up);
        let target = all.center;
        let least = spheres
            .iter()
            .map(|b| {
                let (c, radius) = (b.center - target, b.radius.max(1e-3));
                if self.orthographic {
                    // The view's half sides at the target grow as `d tan`.
                    ((c.dot(r).abs() + radius) / th).max((c.dot(u).abs() + radius) / tv)
                } else {
                    // Each side through the eye, by its inward normal: the sphere's centre
                    // must lie `radius` inside it, and in front of the eye.
                    let sides = [(th, r), (th, -r), (tv, u), (tv, -u)];
                    sides
                        .iter()
                        .map(|&(t, side)| {
                            let n = (f * t - side).normalize();
                            (radius - n.dot(c)) / n.dot(f)
                        })
                        .fold(radius - c.dot(f), f64::max)
                }
            })
            .fold(0.0, f64::max);
        self.target = target.as_vec3();
        self.distance = ((least * MARGIN) as f32).clamp(1e-3, 1e6);
    }
}

/// How much farther than the least distance a frame puts the eye: room around the
/// spheres, whose own bounds are already loose about their surfaces.
pub const MARGIN: f64 = 1.05;

/// The field of view whose height at `distance` is `height`.
fn fov_for(height: f32, distance: f32) -> f32 {
    (2.0 * (0.5 * height / distance).atan()).to_degrees().clamp(1.0, 120.0)
}
