//! The arena's nodes and the handles that name nodes and materials.

use super::{Blend, Modifier, Primitive, Transform};

/// A handle type: a position in one of a scene's tables, shown as the bare index. It also
/// remembers which scene made it, so that another scene refuses it; handles compare,
/// order and hash by position alone, as the tables' entries do.
macro_rules! handle {
    ($(#[$doc:meta])* $name:ident, $index_doc:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy)]
        pub struct $name {
            index: u32,
            scene: u64,
        }

        impl $name {
            /// Position `index` of the scene whose identity is `scene`.
            pub(super) fn new(index: u32, scene: u64) -> Self {
                $name { index, scene }
            }

            #[doc = $index_doc]
            pub fn index(self) -> usize {
                self.index as usize
            }

            /// The identity of the scene that made it.
            pub(super) fn scene(self) -> u64 {
                self.scene
            }
        }

        impl PartialEq for $name {
            fn eq(&self, other: &Self) -> bool {
                self.index == other.index
            }
        }

        impl Eq for $name {}

        impl std::hash::Hash for $name {
            fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
                self.index.hash(state);
            }
        }

        impl PartialOrd for $name {
            fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(other))
            }
        }

        impl Ord for $name {
            fn cmp(&self, other: &Self) -> std::cmp::Ordering {
                self.index.cmp(&other.index)
            }
        }

        /// As `Name(index)`: the scene's identity depends on how many scenes came before.
        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}({})", stringify!($name), self.index)
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.index)
            }
        }
    };
}

handle!(
    /// A handle to a node of a [`Scene`](super::Scene), which only that scene (and its
    /// clones) accepts.
    NodeId,
    "The node's position in the arena."
);
handle!(
    /// A handle to a material of a [`Scene`](super::Scene), which only that scene (and its
    /// clones) accepts.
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
    /// A modifier of an earlier node's field.
    Modifier {
        /// The modification.
        modifier: Modifier,
        /// The node it modifies.
        child: NodeId,
    },
}

/// One node of the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Primitive, blend or modifier.
    pub kind: NodeKind,
    /// Where the node sits in its parent's frame (the world frame for a root).
    pub transform: Transform,
}
