//! Per-block spans: the distances before and after which every primary ray of a square
//! of pixels is clear of the surface, found by marching one beam, a cone or cylinder
//! around the block's rays, forward and back over its tile's objects, coarse to fine
//! (`docs/architecture.md`, Beams). A primary ray's march runs over its block's span,
//! and a block whose beam leaves the scene misses.

use glam::DVec3;

use super::Tape;
use super::cells::par_map;
use super::walk::Scratch;
use crate::compile::Instr;
use crate::scene::PixelRays;

/// Pixels along each side of the finest beams' blocks, whose spans are kept.
pub const BLOCK_SIZE: u32 = 4;

/// A beam stops where its next step would be under this fraction of its radius and
/// tolerance there: close to a surface, where its rays part ways.
const MIN_STEP: f64 = 0.25;

/// A beam past an object's cells' cube runs its whole code only where that is at most
/// this long, and else takes the bound at the cube's nearest point: the beams that reach
/// past the cube are the wide, coarse ones, which stop within a step or two, and the
/// block's `BLOCK_SIZE^2` rays stepping on from there, a few steps of a leaf's short
/// code each, cost less than a long code's evaluation.
const BEAM_CODE: usize = 128;

/// The most steps a beam takes.
const MAX_STEPS: u32 = 32;

/// Relative slack for the `f32` rays and values of the march, which differ from these
/// `f64` ones by a few units in the last place of the distances involved: of the
/// distance along the ray, and of an object's size (`|centre| + radius`).
const SLACK: f64 = 1e-5;

/// The spans of every block of one view, with what it cost to find them.
#[derive(Clone, Debug, PartialEq)]
pub struct Spans {
    /// Blocks per row.
    pub blocks_x: u32,
    /// Per block of [`BLOCK_SIZE`] pixels, row-major from the top left: the distances
    /// along its rays that none of them can hit before and after, rounded outwards to
    /// `f32`; both `f32::MAX` where none hits at all (finite, which WGSL needs). It is
    /// `[0, f32::MAX]` in tiles whose objects have no cells: rays over exact objects
    /// alone reach their contacts in a step or two from anywhere, and a beam would not
    /// pay.
    pub spans: Vec<[f32; 2]>,
    /// Steps taken by all the beams.
    pub steps: u64,
    /// Tape instructions run by all the beams.
    pub evals: u64,
}

/// A beam: the rays of a rectangle of pixels, each within `r0 + beta t` of the point
/// `t` along the central ray `o + t d` at its own distance `t`.
struct Beam {
    o: DVec3,
    d: DVec3,
    r0: f64,
    beta: f64,
}

/// What a view's beams need: the tape, the pixels' rays and the view size, the hit
/// tolerance (per unit distance and constant, as the march has it), the farthest
/// distance a ray goes, and which objects' fields are 1-Lipschitz.
struct View<'a> {
    tape: &'a Tape,
    rays: &'a PixelRays,
    size: [u32; 2],
    tolerance: (f64, f64),
    far: f64,
    exact: Vec<bool>,
}

