//! The reference: the f64 CPU tracer with a tight epsilon, cached under `--out`.

use std::path::Path;

use sdfmarch::compile::Tape;
use sdfmarch::scene::{RenderSettings, SceneFile};

use crate::{CACHE_MAGIC, io_error};

/// The reference's per-pixel results. A miss has `+inf` depth: that is the hit mask.
pub struct Reference {
    pub depth: Vec<f32>,
    pub normals: Vec<[f32; 3]>,
    pub rgba: Vec<u8>,
}

impl Reference {
    fn encode(&self, width: u32, height: u32) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(16 + self.depth.len() * 20);
        bytes.extend_from_slice(CACHE_MAGIC);
        bytes.extend_from_slice(&width.to_le_bytes());
        bytes.extend_from_slice(&height.to_le_bytes());
        for ((d, n), c) in self.depth.iter().zip(&self.normals).zip(self.rgba.chunks_exact(4)) {
            for v in [*d, n[0], n[1], n[2]] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            bytes.extend_from_slice(c);
        }
        bytes
    }

    /// `None` when the bytes are not a cache of this size.
    fn decode(bytes: &[u8], width: u32, height: u32) -> Option<Reference> {
        let pixels = width as usize * height as usize;
        let body = bytes.strip_prefix(CACHE_MAGIC)?;
        let (size, body) = body.split_at_checked(8)?;
        if size != [width.to_le_bytes(), height.to_le_bytes()].concat() || body.len() != pixels * 20 {
            return None;
        }
        let f = |b: &[u8]| f32::from_le_bytes(b.try_into().expect("four bytes"));
        let records = body.chunks_exact(20);
        Some(Reference {
            depth: records.clone().map(|r| f(&r[0..4])).collect(),
            normals: records.clone().map(|r| [f(&r[4..8]), f(&r[8..12]), f(&r[12..16])]).collect(),
            rgba: records.flat_map(|r| r[16..20].iter().copied()).collect(),
        })
    }
}

/// 64-bit FNV-1a: a stable content hash for the cache's file name.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Loads the reference from the cache, or renders it with the f64 tracer and caches it.
pub fn reference(
    out: &Path,
    scene_text: &str,
    file: &SceneFile,
    tape: &Tape,
    settings: &RenderSettings,
) -> sdfmarch::Result<Reference> {
    let (w, h) = (settings.width, settings.height);
    let name = format!(
        "reference-{:016x}-{w}x{h}-steps{}-eps{}-omega{}.bin",
        fnv1a(scene_text.as_bytes()),
        settings.max_steps,
        settings.epsilon,
        settings.omega
    );
    let path = out.join(name);
    if let Ok(bytes) = std::fs::read(&path) {
        match Reference::decode(&bytes, w, h) {
            Some(r) => return Ok(r),
            None => eprintln!("note: {} is not a valid reference cache; rendering it again", path.display()),
        }
    }
    eprintln!("rendering the f64 reference ({w}x{h}, {} steps, epsilon {}) ...", settings.max_steps, settings.epsilon);
    let frame = sdfmarch::cpu::render::<f64>(tape, &file.camera, &file.lighting, settings)?;
    let reference = Reference {
        normals: frame.normals.expect("the CPU tracer returns normals"),
        depth: frame.depth,
        rgba: frame.color.into_raw(),
    };
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, reference.encode(w, h)).map_err(io_error(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io_error(&path))?;
    Ok(reference)
}
