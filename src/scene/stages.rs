//! The culling and pruning stages, each of which can be turned off alone.

use serde::{Deserialize, Serialize};

/// One stage of culling and pruning (`docs/architecture.md`, "The kernel", explains each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Stage {
    /// Frustum culling and per-tile object lists: a primary ray visits only the objects
    /// its tile can see.
    Tiles,
    /// Ray clipping to the listed objects' bounds (needs [`Stage::Tiles`]), and, with
    /// [`Stage::Regions`], a primary ray's steps clipped to a repeat's copies.
    Clip,
    /// Object culling: an object whose bounding sphere is no nearer than the minimum so
    /// far is skipped, and past 64 objects the walk of their hierarchy.
    Objects,
    /// Prune instructions: a blend's operand that its bounds prove cannot change the
    /// value is jumped over.
    Prunes,
    /// Regions: each object's tape pruned per cell of space, and over a tile's list
    /// (with [`Stage::Tiles`]) the cells' bounds, on which a primary ray steps.
    Regions,
    /// Beams: each block of pixels starts and ends its rays where its beams did (needs
    /// [`Stage::Tiles`]).
    Beams,
}

impl Stage {
    /// Every stage, in the order of [`Stages::bits`].
    pub const ALL: [Stage; 6] =
        [Stage::Tiles, Stage::Clip, Stage::Objects, Stage::Prunes, Stage::Regions, Stage::Beams];

    /// Its name in a scene file's `settings.stages` and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Tiles => "tiles",
            Stage::Clip => "clip",
            Stage::Objects => "objects",
            Stage::Prunes => "prunes",
            Stage::Regions => "regions",
            Stage::Beams => "beams",
        }
    }

    /// The stage called `name`, or `None` for a name that is no stage's.
    ///
    /// ```
    /// use sdfmarch::scene::Stage;
    ///
    /// assert_eq!(Stage::from_name("beams"), Some(Stage::Beams));
    /// assert_eq!(Stage::from_name("bvh"), None);
    /// ```
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Its bit in [`Stages::bits`].
    const fn bit(self) -> u32 {
        1 << self as u32
    }
}

/// A set of [`Stage`]s, each of which can be turned off alone where
/// [`RenderSettings::cull`](super::RenderSettings::cull) is on. Every combination draws the
/// same picture, to the march's tolerance: the stages only leave out what cannot change
/// it. In a scene file, `settings.stages` lists the stages to change, as in
/// `"stages": { "beams": false }`.
///
/// ```
/// use sdfmarch::scene::{RenderSettings, Stage, Stages};
///
/// // Everything but the beams, to measure what they buy.
/// let settings = RenderSettings { stages: Stages::ALL.without(Stage::Beams), ..RenderSettings::default() };
/// assert!(settings.culling().has(Stage::Tiles) && !settings.culling().has(Stage::Beams));
/// // Without the tile lists there is nothing to clip to and no beam.
/// let settings = RenderSettings { stages: Stages::ALL.without(Stage::Tiles), ..settings };
/// let culling = settings.culling();
/// assert!(!culling.has(Stage::Clip) && !culling.has(Stage::Beams) && culling.has(Stage::Objects));
/// ```
#[derive(Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(from = "StagesFile", into = "StagesFile")]
pub struct Stages {
    bits: u32,
}

impl Stages {
    /// Every stage: the default.
    pub const ALL: Stages = Stages { bits: (1 << Stage::ALL.len()) - 1 };
    /// No stage: what `cull: false` runs.
    pub const NONE: Stages = Stages { bits: 0 };

    /// Whether `stage` is in the set.
    pub fn has(self, stage: Stage) -> bool {
        self.bits & stage.bit() != 0
    }

    /// The set with `stage` in it where `on`, and out of it otherwise.
    pub fn with(self, stage: Stage, on: bool) -> Stages {
        let bits = if on { self.bits | stage.bit() } else { self.bits & !stage.bit() };
        Stages { bits }
    }

    /// The set without `stage`.
    pub fn without(self, stage: Stage) -> Stages {
        self.with(stage, false)
    }

    /// Whether every stage is on.
    pub fn is_all(&self) -> bool {
        *self == Stages::ALL
    }

    /// Whether any stage is on.
    pub fn any(&self) -> bool {
        *self != Stages::NONE
    }

    /// One bit per stage, bit `k` for the `k`-th of [`Stage::ALL`]: what the kernel reads
    /// (`STAGE_*` in its generated prelude).
    pub fn bits(&self) -> u32 {
        self.bits
    }
}

impl Default for Stages {
    fn default() -> Self {
        Stages::ALL
    }
}

impl std::fmt::Debug for Stages {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_set().entries(Stage::ALL.into_iter().filter(|&s| self.has(s))).finish()
    }
}

/// [`Stages`] as a scene file writes them: a field per stage, each `true` unless given.
#[derive(Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct StagesFile {
    tiles: bool,
    clip: bool,
    objects: bool,
    prunes: bool,
    regions: bool,
    beams: bool,
}

impl Default for StagesFile {
    fn default() -> Self {
        Stages::ALL.into()
    }
}

impl From<StagesFile> for Stages {
    fn from(f: StagesFile) -> Stages {
        let on = [f.tiles, f.clip, f.objects, f.prunes, f.regions, f.beams];
        Stage::ALL.into_iter().zip(on).fold(Stages::NONE, |s, (stage, on)| s.with(stage, on))
    }
}

impl From<Stages> for StagesFile {
    fn from(s: Stages) -> StagesFile {
        StagesFile {
            tiles: s.has(Stage::Tiles),
            clip: s.has(Stage::Clip),
            objects: s.has(Stage::Objects),
            prunes: s.has(Stage::Prunes),
            regions: s.has(Stage::Regions),
            beams: s.has(Stage::Beams),
        }
    }
}
