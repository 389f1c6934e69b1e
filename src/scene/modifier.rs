//! Modifiers: unary nodes that reshape the field of the node below them, after Inigo
//! Quilez's catalogue: some change its value (round, onion), some the point it is
//! evaluated at (mirror, repeat, polar repeat, elongation), and the warps (twist, bend,
//! displace) both, with the bound that keeps their value a distance bound.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{AXES, FieldError, MAX_K, check_each, check_non_negative};

/// The modifiers' one list, as `primitives!` is the primitives': each entry is a variant
/// of [`Modifier`] with its fields, its scene-file name and how it changes its child's
/// value ([`ValueForm`]: `offset`, `shell`, `warp`, or `moves` for those that move the
/// point alone); the enum, [`ModifierKind`] (whose order is the opcodes'), the names and
/// the forms are generated from it. Those that change the field's value come first: each
/// is a tape instruction of its own ([`ModifierKind::is_instruction`]). The others are
/// no instruction.
macro_rules! modifiers {
    ($(
        $(#[$doc:meta])*
        $kind:ident $name:literal $form:ident {
            $( $(#[$field_doc:meta])* $field:ident : $ty:ty, )+
        },
    )+) => {
        /// A modifier of the field `d` of the node below it (its child), in the
        /// modifier's own frame. Each keeps the field 1-Lipschitz, so an exact child
        /// stays a distance bound (and exact where each variant says): the warps, whose
        /// point moves stretch space, divide by their stretch where the point is
        /// (`docs/architecture.md`, Warps).
        ///
        /// ```
        /// use sdfmarch::compile::Tape;
        /// use sdfmarch::cpu::distance;
        /// use sdfmarch::glam::{DVec3, Vec3};
        /// use sdfmarch::scene::{Material, Modifier, Primitive, Scene, Transform};
        ///
        /// # fn main() -> sdfmarch::Result<()> {
        /// let mut scene = Scene::new();
        /// let m = scene.add_material(Material::new(Vec3::ONE))?;
        /// let ball = scene.add_primitive(Primitive::Sphere { radius: 0.25 }, m)?;
        /// // Three balls along x, one unit apart, and the row mirrored in z.
        /// let row = scene.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [3, 1, 1] }, ball)?;
        /// scene.set_transform(ball, Transform::from_translation(Vec3::new(0.0, 0.0, 1.0)))?;
        /// let rows = scene.add_modifier(Modifier::Mirror { axes: [false, false, true] }, row)?;
        /// scene.add_root(rows)?;
        /// let tape = Tape::compile(&scene)?;
        /// // Beside the last ball of the row behind.
        /// assert!((distance(&tape, DVec3::new(1.0, 0.0, -2.0)) - 0.75).abs() < 1e-12);
        /// # Ok(())
        /// # }
        /// ```
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "type", deny_unknown_fields)]
        #[non_exhaustive]
        pub enum Modifier {
            $(
                $(#[$doc])*
                #[serde(rename = $name)]
                $kind { $( $(#[$field_doc])* $field: $ty, )+ },
            )+
        }

        /// The kind of a [`Modifier`], without its parameters.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum ModifierKind {
            $(
                #[doc = concat!("See [`Modifier::", stringify!($kind), "`].")]
                $kind,
            )+
        }

        impl ModifierKind {
            /// Every kind, in the order of their opcodes.
            pub const ALL: &[ModifierKind] = &[$(ModifierKind::$kind),+];

            /// The snake-case name used in scene files.
            pub fn name(self) -> &'static str {
                match self { $(ModifierKind::$kind => $name),+ }
            }

            /// How the modifier changes its child's value `d`, where it does; `None` for
            /// one that moves the point instead.
            pub(crate) fn value_form(self) -> Option<ValueForm> {
                match self { $(ModifierKind::$kind => value_form!($form)),+ }
            }
        }

        impl Modifier {
            /// The kind of this modifier.
            pub fn kind(&self) -> ModifierKind {
                match self { $(Modifier::$kind { .. } => ModifierKind::$kind),+ }
            }
        }
    };
}

/// A [`ValueForm`] from its name in `modifiers!`.
macro_rules! value_form {
    (offset) => {
        Some(ValueForm::Offset)
    };
    (shell) => {
        Some(ValueForm::Shell)
    };
    (warp) => {
        Some(ValueForm::Warp)
    };
    (moves) => {
        None
    };
}

/// How a modifier changes its child's value `d` by its world-space parameter `c`, in
/// every evaluator and in the compile's bounds of it (`field::modifier`,
/// `compile::cells::modifier_ceil`, `compile::tolerance`): each form is written once
/// there, each kind names its form in `modifiers!`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ValueForm {
    /// `d - c`: moved out by `c`, and moving with `d`.
    Offset,
    /// `|d| - c`: a shell of `d`'s surface.
    Shell,
    /// A warp's bound (`field::modifiers`): `d` at a moved or displaced point, divided by
    /// the warp's stretch there, and at least the distance to the warp's bounds. It reads
    /// the point in the modifier's frame, and moves with `d` by at most as much.
    Warp,
}

modifiers! {
    /// `d - radius`: the child's surface moved out by `radius`, its edges and corners
    /// rounded. Exact outside an exact child: the distance to the child, less `radius`.
    Round "round" offset {
        /// How far the surface moves out, in the modifier's frame.
        radius: f32,
    },
    /// `|d| - thickness`: a shell of the child's surface, `thickness` to either side
    /// (twice that thick), hollow inside; nested, shells of shells. Exact where the
    /// child is.
    Onion "onion" shell {
        /// Half the shell's thickness, in the modifier's frame.
        thickness: f32,
    },
    /// The child twisted about the frame's y axis: each section normal to y turned by
    /// `rate * y` radians, the child evaluated at `p` turned by that angle about y (by the
    /// right hand, so that for a positive rate the sections turn from +x towards +z as y
    /// grows, as `polar` turns its copies). The
    /// turn stretches space by at most `1 + |rate| r` at the distance `r` from the axis,
    /// so the value is the child's divided by that stretch along the way to the surface
    /// (`docs/architecture.md`, Warps): a bound, exact on the surface's place and where
    /// the child is a sphere about the axis.
    Twist "twist" warp {
        /// Radians of turn per unit along y, in the modifier's frame; either sign.
        rate: f32,
    },
    /// The child bent about the frame's z axis: the child evaluated at `p` turned about
    /// z by `rate * x` radians by the right hand (Quilez's cheap bend), which bends the x
    /// axis into an arch whose ends curve towards -y for a positive rate. A bound as `twist` is, `r` the distance from the z axis.
    Bend "bend" warp {
        /// Radians of turn per unit along x, in the modifier's frame; either sign.
        rate: f32,
    },
    /// The child's surface displaced by a periodic term: `d + amplitude sin(f x) sin(f y)
    /// sin(f z)` in the modifier's frame, `f` the frequency, divided by `1 + amplitude f`,
    /// the largest the term's slope adds to the child's. A bound.
    Displace "displace" warp {
        /// How far the surface moves either way, in the modifier's frame: at least 0.
        amplitude: f32,
        /// Radians per unit of the term along each axis, in the modifier's frame: at
        /// least 0.
        frequency: f32,
    },
    /// The child and its mirror images in the planes through the frame's origin normal
    /// to each axis set: up to eight copies. Exact where the child is: the distance to
    /// the nearest copy (the union of the copies, not a fold that cuts the child at the
    /// planes).
    Mirror "mirror" moves {
        /// The axes mirrored, x, y and z; at least one.
        axes: [bool; 3],
    },
    /// Copies of the child on a grid centred on the frame's origin: `counts` along each
    /// axis, `spacing` apart, or without end along an axis whose count is 0. Exact where
    /// the child is: at each point the copies that can be nearest are evaluated, two along
    /// each repeated axis where the child fits its cell, more where it reaches past it
    /// (`docs/architecture.md`, Domain modifiers). A repeat without end has no bounds, as
    /// a plane has none: every ray evaluates it, up to the view's `max_distance`, unless
    /// a shape it is intersected with bounds it.
    Repeat "repeat" moves {
        /// The distance between neighbouring copies along each axis, in the frame's units;
        /// positive where that axis repeats.
        spacing: Vec3,
        /// How many copies along each axis: 0 for copies without end, 1 where that axis
        /// does not repeat, at most [`MAX_COPIES`].
        counts: [u32; 3],
    },
    /// `count` copies of the child about the frame's y axis, the first where the child
    /// is and the others turned by multiples of `360 / count` degrees. Exact where the
    /// child is, as `repeat` is.
    Polar "polar" moves {
        /// How many copies, at least 1.
        count: u32,
    },
    /// The child stretched along each axis: its half on each side of the plane through
    /// the frame's origin normal to the axis moved out by `extent` along it, and the
    /// slab between filled with the child's section there, the child evaluated at
    /// `p - clamp(p, -extent, extent)` (a sphere elongated along one axis is a capsule).
    /// Exact outside an exact child, and a bound inside it (the slab's points take the
    /// value of the section's).
    Elongate "elongate" moves {
        /// How far each half moves out along x, y and z, in the modifier's frame: each at
        /// least 0 and at most [`MAX_SPACING`].
        extent: Vec3,
    },
}

/// The most copies of a repeat along one axis, and of a polar repeat: indices stay exact
/// in `f32`, and a grid's corner (spacing times half the count) stays finite.
pub const MAX_COPIES: u32 = 1 << 16;

/// The largest spacing of a repeat, so that its grid's extent stays finite in `f32`.
pub const MAX_SPACING: f32 = 1e30;

/// The largest stretch a warp may make over its bounding sphere: `1 + |rate| R` for a
/// twist or a bend (`R` the sphere's radius), `1 + amplitude frequency` for a
/// displacement. Past it the warp's bound lies so far below the distance that a pixel's
/// cone reads a contact across the shape; `Tape::compile` refuses such a warp, naming its
/// `rate` or `frequency`.
pub const MAX_STRETCH: f64 = 16.0;

/// The largest rate of a twist or a bend and frequency of a displacement, in radians per
/// unit of the modifier's frame: the stretch it makes stays finite in `f32` over any
/// distance a scene spans.
pub const MAX_RATE: f32 = 1e6;

impl Modifier {
    /// Checks every parameter, naming the first bad field: each is at least 0 and at most
    /// a blend's largest `k`, where `d - c` stays finite in `f32` for any value the
    /// kernels make.
    ///
    /// A mirror names at least one axis; a repeat's counts are 0 (without end) to
    /// [`MAX_COPIES`] and its spacing is at most [`MAX_SPACING`], positive along each axis
    /// it repeats; a polar
    /// repeat's count is 1 to [`MAX_COPIES`]; a twist's and a bend's rate and a
    /// displacement's frequency are finite and at most [`MAX_RATE`] in size.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (field, c) = match *self {
            Modifier::Round { radius } => ("radius", radius),
            Modifier::Onion { thickness } => ("thickness", thickness),
            Modifier::Mirror { axes } if !axes.contains(&true) => {
                return Err(FieldError::new("axes", "must set at least one axis"));
            }
            Modifier::Mirror { .. } => return Ok(()),
            Modifier::Repeat { spacing, counts } => return check_repeat(spacing, counts),
            Modifier::Polar { count } => return check_count("count", count),
            Modifier::Elongate { extent } => return check_extent(extent),
            Modifier::Twist { rate } | Modifier::Bend { rate } => return check_rate("rate", rate),
            Modifier::Displace { amplitude, frequency } => {
                check_non_negative("frequency", frequency)?;
                check_rate("frequency", frequency)?;
                ("amplitude", amplitude)
            }
        };
        check_non_negative(field, c)?;
        if c > MAX_K {
            return Err(FieldError::new(field, format!("must be at most {MAX_K:e}, where f32 overflows, not {c:e}")));
        }
        Ok(())
    }

    /// How far the surface moves out, in the modifier's frame: a rounding's radius, an
    /// onion's thickness, a displacement's amplitude, and 0 for those that move points.
    pub fn reach(&self) -> f32 {
        match *self {
            Modifier::Round { radius } => radius,
            Modifier::Onion { thickness } => thickness,
            Modifier::Displace { amplitude, .. } => amplitude,
            Modifier::Mirror { .. }
            | Modifier::Repeat { .. }
            | Modifier::Polar { .. }
            | Modifier::Elongate { .. }
            | Modifier::Twist { .. }
            | Modifier::Bend { .. } => 0.0,
        }
    }
}

