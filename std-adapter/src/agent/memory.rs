//! Host-side instance memory and ensemble members: the core's [`Storage`] over a `Vec`, so a
//! host evaluation can hold thousands of 1000-d vectors without fixing a capacity, and an
//! owning member list for [`Agent`](lense_core::learning::agent::Agent).

use lense_core::{
    Error,
    learning::agent::Members,
    learning::distance::LANES,
    learning::labels::CategoryId,
    learning::learner::{Learner, Member},
    learning::memory::Storage,
    learning::quantize::{Code, Features, Quantization, decode_record},
};

/// A Vec-backed [`Storage`] of runtime dimension and unbounded capacity, keeping its vectors
/// in full precision or quantised ([`Quantization`]), as the member was configured.
#[derive(Debug, Clone, PartialEq)]
pub enum VecMemory {
    /// Full precision.
    F32(VecStore<f32>),
    /// 16-bit codes.
    U16(VecStore<u16>),
    /// 8-bit codes.
    U8(VecStore<u8>),
}

impl Default for VecMemory {
    fn default() -> Self {
        VecMemory::new(0)
    }
}

impl VecMemory {
    /// An empty full-precision memory for vectors of length `dim`.
    pub fn new(dim: usize) -> Self {
        VecMemory::quantized(dim, Quantization::Off)
    }

    /// An empty memory for vectors of length `dim`, stored as `quantization` says.
    pub fn quantized(dim: usize, quantization: Quantization) -> Self {
        match quantization {
            Quantization::Off => VecMemory::F32(VecStore::new(dim)),
            Quantization::U16 => VecMemory::U16(VecStore::new(dim)),
            Quantization::U8 => VecMemory::U8(VecStore::new(dim)),
        }
    }

    fn store(&self) -> &dyn Storage {
        match self {
            VecMemory::F32(s) => s,
            VecMemory::U16(s) => s,
            VecMemory::U8(s) => s,
        }
    }

    fn store_mut(&mut self) -> &mut dyn Storage {
        match self {
            VecMemory::F32(s) => s,
            VecMemory::U16(s) => s,
            VecMemory::U8(s) => s,
        }
    }
}

impl Storage for VecMemory {
    fn dim(&self) -> usize {
        self.store().dim()
    }
    fn quantization(&self) -> Quantization {
        self.store().quantization()
    }
    fn len(&self) -> usize {
        self.store().len()
    }
    fn capacity(&self) -> Option<usize> {
        None
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, Features<'_>)> {
        self.store().instance(index)
    }
    fn lanes(&self, index: usize, stride: usize) -> Option<[(CategoryId, Features<'_>); LANES]> {
        self.store().lanes(index, stride)
    }
    fn count_before(&self, label: CategoryId, end: usize) -> usize {
        self.store().count_before(label, end)
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        self.store_mut().push(label, features)
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        self.store_mut().push_le_bytes(label, bytes)
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        self.store_mut().remove(index)
    }
    fn truncate(&mut self, len: usize) {
        self.store_mut().truncate(len)
    }
    fn forget_category(&mut self, label: CategoryId) -> usize {
        self.store_mut().forget_category(label)
    }
}

/// The vectors of a [`VecMemory`], each bin a `C`, one scale per vector.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VecStore<C: Code> {
    dim: usize,
    labels: Vec<CategoryId>,
    codes: Vec<C>,
    scales: Vec<C::Scale>,
}

impl<C: Code> VecStore<C> {
    fn new(dim: usize) -> Self {
        VecStore {
            dim,
            labels: Vec::new(),
            codes: Vec::new(),
            scales: Vec::new(),
        }
    }

    /// Appends `dim` default codes for the next vector and returns them.
    fn next_row(&mut self) -> &mut [C] {
        let start = self.codes.len();
        self.codes.resize(start + self.dim, C::default());
        &mut self.codes[start..]
    }
}

