//! `FrameName`: a frame id such as `camera_optical`, in a fixed 32-byte NUL-padded field.

use core::fmt;

use iceoryx2::prelude::ZeroCopySend;

use crate::WireError;

/// A frame id (`camera_optical`, `base_link`, `world`) stored as 32 bytes of NUL-padded UTF-8.
///
/// The name is 1 to [`FrameName::MAX_LEN`] bytes, so the field always ends in at least one NUL
/// and a C reader can treat it as a C string. It holds no whitespace or control characters, and
/// every byte after the first NUL is NUL. [`FrameName::as_str`] checks all of this on read.
#[derive(Clone, Copy, PartialEq, Eq, Hash, ZeroCopySend)]
#[type_name("reachline.FrameName.v3")]
#[repr(C)]
pub struct FrameName {
    pub(crate) bytes: [u8; 32],
}

impl FrameName {
    /// The longest name in bytes (the 32-byte field keeps one NUL).
    pub const MAX_LEN: usize = 31;

    /// Checks and stores `name`.
    pub fn new(name: &str) -> Result<FrameName, WireError> {
        let mut bytes = [0u8; 32];
        if name.is_empty() {
            return Err(WireError::BadFrameName { reason: "empty" });
        }
        if name.len() > Self::MAX_LEN {
            return Err(WireError::BadFrameName { reason: "longer than 31 bytes" });
        }
        check_chars(name)?;
        bytes[..name.len()].copy_from_slice(name.as_bytes());
        Ok(FrameName { bytes })
    }

    /// Wraps 32 raw bytes (as read from a C producer) without checking them; read them with
    /// [`FrameName::as_str`], which does.
    pub fn from_raw(bytes: [u8; 32]) -> FrameName {
        FrameName { bytes }
    }

    /// The raw 32 bytes.
    pub fn raw(&self) -> &[u8; 32] {
        &self.bytes
    }

    /// The name, checked: UTF-8, 1 to 31 bytes, no whitespace or control characters, NUL-padded.
    pub fn as_str(&self) -> Result<&str, WireError> {
        let len = self.bytes.iter().position(|&b| b == 0).ok_or(WireError::BadFrameName { reason: "no NUL" })?;
        if len == 0 {
            return Err(WireError::BadFrameName { reason: "empty" });
        }
        if self.bytes[len..].iter().any(|&b| b != 0) {
            return Err(WireError::BadFrameName { reason: "bytes after the first NUL are not NUL" });
        }
        let name =
            core::str::from_utf8(&self.bytes[..len]).map_err(|_| WireError::BadFrameName { reason: "not UTF-8" })?;
        check_chars(name)?;
        Ok(name)
    }

    /// Checks the name (see [`FrameName::as_str`]).
    pub fn validate(&self) -> Result<(), WireError> {
        self.as_str().map(|_| ())
    }
}

fn check_chars(name: &str) -> Result<(), WireError> {
    if name.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(WireError::BadFrameName { reason: "holds whitespace or a control character" });
    }
    Ok(())
}

impl Default for FrameName {
    /// All NUL: not a valid name until one is written.
    fn default() -> FrameName {
        FrameName { bytes: [0; 32] }
    }
}

impl fmt::Debug for FrameName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.as_str() {
            Ok(name) => write!(f, "FrameName({name:?})"),
            Err(_) => write!(f, "FrameName(invalid {:?})", self.bytes),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_a_name() {
        let name = FrameName::new("camera_optical").unwrap();
        assert_eq!(name.as_str().unwrap(), "camera_optical");
        assert_eq!(&name.raw()[..15], b"camera_optical\0");
        assert_eq!(FrameName::new("é/x").unwrap().as_str().unwrap(), "é/x");
        assert_eq!(FrameName::new(&"a".repeat(31)).unwrap().as_str().unwrap().len(), 31);
    }

    #[test]
    fn rejects_bad_names_when_made() {
        for bad in ["", "two words", "tab\t", &"a".repeat(32)] {
            assert!(matches!(FrameName::new(bad), Err(WireError::BadFrameName { .. })), "{bad:?}");
        }
    }

    #[test]
    fn rejects_bad_bytes_when_read() {
        let reason = |bytes: [u8; 32]| match FrameName::from_raw(bytes).as_str() {
            Err(WireError::BadFrameName { reason }) => reason,
            other => panic!("expected BadFrameName, got {other:?}"),
        };
        let mut not_utf8 = [0u8; 32];
        not_utf8[..3].copy_from_slice(&[b'a', 0xff, 0xfe]);
        assert_eq!(reason(not_utf8), "not UTF-8");
        assert_eq!(reason([0; 32]), "empty");
        assert_eq!(reason([b'a'; 32]), "no NUL");
        let mut junk_after_nul = [0u8; 32];
        junk_after_nul[0] = b'a';
        junk_after_nul[5] = b'b';
        assert_eq!(reason(junk_after_nul), "bytes after the first NUL are not NUL");
        let mut control = [0u8; 32];
        control[..2].copy_from_slice(&[b'a', 0x07]);
        assert_eq!(reason(control), "holds whitespace or a control character");
    }
}
