//! Primitive shapes, after Inigo Quilez's distance-function catalogue.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{AXES, FieldError, check_each, check_finite, check_non_negative, check_positive};

/// The most an ellipsoid's largest radius may be of its smallest: 2^126, the range of
/// normal `f32`s, in which `min / r` stays normal.
const ELLIPSOID_MAX_RATIO: f64 = (1u128 << 126) as f64;

/// The primitives' one list: each entry is a variant of [`Primitive`] with its fields,
/// its scene-file name and whether its distance is `exact` or a `bound`; the enum, its
/// [`PrimitiveKind`] (whose order is the opcodes') and the names are generated from it.
/// Each concern's table (the parameters' check, bounds and packing, the field function,
/// the WGSL function `sd_<name>`, the example) is an exhaustive match over it, so a new
/// entry is one line here and the compiler names each table that lacks it.
macro_rules! primitives {
    ($(
        $(#[$doc:meta])*
        $kind:ident $name:literal $exact:ident {
            $( $(#[$field_doc:meta])* $field:ident : $ty:ty, )+
        },
    )+) => {
        /// A primitive shape in its own local frame, centred on the origin unless noted.
        ///
        /// Sizes are in local units. Every variant documents whether its distance is exact (a true
        /// Euclidean distance) or a bound (never larger than the true distance).
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "type", deny_unknown_fields)]
        #[non_exhaustive]
        pub enum Primitive {
            $(
                $(#[$doc])*
                #[serde(rename = $name)]
                $kind { $( $(#[$field_doc])* $field: $ty, )+ },
            )+
        }

        /// The kind of a [`Primitive`], without its parameters.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum PrimitiveKind {
            $(
                #[doc = concat!("See [`Primitive::", stringify!($kind), "`].")]
                $kind,
            )+
        }

        impl PrimitiveKind {
            /// Every kind, in the order of their opcodes.
            pub const ALL: &[PrimitiveKind] = &[$(PrimitiveKind::$kind),+];

            /// The snake-case name used in scene files.
            pub fn name(self) -> &'static str {
                match self { $(PrimitiveKind::$kind => $name),+ }
            }

            /// Whether the distance is exact (true) or only a lower bound (false).
            pub fn is_exact(self) -> bool {
                match self { $(PrimitiveKind::$kind => primitives!(@exact $exact)),+ }
            }
        }

        impl Primitive {
            /// The kind of this primitive.
            pub fn kind(&self) -> PrimitiveKind {
                match self { $(Primitive::$kind { .. } => PrimitiveKind::$kind),+ }
            }
        }
    };
    (@exact exact) => { true };
    (@exact bound) => { false };
}

primitives! {
    /// A sphere. Exact.
    Sphere "sphere" exact {
        /// Radius.
        radius: f32,
    },
    /// An axis-aligned box. Exact.
    Box "box" exact {
        /// Half the size along each axis.
        half_extents: Vec3,
    },
    /// A box with rounded edges; `half_extents` is the outer size. Exact.
    RoundBox "round_box" exact {
        /// Half the outer size along each axis.
        half_extents: Vec3,
        /// Edge radius, at most the smallest half extent.
        radius: f32,
    },
    /// The edges of a box, as square bars. Exact.
    BoxFrame "box_frame" exact {
        /// Half the outer size along each axis.
        half_extents: Vec3,
        /// Bar thickness, at most the smallest half extent.
        thickness: f32,
    },
    /// A torus around the y axis. Exact.
    Torus "torus" exact {
        /// Distance from the centre to the middle of the tube.
        major_radius: f32,
        /// Tube radius.
        minor_radius: f32,
    },
    /// An arc of a torus whose tube circle lies in the xy plane (axis z), symmetric about
    /// +y, spanning `half_angle` radians either side of +y. Exact.
    CappedTorus "capped_torus" exact {
        /// Distance from the centre to the middle of the tube.
        major_radius: f32,
        /// Tube radius.
        minor_radius: f32,
        /// Half the arc's opening angle, in radians, in `[0, pi]`.
        half_angle: f32,
    },
    /// A capsule between two points. Exact.
    Capsule "capsule" exact {
        /// First end point.
        a: Vec3,
        /// Second end point.
        b: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A capsule along the y axis from `-half_height` to `+half_height`. Exact.
    VerticalCapsule "vertical_capsule" exact {
        /// Half the length of the axis segment.
        half_height: f32,
        /// Radius.
        radius: f32,
    },
    /// A capped cylinder along the y axis. Exact.
    Cylinder "cylinder" exact {
        /// Half the height.
        half_height: f32,
        /// Radius.
        radius: f32,
    },
    /// A capped cylinder along y with rounded rims; sizes are outer sizes. Exact.
    RoundedCylinder "rounded_cylinder" exact {
        /// Half the outer height.
        half_height: f32,
        /// Outer radius.
        radius: f32,
        /// Rim radius, at most `radius` and `half_height`.
        rounding: f32,
    },
    /// An axis-aligned ellipsoid. A bound, not exact.
    Ellipsoid "ellipsoid" bound {
        /// Semi-axes; each must be positive, and the largest at most 2^126 times the
        /// smallest.
        radii: Vec3,
    },
    /// A hexagonal prism along z. Exact.
    HexPrism "hex_prism" exact {
        /// Distance from the axis to the middle of a side (the apothem).
        apothem: f32,
        /// Half the length along z.
        half_length: f32,
    },
    /// An equilateral triangular prism along z, apex towards +y. A bound.
    TriPrism "tri_prism" bound {
        /// Circumradius of the triangle (centre to a corner).
        radius: f32,
        /// Half the length along z.
        half_length: f32,
    },
    /// A cone with its tip at the origin and its base `height` below it. Exact.
    Cone "cone" exact {
        /// Base radius; positive.
        radius: f32,
        /// Height; positive.
        height: f32,
    },
    /// A truncated cone along y from `-half_height` (radius `bottom_radius`) to
    /// `+half_height` (radius `top_radius`). Exact.
    CappedCone "capped_cone" exact {
        /// Half the height; positive.
        half_height: f32,
        /// Radius at `y = -half_height`.
        bottom_radius: f32,
        /// Radius at `y = +half_height`.
        top_radius: f32,
    },
    /// The half-space `dot(p, normal) + offset <= 0`. Exact, and unbounded.
    Plane "plane" exact {
        /// Outward normal; any non-zero length, normalised on compile.
        normal: Vec3,
        /// Signed offset along the normal.
        offset: f32,
    },
}

impl Primitive {
    /// Whether the distance is exact rather than a bound.
    pub fn is_exact(&self) -> bool {
        self.kind().is_exact()
    }

    /// Checks every parameter, naming the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        match *self {
            Primitive::Sphere { radius } => check_non_negative("radius", radius),
            Primitive::Box { half_extents } => check_vec_non_negative("half_extents", half_extents),
            Primitive::RoundBox { half_extents, radius } => {
                check_vec_non_negative("half_extents", half_extents)?;
                check_non_negative("radius", radius)?;
                check_at_most("radius", radius, half_extents.min_element(), "the smallest half extent")
            }
            Primitive::BoxFrame { half_extents, thickness } => {
                check_vec_non_negative("half_extents", half_extents)?;
                check_non_negative("thickness", thickness)?;
                check_at_most("thickness", thickness, half_extents.min_element(), "the smallest half extent")
            }
            Primitive::Torus { major_radius, minor_radius } => {
                check_non_negative("major_radius", major_radius)?;
                check_non_negative("minor_radius", minor_radius)
            }
            Primitive::CappedTorus { major_radius, minor_radius, half_angle } => {
                check_non_negative("major_radius", major_radius)?;
                check_non_negative("minor_radius", minor_radius)?;
                check_non_negative("half_angle", half_angle)?;
                check_at_most("half_angle", half_angle, std::f32::consts::PI, "pi")
            }
            Primitive::Capsule { a, b, radius } => {
                check_vec_finite("a", a)?;
                check_vec_finite("b", b)?;
                check_non_negative("radius", radius)
            }
            Primitive::VerticalCapsule { half_height, radius } | Primitive::Cylinder { half_height, radius } => {
                check_non_negative("half_height", half_height)?;
                check_non_negative("radius", radius)
            }
            Primitive::RoundedCylinder { half_height, radius, rounding } => {
                check_non_negative("half_height", half_height)?;
                check_non_negative("radius", radius)?;
                check_non_negative("rounding", rounding)?;
                check_at_most("rounding", rounding, radius.min(half_height), "radius and half_height")
            }
            Primitive::Ellipsoid { radii } => {
                check_each("radii", radii.to_array(), AXES, check_positive)?;
                // The f32 path scales by `min / r` (`field::primitive`), a normal f32 within
                // this ratio.
                let ratio = radii.max_element() as f64 / radii.min_element() as f64;
                if ratio > ELLIPSOID_MAX_RATIO {
                    let reason = format!(
                        "the largest may be at most 2^126 times the smallest (f32's normal range), not {ratio:e} times"
                    );
                    return Err(FieldError::new("radii", reason));
                }
                Ok(())
            }
            Primitive::HexPrism { apothem, half_length } => {
                check_non_negative("apothem", apothem)?;
                check_non_negative("half_length", half_length)
            }
            Primitive::TriPrism { radius, half_length } => {
                check_non_negative("radius", radius)?;
                check_non_negative("half_length", half_length)
            }
            Primitive::Cone { radius, height } => {
                check_positive("radius", radius)?;
                check_positive("height", height)
            }
            Primitive::CappedCone { half_height, bottom_radius, top_radius } => {
                check_positive("half_height", half_height)?;
                check_non_negative("bottom_radius", bottom_radius)?;
                check_non_negative("top_radius", top_radius)
            }
            Primitive::Plane { normal, offset } => {
                check_vec_finite("normal", normal)?;
                check_finite("offset", offset)?;
                // In f64, as the normal is normalised: a tiny one's square underflows f32.
                if normal.as_dvec3().length_squared() > 0.0 {
                    Ok(())
                } else {
                    Err(FieldError::new("normal", "must have a non-zero length"))
                }
            }
        }
    }

    /// Centre and radius of a sphere, in the local frame, that contains the shape;
    /// the radius is infinite for unbounded shapes.
    pub fn local_bounds(&self) -> (glam::DVec3, f64) {
        use glam::DVec3;
        let f = |v: f32| v as f64;
        let hyp = |a: f64, b: f64| (a * a + b * b).sqrt();
        match *self {
            Primitive::Sphere { radius } => (DVec3::ZERO, f(radius)),
            Primitive::Box { half_extents: h }
            | Primitive::RoundBox { half_extents: h, .. }
            | Primitive::BoxFrame { half_extents: h, .. } => (DVec3::ZERO, h.as_dvec3().length()),
            Primitive::Torus { major_radius, minor_radius }
            | Primitive::CappedTorus { major_radius, minor_radius, .. } => {
                (DVec3::ZERO, f(major_radius) + f(minor_radius))
            }
            Primitive::Capsule { a, b, radius } => {
                let (a, b) = (a.as_dvec3(), b.as_dvec3());
                ((a + b) * 0.5, (b - a).length() * 0.5 + f(radius))
            }
            Primitive::VerticalCapsule { half_height, radius } => (DVec3::ZERO, f(half_height) + f(radius)),
            Primitive::Cylinder { half_height, radius } | Primitive::RoundedCylinder { half_height, radius, .. } => {
                (DVec3::ZERO, hyp(f(half_height), f(radius)))
            }
            Primitive::Ellipsoid { radii } => (DVec3::ZERO, f(radii.max_element())),
            Primitive::HexPrism { apothem, half_length } => {
                (DVec3::ZERO, hyp(f(apothem) * 2.0 / 3f64.sqrt(), f(half_length)))
            }
            Primitive::TriPrism { radius, half_length } => (DVec3::ZERO, hyp(f(radius), f(half_length))),
            Primitive::Cone { radius, height } => {
                let (r, h) = (f(radius), f(height));
                // The smallest sphere through the tip and the base rim, or around the base.
                if r >= h {
                    (DVec3::new(0.0, -h, 0.0), r)
                } else {
                    let c = (r * r + h * h) / (2.0 * h);
                    (DVec3::new(0.0, -c, 0.0), c)
                }
            }
            Primitive::CappedCone { half_height, bottom_radius, top_radius } => {
                (DVec3::ZERO, hyp(f(half_height), f(bottom_radius.max(top_radius))))
            }
            Primitive::Plane { .. } => (DVec3::ZERO, f64::INFINITY),
        }
    }

    /// How far from the shape a point can be per unit of its distance: where the distance is
    /// `d >= 0`, the point is within `d` times this of the shape. 1 for exact distances.
    pub fn bound_stretch(&self) -> f64 {
        match *self {
            // A max of face planes: pushing every face out by d moves a corner (two sides and
            // a cap, or a side, the base and a cap) by sqrt(5) d.
            Primitive::TriPrism { .. } => 5f64.sqrt(),
            // The surface point on the ray from the centre, p / |p / r|, is at most
            // d * max(r) / min(r) away.
            Primitive::Ellipsoid { radii } => radii.max_element() as f64 / radii.min_element() as f64,
            _ => 1.0,
        }
    }
}

impl PrimitiveKind {
    /// A valid shape of this kind, about one unit across and centred on the origin (the
    /// plane is `y = 0`): what an editor adds before the user sets its parameters.
    ///
    /// ```
    /// use sdfmarch::scene::PrimitiveKind;
    ///
    /// for &kind in PrimitiveKind::ALL {
    ///     let shape = kind.example();
    ///     assert_eq!(shape.kind(), kind);
    ///     assert!(shape.validate().is_ok());
    /// }
    /// ```
    pub fn example(self) -> Primitive {
        let v = Vec3::splat;
        match self {
            PrimitiveKind::Sphere => Primitive::Sphere { radius: 0.5 },
            PrimitiveKind::Box => Primitive::Box { half_extents: v(0.4) },
            PrimitiveKind::RoundBox => Primitive::RoundBox { half_extents: v(0.4), radius: 0.08 },
            PrimitiveKind::BoxFrame => Primitive::BoxFrame { half_extents: v(0.45), thickness: 0.05 },
            PrimitiveKind::Torus => Primitive::Torus { major_radius: 0.4, minor_radius: 0.12 },
            PrimitiveKind::CappedTorus => {
                Primitive::CappedTorus { major_radius: 0.4, minor_radius: 0.1, half_angle: 2.0 }
            }
            PrimitiveKind::Capsule => {
                Primitive::Capsule { a: Vec3::new(0.0, -0.3, 0.0), b: Vec3::new(0.0, 0.3, 0.0), radius: 0.2 }
            }
            PrimitiveKind::VerticalCapsule => Primitive::VerticalCapsule { half_height: 0.3, radius: 0.2 },
            PrimitiveKind::Cylinder => Primitive::Cylinder { half_height: 0.4, radius: 0.3 },
            PrimitiveKind::RoundedCylinder => {
                Primitive::RoundedCylinder { half_height: 0.4, radius: 0.3, rounding: 0.05 }
            }
            PrimitiveKind::Ellipsoid => Primitive::Ellipsoid { radii: Vec3::new(0.5, 0.3, 0.4) },
            PrimitiveKind::HexPrism => Primitive::HexPrism { apothem: 0.35, half_length: 0.3 },
            PrimitiveKind::TriPrism => Primitive::TriPrism { radius: 0.4, half_length: 0.3 },
            PrimitiveKind::Cone => Primitive::Cone { radius: 0.4, height: 0.8 },
            PrimitiveKind::CappedCone => {
                Primitive::CappedCone { half_height: 0.4, bottom_radius: 0.4, top_radius: 0.15 }
            }
            PrimitiveKind::Plane => Primitive::Plane { normal: Vec3::Y, offset: 0.0 },
        }
    }
}

fn check_vec_finite(field: &str, v: Vec3) -> Result<(), FieldError> {
    check_each(field, v.to_array(), AXES, check_finite)
}

fn check_vec_non_negative(field: &str, v: Vec3) -> Result<(), FieldError> {
    check_each(field, v.to_array(), AXES, check_non_negative)
}

fn check_at_most(field: &'static str, v: f32, limit: f32, what: &str) -> Result<(), FieldError> {
    if v <= limit { Ok(()) } else { Err(FieldError::new(field, format!("{v} exceeds {what} ({limit})"))) }
}
