//! Plain-data encoding of an FMU state for `fmi2SerializeFMUstate`/`fmi2DeSerializeFMUstate`.
//!
//! Layout (little endian): magic `FMUS`, format version (u16), GUID (u16 length + UTF-8), the
//! model's state version (u16), payload length (u32), payload, CRC-32 of everything before it.
//! The format version is this envelope's; the state version is the model's own, bumped when its
//! payload changes shape ([`crate::ModelInfo::state_version`]). A buffer from another FMU, another
//! format or state version, a truncated or a corrupted buffer is refused with a [`StateError`].

use std::fmt;

const MAGIC: &[u8; 4] = b"FMUS";
/// Version of the envelope (this layout); each model versions its own payload.
pub const FORMAT_VERSION: u16 = 2;

/// Why a serialized state was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StateError {
    /// The buffer ended before the named field.
    Truncated(&'static str),
    /// The buffer does not start with the magic bytes.
    NotAState,
    /// Written by a different layout version.
    Version(u16),
    /// Written by a different FMU.
    Guid(String),
    /// Written by this model with another shape of its state.
    StateVersion {
        /// The version in the buffer.
        found: u16,
        /// The version this FMU reads.
        reads: u16,
    },
    /// The checksum does not match: the buffer was altered.
    Checksum,
    /// A field decoded to a value the model cannot hold.
    Invalid(&'static str),
    /// Bytes were left after the payload.
    TrailingBytes(usize),
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::Truncated(field) => write!(f, "serialized state is truncated (at {field})"),
            StateError::NotAState => write!(f, "buffer is not a serialized FMU state"),
            StateError::Version(v) => write!(
                f,
                "serialized state has format version {v}, this FMU reads version {FORMAT_VERSION}"
            ),
            StateError::Guid(g) => write!(f, "serialized state belongs to another FMU (GUID {g})"),
            StateError::StateVersion { found, reads } => write!(
                f,
                "serialized state holds version {found} of this model's state, written by an older build; this FMU reads version {reads} only: save the state again with this FMU"
            ),
            StateError::Checksum => write!(f, "serialized state is corrupted (checksum mismatch)"),
            StateError::Invalid(field) => write!(f, "serialized state has an invalid {field}"),
            StateError::TrailingBytes(n) => {
                write!(f, "serialized state has {n} unexpected trailing bytes")
            }
        }
    }
}

impl std::error::Error for StateError {}

/// Appends plain values to a byte buffer.
#[derive(Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    /// Append an f64 (bit pattern, so NaN payloads and signed zeros survive).
    pub fn f64(&mut self, value: f64) {
        self.bytes.extend_from_slice(&value.to_bits().to_le_bytes());
    }

    /// Append a slice of f64.
    pub fn f64s(&mut self, values: &[f64]) {
        values.iter().for_each(|&v| self.f64(v));
    }

    /// Append an i32.
    pub fn i32(&mut self, value: i32) {
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    /// Append a u8 (flags, enumerations).
    pub fn u8(&mut self, value: u8) {
        self.bytes.push(value);
    }

    /// Append a bool.
    pub fn bool(&mut self, value: bool) {
        self.u8(value as u8);
    }

    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// Reads what a [`StateWriter`] wrote, refusing short buffers.
pub struct StateReader<'a> {
    bytes: &'a [u8],
}

impl<'a> StateReader<'a> {
    /// Read from `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes }
    }

    fn take<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], StateError> {
        if self.bytes.len() < N {
            return Err(StateError::Truncated(field));
        }
        let (head, rest) = self.bytes.split_at(N);
        self.bytes = rest;
        Ok(head.try_into().expect("split_at returned N bytes"))
    }

    /// Read an f64.
    pub fn f64(&mut self, field: &'static str) -> Result<f64, StateError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.take(field)?)))
    }

    /// Fill a slice of f64.
    pub fn f64s(&mut self, out: &mut [f64], field: &'static str) -> Result<(), StateError> {
        for v in out {
            *v = self.f64(field)?;
        }
        Ok(())
    }

    /// Read an i32.
    pub fn i32(&mut self, field: &'static str) -> Result<i32, StateError> {
        Ok(i32::from_le_bytes(self.take(field)?))
    }

    /// Read a u8.
    pub fn u8(&mut self, field: &'static str) -> Result<u8, StateError> {
        Ok(self.take::<1>(field)?[0])
    }

    /// Read a bool (only 0 or 1 are accepted).
    pub fn bool(&mut self, field: &'static str) -> Result<bool, StateError> {
        match self.u8(field)? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(StateError::Invalid(field)),
        }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len()
    }
}