impl Spans {
    /// Marches every block's beams over the objects of its tile: `list(k)` for tile
    /// `(x, y)` of `tiles_x` per row, `k = y * tiles_x + x`, each `tile` pixels a side (a
    /// power of two times [`BLOCK_SIZE`]). Without `beams`, every span is the whole ray.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn build<'a>(
        tape: &Tape,
        rays: &PixelRays,
        size: [u32; 2],
        tolerance: (f64, f64),
        far: f64,
        beams: bool,
        tile: u32,
        list: impl Fn(usize) -> &'a [u32] + Sync,
    ) -> Spans {
        let blocks_x = size[0].div_ceil(BLOCK_SIZE);
        let mut spans = vec![[0.0, f32::MAX]; (blocks_x * size[1].div_ceil(BLOCK_SIZE)) as usize];
        if !beams || tape.cells.is_empty() {
            // No beams asked for, or no object has cells, so no tile gets beams.
            return Spans { blocks_x, spans, steps: 0, evals: 0 };
        }
        let exact = tape
            .objects
            .iter()
            .map(|o| {
                tape.instrs[o.start as usize..o.end as usize]
                    .iter()
                    .all(|i| !matches!(i, Instr::Primitive { kind, .. } if !kind.is_exact()))
            })
            .collect();
        let view = View { tape, rays, size, tolerance, far, exact };
        let tiles_x = size[0].div_ceil(tile);
        let tiles: Vec<u32> = (0..tiles_x * size[1].div_ceil(tile)).collect();
        let per_tile = par_map(&tiles, |s, &k| {
            let (tx, ty) = (k % tiles_x, k / tiles_x);
            let mut out = TileSpans::default();
            // Only objects with cells step on bounds, where rays crawl; a ray over exact
            // objects alone reaches its contact in a step or two from anywhere.
            let list = list(k as usize);
            if list.iter().any(|&o| tape.objects[o as usize].has_cells()) {
                view.descend(list, [tx * tile, ty * tile], tile, [0.0, far], s, &mut out);
            }
            out
        });
        let (mut steps, mut evals) = (0, 0);
        for tile in per_tile {
            for ([i, j], t) in tile.blocks {
                spans[block_index(blocks_x, i, j)] = t;
            }
            (steps, evals) = (steps + tile.steps, evals + tile.evals);
        }
        Spans { blocks_x, spans, steps, evals }
    }

    /// The span of pixel `(i, j)`'s block.
    #[cfg(any(feature = "cpu", feature = "internals"))]
    pub fn span(&self, i: u32, j: u32) -> [f32; 2] {
        self.spans[block_index(self.blocks_x, i, j)]
    }
}

/// The index of pixel `(i, j)`'s block, of `blocks_x` per row.
fn block_index(blocks_x: u32, i: u32, j: u32) -> usize {
    ((j / BLOCK_SIZE) * blocks_x + i / BLOCK_SIZE) as usize
}

/// One tile's blocks (their top-left pixels) and spans, and their cost.
#[derive(Default)]
struct TileSpans {
    blocks: Vec<([u32; 2], [f32; 2])>,
    steps: u64,
    evals: u64,
}

