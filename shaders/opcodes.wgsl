// Opcodes and instruction flags. Each value is defined once here and once in Rust
// (`PrimitiveKind`, `BlendOp`, `SmoothKernel`, `compile::pack`); tests/shader.rs holds
// the two together.

const OP_SPHERE: u32 = 0u;
const OP_BOX: u32 = 1u;
const OP_ROUND_BOX: u32 = 2u;
const OP_BOX_FRAME: u32 = 3u;
const OP_TORUS: u32 = 4u;
const OP_CAPPED_TORUS: u32 = 5u;
const OP_CAPSULE: u32 = 6u;
const OP_VERTICAL_CAPSULE: u32 = 7u;
const OP_CYLINDER: u32 = 8u;
const OP_ROUNDED_CYLINDER: u32 = 9u;
const OP_ELLIPSOID: u32 = 10u;
const OP_HEX_PRISM: u32 = 11u;
const OP_TRI_PRISM: u32 = 12u;
const OP_CONE: u32 = 13u;
const OP_CAPPED_CONE: u32 = 14u;
const OP_PLANE: u32 = 15u;

const OP_UNION: u32 = 32u;
const OP_INTERSECTION: u32 = 33u;
const OP_SUBTRACTION: u32 = 34u;
const OP_XOR: u32 = 35u;
const OP_SMOOTH_UNION: u32 = 36u;
const OP_SMOOTH_INTERSECTION: u32 = 37u;
const OP_SMOOTH_SUBTRACTION: u32 = 38u;

const OP_PRUNE: u32 = 40u;

const KERNEL_QUADRATIC: u32 = 0u;
const KERNEL_CUBIC: u32 = 1u;
const KERNEL_EXPONENTIAL: u32 = 2u;

// Bit 8 of an instruction's code: operand b was evaluated first.
const SWAPPED_BIT: u32 = 256u;
// A primitive without a transform.
const NO_TRANSFORM: u32 = 0xffffffffu;
// Words of the buffer's header: the first instruction's word index.
const HEADER_WORDS: u32 = 3u;
