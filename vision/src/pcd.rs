//! Reading and writing PCD files (PCL's point cloud format, version 0.7).
//!
//! Reads `ascii`, `binary` and `binary_compressed` (LZF) data; fields `x y z`, `rgb`/`rgba`
//! (packed in a float or a u32, low 24 bits), `normal_x normal_y normal_z` and `label`; every other
//! field is skipped. Writes all three. Every malformed input is an error naming the
//! file and the header line or point index: the reader never panics (see the proptest fuzzing in
//! `tests/vision/pcd_fuzz.rs`).

use crate::cloud::{IDENTITY_VIEWPOINT, PointCloud};
use crate::lzf;
use std::fmt;
use std::io::Write;
use std::path::Path;

/// What went wrong reading or writing a PCD file, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct PcdError {
    /// The file (or the name given to an in-memory buffer).
    pub path: String,
    /// The problem.
    pub kind: PcdErrorKind,
}

/// The kinds of PCD errors.
#[derive(Debug, Clone, PartialEq)]
pub enum PcdErrorKind {
    /// The file could not be read or written.
    Io(String),
    /// A header line is missing, malformed or contradicts another (1-based line number).
    Header {
        /// 1-based line number (0 when the header ended early).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The data section is inconsistent at a given point.
    Point {
        /// 0-based point index.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The data section as a whole is inconsistent (compressed block sizes and the like).
    Data(String),
}

impl fmt::Display for PcdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            PcdErrorKind::Io(m) => write!(f, "{}: {m}", self.path),
            PcdErrorKind::Header { line, message } => {
                write!(f, "{}:{line}: bad PCD header: {message}", self.path)
            }
            PcdErrorKind::Point { index, message } => {
                write!(f, "{}: point {index}: {message}", self.path)
            }
            PcdErrorKind::Data(m) => write!(f, "{}: bad PCD data: {m}", self.path),
        }
    }
}

impl std::error::Error for PcdError {}

/// The encoding of a PCD data section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdFormat {
    /// One text line per point.
    Ascii,
    /// Packed little-endian records, point after point.
    Binary,
    /// LZF-compressed, field after field.
    BinaryCompressed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    F,
    U,
    I,
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    size: usize,
    kind: Kind,
    count: usize,
}

/// A parsed PCD header.
#[derive(Debug, Clone)]
struct Header {
    fields: Vec<Field>,
    width: usize,
    height: usize,
    points: usize,
    viewpoint: [f64; 7],
    format: PcdFormat,
    /// Header lines of FIELDS and TYPE, for the layout's errors.
    fields_line: usize,
    type_line: usize,
}

/// The most bytes [`read_pcd`] reads unless `MLNC_MAX_INPUT_BYTES` says otherwise: four times
/// a 4096x3072 capture with colour, normals and labels.
pub const DEFAULT_MAX_CAPTURE_BYTES: u64 = 1 << 30;

/// The capture limit in force: `MLNC_MAX_INPUT_BYTES` if it holds a number, else
/// [`DEFAULT_MAX_CAPTURE_BYTES`].
pub fn max_capture_bytes() -> u64 {
    std::env::var("MLNC_MAX_INPUT_BYTES")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(DEFAULT_MAX_CAPTURE_BYTES)
}

/// Reads a PCD file of at most [`max_capture_bytes`] (a regular file is measured first; a
/// pipe or `/dev/zero` is read no further than the limit).
pub fn read_pcd(path: impl AsRef<Path>) -> Result<PointCloud, PcdError> {
    use std::io::Read;
    let path = path.as_ref();
    let name = path.display().to_string();
    let io = |m: String| PcdError {
        path: name.clone(),
        kind: PcdErrorKind::Io(m),
    };
    let limit = max_capture_bytes();
    let too_big = || {
        io(format!(
            "larger than the capture limit of {limit} bytes ({:.1} MiB); raise it with \
             MLNC_MAX_INPUT_BYTES=<bytes>",
            limit as f64 / 1048576.0
        ))
    };
    let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    if file
        .metadata()
        .is_ok_and(|m| m.is_file() && m.len() > limit)
    {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(too_big());
    }
    parse_pcd(&bytes, &name)
}

/// Parses PCD bytes; `name` is used in error messages.
pub fn parse_pcd(bytes: &[u8], name: &str) -> Result<PointCloud, PcdError> {
    let err = |kind| PcdError {
        path: name.to_string(),
        kind,
    };
    let (header, data_start) = parse_header(bytes).map_err(err)?;
    let data = &bytes[data_start..];
    decode(&header, data).map_err(err)
}

