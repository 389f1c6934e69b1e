//! The pruning walk's state, which the exact pruning (`cells.rs`) and its tolerant proof
//! (`tolerance.rs`) share: a node's interval over a cell, what a blend keeps, and the
//! scratch of one cell's walk.

/// What a blend keeps over a cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Keep {
    Both,
    A,
    B,
}

/// A node's value over a cell: at least `lo`, at most `hi`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Interval {
    pub lo: f64,
    pub hi: f64,
}

/// A step of the evaluation of a cell's code, walking down from its root
/// (`Tape::node_values`).
#[derive(Clone, Copy, Debug)]
pub(super) enum Task {
    /// Evaluate the node at `pos`, which may change harmlessly wherever it lies above
    /// `ceil`.
    Visit { pos: usize, ceil: f64 },
    /// With the blend's operand `first` evaluated, evaluate `second` unless its sphere's
    /// bound over the cell, `below`, shows it out of reach: `gap` beyond what `keep` lets
    /// matter for a union's (whose threshold is `ceil`), or a subtraction's `subtracted`
    /// operand.
    Second { first: usize, second: usize, below: f64, gap: f64, ceil: f64, subtracted: bool },
    /// Blend operands `a` and `b` into the node at `pos`.
    Join { pos: usize, a: usize, b: usize },
    /// Modify the value of its child into the node at `pos`.
    Modify { pos: usize },
}

/// Scratch for one cell's pruning, and for a beam's evaluations.
#[derive(Default)]
pub(super) struct Scratch {
    /// Per position of the code: the node's value at the centre.
    pub value: Vec<f64>,
    /// Per position: how much farther than the radius the node may lie from its value
    /// over the sphere: 0 where its Lipschitz constant is 1; the spread of the copies it
    /// may stand for there, for a candidate of a repeat (`Tape::copy_points`); infinite
    /// where it has no Lipschitz bound.
    pub slack: Vec<f64>,
    /// Per position: where the node's subtree starts.
    pub start: Vec<u32>,
    pub keep: Vec<bool>,
    pub tasks: Vec<Task>,
    /// The value stack of [`Tape::code_value`].
    pub values: Vec<f64>,
    /// Per position, for a tolerant pruning: the node's gain, the deviation its blend
    /// leaves where it left an operand out, and its bound of change
    /// (`compile::tolerance`).
    pub gain: Vec<f64>,
    pub dev: Vec<f64>,
    /// Per position: above what value the node may change without changing the root
    /// (`compile::cells`, `keep`).
    pub ceil: Vec<f64>,
    pub delta: Vec<Interval>,
}

impl Scratch {
    /// The bound of the node at `pos` over the sphere of `radius` about the centre that
    /// [`Tape::node_values`] evaluated: exact at the centre, within its slack of
    /// Lipschitz about it.
    pub(super) fn interval(&self, pos: usize, radius: f64) -> Interval {
        let w = if radius == 0.0 { 0.0 } else { radius + self.slack[pos] };
        Interval { lo: self.value[pos] - w, hi: self.value[pos] + w }
    }
}
