//! The default tables baked by `ltc-fit`, embedded so every user has tables with zero
//! configuration. Regenerate with the command in `docs/ACCURACY.md`.

use crate::table::LtcTable;
use std::sync::OnceLock;

static GGX_BYTES: &[u8] = include_bytes!("../tables/ggx_64.ltct");
static DISNEY_BYTES: &[u8] = include_bytes!("../tables/disney_64.ltct");

/// The default 64² GGX table (decoded and validated once).
///
/// # Panics
/// Never for a correct build: a test checks that the embedded bytes decode.
#[must_use]
pub fn ggx() -> &'static LtcTable {
    static T: OnceLock<LtcTable> = OnceLock::new();
    T.get_or_init(|| LtcTable::from_bytes(GGX_BYTES).expect("embedded GGX table is valid"))
}

/// The default 64² Disney-diffuse table.
///
/// # Panics
/// Never for a correct build: a test checks that the embedded bytes decode.
#[must_use]
pub fn disney_diffuse() -> &'static LtcTable {
    static T: OnceLock<LtcTable> = OnceLock::new();
    T.get_or_init(|| LtcTable::from_bytes(DISNEY_BYTES).expect("embedded Disney table is valid"))
}

/// The embedded GGX bytes (for uploading without decoding twice, or writing out).
#[must_use]
pub fn ggx_bytes() -> &'static [u8] {
    GGX_BYTES
}

#[cfg(test)]
mod tests {
    #[test]
    fn embedded_tables_decode() {
        assert_eq!(super::ggx().size(), 64);
        assert_eq!(super::disney_diffuse().size(), 64);
    }

    /// The embedded files are in the current format, exactly as the crate's writer writes them
    /// (they were converted from version 1 by `from_bytes` then `to_bytes`, payload unchanged;
    /// `ltc-fit`'s bake test compares them with a fresh bake).
    #[test]
    fn embedded_tables_are_current_and_canonical() {
        for (bytes, table) in [(super::GGX_BYTES, super::ggx()), (super::DISNEY_BYTES, super::disney_diffuse())] {
            assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), crate::table::TABLE_VERSION);
            assert!(table.to_bytes() == bytes, "regenerate with `cargo run --release -p ltc-fit`");
        }
    }
}
