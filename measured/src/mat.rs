//! MATLAB files: Level 4, Level 5 (v5 to v7, compressed or not) and v7.3 (HDF5 behind a
//! 512-byte MATLAB header). Real numeric matrices become variables (as f64, column-major);
//! text, cell, struct, sparse and complex variables are skipped: none is a measured signal.
//!
//! Levels 4 and 5 are read here by hand: the `matfile` crate reads Level 5 only, prints to
//! standard output on an element it does not know, and stops without an error at a damaged or
//! truncated element, dropping the variables after it; a measurement must never lose data
//! silently. v7.3 goes through the pure-Rust `hdf5-reader`.

use flate2::read::ZlibDecoder;
use std::io::Read;

use crate::{DataError, Format, Variable};

/// The signature of an HDF5 superblock.
const HDF5_SIGNATURE: &[u8] = b"\x89HDF\r\n\x1a\n";

/// What kind of MATLAB file `bytes` is, if any.
pub fn detect(bytes: &[u8]) -> Option<Format> {
    if bytes.len() >= 128 && bytes.starts_with(b"MATLAB") {
        let version = match &bytes[126..128] {
            b"IM" => u16::from_le_bytes([bytes[124], bytes[125]]),
            b"MI" => u16::from_be_bytes([bytes[124], bytes[125]]),
            _ => return None,
        };
        return match version {
            0x0200 => Some(Format::MatV73),
            _ => Some(Format::MatV5),
        };
    }
    v4_header(bytes, 0).map(|_| Format::MatV4)
}

/// Read the variables of a MATLAB file of the given format.
pub fn read(file: &str, format: Format, bytes: &[u8]) -> Result<Vec<Variable>, DataError> {
    match format {
        Format::MatV4 => read_v4(file, bytes),
        Format::MatV5 => read_v5(file, bytes),
        Format::MatV73 => read_v73(file, bytes),
        Format::Text => unreachable!("text is not a MATLAB file"),
    }
}

/// A Level 4 matrix header.
struct V4Header {
    big_endian: bool,
    precision: u32,
    full_numeric: bool,
    rows: usize,
    cols: usize,
    complex: bool,
    name_len: usize,
}

/// The Level 4 header at `at`, if the bytes there make sense as one (either byte order).
fn v4_header(bytes: &[u8], at: usize) -> Option<V4Header> {
    let head = bytes.get(at..at + 20)?;
    [false, true].into_iter().find_map(|big_endian| {
        let word = |k: usize| {
            let b = [
                head[4 * k],
                head[4 * k + 1],
                head[4 * k + 2],
                head[4 * k + 3],
            ];
            if big_endian {
                u32::from_be_bytes(b)
            } else {
                u32::from_le_bytes(b)
            }
        };
        let (kind, rows, cols, imag, name_len) = (word(0), word(1), word(2), word(3), word(4));
        let (machine, zero, precision, form) =
            (kind / 1000, (kind / 100) % 10, (kind / 10) % 10, kind % 10);
        let plausible = kind < 5000
            && machine == u32::from(big_endian)
            && zero == 0
            && precision <= 5
            && form <= 2
            && imag <= 1
            && (1..=4096).contains(&name_len)
            && rows < 1 << 31
            && cols < 1 << 31;
        plausible.then_some(V4Header {
            big_endian,
            precision,
            full_numeric: form == 0,
            rows: rows as usize,
            cols: cols as usize,
            complex: imag == 1,
            name_len: name_len as usize,
        })
    })
}

/// Bytes of one value of a Level 4 precision code.
fn v4_size(precision: u32) -> usize {
    [8, 4, 4, 2, 2, 1][precision as usize]
}

/// Decode `count` values of Level 4 precision `p`.
fn v4_values(data: &[u8], p: u32, big: bool) -> Vec<f64> {
    let n = v4_size(p);
    data.chunks_exact(n)
        .map(|c| {
            let mut b = [0u8; 8];
            b[..n].copy_from_slice(c);
            if big {
                b[..n].reverse();
            }
            match p {
                0 => f64::from_le_bytes(b),
                1 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                2 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                3 => i16::from_le_bytes([b[0], b[1]]) as f64,
                4 => u16::from_le_bytes([b[0], b[1]]) as f64,
                _ => b[0] as f64,
            }
        })
        .collect()
}

