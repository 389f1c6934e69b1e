//! The GPU storage-buffer layout: `#[repr(C)]` plain-old-data in std430 order.
//! `shaders/pack.wgsl` is the WGSL twin, and a test holds its structs to these.
//!
//! The buffer is a [`GpuHeader`] (three 16-byte words) followed by a body of 16-byte words
//! (`struct TapeBuffer { header: Header, words: array<vec4<u32>> }` in WGSL). Word
//! indices count from the body's first word:
//!
//! | body words | contents |
//! | --- | --- |
//! | 0..n | one [`GpuInstr`] per instruction |
//! | `instr_count`.. | the leaf cells' codes: copies of the instructions each keeps, one [`GpuInstr`] each; past [`COPIED_CELL_CODE`] of them, their indices, four `u32` per word |
//! | `params_base`.. | parameters, four `f32` per word |
//! | `transforms_base`.. | one [`GpuTransform`] (4 words) per transform, then one per step of a modifier that moves points |
//! | `materials_base`.. | one [`GpuMaterial`] (2 words) per material |
//! | `objects_base`.. | one [`GpuObject`] (3 words) per object |
//! | `cells_base`.. | one word per cell: a leaf's first and end positions, its bound as `f32`; or a split cell's first child's word and [`CELL_SPLIT`] |
//! | after the cells | one [`GpuFold`] per fold of an object whose copies share their cells, each followed by a [`GpuFoldTree`] per class |
//! | `bvh_base`.. | where the objects' hierarchy is used ([`Bvh::used`]): one [`GpuBvhNode`] (2 words) per node |
//! | `order_base`.. | the hierarchy's object indices, then its unbounded objects', four `u32` per word |
//!
//! Instructions hold the word indices of their parameters, transform and material, and
//! cells the positions of their instructions and the words of their children. A code
//! runs over positions: an object's, under `instr_count`, are the words of its
//! instructions; a leaf's, from `instr_count + k` for the leaf code's entry `k`, are the
//! words of its copies, or, where the codes are indices, each names one by its index
//! (the entry's lane of word `instr_count + k / 4`), 4 bytes an instruction, not 16.

use bytemuck::{Pod, Zeroable};

use super::{CELL_SPLIT, Cell, Instr, NO_CELLS, NO_TRANSFORM, Tape, code_word};
use crate::scene::SmoothKernel;
use crate::{Result, SceneError};

/// The buffer's header, before its body.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuHeader {
    /// Number of instructions.
    pub instr_count: u32,
    /// Word index of the first parameter word.
    pub params_base: u32,
    /// Word index of the first transform.
    pub transforms_base: u32,
    /// Word index of the first material.
    pub materials_base: u32,
    /// World bounding sphere: centre xyz and radius; radius -1 when unbounded, -2 when
    /// empty (the scene draws nothing).
    pub bounds: [f32; 4],
    /// Word index of the first object.
    pub objects_base: u32,
    /// Number of objects.
    pub object_count: u32,
    /// Word index of the first cell.
    pub cells_base: u32,
    /// Padding.
    pub _pad: u32,
    /// Word index of the first node of the objects' hierarchy, or [`NO_BVH`] where the
    /// kernel visits every object in turn.
    pub bvh_base: u32,
    /// Word index of the hierarchy's object indices: a leaf's `first` counts `u32`s from
    /// here, and its unbounded objects follow the leaves'.
    pub order_base: u32,
    /// Where the unbounded objects' indices start, counted in `u32`s from `order_base`.
    pub unbounded_start: u32,
    /// The number of unbounded objects.
    pub unbounded_count: u32,
}

/// [`GpuHeader::bvh_base`] where the kernel visits every object in turn.
pub const NO_BVH: u32 = u32::MAX;

/// A node of the objects' hierarchy ([`BvhNode`](super::bvh::BvhNode)).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuBvhNode {
    /// Its sphere: centre xyz and radius, the radius grown by `1e-6` of `|centre| +
    /// radius` so that the `f32` sphere holds its objects' `f32` spheres.
    pub sphere: [f32; 4],
    /// A split node's first child's word, or a leaf's first object (counted in `u32`s
    /// from `order_base`); the leaf's object count (0 where split); `1 / stretch` as
    /// `f32` bits; padding.
    pub rest: [u32; 4],
}

