//! Per-tile object lists: for each square of pixels on the screen, the tape's objects
//! whose bounding spheres the tile's primary rays can reach. Objects in no list are
//! outside the view frustum. `shaders/objects.wgsl` reads them (`TileBuffer`).
//!
//! The lists are conservative: every primary ray of a tile lies inside a cone (or, for
//! orthographic cameras, a box) around the tile's corner rays, and an object is left out
//! only when its sphere misses that volume. A ray can therefore hit only listed objects,
//! and marching on their minimum alone is a valid sphere trace of that ray. Shadow rays
//! and normals leave the tile and use every object.
//!
//! Each tile walks the objects' hierarchy ([`Bvh`](super::Bvh)) and leaves out every
//! subtree whose sphere misses its volume, so binning costs about the objects listed,
//! not the tiles times the objects.

use glam::DVec3;

use super::Tape;
use super::beams::{BLOCK_SIZE, Spans};
use crate::scene::{Bounds, Camera, Projection};
use crate::{Result, SceneError};

/// Pixels along each side of a tile.
pub const TILE_SIZE: u32 = 16;

// A tile's beam halves its side down to a block's, each over its parent's span.
const _: () = assert!(TILE_SIZE.is_multiple_of(BLOCK_SIZE) && (TILE_SIZE / BLOCK_SIZE).is_power_of_two());

/// Angular (perspective) or relative (orthographic) slack added to every tile's volume, so
/// that `f32` rays a few ulps outside the `f64` corner rays stay inside.
const SLACK: f64 = 1e-5;

/// The words of a [`GpuTileHeader`].
const HEADER_WORDS: usize = size_of::<GpuTileHeader>() / 4;

/// The head of the tile lists' buffer; word indices count from the word after it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuTileHeader {
    /// Tiles per row.
    pub tiles_x: u32,
    /// [`TILE_SIZE`].
    pub tile_size: u32,
    /// Word index of the first tile's range.
    pub ranges_base: u32,
    /// Word index of the first object index.
    pub objects_base: u32,
    /// Blocks per row ([`Spans::blocks_x`]).
    pub blocks_x: u32,
    /// [`BLOCK_SIZE`].
    pub block_size: u32,
    /// Word index of the first block's span, two `f32`.
    pub spans_base: u32,
}

/// The object list of every tile of one view.
#[derive(Clone, Debug, PartialEq)]
pub struct TileLists {
    /// Tiles per row.
    pub tiles_x: u32,
    /// Tile rows.
    pub tiles_y: u32,
    /// Per tile, row-major from the top left: the first index into `objects` and the count.
    pub ranges: Vec<[u32; 2]>,
    /// Object indices, ascending within each tile.
    pub objects: Vec<u32>,
    /// Where each block's primary rays start and end ([`Spans`]).
    pub spans: Spans,
}

impl TileLists {
    /// The most entries all the lists of a view may hold together: the GPU's buffer indexes
    /// them, with the tiles' ranges and the blocks' spans, in `u32` words.
    pub const MAX_ENTRIES: usize = 1 << 31;

    /// Bins the tape's objects into the tiles of a `width` x `height` view. `tolerance`
    /// is the hit tolerance, per unit distance and constant (`Camera::pixel_footprint`
    /// times epsilon): a tile lists an object where its rays can come within that of the
    /// object's bounds, since a ray hits where its pixel cone touches a surface. Rays go
    /// no further than `far`, where the blocks' beams stop. Lists past
    /// [`TileLists::MAX_ENTRIES`] are refused with [`SceneError::TileListsTooLarge`] as
    /// they pass it.
    #[cfg(feature = "internals")]
    pub fn build(
        tape: &Tape,
        camera: &Camera,
        width: u32,
        height: u32,
        tolerance: (f64, f64),
        far: f64,
    ) -> Result<TileLists> {
        TileLists::build_with(tape, camera, [width, height], tolerance, far, true, TileLists::MAX_ENTRIES)
    }

