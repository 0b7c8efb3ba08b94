//! LZF compression and decompression (the codec of PCD's `binary_compressed` data).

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

/// Compresses `input` as LZF (liblzf's format: literal runs of up to 32 bytes and back
/// references of 3 to 264 bytes up to 8 KiB back), found with a hash of the next three bytes.
/// Deterministic: the same input gives the same bytes.
pub fn compress(input: &[u8]) -> Vec<u8> {
    const HASH_BITS: u32 = 14;
    const MAX_OFFSET: usize = 1 << 13;
    const MAX_MATCH: usize = 264;
    let n = input.len();
    let hash = |i: usize| {
        let v = u32::from_le_bytes([input[i], input[i + 1], input[i + 2], 0]);
        (v.wrapping_mul(2_654_435_761) >> (32 - HASH_BITS)) as usize
    };
    let mut table = vec![usize::MAX; 1 << HASH_BITS];
    let mut out = Vec::with_capacity(n / 2 + 16);
    let (mut lit, mut i) = (0usize, 0usize);
    while i + 2 < n {
        let h = hash(i);
        let cand = table[h];
        table[h] = i;
        if cand == usize::MAX || i - cand > MAX_OFFSET || input[cand..cand + 3] != input[i..i + 3] {
            i += 1;
            continue;
        }
        let max = (n - i).min(MAX_MATCH);
        let mut len = 3;
        while len < max && input[cand + len] == input[i + len] {
            len += 1;
        }
        push_literals(&mut out, &input[lit..i]);
        let (code, off) = (len - 2, i - cand - 1);
        if code < 7 {
            out.push((code << 5 | off >> 8) as u8);
        } else {
            out.push((7 << 5 | off >> 8) as u8);
            out.push((code - 7) as u8);
        }
        out.push(off as u8);
        // Positions inside the match become candidates too (better ratios on repeated runs).
        for j in i + 1..(i + len).min(n.saturating_sub(2)) {
            table[hash(j)] = j;
        }
        i += len;
        lit = i;
    }
    push_literals(&mut out, &input[lit..]);
    out
}

fn push_literals(out: &mut Vec<u8>, bytes: &[u8]) {
    for chunk in bytes.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
}

/// Compresses with literal runs only: valid LZF that any decoder reads, used by tests to make
/// `binary_compressed` files without back references.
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
    fn compress_round_trips_and_shrinks_repeats() {
        let mut data: Vec<u8> = (0..5000u32).map(|i| (i * 7 % 251) as u8).collect();
        data.extend(std::iter::repeat_n(0x7f, 3000));
        data.extend((0..2000u32).map(|i| (i % 3) as u8));
        for len in [0, 1, 2, 3, 4, 40, data.len()] {
            let c = compress(&data[..len]);
            assert_eq!(decompress(&c, len).unwrap(), &data[..len], "length {len}");
        }
        assert!(compress(&data).len() < data.len() / 2);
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
