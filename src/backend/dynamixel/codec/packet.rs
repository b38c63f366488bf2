//! Packet framing of Protocol 2.0: header, LENGTH, byte stuffing, CRC, and a stream parser that
//! finds packets in a byte stream (e-Manual Protocol 2.0, "Instruction Packet", "Status Packet",
//! "Packet Process").
//!
//! A packet on the wire is `FF FF FD 00 | ID | LEN_L LEN_H | INST | BODY… | CRC_L CRC_H`, where
//! BODY is the parameters of an instruction packet or `ERR` plus parameters of a status packet.
//! LENGTH counts INST, BODY and CRC *after* stuffing; the CRC covers everything before it, again
//! after stuffing. Stuffing inserts `FD` after every `FF FF FD` inside INST..BODY so that a header
//! never appears inside a packet.

use super::crc::crc16;
use crate::backend::dynamixel::error::CodecError;

/// The four header bytes (three header bytes and the reserved 0x00).
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Broadcast id: every servo executes the instruction (e-Manual "Packet ID").
pub const BROADCAST_ID: u8 = 0xFE;
/// Largest unicast id.
pub const MAX_ID: u8 = 252;
/// Smallest LENGTH of any packet: instruction + CRC.
pub const MIN_LENGTH: usize = 3;
/// Largest LENGTH this codec accepts. Not a protocol limit (LENGTH is 16 bits) but far above any
/// packet a chain of 253 servos produces with the registers we use; a larger value is taken as a
/// corrupted LENGTH so that the parser resynchronises instead of waiting for 64 KiB.
pub const MAX_LENGTH: usize = 4096;
/// Bytes before the body: header (4), id (1), LENGTH (2), instruction (1).
pub const PREFIX_LEN: usize = 8;
/// Bytes of framing around the body: prefix and CRC.
pub const OVERHEAD: usize = PREFIX_LEN + 2;

/// One packet as found on the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub id: u8,
    /// The instruction byte (0x55 for a status packet).
    pub instruction: u8,
    /// The bytes between instruction and CRC exactly as received (still stuffed).
    pub body: Vec<u8>,
}

impl Frame {
    /// The body with byte stuffing removed.
    pub fn unstuffed_body(&self) -> Vec<u8> {
        unstuff(&self.body)
    }
}

/// Does `data` contain the pattern `FF FF FD` that stuffing would escape?
pub fn needs_stuffing(data: &[u8]) -> bool {
    data.windows(3).any(|w| w == [0xFF, 0xFF, 0xFD])
}

/// Appends `data` to `out` with `FD` inserted after every `FF FF FD`.
pub fn stuff_into(data: &[u8], out: &mut Vec<u8>) {
    let mut ff_run = 0usize;
    for &b in data {
        out.push(b);
        if b == 0xFD && ff_run >= 2 {
            out.push(0xFD);
            ff_run = 0;
        } else if b == 0xFF {
            ff_run += 1;
        } else {
            ff_run = 0;
        }
    }
}

/// Removes the `FD` that follows every `FF FF FD` (the inverse of [`stuff_into`]). A pattern not
/// followed by `FD` (as an unstuffed sender produces) is kept as it is.
pub fn unstuff(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len());
    let mut ff_run = 0usize;
    let mut i = 0;
    while i < data.len() {
        let b = data[i];
        out.push(b);
        if b == 0xFD && ff_run >= 2 {
            if data.get(i + 1) == Some(&0xFD) {
                i += 1;
            }
            ff_run = 0;
        } else if b == 0xFF {
            ff_run += 1;
        } else {
            ff_run = 0;
        }
        i += 1;
    }
    out
}

/// Appends one packet to `out`: header, id, LENGTH, instruction, stuffed `body`, CRC.
pub fn encode_frame(
    id: u8,
    instruction: u8,
    body: &[u8],
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    encode_frame_with(id, instruction, body, true, out)
}

/// Like [`encode_frame`] but without stuffing: the Fast Sync Read status packet is sent this way
/// (e-Manual "Fast Sync Read": "does not perform Byte Stuffing").
pub fn encode_frame_unstuffed(
    id: u8,
    instruction: u8,
    body: &[u8],
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    encode_frame_with(id, instruction, body, false, out)
}