fn header_err(line: usize, message: impl Into<String>) -> PcdErrorKind {
    PcdErrorKind::Header {
        line,
        message: message.into(),
    }
}

fn parse_usize(tok: &str, line: usize, what: &str) -> Result<usize, PcdErrorKind> {
    tok.parse::<usize>().map_err(|_| {
        header_err(
            line,
            format!("{what} `{tok}` is not a non-negative integer"),
        )
    })
}

fn parse_header(bytes: &[u8]) -> Result<(Header, usize), PcdErrorKind> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<(usize, Vec<usize>)> = None;
    let mut kinds: Option<(usize, Vec<Kind>)> = None;
    let mut counts: Option<(usize, Vec<usize>)> = None;
    let mut width = None;
    let mut height = None;
    let mut points = None;
    let mut viewpoint = IDENTITY_VIEWPOINT;
    let mut fields_line = 0;
    // Classic Mac files end their lines with a lone `\r`: then every `\r` ends a line (and the
    // DATA line's ends where binary data starts, even if its first byte is `\n`); otherwise a
    // line ends at `\n` (a `\r` before it is trimmed with the other white space).
    let cr_only = bytes
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .is_some_and(|k| bytes[k] == b'\r' && bytes.get(k + 1) != Some(&b'\n'));
    let eol = if cr_only { b'\r' } else { b'\n' };
    loop {
        if pos >= bytes.len() {
            return Err(header_err(
                line_no,
                "file ends before the DATA line (empty or truncated header)",
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == eol)
            .map_or(bytes.len(), |k| pos + k);
        line_no += 1;
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let text = std::str::from_utf8(raw)
            .map_err(|_| header_err(line_no, "header line is not UTF-8 text"))?
            .trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let mut toks = text.split_whitespace();
        let key = toks.next().unwrap_or_default().to_ascii_uppercase();
        let rest: Vec<&str> = toks.collect();
        match key.as_str() {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => {
                if rest.is_empty() {
                    return Err(header_err(line_no, "FIELDS lists no field"));
                }
                fields_line = line_no;
                // A field the reader uses must be unambiguous (padding `_` may repeat).
                if let Some((k, t)) = rest
                    .iter()
                    .enumerate()
                    .find(|(k, t)| READ_FIELDS.contains(*t) && rest[..*k].contains(t))
                {
                    return Err(header_err(
                        line_no,
                        format!(
                            "field `{t}` is listed twice (the second is field {})",
                            k + 1
                        ),
                    ));
                }
                names = Some(rest.iter().map(|s| s.to_string()).collect());
            }
            "SIZE" => {
                let v = rest
                    .iter()
                    .map(|t| parse_usize(t, line_no, "SIZE"))
                    .collect::<Result<Vec<_>, _>>()?;
                for &s in &v {
                    if ![1, 2, 4, 8].contains(&s) {
                        return Err(header_err(line_no, format!("SIZE {s} is not 1, 2, 4 or 8")));
                    }
                }
                sizes = Some((line_no, v));
            }
            "TYPE" => {
                let v = rest
                    .iter()
                    .map(|t| match *t {
                        "F" | "f" => Ok(Kind::F),
                        "U" | "u" => Ok(Kind::U),
                        "I" | "i" => Ok(Kind::I),
                        other => Err(header_err(
                            line_no,
                            format!("unknown TYPE `{other}` (expected F, U or I)"),
                        )),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                kinds = Some((line_no, v));
            }
            "COUNT" => {
                let v = rest
                    .iter()
                    .map(|t| parse_usize(t, line_no, "COUNT"))
                    .collect::<Result<Vec<_>, _>>()?;
                if v.iter().any(|&c| c == 0 || c > 1 << 16) {
                    return Err(header_err(line_no, "COUNT must be between 1 and 65536"));
                }
                counts = Some((line_no, v));
            }
            "WIDTH" => width = Some((line_no, one_usize(&rest, line_no, "WIDTH")?)),
            "HEIGHT" => height = Some((line_no, one_usize(&rest, line_no, "HEIGHT")?)),
            "POINTS" => points = Some((line_no, one_usize(&rest, line_no, "POINTS")?)),
            "VIEWPOINT" => {
                if rest.len() != 7 {
                    return Err(header_err(line_no, "VIEWPOINT needs 7 numbers"));
                }
                for (k, t) in rest.iter().enumerate() {
                    viewpoint[k] = t.parse::<f64>().map_err(|_| {
                        header_err(line_no, format!("VIEWPOINT value `{t}` is not a number"))
                    })?;
                }
            }
            "DATA" => {
                let format = match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => PcdFormat::Ascii,
                    Some("binary") => PcdFormat::Binary,
                    Some("binary_compressed") => PcdFormat::BinaryCompressed,
                    Some(other) => {
                        return Err(header_err(
                            line_no,
                            format!("unknown DATA format `{other}`"),
                        ));
                    }
                    None => return Err(header_err(line_no, "DATA names no format")),
                };
                let names = names.ok_or_else(|| header_err(line_no, "no FIELDS line"))?;
                let n = names.len();
                let check_len = |what: &str, line: usize, len: usize| {
                    if len != n {
                        Err(header_err(
                            line,
                            format!(
                                "{what} has {len} entries but FIELDS (line {fields_line}) has {n}"
                            ),
                        ))
                    } else {
                        Ok(())
                    }
                };
                let (sl, sizes) = sizes.ok_or_else(|| header_err(line_no, "no SIZE line"))?;
                check_len("SIZE", sl, sizes.len())?;
                let (tl, kinds) = kinds.ok_or_else(|| header_err(line_no, "no TYPE line"))?;
                check_len("TYPE", tl, kinds.len())?;
                let counts = match counts {
                    Some((cl, c)) => {
                        check_len("COUNT", cl, c.len())?;
                        c
                    }
                    None => vec![1; n],
                };
                let mut fields = Vec::with_capacity(n);
                for k in 0..n {
                    if kinds[k] == Kind::F && !(sizes[k] == 4 || sizes[k] == 8) {
                        return Err(header_err(
                            tl,
                            format!("field `{}`: TYPE F needs SIZE 4 or 8", names[k]),
                        ));
                    }
                    fields.push(Field {
                        name: names[k].clone(),
                        size: sizes[k],
                        kind: kinds[k],
                        count: counts[k],
                    });
                }
                let (wl, width) = width.ok_or_else(|| header_err(line_no, "no WIDTH line"))?;
                let height = height.map_or(1, |(_, h)| h);
                let total = width
                    .checked_mul(height)
                    .ok_or_else(|| header_err(wl, "WIDTH x HEIGHT overflows"))?;
                let points = match points {
                    Some((pl, p)) => {
                        if p != total {
                            return Err(header_err(
                                pl,
                                format!(
                                    "POINTS {p} but WIDTH x HEIGHT = {width} x {height} = {total}"
                                ),
                            ));
                        }
                        p
                    }
                    None => total,
                };
                return Ok((
                    Header {
                        fields,
                        width,
                        height,
                        points,
                        viewpoint,
                        format,
                        fields_line,
                        type_line: tl,
                    },
                    pos,
                ));
            }
            other => {
                return Err(header_err(
                    line_no,
                    format!("unknown header keyword `{other}`"),
                ));
            }
        }
    }
}

/// The fields the reader takes values from.
const READ_FIELDS: &[&str] = &[
    "x", "y", "z", "rgb", "rgba", "normal_x", "normal_y", "normal_z", "label",
];

fn one_usize(rest: &[&str], line: usize, what: &str) -> Result<usize, PcdErrorKind> {
    match rest {
        [t] => parse_usize(t, line, what),
        _ => Err(header_err(line, format!("{what} needs exactly one value"))),
    }
}

/// Which field (and element) feeds each attribute of the cloud.
struct Layout {
    xyz: [usize; 3],
    rgb: Option<usize>,
    normal: Option<[usize; 3]>,
    label: Option<usize>,
}

fn layout(h: &Header) -> Result<Layout, PcdErrorKind> {
    let find = |name: &str| h.fields.iter().position(|f| f.name == name);
    let mut xyz = [0; 3];
    for (k, n) in ["x", "y", "z"].iter().enumerate() {
        xyz[k] = find(n).ok_or_else(|| header_err(h.fields_line, format!("no `{n}` field")))?;
        let f = &h.fields[xyz[k]];
        if f.kind != Kind::F {
            return Err(header_err(
                h.type_line,
                format!("field `{n}` must have TYPE F"),
            ));
        }
    }
    let rgb = find("rgb")
        .or_else(|| find("rgba"))
        .filter(|&k| h.fields[k].size == 4);
    let normal = match (find("normal_x"), find("normal_y"), find("normal_z")) {
        (Some(a), Some(b), Some(c)) if [a, b, c].iter().all(|&k| h.fields[k].kind == Kind::F) => {
            Some([a, b, c])
        }
        _ => None,
    };
    let label = find("label").filter(|&k| h.fields[k].kind != Kind::F);
    Ok(Layout {
        xyz,
        rgb,
        normal,
        label,
    })
}

#[inline]
fn value_f64(b: &[u8], kind: Kind) -> f64 {
    match (kind, b.len()) {
        (Kind::F, 4) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        (Kind::F, 8) => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
        (Kind::U, _) => bits_u64(b) as f64,
        (Kind::I, n) => {
            let v = bits_u64(b);
            let shift = 64 - 8 * n as u32;
            ((v << shift) as i64 >> shift) as f64
        }
        _ => f64::NAN,
    }
}

#[inline]
fn bits_u64(b: &[u8]) -> u64 {
    let mut v = 0u64;
    for (k, &x) in b.iter().enumerate().take(8) {
        v |= (x as u64) << (8 * k);
    }
    v
}

#[inline]
fn unpack_rgb(bits: u32) -> [u8; 3] {
    // Only the low 24 bits are colour: the top byte is alpha or garbage (PCL's packed float).
    [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]
}

fn decode(h: &Header, data: &[u8]) -> Result<PointCloud, PcdErrorKind> {
    let lay = layout(h)?;
    let n = h.points;
    let mut rec = 0usize;
    let mut offsets = Vec::with_capacity(h.fields.len());
    for f in &h.fields {
        offsets.push(rec);
        rec = f
            .size
            .checked_mul(f.count)
            .and_then(|s| rec.checked_add(s))
            .ok_or_else(|| PcdErrorKind::Data("record size overflows".into()))?;
    }
    let mut cloud = PointCloud {
        width: h.width,
        height: h.height,
        points: Vec::new(),
        colors: None,
        normals: None,
        labels: None,
        viewpoint: h.viewpoint,
    };
    match h.format {
        PcdFormat::Ascii => decode_ascii(h, &lay, data, &mut cloud)?,
        PcdFormat::Binary => {
            let need = n
                .checked_mul(rec)
                .ok_or_else(|| PcdErrorKind::Data("POINTS x record size overflows".into()))?;
            if data.len() < need {
                return Err(PcdErrorKind::Point {
                    index: data.len() / rec.max(1),
                    message: format!(
                        "data ends here: POINTS {n} needs {need} bytes of binary data, the file has {}",
                        data.len()
                    ),
                });
            }
            if data.len() - need >= rec.max(1) {
                return Err(past_points(n, (data.len() - need) / rec.max(1)));
            }
            let base: Vec<usize> = offsets.clone();
            let stride = vec![rec; h.fields.len()];
            fill_binary(h, &lay, data, &base, &stride, &mut cloud);
        }
        PcdFormat::BinaryCompressed => {
            if data.len() < 8 {
                return Err(PcdErrorKind::Data(
                    "binary_compressed data shorter than its 8-byte size header".into(),
                ));
            }
            let csize = u32::from_le_bytes([data[0], data[1], data[2], data[3]]) as usize;
            let usize_ = u32::from_le_bytes([data[4], data[5], data[6], data[7]]) as usize;
            let need = n
                .checked_mul(rec)
                .ok_or_else(|| PcdErrorKind::Data("POINTS x record size overflows".into()))?;
            if usize_ != need {
                return Err(PcdErrorKind::Data(format!(
                    "uncompressed size {usize_} but POINTS {n} x {rec} bytes = {need}"
                )));
            }
            if data.len() - 8 < csize {
                return Err(PcdErrorKind::Data(format!(
                    "compressed size {csize} but only {} bytes follow",
                    data.len() - 8
                )));
            }
            // LZF expands at most ~264/3 per input byte; refuse sizes no input could produce
            // before allocating them.
            if need > csize.saturating_mul(90) + 64 {
                return Err(PcdErrorKind::Data(format!(
                    "uncompressed size {need} impossible from {csize} compressed bytes"
                )));
            }
            let raw = lzf::decompress(&data[8..8 + csize], need)
                .map_err(|e| PcdErrorKind::Data(format!("LZF: {e}")))?;
            if raw.len() != need {
                return Err(PcdErrorKind::Data(format!(
                    "LZF data decompresses to {} bytes, header says {need}",
                    raw.len()
                )));
            }
            let mut base = Vec::with_capacity(h.fields.len());
            let mut stride = Vec::with_capacity(h.fields.len());
            let mut acc = 0usize;
            for f in &h.fields {
                base.push(acc);
                stride.push(f.size * f.count);
                acc += f.size * f.count * n;
            }
            fill_binary(h, &lay, &raw, &base, &stride, &mut cloud);
        }
    }
    Ok(cloud)
}

/// Reads attributes from binary data: element `k` of field `f` of point `i` sits at
/// `base[f] + i * stride[f] + k * size`. The caller has checked that all of it is in range.
fn fill_binary(
    h: &Header,
    lay: &Layout,
    data: &[u8],
    base: &[usize],
    stride: &[usize],
    cloud: &mut PointCloud,
) {
    let n = h.points;
    let at = |f: usize, i: usize| {
        let s = h.fields[f].size;
        let o = base[f] + i * stride[f];
        &data[o..o + s]
    };
    // One column of f32 values (the common case gets a tight loop).
    let column = |f: usize| -> Vec<f32> {
        let fd = &h.fields[f];
        if fd.kind == Kind::F && fd.size == 4 {
            let (b, st) = (base[f], stride[f]);
            (0..n)
                .map(|i| {
                    let o = b + i * st;
                    f32::from_le_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]])
                })
                .collect()
        } else {
            (0..n)
                .map(|i| value_f64(at(f, i), fd.kind) as f32)
                .collect()
        }
    };
    // The bytes of a 4-byte field stored as one contiguous column (binary_compressed data).
    let packed4 = |f: usize| {
        (h.fields[f].size == 4 && stride[f] == 4).then(|| &data[base[f]..base[f] + 4 * n])
    };
    let f32_at = |c: &[u8]| f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    let [fx, fy, fz] = lay.xyz;
    cloud.points = match (packed4(fx), packed4(fy), packed4(fz)) {
        // x, y, z are TYPE F (checked by `layout`): one pass over three columns.
        (Some(xb), Some(yb), Some(zb)) => xb
            .chunks_exact(4)
            .zip(yb.chunks_exact(4))
            .zip(zb.chunks_exact(4))
            .map(|((x, y), z)| [f32_at(x), f32_at(y), f32_at(z)])
            .collect(),
        _ => {
            let (xs, ys, zs) = (column(fx), column(fy), column(fz));
            (0..n).map(|i| [xs[i], ys[i], zs[i]]).collect()
        }
    };
    if let Some(f) = lay.rgb {
        // Little-endian packed 0x00RRGGBB: bytes are b, g, r, (alpha).
        cloud.colors = Some(match packed4(f) {
            Some(cb) => cb.chunks_exact(4).map(|c| [c[2], c[1], c[0]]).collect(),
            None => {
                let (b, st) = (base[f], stride[f]);
                (0..n)
                    .map(|i| {
                        let o = b + i * st;
                        [data[o + 2], data[o + 1], data[o]]
                    })
                    .collect()
            }
        });
    }
    if let Some([a, b, c]) = lay.normal {
        let (na, nb, nc) = (column(a), column(b), column(c));
        cloud.normals = Some((0..n).map(|i| [na[i], nb[i], nc[i]]).collect());
    }
    if let Some(f) = lay.label {
        cloud.labels = Some(match packed4(f) {
            Some(lb) => lb
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            None => (0..n).map(|i| bits_u64(at(f, i)) as u32).collect(),
        });
    }
}

