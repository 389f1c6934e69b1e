//! Modifiers: unary nodes that reshape the field of the node below them, after Inigo
//! Quilez's catalogue.

use serde::{Deserialize, Serialize};

use super::{FieldError, MAX_K, check_non_negative};

/// The modifiers' one list, as `primitives!` is the primitives': each entry is a variant
/// of [`Modifier`] with its fields and its scene-file name; the enum, [`ModifierKind`]
/// (whose order is the opcodes') and the names are generated from it.
macro_rules! modifiers {
    ($(
        $(#[$doc:meta])*
        $kind:ident $name:literal {
            $( $(#[$field_doc:meta])* $field:ident : $ty:ty, )+
        },
    )+) => {
        /// A modifier of the field `d` of the node below it (its child), in the
        /// modifier's own frame. Each keeps the field 1-Lipschitz, so an exact child
        /// stays a distance bound (and exact where each variant says).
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
        }

        impl Modifier {
            /// The kind of this modifier.
            pub fn kind(&self) -> ModifierKind {
                match self { $(Modifier::$kind { .. } => ModifierKind::$kind),+ }
            }
        }
    };
}

modifiers! {
    /// `d - radius`: the child's surface moved out by `radius`, its edges and corners
    /// rounded. Exact outside an exact child: the distance to the child, less `radius`.
    Round "round" {
        /// How far the surface moves out, in the modifier's frame.
        radius: f32,
    },
    /// `|d| - thickness`: a shell of the child's surface, `thickness` to either side
    /// (twice that thick), hollow inside; nested, shells of shells. Exact where the
    /// child is.
    Onion "onion" {
        /// Half the shell's thickness, in the modifier's frame.
        thickness: f32,
    },
}

impl Modifier {
    /// Checks every parameter, naming the first bad field: each is at least 0 and at most
    /// a blend's largest `k`, where `d - c` stays finite in `f32` for any value the
    /// kernels make.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (field, c) = match *self {
            Modifier::Round { radius } => ("radius", radius),
            Modifier::Onion { thickness } => ("thickness", thickness),
        };
        check_non_negative(field, c)?;
        if c > MAX_K {
            return Err(FieldError::new(field, format!("must be at most {MAX_K:e}, where f32 overflows, not {c:e}")));
        }
        Ok(())
    }

    /// Its one parameter, in the modifier's frame: how far the surface moves out.
    pub fn reach(&self) -> f32 {
        match *self {
            Modifier::Round { radius } => radius,
            Modifier::Onion { thickness } => thickness,
        }
    }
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
        }
    }
}
