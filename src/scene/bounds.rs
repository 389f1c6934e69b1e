//! Conservative bounding spheres.

use glam::DVec3;

use super::Transform;

/// A sphere that contains a shape. An infinite radius means "unbounded".
///
/// Outside the sphere, the shape's distance field is at least the distance to the sphere
/// divided by `stretch` (1 for exact fields). That is what lets an evaluator skip a
/// shape whose sphere is farther than a distance it already has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Centre.
    pub center: DVec3,
    /// Radius; `f64::INFINITY` for unbounded shapes, negative for the empty set.
    pub radius: f64,
    /// How much the field may underestimate the distance to the sphere (at least 1).
    pub stretch: f64,
}

impl Bounds {
    /// Contains nothing.
    pub const EMPTY: Bounds = Bounds { center: DVec3::ZERO, radius: -1.0, stretch: 1.0 };

    /// A lower bound of the shape's distance at `p` from the sphere alone: the distance
    /// to the sphere over `stretch` outside it, and `-inf` inside or when unbounded.
    pub fn lower_bound(&self, p: DVec3) -> f64 {
        let d = (p - self.center).length() - self.radius;
        if self.is_infinite() || d <= 0.0 { f64::NEG_INFINITY } else { d / self.stretch }
    }

    /// Whether the shape is unbounded.
    pub fn is_infinite(&self) -> bool {
        self.radius == f64::INFINITY
    }

    /// Whether the sphere contains nothing.
    pub fn is_empty(&self) -> bool {
        self.radius < 0.0
    }

    /// The smallest sphere containing both.
    pub fn union(&self, o: &Bounds) -> Bounds {
        if self.is_empty() {
            return *o;
        }
        if o.is_empty() {
            return *self;
        }
        let stretch = self.stretch.max(o.stretch);
        if self.is_infinite() || o.is_infinite() {
            return Bounds { center: DVec3::ZERO, radius: f64::INFINITY, stretch };
        }
        let d = (o.center - self.center).length();
        if d + o.radius <= self.radius {
            return Bounds { stretch, ..*self };
        }
        if d + self.radius <= o.radius {
            return Bounds { stretch, ..*o };
        }
        let radius = (d + self.radius + o.radius) * 0.5;
        let center = self.center + (o.center - self.center) * ((radius - self.radius) / d);
        Bounds { center, radius, stretch }
    }

    /// A sphere containing the intersection: the smaller of the two.
    pub fn intersection(&self, o: &Bounds) -> Bounds {
        let stretch = self.stretch.max(o.stretch);
        Bounds { stretch, ..if self.radius <= o.radius { *self } else { *o } }
    }

    /// The sphere with its radius grown by `by`.
    pub fn grown(&self, by: f64) -> Bounds {
        if self.is_empty() { *self } else { Bounds { radius: self.radius + by, ..*self } }
    }

    /// The sphere placed by `t`.
    pub fn transformed(&self, t: &Transform) -> Bounds {
        if self.is_empty() || self.is_infinite() {
            return *self;
        }
        Bounds {
            center: t.to_daffine().transform_point3(self.center),
            radius: self.radius * t.scale as f64,
            stretch: self.stretch,
        }
    }
}
