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
    // The output is written in place (`op` bytes so far) with `SLACK` spare bytes at the end,
    // so that short copies can move a fixed 32 or 16 bytes (a few vector moves, no call):
    // what they write past the copy's end is overwritten by the next ones, or cut off.
    const SLACK: usize = 32;
    let mut out = vec![0u8; expected + SLACK];
    let mut op = 0usize;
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
            if op + run > expected {
                return Err(LzfError::Overflow(expected));
            }
            if ip + 32 <= input.len() {
                out[op..op + 32].copy_from_slice(&input[ip..ip + 32]);
            } else {
                out[op..op + run].copy_from_slice(&input[ip..ip + run]);
            }
            op += run;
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
            if back > op {
                return Err(LzfError::BadReference(ip));
            }
            let len = len + 2;
            if op + len > expected {
                return Err(LzfError::Overflow(expected));
            }
            let start = op - back;
            if back >= 16 && len <= 16 {
                // The 16 bytes read all precede `op`: no overlap.
                out.copy_within(start..start + 16, op);
            } else if back >= len {
                out.copy_within(start..start + len, op);
            } else {
                // The source overlaps the bytes being written (a repeated pattern of period
                // `back`): copy what is already written, which doubles each round.
                let end = op + len;
                while op < end {
                    let avail = (op - start).min(end - op);
                    out.copy_within(start..start + avail, op);
                    op += avail;
                }
                continue;
            }
            op += len;
        }
    }
    out.truncate(op);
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
    fn long_and_overlapping_references() {
        // Byte-at-a-time reference decoder of the same format.
        fn naive(input: &[u8]) -> Vec<u8> {
            let (mut out, mut ip) = (Vec::new(), 0);
            while ip < input.len() {
                let ctrl = input[ip] as usize;
                ip += 1;
                if ctrl < 32 {
                    out.extend_from_slice(&input[ip..ip + ctrl + 1]);
                    ip += ctrl + 1;
                } else {
                    let mut len = ctrl >> 5;
                    if len == 7 {
                        len += input[ip] as usize;
                        ip += 1;
                    }
                    let back = ((ctrl & 0x1f) << 8) + input[ip] as usize + 1;
                    ip += 1;
                    for _ in 0..len + 2 {
                        out.push(out[out.len() - back]);
                    }
                }
            }
            out
        }
        let lit: Vec<u8> = (0..32u8).map(|k| k * 3 + 1).collect();
        let mut c = vec![31u8];
        c.extend_from_slice(&lit);
        // (length code, distance - 1): short and long, overlapping and not, near and far.
        for (len, back) in [
            (0usize, 3usize),
            (5, 0),
            (7 + 200, 2),
            (3, 20),
            (7 + 9, 31),
            (1, 15),
        ] {
            let code = len.min(7);
            c.push((code << 5 | back >> 8) as u8);
            if code == 7 {
                c.push((len - 7) as u8);
            }
            c.push(back as u8);
        }
        c.extend_from_slice(&[2, 9, 8, 7]);
        let want = naive(&c);
        assert_eq!(decompress(&c, want.len()).unwrap(), want);
        assert!(decompress(&c, want.len() - 1).is_err());
    }

    #[test]
    fn hostile_inputs_are_errors() {
        assert!(decompress(&[5, 1, 2], 10).is_err());
        assert!(decompress(&[(1 << 5) as u8, 9], 10).is_err());
        assert!(decompress(&[0, 1, 0xe0], 10).is_err());
        assert!(decompress(&[3, 1, 2, 3, 4], 2).is_err());
    }
}