/// 16-byte words in the header.
pub const HEADER_WORDS: usize = size_of::<GpuHeader>() / 16;

/// The 16-byte words of a `T`.
const fn words_of<T>() -> usize {
    size_of::<T>() / 16
}

/// The body's strides and the words of the fields within each entry, by the name the
/// generated prelude gives them (`wgsl_constants`), where `shaders/pack.wgsl` reads them.
pub(crate) const LAYOUT: [(&str, usize); 17] = [
    ("TRANSFORM_WORDS", words_of::<GpuTransform>()),
    ("TRANSFORM_SCALE_WORD", std::mem::offset_of!(GpuTransform, scale) / 16),
    ("MATERIAL_WORDS", words_of::<GpuMaterial>()),
    ("MATERIAL_METALNESS_WORD", std::mem::offset_of!(GpuMaterial, metalness) / 16),
    ("OBJECT_WORDS", words_of::<GpuObject>()),
    ("OBJECT_SPHERE_WORD", std::mem::offset_of!(GpuObject, sphere) / 16),
    ("OBJECT_INV_RADIUS_WORD", std::mem::offset_of!(GpuObject, inv_radius) / 16),
    ("BVH_NODE_WORDS", words_of::<GpuBvhNode>()),
    ("BVH_NODE_REST_WORD", std::mem::offset_of!(GpuBvhNode, rest) / 16),
    ("FOLD_WORDS", words_of::<GpuFold>()),
    ("FOLD_SPACING_WORD", std::mem::offset_of!(GpuFold, spacing) / 16),
    ("FOLD_HALF_WORD", std::mem::offset_of!(GpuFold, half) / 16),
    ("FOLD_CENTRE_WORD", std::mem::offset_of!(GpuFold, centre) / 16),
    ("FOLD_REACH_WORD", std::mem::offset_of!(GpuFold, reach) / 16),
    ("FOLD_GRID_LO_WORD", std::mem::offset_of!(GpuFold, grid_lo) / 16),
    ("FOLD_GRID_HI_WORD", std::mem::offset_of!(GpuFold, grid_hi) / 16),
    ("FOLD_TREE_WORDS", words_of::<GpuFoldTree>()),
];

/// The fold of an object whose copies share their cells ([`Fold`](super::Fold)), read by
/// `fold_code` in `shaders/folds.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuFold {
    /// The word of the step that maps a world point into the modifier's frame; a bit per
    /// axis that repeats (bit 0 for x), and one per axis mirrored (bit 3 for x); the
    /// classes along x and along y.
    pub head: [u32; 4],
    /// Each axis's spacing, and the modifier's world scale.
    pub spacing: [f32; 4],
    /// Half the count less one, and padding.
    pub half: [f32; 4],
    /// The child's bounding sphere: its centre, about which the copies are told apart,
    /// and its radius.
    pub centre: [f32; 4],
    /// How many cells past its own the child reaches, and how far every other copy's
    /// sphere lies from a copy's own cell (`Fold::clear`).
    pub reach: [f32; 4],
    /// The box that holds every copy in the modifier's frame, each with padding.
    pub grid_lo: [f32; 4],
    pub grid_hi: [f32; 4],
}

/// One class's tree of a [`GpuFold`]: its cube's centre and half side (in the modifier's
/// frame, folded), then its root cell's word and `1 / half` as `f32` bits, rounded once.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuFoldTree {
    pub cube: [f32; 4],
    pub rest: [u32; 4],
}

/// Lane 1 of an object's last word where it has no fold.
pub(crate) const NO_FOLD: u32 = u32::MAX;

/// One root of the scene (see [`Object`](super::Object)).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuObject {
    /// First instruction, one past the last, `1 / stretch` as `f32` bits, and the word
    /// of its cell tree's root or [`NO_CELLS`].
    pub range: [u32; 4],
    /// Bounding sphere: centre xyz and radius, or radius -1 when unbounded.
    pub sphere: [f32; 4],
    /// `1 / radius` of the bounding sphere, rounded once, in lane 0: the cell lookup's
    /// scale; in lane 1 the word of its fold as `u32` bits, or [`NO_FOLD`]; the rest is
    /// padding.
    pub inv_radius: [f32; 4],
}

