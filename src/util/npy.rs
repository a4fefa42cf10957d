//! Reading and writing NumPy `.npy` files of little-endian `f64` matrices — the format of
//! DeepRacer route files (`'<f8'`, C order, shape (N, 6)).
//!
//! Only what DeepRacer tracks need is supported; anything else is refused with an error that
//! says what was found and what was expected.
//!
//! ```
//! use reward_studio::util::npy::{read_f64_matrix, write_f64_matrix};
//! let bytes = write_f64_matrix(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
//! let m = read_f64_matrix(&bytes).unwrap();
//! assert_eq!((m.rows, m.cols), (2, 3));
//! assert_eq!(m.row(1), &[4.0, 5.0, 6.0]);
//! ```

use std::fmt;

const MAGIC: &[u8] = b"\x93NUMPY";

/// A row-major matrix of `f64` read from a `.npy` file.
#[derive(Clone, Debug, PartialEq)]
pub struct F64Matrix {
    pub rows: usize,
    pub cols: usize,
    /// `rows * cols` values, row after row.
    pub data: Vec<f64>,
}

impl F64Matrix {
    /// Row `i` as a slice of `cols` values. Panics if `i >= rows` (a programming error).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }
}

/// What is wrong with a `.npy` file.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyError {
    /// Fewer bytes than the preamble and the header it declares need (`u64`: a v2 header's
    /// declared length can pass `usize` on 32-bit targets).
    Truncated { needed: u64, found: u64 },
    /// The file does not start with `\x93NUMPY`.
    BadMagic,
    /// A format version other than 1.0, 2.0 or 3.0.
    UnsupportedVersion { major: u8, minor: u8 },
    /// The header dictionary could not be read.
    BadHeader(String),
    /// A dtype other than `'<f8'`.
    Dtype(String),
    /// `fortran_order` is True.
    FortranOrder,
    /// The shape is not two-dimensional.
    Shape(String),
    /// The data section is not `rows * cols * 8` bytes long.
    DataLength { expected: usize, found: usize },
}

impl fmt::Display for NpyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { needed, found } => write!(
                f,
                "file is truncated: a .npy header needs at least {needed} bytes, found {found}"
            ),
            Self::BadMagic => write!(
                f,
                "not a NumPy .npy file: it does not start with the magic bytes \\x93NUMPY"
            ),
            Self::UnsupportedVersion { major, minor } => write!(
                f,
                "unsupported .npy format version {major}.{minor} (expected 1.0, 2.0 or 3.0)"
            ),
            Self::BadHeader(why) => write!(f, "unreadable .npy header: {why}"),
            Self::Dtype(dtype) => write!(
                f,
                "dtype is {dtype}, expected '<f8' (little-endian 64-bit floats, as DeepRacer writes)"
            ),
            Self::FortranOrder => write!(
                f,
                "array is in Fortran (column-major) order, expected fortran_order False"
            ),
            Self::Shape(shape) => write!(f, "shape is {shape}, expected a 2-D array (N, 6)"),
            Self::DataLength { expected, found } => write!(
                f,
                "data section is {found} bytes, expected {expected} for the shape in the header"
            ),
        }
    }
}

impl std::error::Error for NpyError {}

/// Parse a `.npy` file holding a 2-D `'<f8'` C-order array.
pub fn read_f64_matrix(bytes: &[u8]) -> Result<F64Matrix, NpyError> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(NpyError::Truncated {
                needed: 10,
                found: bytes.len() as u64,
            });
        }
        return Err(NpyError::BadMagic);
    }
    if bytes.len() < 10 {
        return Err(NpyError::Truncated {
            needed: 10,
            found: bytes.len() as u64,
        });
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (header_len, header_start) = match (major, minor) {
        (1, 0) => (u64::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10u64),
        (2, 0) | (3, 0) => {
            if bytes.len() < 12 {
                return Err(NpyError::Truncated {
                    needed: 12,
                    found: bytes.len() as u64,
                });
            }
            let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (u64::from(len), 12)
        }
        _ => return Err(NpyError::UnsupportedVersion { major, minor }),
    };
    // In u64: 12 + a v2 header's 0xffff_ffff passes a 32-bit usize.
    let needed = header_start + header_len;
    if (bytes.len() as u64) < needed {
        return Err(NpyError::Truncated {
            needed,
            found: bytes.len() as u64,
        });
    }
    let (header_start, data_start) = (header_start as usize, needed as usize);
    let header = std::str::from_utf8(&bytes[header_start..data_start])
        .map_err(|_| NpyError::BadHeader("header is not ASCII text".to_owned()))?;
    let header = Header::parse(header)?;
    if header.descr != "<f8" {
        return Err(NpyError::Dtype(format!("'{}'", header.descr)));
    }
    if header.fortran_order {
        return Err(NpyError::FortranOrder);
    }
    let (rows, cols) = match header.shape.as_slice() {
        [rows, cols] => (*rows, *cols),
        other => return Err(NpyError::Shape(format_shape(other))),
    };
    let data = &bytes[data_start..];
    let expected = rows
        .checked_mul(cols)
        .and_then(|n| n.checked_mul(8))
        .ok_or_else(|| NpyError::Shape(format_shape(&header.shape)))?;
    if data.len() != expected {
        return Err(NpyError::DataLength {
            expected,
            found: data.len(),
        });
    }
    let data = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    Ok(F64Matrix { rows, cols, data })
}

/// Write a `.npy` v1.0 file of a `rows × cols` `'<f8'` C-order array, padded as NumPy pads it
/// (header plus preamble a multiple of 64 bytes, ending in a newline).
///
/// Panics if `data.len() != rows * cols` (a programming error).
pub fn write_f64_matrix(rows: usize, cols: usize, data: &[f64]) -> Vec<u8> {
    assert_eq!(
        data.len(),
        rows * cols,
        "matrix data does not fit its shape"
    );
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    let unpadded = MAGIC.len() + 2 + 2 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 8);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