fn encode_frame_with(
    id: u8,
    instruction: u8,
    body: &[u8],
    stuffed: bool,
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    let start = out.len();
    out.extend_from_slice(&HEADER);
    out.push(id);
    out.extend_from_slice(&[0, 0]);
    out.push(instruction);
    if stuffed {
        stuff_into(body, out);
    } else {
        out.extend_from_slice(body);
    }
    let length = out.len() - start - 7 + 2;
    if length > MAX_LENGTH {
        out.truncate(start);
        return Err(CodecError::TooLong { length });
    }
    let [lo, hi] = (length as u16).to_le_bytes();
    out[start + 5] = lo;
    out[start + 6] = hi;
    let crc = crc16(&out[start..]);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(())
}

/// The outcome of looking for one packet at the front of a buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Decoded {
    /// A packet with a valid CRC; `consumed` bytes (garbage before it included) are used up.
    Frame { frame: Frame, consumed: usize },
    /// No complete packet yet. The first `discard` bytes cannot start a packet and may be dropped.
    NeedMore { discard: usize },
    /// A header was found but what follows is not a valid packet; drop `skip` bytes and look again.
    Invalid { error: CodecError, skip: usize },
}

/// Finds the first header `FF FF FD` (not followed by the stuffing byte `FD`) in `buf`.
fn find_header(buf: &[u8]) -> Option<usize> {
    let mut i = 0;
    while i + 3 <= buf.len() {
        if buf[i] == 0xFF && buf[i + 1] == 0xFF && buf[i + 2] == 0xFD {
            if buf.get(i + 3) != Some(&0xFD) {
                return Some(i);
            }
            i += 4;
            continue;
        }
        i += 1;
    }
    None
}

/// Looks for one packet in `buf` (e-Manual "Processing Order of Reception": search the header,
/// ignoring `FF FF FD FD`; read LENGTH bytes; check the CRC over the stuffed bytes). Never panics.
pub fn decode(buf: &[u8]) -> Decoded {
    let Some(i) = find_header(buf) else {
        // Keep a trailing `FF` or `FF FF`: it may be the start of a header.
        let keep = buf.iter().rev().take(2).take_while(|&&b| b == 0xFF).count();
        return Decoded::NeedMore {
            discard: buf.len() - keep,
        };
    };
    let rest = &buf[i..];
    if rest.len() < 7 {
        return Decoded::NeedMore { discard: i };
    }
    // The header cannot overlap itself, so skipping its three bytes never skips a real header.
    let skip = i + 3;
    if rest[3] != 0x00 {
        return Decoded::Invalid {
            error: CodecError::BadReserved { found: rest[3] },
            skip,
        };
    }
    let id = rest[4];
    if id == 0xFD || id == 0xFF {
        return Decoded::Invalid {
            error: CodecError::BadId { id },
            skip,
        };
    }
    let length = usize::from(u16::from_le_bytes([rest[5], rest[6]]));
    if !(MIN_LENGTH..=MAX_LENGTH).contains(&length) {
        return Decoded::Invalid {
            error: CodecError::BadLength { length },
            skip,
        };
    }
    let total = 7 + length;
    if rest.len() < total {
        return Decoded::NeedMore { discard: i };
    }
    let received = u16::from_le_bytes([rest[total - 2], rest[total - 1]]);
    let computed = crc16(&rest[..total - 2]);
    if received != computed {
        return Decoded::Invalid {
            error: CodecError::BadCrc {
                id,
                computed,
                received,
            },
            skip,
        };
    }
    Decoded::Frame {
        frame: Frame {
            id,
            instruction: rest[7],
            body: rest[8..total - 2].to_vec(),
        },
        consumed: i + total,
    }
}

/// Assembles packets from partial reads: push bytes as they arrive, take packets as they complete.
#[derive(Debug, Default, Clone)]
pub struct FrameReader {
    buf: Vec<u8>,
    /// Bytes dropped as garbage or as parts of invalid packets, since creation.
    pub discarded_bytes: usize,
}

