//! Sparse replacing eligibility traces over the entries of a weight table.

/// Eligibility traces `e[i]` over `len` weights, with the list of non-zero entries so that an
/// update touches only those.
#[derive(Debug, Clone, Default)]
pub(crate) struct Traces {
    e: Vec<f64>,
    member: Vec<bool>,
    active: Vec<usize>,
}

impl Traces {
    pub(crate) fn new(len: usize) -> Self {
        Self { e: vec![0.0; len], member: vec![false; len], active: Vec::new() }
    }

    /// Sets `e[i] = 1`.
    pub(crate) fn set_one(&mut self, i: usize) {
        self.e[i] = 1.0;
        if !self.member[i] {
            self.member[i] = true;
            self.active.push(i);
        }
    }

    /// Sets `e[i] = 0` (the entry leaves the list at the next decay).
    pub(crate) fn zero(&mut self, i: usize) {
        self.e[i] = 0.0;
    }

    /// `w[i] += step · e[i]` for every traced entry, then `e *= decay`, dropping entries below
    /// `threshold`.
    pub(crate) fn apply_and_decay(&mut self, w: &mut [f64], step: f64, decay: f64, threshold: f64) {
        let mut k = 0;
        while k < self.active.len() {
            let i = self.active[k];
            w[i] += step * self.e[i];
            self.e[i] *= decay;
            if self.e[i] < threshold || self.e[i] == 0.0 {
                self.e[i] = 0.0;
                self.member[i] = false;
                self.active.swap_remove(k);
            } else {
                k += 1;
            }
        }
    }

    /// Drops every trace.
    pub(crate) fn clear(&mut self) {
        for &i in &self.active {
            self.e[i] = 0.0;
            self.member[i] = false;
        }
        self.active.clear();
    }

    /// Number of weights covered.
    pub(crate) fn len(&self) -> usize {
        self.e.len()
    }
}