fn read_v4(file: &str, bytes: &[u8]) -> Result<Vec<Variable>, DataError> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let Some(h) = v4_header(bytes, at) else {
            return Err(DataError::file(
                file,
                format!(
                    "not a MATLAB v4 matrix header at byte {at} (after {}): a truncated or damaged file",
                    names(&out)
                ),
            ));
        };
        let name_at = at + 20;
        let data_at = name_at + h.name_len;
        let count = h.rows * h.cols * if h.complex { 2 } else { 1 };
        let end = data_at + count * v4_size(h.precision);
        let name = bytes
            .get(name_at..data_at)
            .map(|n| {
                String::from_utf8_lossy(n)
                    .trim_end_matches('\0')
                    .to_string()
            })
            .unwrap_or_default();
        if end > bytes.len() {
            return Err(DataError::file(
                file,
                format!(
                    "truncated: variable {name:?} ({}x{}) needs {} bytes, the file has {}",
                    h.rows,
                    h.cols,
                    end - at,
                    bytes.len() - at
                ),
            ));
        }
        if h.full_numeric && !h.complex {
            let values = v4_values(&bytes[data_at..end], h.precision, h.big_endian);
            out.push(Variable::matrix(&name, h.rows, h.cols, values));
        }
        at = end;
    }
    Ok(out)
}

/// Names of the variables read so far, for messages.
fn names(vars: &[Variable]) -> String {
    match vars.last() {
        None => "the start of the file".to_string(),
        Some(v) => format!("variable {:?}", v.name),
    }
}

/// Level 5 data types.
const MI_INT32: u32 = 5;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

/// Numeric array classes (mxDOUBLE_CLASS … mxUINT64_CLASS).
const NUMERIC_CLASSES: std::ops::RangeInclusive<u32> = 6..=15;

/// A Level 5 reader over one buffer.
struct V5<'a> {
    bytes: &'a [u8],
    big: bool,
}

/// One data element: its type and its data.
struct Element<'a> {
    kind: u32,
    data: &'a [u8],
}