fn format_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The three keys of a `.npy` header dictionary.
#[derive(Debug, PartialEq)]
struct Header {
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
}

impl Header {
    /// Parse the Python-literal dict `{'descr': '<f8', 'fortran_order': False, 'shape': (N, 6), }`.
    fn parse(text: &str) -> Result<Self, NpyError> {
        let bad = |why: &str| NpyError::BadHeader(why.to_owned());
        let text = text.trim_end_matches(['\n', ' ', '\0']).trim();
        let inner = text
            .strip_prefix('{')
            .and_then(|t| t.strip_suffix('}'))
            .ok_or_else(|| bad("expected a dictionary in braces"))?;
        let descr = value_after(inner, "descr")
            .ok_or_else(|| bad("no 'descr' key"))?
            .trim_start();
        let quote = descr
            .chars()
            .next()
            .filter(|c| *c == '\'' || *c == '"')
            .ok_or_else(|| bad("'descr' is not a string (structured dtypes are not supported)"))?;
        let descr = descr[1..]
            .split(quote)
            .next()
            .ok_or_else(|| bad("unterminated 'descr' string"))?
            .to_owned();
        let fortran = value_after(inner, "fortran_order")
            .ok_or_else(|| bad("no 'fortran_order' key"))?
            .trim_start();
        let fortran_order = if fortran.starts_with("True") {
            true
        } else if fortran.starts_with("False") {
            false
        } else {
            return Err(bad("'fortran_order' is neither True nor False"));
        };
        let shape = value_after(inner, "shape")
            .ok_or_else(|| bad("no 'shape' key"))?
            .trim_start();
        let shape = shape
            .strip_prefix('(')
            .and_then(|s| s.split(')').next())
            .ok_or_else(|| bad("'shape' is not a tuple"))?;
        let shape = shape
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.trim_end_matches('L')
                    .parse::<usize>()
                    .map_err(|_| bad(&format!("shape entry {s:?} is not a whole number")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            descr,
            fortran_order,
            shape,
        })
    }
}

/// The text after `'key':` (or `"key":`) in a Python dict literal.
fn value_after<'a>(dict: &'a str, key: &str) -> Option<&'a str> {
    for quote in ['\'', '"'] {
        let needle = format!("{quote}{key}{quote}");
        if let Some(at) = dict.find(&needle) {
            let rest = dict[at + needle.len()..].trim_start();
            return rest.strip_prefix(':');
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_header(header: &str, data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn round_trip_keeps_every_bit() {
        let data = [0.1, -2.5e-300, f64::MAX, 3.0, 1.0 / 3.0, -0.0];
        let bytes = write_f64_matrix(3, 2, &data);
        assert_eq!(
            (10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize) % 64,
            0
        );
        let m = read_f64_matrix(&bytes).unwrap();
        assert_eq!((m.rows, m.cols), (3, 2));
        for (a, b) in m.data.iter().zip(data) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn errors_say_what_is_wrong() {
        assert_eq!(
            read_f64_matrix(b"PK\x03\x04zipfile"),
            Err(NpyError::BadMagic)
        );
        assert!(matches!(
            read_f64_matrix(b"\x93NUM"),
            Err(NpyError::Truncated { .. })
        ));
        let mut v4 = write_f64_matrix(1, 1, &[1.0]);
        v4[6] = 4;
        assert_eq!(
            read_f64_matrix(&v4).unwrap_err().to_string(),
            "unsupported .npy format version 4.0 (expected 1.0, 2.0 or 3.0)"
        );
        let f4 = with_header(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1), }\n",
            &[0; 4],
        );
        assert_eq!(
            read_f64_matrix(&f4).unwrap_err().to_string(),
            "dtype is '<f4', expected '<f8' (little-endian 64-bit floats, as DeepRacer writes)"
        );
        let fortran = with_header(
            "{'descr': '<f8', 'fortran_order': True, 'shape': (1, 1), }\n",
            &[0; 8],
        );
        assert_eq!(read_f64_matrix(&fortran), Err(NpyError::FortranOrder));
        let one_d = with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (6,), }\n",
            &[0; 48],
        );
        assert_eq!(
            read_f64_matrix(&one_d).unwrap_err().to_string(),
            "shape is (6,), expected a 2-D array (N, 6)"
        );
        let short = with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 6), }\n",
            &[0; 40],
        );
        assert_eq!(
            read_f64_matrix(&short),
            Err(NpyError::DataLength {
                expected: 96,
                found: 40
            })
        );
    }

    /// A v2 header that declares 0xffff_ffff bytes: 12 + that overflowed a 32-bit `usize`
    /// (wasm32) before the sum was taken in u64.
    #[test]
    fn a_header_length_past_the_file_is_truncated_not_an_overflow() {
        let bytes = b"\x93NUMPY\x02\x00\xff\xff\xff\xff";
        assert_eq!(
            read_f64_matrix(bytes),
            Err(NpyError::Truncated {
                needed: 12 + 0xffff_ffff,
                found: 12
            })
        );
    }

    #[test]
    fn reads_version_2_headers() {
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }\n";
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&[2, 0]);
        bytes.extend_from_slice(&(header.len() as u32).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        bytes.extend_from_slice(&1.5f64.to_le_bytes());
        bytes.extend_from_slice(&(-4.0f64).to_le_bytes());
        assert_eq!(read_f64_matrix(&bytes).unwrap().data, vec![1.5, -4.0]);
    }
}