    /// [`TileLists::build`], with the blocks' beams where `beams` is set (else every
    /// block's span is the whole ray), refusing lists of more than `max_entries`.
    pub(crate) fn build_with(
        tape: &Tape,
        camera: &Camera,
        [width, height]: [u32; 2],
        tolerance: (f64, f64),
        far: f64,
        beams: bool,
        max_entries: usize,
    ) -> Result<TileLists> {
        let eye = camera.eye.as_dvec3();
        let rays = camera.rays(width, height);
        let tiles_x = width.div_ceil(TILE_SIZE);
        let tiles_y = height.div_ceil(TILE_SIZE);
        let mut ranges = Vec::with_capacity((tiles_x * tiles_y) as usize);
        let mut objects = Vec::new();
        for ty in 0..tiles_y {
            for tx in 0..tiles_x {
                let (i0, j0) = (tx * TILE_SIZE, ty * TILE_SIZE);
                let (i1, j1) = ((i0 + TILE_SIZE).min(width) - 1, (j0 + TILE_SIZE).min(height) - 1);
                let corners = [(i0, j0), (i1, j0), (i0, j1), (i1, j1)].map(|(i, j)| rays.ray(i, j));
                let volume = TileVolume::new(camera, &corners);
                let start = objects.len();
                let reach = |b: &Bounds| tolerance.0 * ((b.center - eye).length() + b.radius) + tolerance.1;
                objects.extend(&tape.bvh.unbounded);
                // The objects' hierarchy, a subtree left out where its sphere misses the
                // volume. A node's sphere holds its objects', and its reach is at least
                // theirs; the margin covers the slab's slack, which grows with the
                // distance off its axis by up to `2 SLACK` of the node's radius.
                let mut todo = Vec::from_iter((!tape.bvh.nodes.is_empty()).then_some(0));
                while let Some(k) = todo.pop() {
                    let node = &tape.bvh.nodes[k];
                    let b = &node.bounds;
                    if !volume.touches(b.center, (b.radius + reach(b)) * (1.0 + 2.0 * SLACK)) {
                        continue;
                    }
                    if node.count == 0 {
                        todo.extend([node.first as usize, node.first as usize + 1]);
                        continue;
                    }
                    for &i in &tape.bvh.order[node.first as usize..(node.first + node.count) as usize] {
                        let b = &tape.objects[i as usize].bounds;
                        if !b.is_empty() && volume.touches(b.center, b.radius + reach(b)) {
                            objects.push(i);
                        }
                    }
                }
                if objects.len() > max_entries {
                    return Err(SceneError::TileListsTooLarge {
                        needed: objects.len() as u64,
                        limit: max_entries as u64,
                    }
                    .into());
                }
                objects[start..].sort_unstable();
                ranges.push([start as u32, (objects.len() - start) as u32]);
            }
        }
        let list = |k: usize| &objects[ranges[k][0] as usize..(ranges[k][0] + ranges[k][1]) as usize];
        let spans = Spans::build(tape, &rays, [width, height], tolerance, far, beams, TILE_SIZE, list);
        Ok(TileLists { tiles_x, tiles_y, ranges, objects, spans })
    }

    /// The objects that pixel `(i, j)`'s primary ray can reach.
    #[cfg(any(feature = "cpu", feature = "internals"))]
    pub fn list(&self, i: u32, j: u32) -> &[u32] {
        let [start, count] = self.ranges[((j / TILE_SIZE) * self.tiles_x + i / TILE_SIZE) as usize];
        &self.objects[start as usize..(start + count) as usize]
    }

    /// The number of tiles.
    pub fn tiles(&self) -> usize {
        self.ranges.len()
    }

    /// The mean length of a tile's list.
    pub fn objects_per_tile(&self) -> f64 {
        self.objects.len() as f64 / self.ranges.len().max(1) as f64
    }

    /// How many objects are in at least one list: those inside the view frustum.
    pub fn visible_objects(&self) -> usize {
        let mut seen = vec![false; self.objects.iter().max().map_or(0, |&k| k as usize + 1)];
        for &k in &self.objects {
            seen[k as usize] = true;
        }
        seen.into_iter().filter(|&s| s).count()
    }