/// One instruction word.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuInstr {
    /// The [`code_word`]: opcode, swapped flag and smooth kernel.
    pub code: u32,
    /// Word index of the parameters (a blend's `k` and a modifier's parameter are the
    /// first lane).
    pub param: u32,
    /// A primitive's transform word index, or [`NO_TRANSFORM`]; a prune's skip count
    /// (WGSL reads the lane as `instr_transform` or `instr_skip`); 0 for a blend or a
    /// modifier.
    pub operand: u32,
    /// A primitive's material word index; 0 otherwise.
    pub material: u32,
}

/// A world-to-local transform: `p_local = rows * vec4(p, 1)`, distance times `scale.x`;
/// where lane 1 of `scale` holds a step's word as `u32` bits, not [`NO_DOMAIN`], the
/// point first goes along that chain of steps. A step of a chain
/// ([`DomainStage`](super::domain::DomainStage)) takes the same four words: its map into
/// the modifier's frame, then in `scale` the op's code, its parameters' word and whether
/// it is the last, as `u32` bits.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuTransform {
    /// The three rows of the affine map.
    pub rows: [[f32; 4]; 3],
    /// Scale in lane 0, and the chain's first step's word in lane 1; for a step, its op,
    /// parameters and last flag.
    pub scale: [f32; 4],
}

/// Lane 1 of a transform's scale word where no chain of steps comes first.
pub const NO_DOMAIN: u32 = u32::MAX;

/// A material.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Linear albedo in xyz, roughness in w.
    pub albedo_roughness: [f32; 4],
    /// Metalness in lane 0; the rest is padding.
    pub metalness: [f32; 4],
}

/// The most leaf-cell code that the buffer holds as copies of the instructions (16 bytes
/// each, 64 MB): a kernel reads those as it reads an object's own. Past it, the leaves'
/// codes are instruction indices (4 bytes each), and the kernel that reads them
/// ([`KernelKey::indexed_code`](crate::gpu::KernelKey::indexed_code)) pays a load an
/// instruction more.
pub(crate) const COPIED_CELL_CODE: usize = 1 << 22;

/// Whether `tape`'s leaf codes are packed as instruction indices ([`COPIED_CELL_CODE`]).
pub(crate) fn indexes_cell_code(tape: &Tape) -> bool {
    tape.cell_code.len() > COPIED_CELL_CODE
}

/// The packed words of fold `f` of `tape`, whose step is at word `step`.
fn gpu_fold(tape: &Tape, f: &super::Fold, step: u32) -> GpuFold {
    use super::folds::FoldAxis;
    let mut g = GpuFold::zeroed();
    g.head = [step, 0, f.axes[0].classes(), f.axes[1].classes()];
    for (a, axis) in f.axes.iter().enumerate() {
        if *axis == FoldAxis::Mirror {
            g.head[1] |= 8 << a;
        }
        g.centre[a] = f.child.center[a] as f32;
        if let FoldAxis::Repeat { spacing, half, reach, .. } = *axis {
            g.head[1] |= 1 << a;
            (g.spacing[a], g.half[a], g.reach[a]) = (spacing as f32, half as f32, reach as f32);
        } else {
            // An axis that does not repeat divides by 1, not 0, in `fold_code`'s own copy.
            g.spacing[a] = 1.0;
        }
        (g.grid_lo[a], g.grid_hi[a]) = (f.grid[0][a] as f32, f.grid[1][a] as f32);
    }
    g.spacing[3] = tape.domains[f.stage as usize].to_frame.scale as f32;
    (g.centre[3], g.reach[3]) = (f.child.radius as f32, f.clear as f32);
    g
}

/// A tape packed into the bytes of one storage buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct PackedTape {
    /// The buffer contents; a multiple of 16 bytes long.
    pub bytes: Vec<u8>,
    /// The header at the start of `bytes`.
    pub header: GpuHeader,
}

