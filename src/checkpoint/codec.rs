//! Plain little-endian encoding of a checkpoint: fixed-width integers, `f64` as its IEEE bits
//! (so every value, NaN included, comes back bit for bit), strings and arrays prefixed by
//! their length as a `u64`. No dependency and no format version drift beyond our own
//! [`super::FORMAT_VERSION`].

/// Appends values to a byte buffer.
#[derive(Default)]
pub struct Encoder {
    pub bytes: Vec<u8>,
}

impl Encoder {
    pub fn u64(&mut self, value: u64) {
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }
    pub fn usize(&mut self, value: usize) {
        self.u64(value as u64);
    }
    pub fn f64(&mut self, value: f64) {
        self.u64(value.to_bits());
    }
    pub fn i32(&mut self, value: i32) {
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }
    pub fn bool(&mut self, value: bool) {
        self.bytes.push(u8::from(value));
    }
    pub fn str(&mut self, value: &str) {
        self.usize(value.len());
        self.bytes.extend_from_slice(value.as_bytes());
    }
    pub fn f64s(&mut self, values: &[f64]) {
        self.usize(values.len());
        values.iter().for_each(|&v| self.f64(v));
    }
    pub fn u64s(&mut self, values: &[u64]) {
        self.usize(values.len());
        values.iter().for_each(|&v| self.u64(v));
    }
    pub fn i32s(&mut self, values: &[i32]) {
        self.usize(values.len());
        values.iter().for_each(|&v| self.i32(v));
    }
    pub fn bytes(&mut self, values: &[u8]) {
        self.usize(values.len());
        self.bytes.extend_from_slice(values);
    }
}

/// Reads values back in the order they were written; every read fails cleanly on a short
/// or malformed buffer.
pub struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
}

pub type DecodeResult<T> = Result<T, String>;

impl<'a> Decoder<'a> {
    pub fn new(bytes: &'a [u8]) -> Decoder<'a> {
        Decoder { bytes, at: 0 }
    }
    fn take(&mut self, n: usize) -> DecodeResult<&'a [u8]> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len())
            .ok_or_else(|| format!("truncated at byte {}", self.at))?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }
    pub fn u64(&mut self) -> DecodeResult<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn usize(&mut self) -> DecodeResult<usize> {
        usize::try_from(self.u64()?).map_err(|e| e.to_string())
    }
    pub fn f64(&mut self) -> DecodeResult<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn i32(&mut self) -> DecodeResult<i32> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn bool(&mut self) -> DecodeResult<bool> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("bad boolean {other} at byte {}", self.at - 1)),
        }
    }
    /// A length, checked against the bytes left (`width` bytes per element at least).
    fn len(&mut self, width: usize) -> DecodeResult<usize> {
        let n = self.usize()?;
        if n.saturating_mul(width) > self.bytes.len() - self.at {
            return Err(format!(
                "length {n} at byte {} runs past the end",
                self.at - 8
            ));
        }
        Ok(n)
    }
    pub fn str(&mut self) -> DecodeResult<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|e| e.to_string())
    }
    pub fn f64s(&mut self) -> DecodeResult<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn u64s(&mut self) -> DecodeResult<Vec<u64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
    pub fn i32s(&mut self) -> DecodeResult<Vec<i32>> {
        let n = self.len(4)?;
        (0..n).map(|_| self.i32()).collect()
    }
    pub fn bytes(&mut self) -> DecodeResult<Vec<u8>> {
        let n = self.len(1)?;
        Ok(self.take(n)?.to_vec())
    }
    /// Fails unless every byte was read.
    pub fn finish(&self) -> DecodeResult<()> {
        if self.at == self.bytes.len() {
            Ok(())
        } else {
            Err(format!(
                "{} unread bytes at the end",
                self.bytes.len() - self.at
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_bit_for_bit() {
        let mut e = Encoder::default();
        e.f64(f64::NAN);
        e.f64(-0.0);
        e.f64s(&[1.0 / 3.0, f64::INFINITY]);
        e.str("tank");
        e.i32s(&[-7, 9]);
        e.bool(true);
        let mut d = Decoder::new(&e.bytes);
        assert_eq!(d.f64().unwrap().to_bits(), f64::NAN.to_bits());
        assert_eq!(d.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert_eq!(d.f64s().unwrap(), vec![1.0 / 3.0, f64::INFINITY]);
        assert_eq!(d.str().unwrap(), "tank");
        assert_eq!(d.i32s().unwrap(), vec![-7, 9]);
        assert!(d.bool().unwrap());
        d.finish().unwrap();
        assert!(Decoder::new(&e.bytes[..5]).f64().is_err());
    }
}
