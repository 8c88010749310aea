//! FNV-1a 64: the project's content hash. Stable across platforms and versions (it is
//! stored in demonstration headers and checkpoint configs, and seeds the frozen encoder's
//! symbol vectors), so it must never change.

use std::hash::Hasher;

/// FNV-1a 64 of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    h.finish()
}

/// FNV-1a 64 of several byte strings, each followed by a 0 byte (so that `["ab", "c"]`
/// and `["a", "bc"]` differ).
pub fn fnv1a_parts<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    let mut h = fnv::FnvHasher::default();
    for p in parts {
        h.write(p);
        h.write_u8(0);
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_matches_the_published_fnv1a_test_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn parts_are_separated_by_a_zero_byte() {
        assert_eq!(fnv1a_parts([&b"ab"[..]]), fnv1a(b"ab\0"));
        assert_ne!(
            fnv1a_parts([&b"ab"[..], b"c"]),
            fnv1a_parts([&b"a"[..], b"bc"])
        );
    }
}