/// Data that goes on past the header's POINTS: refused rather than cut off without a word.
fn past_points(n: usize, more: usize) -> PcdErrorKind {
    PcdErrorKind::Point {
        index: n,
        message: format!(
            "the data goes on for {more} more point(s) past POINTS {n}; the header undercounts \
             (fix WIDTH, HEIGHT and POINTS)"
        ),
    }
}

fn decode_ascii(
    h: &Header,
    lay: &Layout,
    data: &[u8],
    cloud: &mut PointCloud,
) -> Result<(), PcdErrorKind> {
    let n = h.points;
    let text = std::str::from_utf8(data).map_err(|e| PcdErrorKind::Point {
        index: 0,
        message: format!("ascii data is not UTF-8 text (byte {})", e.valid_up_to()),
    })?;
    // Column of element 0 of each field.
    let mut col = Vec::with_capacity(h.fields.len());
    let mut ncols = 0;
    for f in &h.fields {
        col.push(ncols);
        ncols += f.count;
    }
    // Never trust POINTS for the allocation: a lying header must not exhaust memory.
    let cap = n.min(text.len() / 2 + 1);
    let mut points = Vec::with_capacity(cap);
    let mut colors = lay.rgb.map(|_| Vec::with_capacity(cap));
    let mut normals = lay.normal.map(|_| Vec::with_capacity(cap));
    let mut labels = lay.label.map(|_| Vec::with_capacity(cap));
    let mut toks: Vec<&str> = Vec::with_capacity(ncols);
    // Any line end: `\n`, `\r\n` or a classic Mac `\r` (empty lines are skipped anyway).
    let mut lines = text.split(['\n', '\r']).filter(|l| !l.trim().is_empty());
    for i in 0..n {
        let Some(line) = lines.next() else {
            return Err(PcdErrorKind::Point {
                index: i,
                message: format!("data ends here but POINTS is {n}"),
            });
        };
        toks.clear();
        toks.extend(line.split_whitespace());
        if toks.len() != ncols {
            return Err(PcdErrorKind::Point {
                index: i,
                message: format!(
                    "{} values on the line, the header declares {ncols}",
                    toks.len()
                ),
            });
        }
        let num = |f: usize| -> Result<f64, PcdErrorKind> {
            let t = toks[col[f]];
            let v = match h.fields[f].kind {
                Kind::F => t.parse::<f64>().ok(),
                _ => t
                    .parse::<i64>()
                    .ok()
                    .map(|v| v as f64)
                    .or_else(|| t.parse::<u64>().ok().map(|v| v as f64)),
            };
            v.ok_or_else(|| PcdErrorKind::Point {
                index: i,
                message: format!("`{t}` is not a valid value of field `{}`", h.fields[f].name),
            })
        };
        points.push([
            num(lay.xyz[0])? as f32,
            num(lay.xyz[1])? as f32,
            num(lay.xyz[2])? as f32,
        ]);
        if let (Some(f), Some(c)) = (lay.rgb, colors.as_mut()) {
            let t = toks[col[f]];
            let bits = match h.fields[f].kind {
                // A packed float: reinterpret its bits.
                Kind::F => t.parse::<f32>().ok().map(f32::to_bits),
                _ => t.parse::<u64>().ok().map(|v| v as u32),
            };
            let bits = bits.ok_or_else(|| PcdErrorKind::Point {
                index: i,
                message: format!("`{t}` is not a packed colour"),
            })?;
            c.push(unpack_rgb(bits));
        }
        if let (Some([a, b, cc]), Some(v)) = (lay.normal, normals.as_mut()) {
            v.push([num(a)? as f32, num(b)? as f32, num(cc)? as f32]);
        }
        if let (Some(f), Some(v)) = (lay.label, labels.as_mut()) {
            v.push(num(f)? as u32);
        }
    }
    let more = lines.count();
    if more > 0 {
        return Err(past_points(n, more));
    }
    cloud.points = points;
    cloud.colors = colors;
    cloud.normals = normals;
    cloud.labels = labels;
    Ok(())
}

