//! The `rustdds` adapter that passes CDR bytes through untouched: rustdds writes and strips the
//! 4-byte encapsulation header itself (a `SerializedPayload` is that header and the body), so the
//! writer hands it the body and the reader puts the header back.

use std::convert::Infallible;

use reachline_ros2::cdr::HEADER_LEN;
use rustdds::RepresentationIdentifier;
use rustdds::bytes::Bytes;
use rustdds::no_key::{Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter};

/// Writes a body as little-endian CDR, reads plain CDR of either byte order back as a whole
/// message; neither step can fail, so rustdds's own errors are the only ones left.
pub(crate) struct CdrAdapter;

/// Decodes a sample into `header ++ body`.
#[derive(Clone, Copy)]
pub(crate) struct CdrDecoder;

impl SerializerAdapter<Bytes> for CdrAdapter {
    type Error = Infallible;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(body: &Bytes) -> Result<Bytes, Infallible> {
        Ok(body.clone()) // a reference count, not a copy
    }
}

impl DeserializerAdapter<Vec<u8>> for CdrAdapter {
    type Error = Infallible;
    type Decoded = Vec<u8>;

    // XCDR2 and parameter lists are other layouts: rustdds refuses those samples itself.
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE]
    }

    fn transform_decoded(message: Vec<u8>) -> Vec<u8> {
        message
    }
}

impl DefaultDecoder<Vec<u8>> for CdrAdapter {
    type Decoder = CdrDecoder;
    const DECODER: CdrDecoder = CdrDecoder;
}

impl Decode<'_, Vec<u8>> for CdrDecoder {
    type Error = Infallible;

    fn decode_bytes(self, body: &[u8], encoding: RepresentationIdentifier) -> Result<Vec<u8>, Infallible> {
        // The options bytes are not passed on; reachline_ros2 ignores them too (end padding at most).
        let mut message = Vec::with_capacity(HEADER_LEN + body.len());
        message.extend_from_slice(&encoding.to_bytes());
        message.extend_from_slice(&[0, 0]);
        message.extend_from_slice(body);
        Ok(message)
    }
}