fn check_rate(field: &str, rate: f32) -> Result<(), FieldError> {
    if rate.is_finite() && rate.abs() <= MAX_RATE {
        return Ok(());
    }
    Err(FieldError::new(field, format!("must be finite and at most {MAX_RATE:e} in size, not {rate:e}")))
}

fn check_count(field: &str, n: u32) -> Result<(), FieldError> {
    if (1..=MAX_COPIES).contains(&n) {
        return Ok(());
    }
    Err(FieldError::new(field, format!("must be 1 to {MAX_COPIES}, not {n}")))
}

fn check_extent(extent: Vec3) -> Result<(), FieldError> {
    check_each("extent", extent.to_array(), AXES, check_non_negative)?;
    for (axis, e) in AXES.iter().zip(extent.to_array()) {
        if e > MAX_SPACING {
            return Err(FieldError::new(
                format!("extent.{axis}"),
                format!("must be at most {MAX_SPACING:e}, not {e:e}"),
            ));
        }
    }
    Ok(())
}

fn check_repeat(spacing: Vec3, counts: [u32; 3]) -> Result<(), FieldError> {
    for (axis, &n) in AXES.iter().zip(&counts) {
        if n > MAX_COPIES {
            return Err(FieldError::new(
                format!("counts.{axis}"),
                format!("must be 0 (without end) to {MAX_COPIES}, not {n}"),
            ));
        }
    }
    check_each("spacing", spacing.to_array(), AXES, check_non_negative)?;
    for ((axis, &n), s) in AXES.iter().zip(&counts).zip(spacing.to_array()) {
        if n != 1 && s == 0.0 {
            return Err(FieldError::new(
                format!("spacing.{axis}"),
                "must be positive where its count is not 1 (where the axis repeats)",
            ));
        }
        if s > MAX_SPACING {
            return Err(FieldError::new(
                format!("spacing.{axis}"),
                format!("must be at most {MAX_SPACING:e}, not {s:e}"),
            ));
        }
    }
    Ok(())
}