impl<'a> V5<'a> {
    fn u32_at(&self, at: usize) -> Option<u32> {
        let b: [u8; 4] = self.bytes.get(at..at + 4)?.try_into().ok()?;
        Some(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    /// The element at `at` and where the next one starts; `None` when it runs past the end.
    fn element(&self, at: usize) -> Option<(Element<'a>, usize)> {
        let first = self.u32_at(at)?;
        if first >> 16 != 0 {
            // Small data element: type and size in one word, data in the next four bytes.
            let (kind, n) = (first & 0xffff, (first >> 16) as usize);
            let data = self.bytes.get(at + 4..at + 4 + n.min(4))?;
            return Some((Element { kind, data }, at + 8));
        }
        let n = self.u32_at(at + 4)? as usize;
        let data = self.bytes.get(at + 8..at + 8 + n)?;
        let next = if first == MI_COMPRESSED {
            at + 8 + n
        } else {
            at + 8 + n.div_ceil(8) * 8
        };
        Some((Element { kind: first, data }, next))
    }

    /// Values of a numeric element as f64.
    fn values(&self, e: &Element) -> Option<Vec<f64>> {
        let big = self.big;
        macro_rules! decode {
            ($t:ty, $n:expr) => {
                e.data
                    .chunks_exact($n)
                    .map(|c| {
                        let b: [u8; $n] = c.try_into().expect("chunk size");
                        (if big {
                            <$t>::from_be_bytes(b)
                        } else {
                            <$t>::from_le_bytes(b)
                        }) as f64
                    })
                    .collect()
            };
        }
        Some(match e.kind {
            1 => decode!(i8, 1),
            2 => decode!(u8, 1),
            3 => decode!(i16, 2),
            4 => decode!(u16, 2),
            5 => decode!(i32, 4),
            6 => decode!(u32, 4),
            7 => decode!(f32, 4),
            9 => decode!(f64, 8),
            12 => decode!(i64, 8),
            13 => decode!(u64, 8),
            _ => return None,
        })
    }
}

fn read_v5(file: &str, bytes: &[u8]) -> Result<Vec<Variable>, DataError> {
    let big = &bytes[126..128] == b"MI";
    let top = V5 { bytes, big };
    let mut out = Vec::new();
    let mut at = 128;
    while at < bytes.len() {
        let truncated = || {
            DataError::file(
                file,
                format!(
                    "truncated or damaged at byte {at} (after {}): a data element runs past the end of the file",
                    names(&out)
                ),
            )
        };
        // Padding at the very end of a file is harmless.
        if bytes[at..].iter().all(|b| *b == 0) {
            break;
        }
        let (element, next) = top.element(at).ok_or_else(truncated)?;
        match element.kind {
            MI_MATRIX => out.extend(matrix(file, &top, element.data)?),
            MI_COMPRESSED => {
                let mut inflated = Vec::new();
                ZlibDecoder::new(element.data)
                    .read_to_end(&mut inflated)
                    .map_err(|e| {
                        DataError::file(
                            file,
                            format!(
                                "a compressed variable at byte {at} (after {}) does not inflate: {e}",
                                names(&out)
                            ),
                        )
                    })?;
                let inner = V5 {
                    bytes: &inflated,
                    big,
                };
                let (e, _) = inner.element(0).ok_or_else(truncated)?;
                if e.kind == MI_MATRIX {
                    out.extend(matrix(file, &inner, e.data)?);
                }
            }
            _ => {}
        }
        at = next;
    }
    Ok(out)
}

/// The variable of a miMATRIX element, if it is a real numeric matrix.
fn matrix(file: &str, v5: &V5, data: &[u8]) -> Result<Option<Variable>, DataError> {
    let inner = V5 {
        bytes: data,
        big: v5.big,
    };
    let damaged = |what: &str| DataError::file(file, format!("a damaged matrix: {what}"));
    if data.is_empty() {
        return Ok(None);
    }
    let (_, at) = inner.element(0).ok_or_else(|| damaged("no array flags"))?;
    let flag_word = inner.u32_at(8).unwrap_or(0);
    let class = flag_word & 0xff;
    let complex = flag_word & 0x0800 != 0;
    let (dims, at) = inner.element(at).ok_or_else(|| damaged("no dimensions"))?;
    let (name, at) = inner.element(at).ok_or_else(|| damaged("no name"))?;
    let name = String::from_utf8_lossy(name.data).to_string();
    if !NUMERIC_CLASSES.contains(&class) || complex {
        return Ok(None);
    }
    if dims.kind != MI_INT32 {
        return Err(damaged(&format!("{name:?}: dimensions are not int32")));
    }
    let dims: Vec<usize> = inner
        .values(&dims)
        .unwrap_or_default()
        .iter()
        .map(|d| *d as usize)
        .collect();
    let (real, _) = inner
        .element(at)
        .ok_or_else(|| damaged(&format!("{name:?} has no data")))?;
    let values = inner
        .values(&real)
        .ok_or_else(|| damaged(&format!("{name:?}: data of type {}", real.kind)))?;
    let rows = dims.first().copied().unwrap_or(0);
    let cols: usize = dims.iter().skip(1).product();
    if values.len() != rows * cols {
        return Err(damaged(&format!(
            "{name:?} is {rows}x{cols} but holds {} values",
            values.len()
        )));
    }
    Ok(Some(Variable::matrix(&name, rows, cols, values)))
}

fn read_v73(file: &str, bytes: &[u8]) -> Result<Vec<Variable>, DataError> {
    let refuse = |e: hdf5_reader::error::Error| {
        DataError::file(
            file,
            format!("a MATLAB v7.3 file that HDF5 cannot read (truncated or damaged?): {e}"),
        )
    };
    if bytes.get(512..520) != Some(HDF5_SIGNATURE) {
        return Err(DataError::file(
            file,
            "a MATLAB v7.3 header without the HDF5 data behind it (truncated or damaged?)",
        ));
    }
    let h5 = hdf5_reader::Hdf5File::from_bytes(bytes).map_err(refuse)?;
    let root = h5.root_group().map_err(refuse)?;
    let mut out = Vec::new();
    for dataset in root.datasets().map_err(refuse)? {
        let class = dataset
            .attribute("MATLAB_class")
            .and_then(|a| a.read_string())
            .unwrap_or_default();
        let numeric = matches!(
            class.as_str(),
            "double"
                | "single"
                | "int8"
                | "uint8"
                | "int16"
                | "uint16"
                | "int32"
                | "uint32"
                | "int64"
                | "uint64"
        );
        if !numeric {
            continue;
        }
        let Some(values) = h5_values(&dataset) else {
            // Complex (compound) data is not a measured signal.
            continue;
        };
        // HDF5 holds MATLAB's column-major matrix with the dimensions reversed.
        let shape = dataset.shape();
        let cols = shape.first().copied().unwrap_or(1) as usize;
        let rows: usize = shape.iter().skip(1).product::<u64>() as usize;
        let rows = if shape.len() < 2 { 1 } else { rows };
        out.push(Variable::matrix(dataset.name(), rows, cols, values));
    }
    Ok(out)
}

/// A dataset's values as f64, whatever its numeric type.
fn h5_values(d: &hdf5_reader::Dataset) -> Option<Vec<f64>> {
    macro_rules! try_type {
        ($($t:ty),*) => {
            $(if let Ok(a) = d.read_array::<$t>() {
                return Some(a.iter().map(|v| *v as f64).collect());
            })*
        };
    }
    try_type!(f64, f32, i8, u8, i16, u16, i32, u32, i64, u64);
    None
}
