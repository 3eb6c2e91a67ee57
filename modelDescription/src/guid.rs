//! The FMU's GUID (spec 2.2.1, attribute `guid`): a fingerprint of what the binary computes.

use sha2::{Digest, Sha256};

/// The GUID of an FMU built from `machine_bytes` (the machine file exactly as shipped in
/// `resources/`) by `build` (e.g. the crate version) for `model_identifier`.
///
/// It is the first 128 bits of SHA-256 over the three inputs, each prefixed by its length
/// (so that no two different triples collide by concatenation), formatted
/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` in lowercase hex. The exporter writes it into
/// modelDescription.xml; the binary recomputes it at fmi2Instantiate from the shipped
/// machine file and rejects a master that passes another.
pub fn guid(model_identifier: &str, machine_bytes: &[u8], build: &str) -> String {
    let mut h = Sha256::new();
    for part in [model_identifier.as_bytes(), machine_bytes, build.as_bytes()] {
        h.update((part.len() as u64).to_le_bytes());
        h.update(part);
    }
    let d = h.finalize();
    let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// SHA-256 of `bytes`: the integrity check of a serialized FMU state.
pub fn checksum(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

#[cfg(test)]
mod tests {
    use super::guid;

    #[test]
    fn has_the_braced_8_4_4_4_12_form() {
        let g = guid("Rotor", b"[machine]\n", "0.1.0");
        let groups: Vec<&str> = g.trim_start_matches('{').trim_end_matches('}').split('-').collect();
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(groups.iter().map(|s| s.len()).collect::<Vec<_>>(), vec![8, 4, 4, 4, 12]);
        assert!(groups.iter().all(|s| s.chars().all(|c| c.is_ascii_hexdigit())));
    }

    #[test]
    fn depends_on_each_input() {
        let base = guid("Rotor", b"abc", "1");
        assert_eq!(base, guid("Rotor", b"abc", "1"));
        assert_ne!(base, guid("Amb", b"abc", "1"));
        assert_ne!(base, guid("Rotor", b"abd", "1"));
        assert_ne!(base, guid("Rotor", b"abc", "2"));
        assert_ne!(guid("ab", b"c", "1"), guid("a", b"bc", "1"));
    }
}