impl ModifierKind {
    /// A valid modifier of this kind, for a child about one unit across: what an editor
    /// adds before the user sets its parameter.
    ///
    /// ```
    /// use sdfmarch::scene::ModifierKind;
    ///
    /// for &kind in ModifierKind::ALL {
    ///     let modifier = kind.example();
    ///     assert_eq!(modifier.kind(), kind);
    ///     assert!(modifier.validate().is_ok());
    /// }
    /// ```
    pub fn example(self) -> Modifier {
        match self {
            ModifierKind::Round => Modifier::Round { radius: 0.05 },
            ModifierKind::Onion => Modifier::Onion { thickness: 0.03 },
            ModifierKind::Mirror => Modifier::Mirror { axes: [true, false, false] },
            ModifierKind::Repeat => Modifier::Repeat { spacing: Vec3::splat(1.5), counts: [3, 1, 3] },
            ModifierKind::Polar => Modifier::Polar { count: 6 },
            ModifierKind::Elongate => Modifier::Elongate { extent: Vec3::new(0.5, 0.0, 0.0) },
            ModifierKind::Twist => Modifier::Twist { rate: 1.5 },
            ModifierKind::Bend => Modifier::Bend { rate: 0.5 },
            ModifierKind::Displace => Modifier::Displace { amplitude: 0.03, frequency: 12.0 },
        }
    }

    /// Whether the modifier moves the point its child is evaluated at (mirror, repeat,
    /// polar, elongate, twist, bend): a step of each primitive's way from the world to its
    /// frame.
    pub fn moves_points(self) -> bool {
        !matches!(self, ModifierKind::Round | ModifierKind::Onion | ModifierKind::Displace)
    }

    /// Whether the modifier is a warp (twist, bend, displace): an instruction that reads
    /// the point in its frame and bounds its child's value by its stretch there.
    pub fn is_warp(self) -> bool {
        self.value_form() == Some(ValueForm::Warp)
    }

    /// Whether the modifier changes its child's value (round, onion and the warps): a tape
    /// instruction of its own, after its child's.
    pub fn is_instruction(self) -> bool {
        self.value_form().is_some()
    }
}
