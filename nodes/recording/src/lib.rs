//! The recording wire format read back, in one place for every reader (plot, replay, tests):
//! the CDR framing of each payload ([`cdr`]) and a streaming MCAP reader ([`stream`]) that holds
//! one record or chunk at a time, never the whole file, and ends at the first damaged record
//! with the reason instead of panicking.

#![forbid(unsafe_code)]

pub mod cdr;
pub mod stream;

pub use cdr::{decode_cdr, encode_cdr_into, CDR_BE_KIND, CDR_HEADER_BYTES, CDR_LE_HEADER, CDR_LE_KIND};
pub use stream::{ChannelInfo, McapItem, McapMessage, McapStream, StreamEnd, StreamError};
