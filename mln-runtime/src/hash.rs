//! The one small fast hasher of the runtime, for the integer keys of grounding, network
//! building and the generated samplers' evidence maps (FxHash's multiply-rotate: no defence
//! against hash flooding, which a sampler reading its own model's atoms does not need).

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// FxHash-style hasher for small integer keys.
#[derive(Default, Clone, Copy, Debug)]
pub struct FxHasher(u64);

impl Hasher for FxHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_u128(&mut self, i: u128) {
        self.write_u64(i as u64);
        self.write_u64((i >> 64) as u64);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// The hasher builder of [`FxHasher`] maps.
pub type FastHash = BuildHasherDefault<FxHasher>;
/// A map with [`FxHasher`].
pub(crate) type FxMap<K, V> = HashMap<K, V, FastHash>;
/// A set with [`FxHasher`].
pub(crate) type FxSet<K> = HashSet<K, FastHash>;
