//! The RDT (Raw Data Transfer) protocol of the ATI Net F/T (its manual,
//! "UDP interface using RDT"): requests are 8 bytes, records 36 bytes, all
//! big-endian.

/// The port RDT listens on.
pub const PORT: u16 = 49152;
/// Every request starts with this header.
pub const HEADER: u16 = 0x1234;
/// Stop streaming.
pub const CMD_STOP: u16 = 0x0000;
/// Start high-speed real-time streaming.
pub const CMD_START_REALTIME: u16 = 0x0002;
/// Set the software bias (tare) to the current reading.
pub const CMD_SET_BIAS: u16 = 0x0042;
/// Bytes in a request.
pub const REQUEST_LEN: usize = 8;
/// Bytes in a record.
pub const RECORD_LEN: usize = 36;

/// A request: header, command, sample count (0: until told to stop).
pub fn request(command: u16, samples: u32) -> [u8; REQUEST_LEN] {
    let mut b = [0u8; REQUEST_LEN];
    b[0..2].copy_from_slice(&HEADER.to_be_bytes());
    b[2..4].copy_from_slice(&command.to_be_bytes());
    b[4..8].copy_from_slice(&samples.to_be_bytes());
    b
}

/// Parses a request (the loopback stand-in's side).
pub fn parse_request(b: &[u8]) -> Option<(u16, u32)> {
    if b.len() != REQUEST_LEN || u16::from_be_bytes([b[0], b[1]]) != HEADER {
        return None;
    }
    Some((
        u16::from_be_bytes([b[2], b[3]]),
        u32::from_be_bytes([b[4], b[5], b[6], b[7]]),
    ))
}

/// One record as sent: sequence numbers, status word, six counts
/// (Fx, Fy, Fz, Tx, Ty, Tz).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Record {
    /// RDT sequence number (one per record sent).
    pub rdt_sequence: u32,
    /// The sensor's internal sample number.
    pub ft_sequence: u32,
    /// Status word; 0 is healthy.
    pub status: u32,
    /// Counts, force then torque.
    pub counts: [i32; 6],
}

impl Record {
    /// Decodes 36 bytes.
    pub fn decode(b: &[u8]) -> Option<Record> {
        if b.len() != RECORD_LEN {
            return None;
        }
        let u = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        let mut counts = [0i32; 6];
        for (k, c) in counts.iter_mut().enumerate() {
            *c = u(12 + 4 * k) as i32;
        }
        Some(Record {
            rdt_sequence: u(0),
            ft_sequence: u(4),
            status: u(8),
            counts,
        })
    }

    /// Encodes 36 bytes (the loopback stand-in's side).
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut b = [0u8; RECORD_LEN];
        b[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        b[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        b[8..12].copy_from_slice(&self.status.to_be_bytes());
        for (k, c) in self.counts.iter().enumerate() {
            b[12 + 4 * k..16 + 4 * k].copy_from_slice(&c.to_be_bytes());
        }
        b
    }
}

/// The counts-per-unit of the sensor's calibration, from its
/// `netftapi2.xml` (`cfgcpf`, `cfgcpt`).
pub fn parse_calibration(xml: &str) -> Option<(f64, f64)> {
    let field = |tag: &str| -> Option<f64> {
        let open = format!("<{tag}>");
        let start = xml.find(&open)? + open.len();
        let end = start + xml[start..].find('<')?;
        xml[start..end].trim().parse().ok()
    };
    Some((field("cfgcpf")?, field("cfgcpt")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_and_requests_round_trip_big_endian() {
        let r = Record {
            rdt_sequence: 7,
            ft_sequence: 0x0102_0304,
            status: 0x8000_0000,
            counts: [1, -1, 1_000_000, -2_000_000, 0, i32::MAX],
        };
        let b = r.encode();
        assert_eq!(&b[4..8], &[1, 2, 3, 4]);
        assert_eq!(&b[16..20], &[0xff, 0xff, 0xff, 0xff]);
        assert_eq!(Record::decode(&b), Some(r));
        assert_eq!(Record::decode(&b[..35]), None);
        assert_eq!(
            request(CMD_SET_BIAS, 0),
            [0x12, 0x34, 0x00, 0x42, 0, 0, 0, 0]
        );
        assert_eq!(parse_request(&request(2, 5)), Some((2, 5)));
        assert_eq!(parse_request(&[0; 8]), None);
    }

    #[test]
    fn the_calibration_is_read_from_the_xml() {
        let xml = "<netft><cfgcpf>1000000</cfgcpf><cfgcpt> 1000 </cfgcpt></netft>";
        assert_eq!(parse_calibration(xml), Some((1e6, 1e3)));
        assert_eq!(parse_calibration("<netft></netft>"), None);
    }
}
