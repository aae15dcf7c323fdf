//! Host-side instance memory and ensemble members: the core's [`Storage`] over a `Vec`, so a
//! host evaluation can hold thousands of 1000-d vectors without fixing a capacity, and an
//! owning member list for [`Agent`](lense_core::learning::agent::Agent).

use lense_core::{
    Error,
    learning::agent::Members,
    learning::labels::CategoryId,
    learning::learner::{Learner, Member},
    learning::memory::Storage,
};

/// A Vec-backed [`Storage`] of runtime dimension and unbounded capacity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VecMemory {
    dim: usize,
    labels: Vec<CategoryId>,
    features: Vec<f32>,
}

impl VecMemory {
    /// An empty memory for vectors of length `dim`.
    pub fn new(dim: usize) -> Self {
        VecMemory {
            dim,
            labels: Vec::new(),
            features: Vec::new(),
        }
    }
}

impl Storage for VecMemory {
    fn dim(&self) -> usize {
        self.dim
    }
    fn len(&self) -> usize {
        self.labels.len()
    }
    fn capacity(&self) -> Option<usize> {
        None
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, &[f32])> {
        let label = *self.labels.get(index)?;
        let start = index.checked_mul(self.dim)?;
        Some((label, self.features.get(start..start + self.dim)?))
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        if features.len() != self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: features.len(),
            });
        }
        self.features.extend_from_slice(features);
        self.labels.push(label);
        Ok(())
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        if bytes.len() != 4 * self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: bytes.len() / 4,
            });
        }
        let values = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        self.features.extend(values);
        self.labels.push(label);
        Ok(())
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        if index >= self.labels.len() {
            return Err(Error::InvalidParameter("instance index out of range"));
        }
        self.labels.remove(index);
        self.features
            .drain(index * self.dim..(index + 1) * self.dim);
        Ok(())
    }
    fn truncate(&mut self, len: usize) {
        self.labels.truncate(len);
        self.features.truncate(len * self.dim);
    }
    fn forget_category(&mut self, label: CategoryId) -> usize {
        let before = self.labels.len();
        let dim = self.dim;
        let mut keep = self.labels.iter().map(|&l| l != label);
        let features = std::mem::take(&mut self.features);
        self.features = features
            .chunks_exact(dim.max(1))
            .filter(|_| keep.next().unwrap_or(false))
            .flatten()
            .copied()
            .collect();
        self.labels.retain(|&l| l != label);
        before - self.labels.len()
    }
}

/// A host learner: any representation, a [`VecMemory`] and a `Vec` query buffer.
pub type HostLearner<R> = Learner<R, VecMemory, Vec<f32>>;

/// An owning list of ensemble members of type `M` for a host
/// [`Agent`](lense_core::learning::agent::Agent).
#[derive(Debug)]
pub struct HostMembers<M>(pub Vec<M>);

impl<V: ?Sized, M: Member<V>> Members<V> for HostMembers<M> {
    type Member = M;
    fn count(&self) -> usize {
        self.0.len()
    }
    fn get(&self, i: usize) -> Option<&M> {
        self.0.get(i)
    }
    fn get_mut(&mut self, i: usize) -> Option<&mut M> {
        self.0.get_mut(i)
    }
}

/// Most categories a host agent can name.
pub const HOST_CATEGORIES: usize = 1024;
/// Longest category name on a host, in bytes.
pub const HOST_NAME_BYTES: usize = 48;

/// The agent a host uses: owned members of type `M`, up to [`HOST_CATEGORIES`] names.
pub type HostAgent<V, M> =
    lense_core::learning::agent::Agent<V, HostMembers<M>, HOST_CATEGORIES, HOST_NAME_BYTES>;

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::learning::memory::FixedMemory;

    const A: CategoryId = CategoryId(0);
    const B: CategoryId = CategoryId(1);

    /// VecMemory must behave exactly like the firmware's FixedMemory.
    #[test]
    fn behaves_like_fixed_memory() {
        let mut v = VecMemory::new(2);
        let mut f: FixedMemory<8, 2> = FixedMemory::new();
        let ops = [
            (A, [1.0, 2.0]),
            (B, [3.0, 4.0]),
            (A, [5.0, 6.0]),
            (B, [7.0, 8.0]),
        ];
        for (l, x) in ops {
            v.push(l, &x).unwrap();
            f.push(l, &x).unwrap();
        }
        let same = |v: &VecMemory, f: &FixedMemory<8, 2>| {
            assert_eq!(v.len(), f.len());
            for i in 0..v.len() {
                assert_eq!(v.instance(i), f.instance(i));
            }
        };
        same(&v, &f);
        v.remove(1).unwrap();
        f.remove(1).unwrap();
        same(&v, &f);
        assert_eq!(v.forget_category(A), f.forget_category(A));
        same(&v, &f);
        let bytes: Vec<u8> = [9.0f32, 10.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        v.push_le_bytes(A, &bytes).unwrap();
        f.push_le_bytes(A, &bytes).unwrap();
        same(&v, &f);
        v.truncate(1);
        f.truncate(1);
        same(&v, &f);
        assert_eq!(
            v.push(A, &[1.0]),
            Err(Error::DimensionMismatch {
                expected: 2,
                got: 1
            })
        );
        assert!(v.remove(7).is_err());
        assert_eq!(v.capacity(), None);
    }
}