impl<C: Code> Storage for VecStore<C> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn quantization(&self) -> Quantization {
        C::QUANTIZATION
    }
    fn len(&self) -> usize {
        self.labels.len()
    }
    fn capacity(&self) -> Option<usize> {
        None
    }
    fn instance(&self, index: usize) -> Option<(CategoryId, Features<'_>)> {
        let label = *self.labels.get(index)?;
        let start = index.checked_mul(self.dim)?;
        let codes = self.codes.get(start..start + self.dim)?;
        Some((label, C::features(codes, *self.scales.get(index)?)))
    }
    fn count_before(&self, label: CategoryId, end: usize) -> usize {
        self.labels
            .iter()
            .take(end)
            .filter(|&&l| l == label)
            .count()
    }
    /// The [`LANES`] vectors with one check of the whole range (the last lane's end).
    fn lanes(&self, index: usize, stride: usize) -> Option<[(CategoryId, Features<'_>); LANES]> {
        let last = index.checked_add(stride.checked_mul(LANES - 1)?)?;
        if last >= self.labels.len() || last >= self.scales.len() {
            return None;
        }
        let codes = self.codes.get(..(last + 1).checked_mul(self.dim)?)?;
        let lane = |j: usize| {
            let i = index + j * stride;
            let row = codes.get(i * self.dim..(i + 1) * self.dim)?;
            Some((*self.labels.get(i)?, C::features(row, *self.scales.get(i)?)))
        };
        Some([lane(0)?, lane(1)?, lane(2)?, lane(3)?])
    }
    fn push(&mut self, label: CategoryId, features: &[f32]) -> Result<(), Error> {
        if features.len() != self.dim {
            return Err(Error::DimensionMismatch {
                expected: self.dim,
                got: features.len(),
            });
        }
        let scale = C::encode(features, self.next_row());
        self.scales.push(scale);
        self.labels.push(label);
        Ok(())
    }
    fn push_le_bytes(&mut self, label: CategoryId, bytes: &[u8]) -> Result<(), Error> {
        let scale = decode_record(bytes, self.next_row());
        match scale {
            Ok(scale) => {
                self.scales.push(scale);
                self.labels.push(label);
                Ok(())
            }
            Err(e) => {
                self.codes.truncate(self.labels.len() * self.dim);
                Err(e)
            }
        }
    }
    fn remove(&mut self, index: usize) -> Result<(), Error> {
        if index >= self.labels.len() {
            return Err(Error::InvalidParameter("instance index out of range"));
        }
        self.labels.remove(index);
        self.scales.remove(index);
        self.codes.drain(index * self.dim..(index + 1) * self.dim);
        Ok(())
    }
    fn truncate(&mut self, len: usize) {
        self.labels.truncate(len);
        self.scales.truncate(len);
        self.codes.truncate(len * self.dim);
    }
    fn forget_category(&mut self, label: CategoryId) -> usize {
        let before = self.labels.len();
        let keep: Vec<bool> = self.labels.iter().map(|&l| l != label).collect();
        let mut row = keep.iter();
        let codes = std::mem::take(&mut self.codes);
        self.codes = codes
            .chunks_exact(self.dim.max(1))
            .filter(|_| row.next().copied().unwrap_or(false))
            .flatten()
            .copied()
            .collect();
        let mut row = keep.iter();
        self.scales.retain(|_| row.next().copied().unwrap_or(false));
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

    /// The four lanes a k-NN scan reads are the four instances `index + j·stride` (or none
    /// when one is missing), and each label's count is the instances of it, in every
    /// quantisation, as the trait's defaults over `instance` give them.
    #[test]
    fn lanes_and_counts_are_those_of_the_instances() {
        for quantization in [Quantization::Off, Quantization::U16, Quantization::U8] {
            let mut v = VecMemory::quantized(3, quantization);
            let mut f: FixedMemory<16, 3> = FixedMemory::new();
            for i in 0..11u8 {
                let label = if i % 3 == 0 { A } else { B };
                let x = [f32::from(i), 1.0 - f32::from(i), 0.5];
                v.push(label, &x).unwrap();
                f.push(label, &x).unwrap();
            }
            for stride in 0..5 {
                for index in 0..12 {
                    let expected = (0..LANES)
                        .map(|j| v.instance(index + j * stride))
                        .collect::<Option<Vec<_>>>();
                    let got = v.lanes(index, stride).map(|lanes| lanes.to_vec());
                    assert_eq!(got, expected, "{quantization:?} {index} {stride}");
                    let fixed = f.lanes(index, stride).map(|lanes| lanes.map(|(l, _)| l));
                    let labels = got.map(|g| g.iter().map(|(l, _)| *l).collect::<Vec<_>>());
                    assert_eq!(fixed.map(|l| l.to_vec()), labels);
                }
            }
            assert_eq!((v.count(A), v.count(B)), (4, 7));
            assert_eq!((f.count(A), f.count(B)), (4, 7));
            for end in 0..14 {
                let of_instances = |label| {
                    (0..end)
                        .filter(|&i| matches!(v.instance(i), Some((l, _)) if l == label))
                        .count()
                };
                for label in [A, B] {
                    assert_eq!(v.count_before(label, end), of_instances(label), "{end}");
                    assert_eq!(f.count_before(label, end), of_instances(label), "{end}");
                }
            }
        }
    }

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

    /// A quantised VecMemory stores the same codes as the firmware's quantised FixedMemory,
    /// through every operation, and refuses a record of the wrong length leaving nothing.
    #[test]
    fn quantised_memory_behaves_like_fixed_memory() {
        let mut v = VecMemory::quantized(3, Quantization::U8);
        let mut f: FixedMemory<8, 3, u8> = FixedMemory::new();
        let ops = [
            (A, [0.1, 0.7, 0.0]),
            (B, [3.0, 4.0, 1.0]),
            (A, [0.5, 0.5, 0.5]),
            (B, [7.0, 0.0, 8.0]),
        ];
        for (l, x) in ops {
            v.push(l, &x).unwrap();
            f.push(l, &x).unwrap();
        }
        let same = |v: &VecMemory, f: &FixedMemory<8, 3, u8>| {
            assert_eq!(v.len(), f.len());
            for i in 0..v.len() {
                assert_eq!(v.instance(i), f.instance(i));
            }
        };
        same(&v, &f);
        assert_eq!(v.quantization(), Quantization::U8);
        v.remove(0).unwrap();
        f.remove(0).unwrap();
        same(&v, &f);
        assert_eq!(v.forget_category(B), f.forget_category(B));
        same(&v, &f);
        assert_eq!(v.len(), 1);
        let Some((_, Features::U8(codes, scale))) = v.instance(0) else {
            panic!("stored as u8");
        };
        let mut record = scale.to_le_bytes().to_vec();
        record.extend_from_slice(codes);
        assert!(v.push_le_bytes(B, &record[..5]).is_err());
        assert_eq!(v.len(), 1);
        v.push_le_bytes(B, &record).unwrap();
        f.push_le_bytes(B, &record).unwrap();
        same(&v, &f);
        v.truncate(1);
        f.truncate(1);
        same(&v, &f);
        let mut w = VecMemory::quantized(2, Quantization::U16);
        w.push(A, &[0.0, 1.0]).unwrap();
        assert!(matches!(
            w.instance(0),
            Some((A, Features::U16(&[0, 65535], _)))
        ));
    }
}
