//! The little-endian binary codec of checkpoint payloads ([`Encoder`], [`Decoder`]), its
//! error ([`DecodeError`]) and the FNV-1a hash of checksums and fingerprints. Callers use
//! the same codec for their own checkpoint sections (probe state, output schedule).

use crate::math::{Real, Vec2};

/// A payload that does not decode.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
#[error("{what} at byte {at} of the payload")]
pub struct DecodeError {
    /// Byte offset in the payload.
    pub at: usize,
    /// What went wrong.
    pub what: String,
}

/// FNV-1a 64-bit hash (Fowler, Noll & Vo), used as checksum and fingerprint: fast, no
/// dependency, and ample against accidental corruption (not against tampering).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Little-endian binary writer for checkpoint payloads (also used by callers for their
/// own sections, e.g. probe state).
#[derive(Default, Debug)]
pub struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    /// An empty encoder.
    pub fn new() -> Self {
        Self::default()
    }
    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// A boolean as one byte.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    /// A `u32`.
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A `u64`.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A real, as its exact bits.
    pub fn f64(&mut self, v: Real) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A length-prefixed UTF-8 string.
    pub fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
    /// A length-prefixed array of reals.
    pub fn f64s(&mut self, v: &[Real]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    /// A length-prefixed array of 2-D vectors.
    pub fn vec2s(&mut self, v: &[Vec2]) {
        self.u64(v.len() as u64);
        for r in v {
            self.f64(r.x);
            self.f64(r.y);
        }
    }
    /// An optional real (`None` as a flag byte).
    pub fn opt_f64(&mut self, v: Option<Real>) {
        self.bool(v.is_some());
        self.f64(v.unwrap_or(0.0));
    }
}

/// Reader matching [`Encoder`]; every read checks the remaining length.
#[derive(Debug)]
pub struct Decoder<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Decoder<'a> {
    /// Reads from `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, at: 0 }
    }
    /// An error at the current position.
    pub fn error(&self, what: impl Into<String>) -> DecodeError {
        DecodeError {
            at: self.at,
            what: what.into(),
        }
    }
    /// True when every byte has been read.
    pub fn is_at_end(&self) -> bool {
        self.at == self.buf.len()
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.buf.len() - self.at < n {
            return Err(self.error(format!(
                "unexpected end of data (need {n} bytes, {} left)",
                self.buf.len() - self.at
            )));
        }
        let s = &self.buf[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }
    /// A boolean (0 or 1).
    pub fn bool(&mut self) -> Result<bool, DecodeError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(self.error(format!("invalid boolean byte {b}"))),
        }
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    /// A real.
    pub fn f64(&mut self) -> Result<Real, DecodeError> {
        Ok(Real::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    /// A length prefix for elements of `elem` bytes, checked against the remaining data
    /// (so a corrupt length never triggers a huge allocation).
    pub fn len(&mut self, elem: usize) -> Result<usize, DecodeError> {
        let n = self.u64()?;
        let left = (self.buf.len() - self.at) as u64;
        match n.checked_mul(elem.max(1) as u64) {
            Some(b) if b <= left => {}
            _ => return Err(self.error(format!("length {n} exceeds the remaining {left} bytes"))),
        }
        Ok(n as usize)
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.len(1)?;
        self.take(n)
    }
    /// A length-prefixed UTF-8 string.
    pub fn str(&mut self) -> Result<String, DecodeError> {
        let b = self.bytes()?;
        String::from_utf8(b.to_vec()).map_err(|_| self.error("invalid UTF-8 string"))
    }
    /// A length-prefixed array of reals.
    pub fn f64s(&mut self) -> Result<Vec<Real>, DecodeError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// A length-prefixed array of 2-D vectors.
    pub fn vec2s(&mut self) -> Result<Vec<Vec2>, DecodeError> {
        let n = self.len(16)?;
        (0..n)
            .map(|_| Ok(Vec2::new(self.f64()?, self.f64()?)))
            .collect()
    }
    /// An optional real.
    pub fn opt_f64(&mut self) -> Result<Option<Real>, DecodeError> {
        let some = self.bool()?;
        let v = self.f64()?;
        Ok(some.then_some(v))
    }
}
