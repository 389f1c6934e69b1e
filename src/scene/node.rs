//! The arena's nodes and the handles that name nodes and materials.

use super::{Blend, Primitive, Transform};

/// A handle type: a position in one of a scene's tables, shown as the bare index.
macro_rules! handle {
    ($(#[$doc:meta])* $name:ident, $index_doc:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(super) u32);

        impl $name {
            #[doc = $index_doc]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

handle!(
    /// A handle to a node of a [`Scene`](super::Scene).
    NodeId,
    "The node's position in the arena."
);
handle!(
    /// A handle to a material of a [`Scene`](super::Scene).
    MaterialId,
    "The material's position in the scene's table."
);

/// What a node is.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum NodeKind {
    /// A leaf shape with its material.
    Primitive {
        /// The shape.
        shape: Primitive,
        /// Its material.
        material: MaterialId,
    },
    /// A binary blend of two earlier nodes.
    Blend {
        /// The operation.
        blend: Blend,
        /// First operand (the minuend of a subtraction).
        a: NodeId,
        /// Second operand (the subtrahend of a subtraction).
        b: NodeId,
    },
}

/// One node of the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Primitive or blend.
    pub kind: NodeKind,
    /// Where the node sits in its parent's frame (the world frame for a root).
    pub transform: Transform,
}
