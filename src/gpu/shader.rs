//! Assembles the kernel's WGSL from the files in `shaders/` and validates it with naga.

use crate::{Error, Result};

/// The WGSL sources, in assembly order, with their paths for error messages.
pub const SOURCES: &[(&str, &str)] = &[
    ("shaders/opcodes.wgsl", include_str!("../../shaders/opcodes.wgsl")),
    ("shaders/primitives.wgsl", include_str!("../../shaders/primitives.wgsl")),
    ("shaders/blends.wgsl", include_str!("../../shaders/blends.wgsl")),
    ("shaders/eval.wgsl", include_str!("../../shaders/eval.wgsl")),
    ("shaders/trace.wgsl", include_str!("../../shaders/trace.wgsl")),
    ("shaders/compute.wgsl", include_str!("../../shaders/compute.wgsl")),
];

/// What a pipeline is specialised on: a different key is a different pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelKey {
    /// Size of the private evaluation stacks: the tape's maximum depth.
    pub stack_size: u32,
    /// The `UNROLL` pipeline constant (see `shaders/eval.wgsl`).
    pub unroll: bool,
}

/// Assembled WGSL with a map back to the source files.
#[derive(Clone, Debug)]
pub struct Kernel {
    /// The whole module's source.
    pub source: String,
    /// `(first line, file)` of each part, in order; the generated prelude is `<generated>`.
    parts: Vec<(usize, &'static str)>,
}

impl Kernel {
    /// Assembles the kernel for `key`.
    pub fn assemble(key: KernelKey) -> Kernel {
        let mut source = format!("const STACK_SIZE: u32 = {}u;\n", key.stack_size.max(1));
        let mut parts = vec![(1, "<generated>")];
        for (path, text) in SOURCES {
            parts.push((source.lines().count() + 1, *path));
            source.push_str(text);
            if !text.ends_with('\n') {
                source.push('\n');
            }
        }
        Kernel { source, parts }
    }

    /// Parses and validates the source with naga, without a device.
    pub fn validate(&self) -> Result<naga::Module> {
        let module = naga::front::wgsl::parse_str(&self.source).map_err(|e| {
            let at = e.location(&self.source);
            self.error(at, e.emit_to_string(&self.source))
        })?;
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
            .validate(&module)
            .map_err(|e| {
                let at = e.location(&self.source);
                self.error(at, e.emit_to_string(&self.source))
            })?;
        Ok(module)
    }

    fn error(&self, at: Option<naga::SourceLocation>, message: String) -> Error {
        let (line, column) = at.map_or((0, 0), |l| (l.line_number as usize, l.line_position as usize));
        let (start, file) =
            self.parts.iter().rev().find(|(start, _)| *start <= line.max(1)).copied().unwrap_or((1, "<generated>"));
        Error::Shader { file: file.to_string(), line: line + 1 - start.min(line.max(1)), column, message }
    }
}
