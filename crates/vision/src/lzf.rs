//! LZF decompression (the codec of PCD's `binary_compressed` data).

/// Why LZF data could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LzfError {
    /// A literal run or back reference reads past the compressed input.
    #[error("compressed data ends inside a block at byte {0}")]
    Truncated(usize),
    /// A back reference points before the start of the output.
    #[error("back reference before start of output at byte {0}")]
    BadReference(usize),
    /// The output would grow past the size announced in the header.
    #[error("decompressed data exceeds the announced {0} bytes")]
    Overflow(usize),
}

/// Decompresses `input` into exactly `expected` bytes (the size PCD stores beside the data).
///
/// Every index is checked, so hostile input yields an error, never a panic.
pub fn decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, LzfError> {
    let mut out = Vec::with_capacity(expected);
    let mut ip = 0usize;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            // Literal run of ctrl + 1 bytes.
            let run = ctrl + 1;
            if ip + run > input.len() {
                return Err(LzfError::Truncated(ip));
            }
            if out.len() + run > expected {
                return Err(LzfError::Overflow(expected));
            }
            out.extend_from_slice(&input[ip..ip + run]);
            ip += run;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                let Some(&extra) = input.get(ip) else {
                    return Err(LzfError::Truncated(ip));
                };
                len += extra as usize;
                ip += 1;
            }
            let Some(&low) = input.get(ip) else {
                return Err(LzfError::Truncated(ip));
            };
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + low as usize + 1;
            if back > out.len() {
                return Err(LzfError::BadReference(ip));
            }
            let len = len + 2;
            if out.len() + len > expected {
                return Err(LzfError::Overflow(expected));
            }
            let start = out.len() - back;
            if back >= len {
                out.extend_from_within(start..start + len);
            } else {
                // The source overlaps the bytes being written: copy byte by byte.
                for k in 0..len {
                    let b = out[start + k];
                    out.push(b);
                }
            }
        }
    }
    Ok(out)
}

/// Compresses with literal runs only: valid LZF that any decoder reads, used by tests to make
/// `binary_compressed` files (the writer itself emits `binary` and `ascii`).
pub fn compress_literal(input: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(input.len() + input.len() / 32 + 1);
    for chunk in input.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literal_round_trip() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let c = compress_literal(&data);
        assert_eq!(decompress(&c, data.len()).unwrap(), data);
    }

    #[test]
    fn back_reference_repeats() {
        // "ab" literal, then a reference of length 4 at distance 2: "ababab".
        let c = [1u8, b'a', b'b', (2 << 5) as u8, 1];
        assert_eq!(decompress(&c, 6).unwrap(), b"ababab");
    }

    #[test]
    fn hostile_inputs_are_errors() {
        assert!(decompress(&[5, 1, 2], 10).is_err());
        assert!(decompress(&[(1 << 5) as u8, 9], 10).is_err());
        assert!(decompress(&[0, 1, 0xe0], 10).is_err());
        assert!(decompress(&[3, 1, 2, 3, 4], 2).is_err());
    }
}