impl View<'_> {
    /// Marches the beam of the `side` x `side` pixels from `corner` over `span`, forward
    /// from its start and back from its end, then its four quarters over what is left,
    /// down to [`BLOCK_SIZE`].
    fn descend(&self, list: &[u32], corner: [u32; 2], side: u32, span: [f64; 2], s: &mut Scratch, out: &mut TileSpans) {
        let [w, h] = self.size;
        if corner[0] >= w || corner[1] >= h {
            return;
        }
        let span = if span[0] == f64::INFINITY {
            span
        } else {
            let [i1, j1] = [(corner[0] + side).min(w) - 1, (corner[1] + side).min(h) - 1];
            let beam = self.beam(corner, [i1, j1]);
            // Clear up to `start` and, as the parent proved, past `span[1]`: where the two
            // meet, clear all along.
            match self.march(&beam, list, span[0], span[1], s, out) {
                start if start >= span[1] => [f64::INFINITY; 2],
                start => [start, self.march(&beam, list, span[1], start, s, out)],
            }
        };
        if side == BLOCK_SIZE {
            // Rounded outwards, so that no ray skips a distance not proven clear; a block
            // that misses keeps `f32::MAX` at both ends.
            let [start, end] = span.map(|t| (t as f32).min(f32::MAX));
            let start = if start as f64 > span[0] { start.next_down() } else { start };
            let end = if (end as f64) < span[1] && end < f32::MAX { end.next_up() } else { end };
            out.blocks.push((corner, [start, end]));
            return;
        }
        let half = side / 2;
        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            self.descend(list, [corner[0] + dx, corner[1] + dy], half, span, s, out);
        }
    }

    /// The beam around the rays of pixels `a..=b`: from their corner rays, since the
    /// origins of an orthographic view and the directions of a perspective one deviate
    /// most from the central ray at a corner.
    fn beam(&self, a: [u32; 2], b: [u32; 2]) -> Beam {
        let rays = [(a[0], a[1]), (b[0], a[1]), (a[0], b[1]), (b[0], b[1])].map(|(i, j)| self.rays.ray(i, j));
        let o = rays.iter().map(|r| r.0).sum::<DVec3>() / 4.0;
        let d = rays.iter().map(|r| r.1).sum::<DVec3>().normalize();
        let r0 = rays.iter().map(|r| (r.0 - o).length()).fold(0.0, f64::max);
        let beta = rays.iter().map(|r| (r.1 - d).length()).fold(0.0, f64::max);
        Beam { o, d, r0, beta }
    }

    /// Marches `beam` over the objects of `list` from `t` towards `to`, forward where `to`
    /// is beyond `t`, else back: returns where it stopped, up to which every one of its
    /// rays is clear of every surface by more than its hit tolerance. Forward, `+inf`
    /// where it passes the far end; back, at least `to`.
    ///
    /// At `t`, every ray's point lies within `r = r0 + beta t` of the central point `p`,
    /// and `s` further on or back within `r + s`, so where `v` bounds the scene's value
    /// from below over the ball of radius `r` about `p`, the ray's value there is at least
    /// `v - s`: above the tolerance, at most `tol + cone s`, for `s < (v - tol) / (1 + cone)`.
    fn march(&self, beam: &Beam, list: &[u32], mut t: f64, to: f64, s: &mut Scratch, out: &mut TileSpans) -> f64 {
        let (cone, flat) = self.tolerance;
        let forward = to > t;
        for _ in 0..MAX_STEPS {
            if forward && t >= self.far {
                return f64::INFINITY;
            }
            if !forward && t <= to {
                return to;
            }
            let p = beam.o + beam.d * t;
            let slack = SLACK * (beam.o.length() + t);
            let r = beam.r0 + beam.beta * t + slack;
            let tol = cone * t + flat + slack;
            out.steps += 1;
            // Where the bound is under `least`, the step would be under MIN_STEP of `r + tol`.
            let least = tol + MIN_STEP * (r + tol) * (1.0 + cone);
            let v = self.ball_bound(list, p, r, least, s, &mut out.evals);
            if v < least {
                return t;
            }
            let step = (v - tol) / (1.0 + cone);
            t = if forward { t + step } else { t - step };
        }
        match forward {
            true if t >= self.far => f64::INFINITY,
            true => t,
            false => t.max(to),
        }
    }

    /// A lower bound of the minimum over `list`'s objects of their values over the ball
    /// of radius `r` about `p`: where an object's field is 1-Lipschitz, its leaf cell's
    /// bound at `p` less `r` where that is at least `least` or the minimum so far (past
    /// the cells' cube of an object whose code is longer than [`BEAM_CODE`], the bound
    /// at the cube's nearest point less the way there), else its value at `p` less
    /// `r`; else from its bounding sphere alone; or, as soon as the minimum so far
    /// is under `least`, that minimum, which is under `least` too.
    fn ball_bound(&self, list: &[u32], p: DVec3, r: f64, least: f64, s: &mut Scratch, evals: &mut u64) -> f64 {
        let mut best = f64::INFINITY;
        for &k in list {
            let o = &self.tape.objects[k as usize];
            let b = &o.bounds;
            let outside = (p - b.center).length() - b.radius;
            let sphere = if b.is_infinite() || outside <= r { f64::NEG_INFINITY } else { (outside - r) / b.stretch };
            if sphere >= best {
                continue;
            }
            let v = if self.exact[k as usize] {
                // Less the f32 rounding of values of the object's size.
                let size = if b.is_infinite() { 0.0 } else { b.center.length() + b.radius };
                // Past its cells' cube, the bound at the cube's nearest point, less the
                // way there, where the object's code is too long to pay.
                let long = o.has_cells() && (o.end - o.start) as usize > BEAM_CODE;
                let leaf = self.tape.leaf_at(k as usize, p);
                let bound = match leaf {
                    Some((_, bound)) => Some(bound),
                    None if long => Some(self.tape.bound_near(k as usize, p)),
                    None => None,
                };
                // The bound, one evaluation, where it clears `least` alone or cannot
                // lower the minimum so far, and past the cube.
                let stored = leaf.and_then(|(code, _)| code);
                match bound.map(|bound| bound - r - SLACK * size) {
                    Some(bound) if bound >= least.min(best) || stored.is_none() && (leaf.is_none() || long) => {
                        *evals += 1;
                        bound
                    }
                    _ => {
                        let (value, ran) = match stored {
                            Some(code) => self.tape.code_value(code.iter().copied(), p, s),
                            None => self.tape.code_value(o.start..o.end, p, s),
                        };
                        *evals += ran;
                        value - r - SLACK * size
                    }
                }
            } else {
                sphere
            };
            best = best.min(v.max(sphere));
            if best < least {
                break;
            }
        }
        best
    }
}
