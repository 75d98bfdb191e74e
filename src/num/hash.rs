//! A fast, deterministic hasher for the hull's small integer and coordinate keys (the standard
//! library's SipHash is built to resist chosen keys, which costs several times as much per
//! lookup; the hull's keys are its own indices and coordinates, and nothing depends on the
//! iteration order of its maps). The mixing is FxHash's (as in rustc): per word, rotate left by
//! 5, xor the word, multiply by an odd constant.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// FxHash-style hasher (see the module doc).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct Fx(u64);

const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl Fx {
    fn add(&mut self, w: u64) {
        self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(K);
    }
}

impl Hasher for Fx {
    fn write(&mut self, bytes: &[u8]) {
        for c in bytes.chunks(8) {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            self.add(u64::from_le_bytes(w));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    fn write_i64(&mut self, i: i64) {
        self.add(i as u64);
    }
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A `HashMap` with the [`Fx`] hasher.
pub(crate) type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<Fx>>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::{BuildHasher, Hash};

    fn h<T: Hash>(t: &T) -> u64 {
        BuildHasherDefault::<Fx>::default().hash_one(t)
    }

    /// The hasher is deterministic, tells apart keys that differ in one word, and a map with it
    /// finds what was put in.
    #[test]
    fn fx_is_deterministic_and_separates_keys() {
        assert_eq!(h(&7u32), h(&7u32));
        assert_ne!(h(&7u32), h(&8u32));
        assert_ne!(h(&[1u64, 2, 3]), h(&[1u64, 2, 4]));
        assert_ne!(h(&(1u32, 2u32)), h(&(2u32, 1u32)));
        let mut m: FxMap<[u64; 3], u32> = FxMap::default();
        for i in 0..1000u64 {
            m.insert([i, i * 3, i ^ 5], i as u32);
        }
        assert_eq!(m.len(), 1000);
        assert!((0..1000u64).all(|i| m[&[i, i * 3, i ^ 5]] == i as u32));
        let mut x = Fx::default();
        x.write(&[1, 2, 3]);
        let mut y = Fx::default();
        y.write(&[1, 2, 4]);
        assert_ne!(x.finish(), y.finish());
    }
}
