//! CDR, the serialisation ROS 2 messages travel and are stored in (OMG
//! XCDR1, little endian, as rosbag2 writes it): a 4-byte encapsulation
//! header, then each primitive aligned to its own size counted from the end
//! of the header; a string is its length with the terminating NUL, its
//! bytes and the NUL; a sequence is its length, then its elements.

/// A message being encoded.
pub struct Cdr {
    bytes: Vec<u8>,
}

/// The encapsulation header of little-endian plain CDR.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl Cdr {
    /// An empty message.
    pub fn new() -> Self {
        Cdr {
            bytes: CDR_LE.to_vec(),
        }
    }

    fn align(&mut self, n: usize) {
        let offset = self.bytes.len() - CDR_LE.len();
        let pad = (n - offset % n) % n;
        self.bytes.extend(std::iter::repeat_n(0, pad));
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.bytes.extend(v.to_le_bytes());
        self
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.bytes.extend(v.to_le_bytes());
        self
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.bytes.extend(v.to_le_bytes());
        self
    }

    /// A `string`.
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.bytes.extend(s.as_bytes());
        self.bytes.push(0);
        self
    }

    /// The encoded message.
    pub fn finish(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_align_to_their_size_after_the_header() {
        // A Time (int32, uint32), a string "w" and a float64: the string
        // ends at offset 14 from the header, the float is aligned to 16.
        let bytes = Cdr::new().i32(1).u32(2).string("w").f64(1.5).finish();
        let mut want = vec![0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, b'w', 0];
        want.extend([0; 2]);
        want.extend(1.5f64.to_le_bytes());
        assert_eq!(bytes, want);
    }
}