impl FrameReader {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Drops everything buffered (before a new transaction).
    pub fn clear(&mut self) {
        self.discarded_bytes += self.buf.len();
        self.buf.clear();
    }

    /// Bytes buffered but not yet part of a packet.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// The next complete packet, an error for an invalid one (already skipped), or `None` when
    /// more bytes are needed.
    pub fn next_frame(&mut self) -> Option<Result<Frame, CodecError>> {
        match decode(&self.buf) {
            Decoded::Frame { frame, consumed } => {
                self.discarded_bytes += consumed - (OVERHEAD + frame.body.len());
                self.buf.drain(..consumed);
                Some(Ok(frame))
            }
            Decoded::NeedMore { discard } => {
                self.discarded_bytes += discard;
                self.buf.drain(..discard);
                None
            }
            Decoded::Invalid { error, skip } => {
                self.discarded_bytes += skip;
                self.buf.drain(..skip);
                Some(Err(error))
            }
        }
    }

    /// Gives up on a partial packet at the front (its LENGTH may be corrupted): skips its header
    /// so that a later header in the buffered bytes can be found. Returns whether it skipped.
    pub fn abandon_partial(&mut self) -> bool {
        match find_header(&self.buf) {
            Some(i) => {
                self.discarded_bytes += i + 3;
                self.buf.drain(..i + 3);
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stuffing_escapes_every_pattern() {
        let mut out = Vec::new();
        stuff_into(&[0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFF, 0xFD], &mut out);
        assert_eq!(
            out,
            [0xFF, 0xFF, 0xFD, 0xFD, 0x01, 0xFF, 0xFF, 0xFF, 0xFD, 0xFD]
        );
        assert_eq!(
            unstuff(&out),
            [0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFF, 0xFD]
        );
    }

    #[test]
    fn header_right_after_another_ff_is_found() {
        let mut bytes = vec![0xFF];
        encode_frame(1, 0x01, &[], &mut bytes).unwrap();
        match decode(&bytes) {
            Decoded::Frame { frame, consumed } => {
                assert_eq!(frame.id, 1);
                assert_eq!(consumed, bytes.len());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn resynchronises_after_garbage_and_bad_crc() {
        let mut good = Vec::new();
        encode_frame(3, 0x55, &[0x00, 0x10], &mut good).unwrap();
        let mut bad = good.clone();
        let n = bad.len();
        bad[n - 3] ^= 0x40;
        let mut reader = FrameReader::new();
        reader.push(&[0x12, 0xFF, 0xFD, 0xFF]);
        reader.push(&bad);
        reader.push(&[0xFF, 0xFF, 0x00]);
        reader.push(&good);
        assert!(matches!(
            reader.next_frame(),
            Some(Err(CodecError::BadCrc { id: 3, .. }))
        ));
        let frame = reader.next_frame().unwrap().unwrap();
        assert_eq!((frame.id, frame.body.as_slice()), (3, &[0x00, 0x10][..]));
        assert!(reader.next_frame().is_none());
        assert_eq!(reader.pending(), 0);
    }

    #[test]
    fn partial_reads_assemble() {
        let mut bytes = Vec::new();
        encode_frame(7, 0x55, &[0, 1, 2, 3], &mut bytes).unwrap();
        let mut reader = FrameReader::new();
        for chunk in bytes.chunks(3) {
            assert!(reader.next_frame().is_none());
            reader.push(chunk);
        }
        assert_eq!(reader.next_frame().unwrap().unwrap().id, 7);
    }

    #[test]
    fn corrupted_length_can_be_abandoned() {
        let mut good = Vec::new();
        encode_frame(2, 0x55, &[0x00], &mut good).unwrap();
        let mut reader = FrameReader::new();
        reader.push(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x00, 0x02]); // LENGTH 512, never completes
        reader.push(&good);
        assert!(reader.next_frame().is_none());
        assert!(reader.abandon_partial());
        assert_eq!(reader.next_frame().unwrap().unwrap().id, 2);
    }
}