    /// The GPU layout, as `u32` words: a [`GpuTileHeader`], then the ranges, the object
    /// indices and the blocks' spans (`TileBuffer` in `shaders/objects.wgsl`).
    pub(crate) fn to_words(&self) -> Vec<u32> {
        let objects_base = 2 * self.ranges.len() as u32;
        let header = GpuTileHeader {
            tiles_x: self.tiles_x,
            tile_size: TILE_SIZE,
            ranges_base: 0,
            objects_base,
            blocks_x: self.spans.blocks_x,
            block_size: BLOCK_SIZE,
            spans_base: objects_base + self.objects.len() as u32,
        };
        let mut words = bytemuck::cast::<GpuTileHeader, [u32; HEADER_WORDS]>(header).to_vec();
        words.extend(self.ranges.iter().flatten());
        words.extend(&self.objects);
        words.extend(self.spans.spans.iter().flatten().map(|t| t.to_bits()));
        words
    }

    /// The words of an empty buffer, bound where the tile lists are off: a header of zeros and
    /// one body word, the least a binding of `TileBuffer` may hold.
    pub(crate) fn empty_words() -> Vec<u32> {
        vec![0; HEADER_WORDS + 1]
    }
}

/// The region of space that a tile's primary rays sweep.
enum TileVolume {
    /// A cone from `apex` around unit `axis`, of half-angle `angle`.
    Cone { apex: DVec3, axis: DVec3, angle: f64 },
    /// The rays from a rectangle of the image plane along `forward`: `min..max` in the
    /// `(right, up)` coordinates of `origin`.
    Slab { origin: DVec3, right: DVec3, up: DVec3, forward: DVec3, min: [f64; 2], max: [f64; 2] },
}

impl TileVolume {
    fn new(camera: &Camera, corners: &[(DVec3, DVec3); 4]) -> TileVolume {
        match camera.projection {
            Projection::Perspective { .. } => {
                let axis = corners.iter().map(|c| c.1).sum::<DVec3>().normalize();
                let angle = corners.iter().map(|c| axis.dot(c.1).clamp(-1.0, 1.0).acos()).fold(0.0, f64::max);
                TileVolume::Cone { apex: corners[0].0, axis, angle: angle + SLACK }
            }
            Projection::Orthographic { .. } => {
                let b = camera.basis();
                let origin = camera.eye.as_dvec3();
                let coords = corners.map(|c| [(c.0 - origin).dot(b.right), (c.0 - origin).dot(b.up)]);
                let min = [0, 1].map(|a| coords.iter().map(|c| c[a]).fold(f64::INFINITY, f64::min));
                let max = [0, 1].map(|a| coords.iter().map(|c| c[a]).fold(f64::NEG_INFINITY, f64::max));
                TileVolume::Slab { origin, right: b.right, up: b.up, forward: b.forward, min, max }
            }
        }
    }

