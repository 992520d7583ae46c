//! CrowdNav's replay memory: a circular buffer of (network input, value target) pairs; once
//! full, each new item overwrites the oldest.

/// The memory; every item is `width` input values and one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Memory {
    /// Items it holds at most.
    pub capacity: usize,
    /// Input values per item.
    pub width: usize,
    /// `len × width` inputs (in slot order).
    pub inputs: Vec<f32>,
    /// `len` targets.
    pub targets: Vec<f32>,
    /// The slot the next item goes to once the memory is full.
    pub position: usize,
}

impl Memory {
    /// An empty memory.
    pub fn new(capacity: usize, width: usize) -> Self {
        Self {
            capacity,
            width,
            inputs: Vec::new(),
            targets: Vec::new(),
            position: 0,
        }
    }

    /// Items held.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// Adds one item.
    pub fn push(&mut self, input: &[f32], target: f32) {
        debug_assert_eq!(input.len(), self.width);
        if self.len() < self.capacity {
            self.inputs.extend_from_slice(input);
            self.targets.push(target);
        } else {
            let k = self.position;
            self.inputs[k * self.width..(k + 1) * self.width].copy_from_slice(input);
            self.targets[k] = target;
        }
        self.position = (self.position + 1) % self.capacity;
    }

    /// Gathers the items `indices` into `inputs` and `targets`.
    pub fn gather(&self, indices: &[usize], inputs: &mut Vec<f32>, targets: &mut Vec<f32>) {
        inputs.clear();
        targets.clear();
        for &i in indices {
            inputs.extend_from_slice(&self.inputs[i * self.width..(i + 1) * self.width]);
            targets.push(self.targets[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_overwriting_the_oldest() {
        let mut m = Memory::new(3, 1);
        for k in 0..5 {
            m.push(&[k as f32], k as f32 * 10.0);
        }
        assert_eq!(m.len(), 3);
        assert_eq!(m.inputs, [3.0, 4.0, 2.0]);
        assert_eq!(m.targets, [30.0, 40.0, 20.0]);
        assert_eq!(m.position, 2);
    }
}
