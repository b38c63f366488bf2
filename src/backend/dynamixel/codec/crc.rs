//! CRC-16 of Protocol 2.0 (e-Manual, "CRC Calculation", `/docs/en/dxl/crc/`).
//!
//! CRC-16/IBM without reflection: polynomial `0x8005` (x¹⁶ + x¹⁵ + x² + 1), initial value 0,
//! most significant bit first, no final XOR. It covers every byte of a packet from the header
//! `FF FF FD 00` to the last parameter, after byte stuffing. The lookup table is derived from the
//! polynomial at compile time; its first entries (`0x0000, 0x8005, 0x800F, 0x000A`) match the
//! table printed in the e-Manual (checked by a test).

/// The 256-entry lookup table of the polynomial `0x8005`.
pub const TABLE: [u16; 256] = build_table();

const POLYNOMIAL: u16 = 0x8005;

const fn build_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ POLYNOMIAL
            } else {
                c << 1
            };
            bit += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// CRC of `data`, starting from 0.
pub fn crc16(data: &[u8]) -> u16 {
    update(0, data)
}

/// Continues a CRC over more bytes (a running CRC, as the servos of a Fast Sync Read use).
pub fn update(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        let index = usize::from(((crc >> 8) as u8) ^ b);
        crc = (crc << 8) ^ TABLE[index];
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_starts_like_the_e_manual() {
        assert_eq!(
            &TABLE[..8],
            &[0x0000, 0x8005, 0x800F, 0x000A, 0x801B, 0x001E, 0x0014, 0x8011]
        );
        assert_eq!(TABLE[255], 0x0202);
    }

    #[test]
    fn ping_example_crc() {
        // e-Manual Protocol 2.0, Ping example 1: CRC 0x4E19 sent as 19 4E.
        assert_eq!(
            crc16(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01]),
            0x4E19
        );
    }

    #[test]
    fn running_crc_equals_whole_crc() {
        let data = [1u8, 2, 3, 0xFF, 0xFD, 9];
        assert_eq!(update(update(0, &data[..2]), &data[2..]), crc16(&data));
    }
}
