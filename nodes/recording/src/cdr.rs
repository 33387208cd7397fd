//! CDR framing of a recorded payload: a 4-byte encapsulation header, then the message.

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;

/// The encapsulation header the recorder writes before every payload: plain CDR, little-endian.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// The encapsulation header's first two bytes for little-endian plain CDR.
pub const CDR_LE_KIND: [u8; 2] = [0x00, 0x01];
/// The encapsulation header's first two bytes for big-endian plain CDR.
pub const CDR_BE_KIND: [u8; 2] = [0x00, 0x00];
/// Length of the encapsulation header before every payload (bytes).
pub const CDR_HEADER_BYTES: usize = 4;

/// Encodes one payload into `buf` (cleared first): [`CDR_LE_HEADER`], then `msg` as
/// little-endian CDR — what the recorder writes and the live view sends.
pub fn encode_cdr_into<M: serde::Serialize>(buf: &mut Vec<u8>, msg: &M) -> Result<(), String> {
    buf.clear();
    buf.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<M, LittleEndian, _>(buf, msg).map_err(|e| e.to_string())
}

/// Decodes one payload: the encapsulation header (little- or big-endian plain CDR), then the
/// message. Never panics: a short, foreign or malformed payload is an error saying what is wrong.
pub fn decode_cdr<M: DeserializeOwned>(data: &[u8]) -> Result<M, String> {
    let (header, body) =
        data.split_at_checked(CDR_HEADER_BYTES).ok_or("shorter than the 4-byte CDR encapsulation header")?;
    let decoded = if header[..2] == CDR_LE_KIND {
        cdr_encoding::from_bytes::<M, LittleEndian>(body)
    } else if header[..2] == CDR_BE_KIND {
        cdr_encoding::from_bytes::<M, BigEndian>(body)
    } else {
        return Err(format!("encapsulation {header:02x?} is not plain CDR"));
    };
    decoded.map(|(m, _)| m).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::{decode_cdr, CDR_LE_HEADER};
    use byteorder::{BigEndian, LittleEndian};

    #[test]
    fn both_byte_orders_decode_and_foreign_headers_are_named() {
        let mut le = CDR_LE_HEADER.to_vec();
        cdr_encoding::to_writer::<_, LittleEndian, _>(&mut le, &(7u32, 2.5f64)).unwrap();
        assert_eq!(decode_cdr::<(u32, f64)>(&le), Ok((7, 2.5)));
        let mut be = vec![0, 0, 0, 0];
        cdr_encoding::to_writer::<_, BigEndian, _>(&mut be, &(7u32, 2.5f64)).unwrap();
        assert_eq!(decode_cdr::<(u32, f64)>(&be), Ok((7, 2.5)));
        assert!(decode_cdr::<u32>(&[0, 1]).unwrap_err().contains("shorter"));
        assert!(decode_cdr::<u32>(&[0, 3, 0, 0, 1, 0, 0, 0]).unwrap_err().contains("not plain CDR"));
        assert!(decode_cdr::<(u32, f64)>(&le[..8]).is_err());
    }
}