    /// Whether the sphere at `c` of radius `r` can meet the volume.
    fn touches(&self, c: DVec3, r: f64) -> bool {
        match *self {
            TileVolume::Cone { apex, axis, angle } => {
                let v = c - apex;
                let dist = v.length();
                if dist <= r {
                    return true;
                }
                let off_axis = (axis.dot(v) / dist).clamp(-1.0, 1.0).acos();
                off_axis <= angle + (r / dist).asin()
            }
            TileVolume::Slab { origin, right, up, forward, min, max } => {
                let v = c - origin;
                let (x, y) = (v.dot(right), v.dot(up));
                let slack = SLACK * (1.0 + (max[0] - min[0]).max(max[1] - min[1]) + x.abs() + y.abs());
                let dx = (min[0] - x).max(x - max[0]).max(0.0);
                let dy = (min[1] - y).max(y - max[1]).max(0.0);
                v.dot(forward) >= -r && (dx * dx + dy * dy).sqrt() <= r + slack
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::{TILE_SIZE, TileLists, TileVolume};
    use crate::compile::Tape;
    use crate::scene::{Camera, Material, Primitive, Projection, Scene, Transform};

    /// A plane and 400 spheres of sizes from 1e-3 to 1, scattered over a slab 40 wide.
    fn scattered() -> Tape {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let plane = s.add_primitive(Primitive::Plane { normal: Vec3::Y, offset: 3.0 }, m).unwrap();
        s.add_root(plane).unwrap();
        let mut x = 0.25f32;
        let mut next = || {
            x = (x * 5.3 + 0.17).fract();
            x
        };
        for _ in 0..400 {
            let id = s.add_primitive(Primitive::Sphere { radius: 10f32.powf(-3.0 * next()) }, m).unwrap();
            let at = Vec3::new(next() * 40.0 - 20.0, next() * 6.0 - 3.0, next() * 30.0 - 35.0);
            s.set_transform(id, Transform::from_translation(at)).unwrap();
            s.add_root(id).unwrap();
        }
        Tape::compile(&s).unwrap()
    }

    /// The hierarchy's lists are those of testing every object against every tile.
    #[test]
    fn lists_from_the_hierarchy_are_those_of_every_object_tested() {
        let tape = scattered();
        for projection in [Projection::Perspective { fov_y_degrees: 70.0 }, Projection::Orthographic { height: 12.0 }] {
            let camera =
                Camera { eye: Vec3::new(0.5, 1.0, 4.0), target: Vec3::new(0.0, 0.0, -10.0), up: Vec3::Y, projection };
            let (w, h) = (200, 120);
            let tolerance = (0.002, if matches!(projection, Projection::Orthographic { .. }) { 0.01 } else { 0.0 });
            let lists = TileLists::build(&tape, &camera, w, h, tolerance, 100.0).unwrap();
            let rays = camera.rays(w, h);
            let eye = camera.eye.as_dvec3();
            let mut listed = 0;
            for ty in 0..h.div_ceil(TILE_SIZE) {
                for tx in 0..w.div_ceil(TILE_SIZE) {
                    let (i0, j0) = (tx * TILE_SIZE, ty * TILE_SIZE);
                    let (i1, j1) = ((i0 + TILE_SIZE).min(w) - 1, (j0 + TILE_SIZE).min(h) - 1);
                    let volume = TileVolume::new(
                        &camera,
                        &[(i0, j0), (i1, j0), (i0, j1), (i1, j1)].map(|(i, j)| rays.ray(i, j)),
                    );
                    let every: Vec<u32> = (0..tape.objects.len() as u32)
                        .filter(|&k| {
                            let b = &tape.objects[k as usize].bounds;
                            let reach = tolerance.0 * ((b.center - eye).length() + b.radius) + tolerance.1;
                            b.is_infinite() || (!b.is_empty() && volume.touches(b.center, b.radius + reach))
                        })
                        .collect();
                    assert_eq!(lists.list(i0, j0), every.as_slice(), "tile ({tx}, {ty}), {projection:?}");
                    listed += every.len();
                }
            }
            assert!(listed > 2 * lists.tiles(), "{projection:?}: the tiles list few objects ({listed})");
        }
    }

    /// Lists past their budget are refused as they pass it, with the count reached: a
    /// view of the scattered tape lists more than 100 objects in all.
    #[test]
    fn lists_past_their_budget_are_refused() {
        let tape = scattered();
        let camera = Camera::perspective_degrees(Vec3::new(0.5, 1.0, 4.0), Vec3::new(0.0, 0.0, -10.0), 70.0);
        let build = |max| TileLists::build_with(&tape, &camera, [200, 120], (0.002, 0.0), 100.0, true, max);
        let all = build(TileLists::MAX_ENTRIES).unwrap().objects.len();
        assert!(all > 100, "{all} entries");
        match build(100) {
            Err(crate::Error::Scene(crate::SceneError::TileListsTooLarge { needed, limit })) => {
                assert_eq!(limit, 100);
                assert!(needed > 100 && needed <= all as u64, "{needed} of {all}");
            }
            other => panic!("expected TileListsTooLarge, got {:?}", other.map(|l| l.objects.len())),
        }
        assert_eq!(build(all).unwrap().objects.len(), all);
    }
}
