//! [`AlignedVec`]: an owned array whose data start on a 64-byte boundary.

use bytemuck::{Pod, Zeroable};
use std::marker::PhantomData;
use std::ops::Deref;

/// The alignment of every packed array, in memory and in the file.
pub const ALIGN: usize = 64;

#[repr(C, align(64))]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Block([u8; ALIGN]);

/// An array of plain-old-data `T`, written where it is built, whose first
/// element is 64-byte aligned, so that an array never straddles more cache lines
/// than it must.
#[derive(Clone)]
pub struct AlignedVec<T: Pod> {
    blocks: Vec<Block>,
    len: usize,
    _t: PhantomData<T>,
}

impl<T: Pod> AlignedVec<T> {
    /// An empty array.
    pub fn new() -> Self {
        Self::from(&[][..])
    }

    /// An array of `len` zeroed elements, for a builder that fills it in place
    /// (through [`AlignedVec::as_mut_slice`]) rather than copying it in.
    pub(crate) fn zeroed(len: usize) -> Self {
        let blocks = vec![Block([0; ALIGN]); (len * size_of::<T>()).div_ceil(ALIGN)];
        AlignedVec { blocks, len, _t: PhantomData }
    }

    /// The elements, to fill or rewrite in place.
    pub(crate) fn as_mut_slice(&mut self) -> &mut [T] {
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut self.blocks);
        bytemuck::cast_slice_mut(&mut bytes[..self.len * size_of::<T>()])
    }
}

impl<T: Pod> Default for AlignedVec<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Pod> From<&[T]> for AlignedVec<T> {
    fn from(items: &[T]) -> Self {
        let bytes: &[u8] = bytemuck::cast_slice(items);
        let mut blocks = vec![Block([0; ALIGN]); bytes.len().div_ceil(ALIGN)];
        bytemuck::cast_slice_mut::<Block, u8>(&mut blocks)[..bytes.len()].copy_from_slice(bytes);
        AlignedVec { blocks, len: items.len(), _t: PhantomData }
    }
}

impl<T: Pod> From<Vec<T>> for AlignedVec<T> {
    fn from(items: Vec<T>) -> Self {
        Self::from(&items[..])
    }
}

impl<T: Pod> FromIterator<T> for AlignedVec<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        Self::from(iter.into_iter().collect::<Vec<T>>())
    }
}

impl<T: Pod> Deref for AlignedVec<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        let bytes: &[u8] = bytemuck::cast_slice(&self.blocks);
        bytemuck::cast_slice(&bytes[..self.len * size_of::<T>()])
    }
}

impl<T: Pod + std::fmt::Debug> std::fmt::Debug for AlignedVec<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_start_on_64_byte_boundaries() {
        for n in [0usize, 1, 7, 100] {
            let v: AlignedVec<[f32; 9]> = (0..n).map(|i| [i as f32; 9]).collect();
            assert_eq!(v.len(), n);
            assert_eq!(v.as_ptr() as usize % ALIGN, 0);
            assert!(v.iter().enumerate().all(|(i, x)| x[8] == i as f32));
        }
    }

    #[test]
    fn zeroed_arrays_are_aligned_and_filled_in_place() {
        for n in [0usize, 1, 7, 100] {
            let mut v = AlignedVec::<[u32; 3]>::zeroed(n);
            assert_eq!((v.len(), v.as_ptr() as usize % ALIGN), (n, 0));
            assert!(v.iter().all(|x| *x == [0; 3]));
            for (i, x) in v.as_mut_slice().iter_mut().enumerate() {
                *x = [i as u32; 3];
            }
            assert_eq!(&v[..], &(0..n).map(|i| [i as u32; 3]).collect::<Vec<_>>()[..]);
        }
    }
}