/// Wrap a payload of the model's state version `state_version` with the header and checksum.
pub fn seal(guid: &str, state_version: u16, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + guid.len() + 18);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&state_version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Check header and checksum of a sealed buffer, written by the model with `guid` at its state
/// version `state_version`, and return its payload.
pub fn unseal<'a>(
    guid: &str,
    state_version: u16,
    sealed: &'a [u8],
) -> Result<&'a [u8], StateError> {
    let mut r = StateReader::new(sealed);
    if r.take::<4>("magic")? != *MAGIC {
        return Err(StateError::NotAState);
    }
    let version = u16::from_le_bytes(r.take("format version")?);
    if version != FORMAT_VERSION {
        return Err(StateError::Version(version));
    }
    let guid_len = u16::from_le_bytes(r.take("GUID length")?) as usize;
    if r.remaining() < guid_len {
        return Err(StateError::Truncated("GUID"));
    }
    let found = &r.bytes[..guid_len];
    r.bytes = &r.bytes[guid_len..];
    let found_version = u16::from_le_bytes(r.take("state version")?);
    let payload_len = u32::from_le_bytes(r.take("payload length")?) as usize;
    if r.remaining() < payload_len + 4 {
        return Err(StateError::Truncated("payload"));
    }
    if r.remaining() > payload_len + 4 {
        return Err(StateError::TrailingBytes(r.remaining() - payload_len - 4));
    }
    let body_end = sealed.len() - 4;
    let crc = u32::from_le_bytes(sealed[body_end..].try_into().expect("4 bytes"));
    if crc32fast::hash(&sealed[..body_end]) != crc {
        return Err(StateError::Checksum);
    }
    if found != guid.as_bytes() {
        return Err(StateError::Guid(
            String::from_utf8_lossy(found).into_owned(),
        ));
    }
    if found_version != state_version {
        return Err(StateError::StateVersion {
            found: found_version,
            reads: state_version,
        });
    }
    Ok(&sealed[body_end - payload_len..body_end])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut w = StateWriter::default();
        w.f64(1.5);
        w.i32(-7);
        w.bool(true);
        seal("{guid-a}", 3, &w.into_bytes())
    }

    #[test]
    fn round_trip() {
        let sealed = sample();
        let payload = unseal("{guid-a}", 3, &sealed).unwrap();
        let mut r = StateReader::new(payload);
        assert_eq!(r.f64("x").unwrap(), 1.5);
        assert_eq!(r.i32("n").unwrap(), -7);
        assert!(r.bool("b").unwrap());
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn refuses_other_guid_truncation_and_corruption() {
        let sealed = sample();
        assert!(matches!(
            unseal("{guid-b}", 3, &sealed),
            Err(StateError::Guid(_))
        ));
        for cut in [0, 3, 8, sealed.len() - 1] {
            assert!(
                unseal("{guid-a}", 3, &sealed[..cut]).is_err(),
                "cut at {cut}"
            );
        }
        for i in 0..sealed.len() {
            let mut bad = sealed.clone();
            bad[i] ^= 0x40;
            assert!(
                unseal("{guid-a}", 3, &bad).is_err(),
                "flipped byte {i} accepted"
            );
        }
        assert_eq!(
            unseal("{guid-a}", 3, b"garbage!"),
            Err(StateError::NotAState)
        );
    }

    #[test]
    fn refuses_another_state_version_of_the_same_model_clearly() {
        let e = unseal("{guid-a}", 4, &sample()).unwrap_err();
        assert_eq!(e, StateError::StateVersion { found: 3, reads: 4 });
        assert!(
            e.to_string().contains("version 3 of this model's state"),
            "{e}"
        );
    }
}