impl PackedTape {
    /// Packs a tape. Fails if an index would not fit in 32 bits.
    pub fn pack(tape: &Tape) -> Result<PackedTape> {
        let words = |n: usize| -> Result<u32> {
            u32::try_from(n).map_err(|_| {
                SceneError::TapeTooLarge { what: "buffer words", needed: n as u64, limit: u32::MAX as u64 }.into()
            })
        };
        let indexed = indexes_cell_code(tape);
        let code_base = tape.instrs.len();
        let code_words = if indexed { tape.cell_code.len().div_ceil(4) } else { tape.cell_code.len() };
        let params_base = code_base + code_words;
        let transforms_base = params_base + tape.params.len() / 4;
        let materials_base =
            transforms_base + words_of::<GpuTransform>() * (tape.transforms.len() + tape.domains.len());
        let objects_base = materials_base + words_of::<GpuMaterial>() * tape.materials.len();
        let cells_base = objects_base + words_of::<GpuObject>() * tape.objects.len();
        let bvh = &tape.bvh;
        let folds_base = cells_base + tape.cells.len();
        let mut fold_words = Vec::with_capacity(tape.folds.len());
        let mut next = folds_base;
        for f in &tape.folds {
            fold_words.push(next as u32);
            next += words_of::<GpuFold>() + words_of::<GpuFoldTree>() * f.trees.len();
        }
        let bvh_base = next;
        let nodes = if bvh.used(tape.objects.len()) { bvh.nodes.len() } else { 0 };
        let order_base = bvh_base + words_of::<GpuBvhNode>() * nodes;
        let order: Vec<u32> = match nodes {
            0 => Vec::new(),
            _ => bvh.order.iter().chain(&bvh.unbounded).copied().collect(),
        };
        let total = HEADER_WORDS + order_base + order.len().div_ceil(4);
        words(total)?;
        let sphere = |b: &crate::scene::Bounds| {
            let r = if b.is_infinite() {
                -1.0
            } else if b.is_empty() {
                -2.0
            } else {
                b.radius as f32
            };
            [b.center.x as f32, b.center.y as f32, b.center.z as f32, r]
        };
        let header = GpuHeader {
            instr_count: tape.instrs.len() as u32,
            params_base: params_base as u32,
            transforms_base: transforms_base as u32,
            materials_base: materials_base as u32,
            bounds: sphere(&tape.bounds),
            objects_base: objects_base as u32,
            object_count: tape.objects.len() as u32,
            cells_base: cells_base as u32,
            _pad: 0,
            bvh_base: if nodes > 0 { bvh_base as u32 } else { NO_BVH },
            order_base: order_base as u32,
            unbounded_start: bvh.order.len() as u32,
            unbounded_count: bvh.unbounded.len() as u32,
        };
        let mut bytes = Vec::with_capacity(total * 16);
        bytes.extend_from_slice(bytemuck::bytes_of(&header));
        let transform_word = |t: Option<u32>| {
            t.map_or(NO_TRANSFORM, |t| (transforms_base + words_of::<GpuTransform>() * t as usize) as u32)
        };
        let copies = tape.cell_code.iter().filter(|_| !indexed).map(|&i| &tape.instrs[i as usize]);
        for i in tape.instrs.iter().chain(copies) {
            let param = (params_base + i.param() as usize / 4) as u32;
            let g = match *i {
                Instr::Primitive { transform, material, .. } => GpuInstr {
                    code: code_word(i.opcode(), false, SmoothKernel::default()),
                    param,
                    operand: transform_word(transform),
                    material: (materials_base + words_of::<GpuMaterial>() * material as usize) as u32,
                },
                Instr::Blend { kernel, swapped, .. } => {
                    GpuInstr { code: code_word(i.opcode(), swapped, kernel), param, operand: 0, material: 0 }
                }
                Instr::Modifier { transform, .. } => GpuInstr {
                    code: code_word(i.opcode(), false, SmoothKernel::default()),
                    param,
                    operand: transform_word(transform),
                    material: 0,
                },
                Instr::Prune { skip, .. } => GpuInstr {
                    code: code_word(i.opcode(), false, SmoothKernel::default()),
                    param,
                    operand: skip,
                    material: 0,
                },
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for chunk in tape.cell_code.chunks(4).filter(|_| indexed) {
            let mut word = [0u32; 4];
            word[..chunk.len()].copy_from_slice(chunk);
            bytes.extend_from_slice(bytemuck::bytes_of(&word));
        }
        for p in &tape.params {
            bytes.extend_from_slice(&(*p as f32).to_le_bytes());
        }
        // The domains' steps follow the transforms, each a transform's four words.
        let stage_word =
            |d: u32| (transforms_base + words_of::<GpuTransform>() * (tape.transforms.len() + d as usize)) as u32;
        let rows = |t: &super::InverseTransform| {
            let m = t.matrix;
            let row = |r: usize| [m.col(0)[r] as f32, m.col(1)[r] as f32, m.col(2)[r] as f32, t.offset[r] as f32];
            [row(0), row(1), row(2)]
        };
        for t in &tape.transforms {
            let domain = f32::from_bits(t.domain.map_or(NO_DOMAIN, stage_word));
            let g = GpuTransform { rows: rows(t), scale: [t.scale as f32, domain, 0.0, 0.0] };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for d in &tape.domains {
            let lanes = [d.op.code(), (params_base + d.param as usize / 4) as u32, u32::from(d.last), 0];
            let g = GpuTransform { rows: rows(&d.to_frame), scale: lanes.map(f32::from_bits) };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for m in &tape.materials {
            let g = GpuMaterial {
                albedo_roughness: [m.albedo.x, m.albedo.y, m.albedo.z, m.roughness],
                metalness: [m.metalness, 0.0, 0.0, 0.0],
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for o in &tape.objects {
            let inv_stretch = (1.0 / o.bounds.stretch) as f32;
            let cells = o.cells.map_or(NO_CELLS, |c| (cells_base + c as usize) as u32);
            let fold = f32::from_bits(o.fold.map_or(NO_FOLD, |f| fold_words[f as usize]));
            let g = GpuObject {
                range: [o.start, o.end, inv_stretch.to_bits(), cells],
                sphere: sphere(&o.bounds),
                inv_radius: [(1.0 / o.bounds.radius) as f32, fold, 0.0, 0.0],
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for c in &tape.cells {
            let word: [u32; 4] = match *c {
                Cell::Leaf { start, end, bound } => {
                    [(code_base as u32) + start, (code_base as u32) + end, (bound as f32).to_bits(), 0]
                }
                Cell::Split { first } => [(cells_base as u32) + first, CELL_SPLIT, 0, 0],
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&word));
        }
        for f in &tape.folds {
            bytes.extend_from_slice(bytemuck::bytes_of(&gpu_fold(tape, f, stage_word(f.stage))));
            for t in &f.trees {
                let c = t.centre.as_vec3();
                let g = GpuFoldTree {
                    cube: [c.x, c.y, c.z, t.half as f32],
                    rest: [(cells_base as u32) + t.root, ((1.0 / t.half) as f32).to_bits(), 0, 0],
                };
                bytes.extend_from_slice(bytemuck::bytes_of(&g));
            }
        }
        for n in &bvh.nodes[..nodes] {
            let b = &n.bounds;
            let grown = b.radius + 1e-6 * (b.center.length() + b.radius);
            let first =
                if n.count == 0 { (bvh_base + words_of::<GpuBvhNode>() * n.first as usize) as u32 } else { n.first };
            let g = GpuBvhNode {
                sphere: [b.center.x as f32, b.center.y as f32, b.center.z as f32, grown as f32],
                rest: [first, n.count, ((1.0 / b.stretch) as f32).to_bits(), 0],
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
        for chunk in order.chunks(4) {
            let mut word = [0u32; 4];
            word[..chunk.len()].copy_from_slice(chunk);
            bytes.extend_from_slice(bytemuck::bytes_of(&word));
        }
        debug_assert_eq!(bytes.len(), total * 16);
        Ok(PackedTape { bytes, header })
    }
}