/// Writes a cloud as PCD: fields `x y z`, then `rgb` (U 4), `normal_x normal_y normal_z` and
/// `label` (U 4) when the cloud has them. `BinaryCompressed` stores the binary records field
/// after field and LZF-compresses them (as PCL does).
pub fn write_pcd(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    format: PcdFormat,
) -> Result<(), PcdError> {
    let path = path.as_ref();
    let bytes = pcd_bytes(cloud, format);
    std::fs::write(path, bytes).map_err(|e| PcdError {
        path: path.display().to_string(),
        kind: PcdErrorKind::Io(e.to_string()),
    })
}

/// Encodes a cloud as PCD bytes (see [`write_pcd`]).
pub fn pcd_bytes(cloud: &PointCloud, format: PcdFormat) -> Vec<u8> {
    let n = cloud.len();
    let mut names = vec!["x", "y", "z"];
    let mut types = vec!["F", "F", "F"];
    if cloud.colors.is_some() {
        names.push("rgb");
        types.push("U");
    }
    if cloud.normals.is_some() {
        names.extend(["normal_x", "normal_y", "normal_z"]);
        types.extend(["F", "F", "F"]);
    }
    if cloud.labels.is_some() {
        names.push("label");
        types.push("U");
    }
    let k = names.len();
    let (width, height) = if cloud.width * cloud.height == n {
        (cloud.width, cloud.height)
    } else {
        (n, 1)
    };
    let v = cloud.viewpoint;
    let mut out = Vec::with_capacity(256 + n * k * 4);
    let fmt_name = match format {
        PcdFormat::Ascii => "ascii",
        PcdFormat::Binary => "binary",
        PcdFormat::BinaryCompressed => "binary_compressed",
    };
    let _ = write!(
        out,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT {} {} {} {} {} {} {}\nPOINTS {n}\nDATA {fmt_name}\n",
        names.join(" "),
        vec!["4"; k].join(" "),
        types.join(" "),
        vec!["1"; k].join(" "),
        v[0],
        v[1],
        v[2],
        v[3],
        v[4],
        v[5],
        v[6]
    );
    let packed = |c: &[u8; 3]| ((c[0] as u32) << 16) | ((c[1] as u32) << 8) | c[2] as u32;
    let header_len = out.len();
    for i in 0..n {
        let p = cloud.points[i];
        match format {
            PcdFormat::Ascii => {
                let mut line = String::with_capacity(64);
                let push_f = |x: f32, line: &mut String| {
                    if !line.is_empty() {
                        line.push(' ');
                    }
                    if x.is_nan() {
                        line.push_str("nan");
                    } else {
                        line.push_str(&x.to_string());
                    }
                };
                for x in p {
                    push_f(x, &mut line);
                }
                if let Some(c) = &cloud.colors {
                    line.push(' ');
                    line.push_str(&packed(&c[i]).to_string());
                }
                if let Some(nn) = &cloud.normals {
                    for x in nn[i] {
                        push_f(x, &mut line);
                    }
                }
                if let Some(l) = &cloud.labels {
                    line.push(' ');
                    line.push_str(&l[i].to_string());
                }
                line.push('\n');
                out.extend_from_slice(line.as_bytes());
            }
            _ => {
                for x in p {
                    out.extend_from_slice(&x.to_le_bytes());
                }
                if let Some(c) = &cloud.colors {
                    out.extend_from_slice(&packed(&c[i]).to_le_bytes());
                }
                if let Some(nn) = &cloud.normals {
                    for x in nn[i] {
                        out.extend_from_slice(&x.to_le_bytes());
                    }
                }
                if let Some(l) = &cloud.labels {
                    out.extend_from_slice(&l[i].to_le_bytes());
                }
            }
        }
    }
    if format == PcdFormat::BinaryCompressed {
        // Records to columns: field f of point i moves from (i * k + f) * 4 to (f * n + i) * 4.
        let records = out.split_off(header_len);
        let mut cols = vec![0u8; records.len()];
        for (i, rec) in records.chunks_exact(4 * k).enumerate() {
            for (f, b) in rec.chunks_exact(4).enumerate() {
                cols[(f * n + i) * 4..(f * n + i) * 4 + 4].copy_from_slice(b);
            }
        }
        let comp = lzf::compress(&cols);
        out.extend_from_slice(&(comp.len() as u32).to_le_bytes());
        out.extend_from_slice(&(cols.len() as u32).to_le_bytes());
        out.extend_from_slice(&comp);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> PointCloud {
        let mut c = PointCloud::from_points(vec![
            [0.1, -2.5, 3.0],
            [f32::NAN, f32::NAN, f32::NAN],
            [1e-7, 123.456, -0.0],
            [4.0, 5.0, 6.0],
        ]);
        c.width = 2;
        c.height = 2;
        c.colors = Some(vec![[1, 2, 3], [0, 0, 0], [255, 128, 7], [9, 9, 9]]);
        c.normals = Some(vec![[0.0, 0.0, 1.0]; 4]);
        c.labels = Some(vec![0, 1, 2, 70]);
        c
    }

    fn same(a: &PointCloud, b: &PointCloud) {
        assert_eq!((a.width, a.height), (b.width, b.height));
        assert_eq!(a.colors, b.colors);
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.normals, b.normals);
        for (p, q) in a.points.iter().zip(&b.points) {
            for k in 0..3 {
                assert!(p[k].to_bits() == q[k].to_bits() || (p[k].is_nan() && q[k].is_nan()));
            }
        }
    }

    #[test]
    fn round_trip_binary_ascii_and_compressed() {
        let c = sample();
        for f in [
            PcdFormat::Binary,
            PcdFormat::Ascii,
            PcdFormat::BinaryCompressed,
        ] {
            let b = pcd_bytes(&c, f);
            let r = parse_pcd(&b, "mem").unwrap();
            same(&c, &r);
        }
    }

    /// `bytes` with the header's line ends (through the DATA line) made `eol`, and the data's
    /// too when `data_too` (ascii data).
    fn with_line_ends(bytes: &[u8], eol: &[u8], data_too: bool) -> Vec<u8> {
        let data = bytes.windows(5).position(|w| w == b"DATA ").unwrap();
        let header_end = data + bytes[data..].iter().position(|&b| b == b'\n').unwrap() + 1;
        let (head, rest) = bytes.split_at(header_end);
        let convert = |part: &[u8], out: &mut Vec<u8>| {
            for &b in part {
                match b {
                    b'\n' => out.extend_from_slice(eol),
                    _ => out.push(b),
                }
            }
        };
        let mut out = Vec::new();
        convert(head, &mut out);
        match data_too {
            true => convert(rest, &mut out),
            false => out.extend_from_slice(rest),
        }
        out
    }

    #[test]
    fn classic_mac_and_windows_line_ends_read_the_same_cloud() {
        let mut c = sample();
        // The first binary byte is `\n`: it belongs to the data, not to the DATA line's end.
        c.points[0][0] = f32::from_bits(0x3f80_000a);
        for f in [
            PcdFormat::Binary,
            PcdFormat::Ascii,
            PcdFormat::BinaryCompressed,
        ] {
            let b = pcd_bytes(&c, f);
            for eol in [&b"\r"[..], b"\r\n"] {
                let text = with_line_ends(&b, eol, f == PcdFormat::Ascii);
                let r = parse_pcd(&text, "mem").unwrap_or_else(|e| panic!("{f:?} {eol:?}: {e}"));
                same(&c, &r);
            }
        }
        // Errors are on their own line of a CR-only header.
        let bad = b"VERSION .7\rFIELDS x y z\rSIZE 4 4 4\rTYPE F F Q\rWIDTH 1\rDATA ascii\r1 2 3\r";
        let e = parse_pcd(bad, "mac.pcd").unwrap_err();
        assert_eq!(
            e.to_string(),
            "mac.pcd:4: bad PCD header: unknown TYPE `Q` (expected F, U or I)"
        );
    }

    #[test]
    fn a_field_the_reader_uses_twice_is_refused_padding_is_not() {
        let twice = b"VERSION .7\nFIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA ascii\n1 2 3 4\n";
        let e = parse_pcd(twice, "m.pcd").unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.pcd:2: bad PCD header: field `x` is listed twice (the second is field 4)"
        );
        let padded = b"VERSION .7\nFIELDS x _ y _ z\nSIZE 4 4 4 4 4\nTYPE F F F F F\nWIDTH 1\nDATA ascii\n1 0 2 0 3\n";
        assert_eq!(
            parse_pcd(padded, "m.pcd").unwrap().points,
            [[1.0, 2.0, 3.0]]
        );
    }

    #[test]
    fn reads_binary_compressed() {
        let c = sample();
        // Re-encode the binary records field by field and LZF them.
        let n = c.len();
        let mut cols: Vec<u8> = Vec::new();
        for k in 0..3 {
            for p in &c.points {
                cols.extend_from_slice(&p[k].to_le_bytes());
            }
        }
        for col in c.colors.as_ref().unwrap() {
            let v = ((col[0] as u32) << 16 | (col[1] as u32) << 8 | col[2] as u32) | 0x7f00_0000;
            cols.extend_from_slice(&v.to_le_bytes());
        }
        let comp = lzf::compress_literal(&cols);
        let mut b = format!(
            "VERSION .7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS {n}\nDATA binary_compressed\n"
        )
        .into_bytes();
        b.extend_from_slice(&(comp.len() as u32).to_le_bytes());
        b.extend_from_slice(&(cols.len() as u32).to_le_bytes());
        b.extend_from_slice(&comp);
        let r = parse_pcd(&b, "mem").unwrap();
        assert_eq!(r.colors, c.colors, "alpha byte must be ignored");
        assert_eq!(r.points[3], c.points[3]);
        assert!(r.is_organized());
    }

    #[test]
    fn skips_extra_fields_and_reads_packed_float_rgb() {
        let rgb = f32::from_bits(0x01_20_40_60);
        let t = format!(
            "FIELDS x y z intensity rgb\nSIZE 4 4 4 4 4\nTYPE F F F F F\nCOUNT 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3 99 {rgb:e}\n"
        );
        let r = parse_pcd(t.as_bytes(), "mem").unwrap();
        assert_eq!(r.points, vec![[1.0, 2.0, 3.0]]);
        assert_eq!(r.colors, Some(vec![[0x20, 0x40, 0x60]]));
    }

    fn err_of(t: &str) -> String {
        parse_pcd(t.as_bytes(), "bad.pcd").unwrap_err().to_string()
    }

    #[test]
    fn bad_headers_are_named() {
        let e = err_of("FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nDATA ascii\n0 0 0\n");
        assert!(
            e.contains("bad.pcd:3") && e.contains("unknown TYPE `Q`"),
            "{e}"
        );
        let e = err_of(
            "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 2\nPOINTS 5\nDATA ascii\n",
        );
        assert!(e.contains("POINTS 5 but WIDTH x HEIGHT"), "{e}");
        let e = err_of("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA ascii\n0 0 0\n1 1 1\n");
        assert!(e.contains("point 2") && e.contains("data ends"), "{e}");
        let e = err_of("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1000\nDATA binary\n\0\0");
        assert!(e.contains("point 0"), "{e}");
        assert!(err_of("").contains("file ends before the DATA line"));
        let e = err_of("FIELDS a b\nSIZE 4 4\nTYPE F F\nWIDTH 0\nDATA ascii\n");
        assert!(e.contains("no `x` field"), "{e}");
    }

    #[test]
    fn empty_cloud_reads() {
        let r = parse_pcd(
            b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 0\nPOINTS 0\nDATA binary\n",
            "e",
        )
        .unwrap();
        assert!(r.is_empty());
    }
}
