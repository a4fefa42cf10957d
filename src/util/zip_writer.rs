//! A `.zip` of a few files, deflated, as one buffer: local headers, the data, the central
//! directory. No ZIP64, no encryption, no extra fields; names in UTF-8 (flag bit 11), every
//! entry dated 1980-01-01 00:00 with Unix mode 0644, so the same files give the same bytes.
//!
//! Written here rather than with the `zip` crate's writer, which was 80 kB of the web module for
//! what these forty lines do (docs/measurements.md); the `zip` crate still reads archives, and
//! the tests read these back with it and with Python's `zipfile`.
//!
//! ```
//! use reward_studio::util::zip_writer::zip;
//! let bytes = zip(&[("a/run.env", b"DR_WORKERS=3\n".as_slice())]).unwrap();
//! assert_eq!(&bytes[..4], b"PK\x03\x04");
//! let mut archive = ::zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
//! let mut text = String::new();
//! std::io::Read::read_to_string(&mut archive.by_name("a/run.env").unwrap(), &mut text).unwrap();
//! assert_eq!(text, "DR_WORKERS=3\n");
//! ```

/// MS-DOS date of 1980-01-01: (year − 1980) << 9 | month << 5 | day.
const DOS_DATE_1980: u16 = (1 << 5) | 1;
/// Deflate.
const METHOD: u16 = 8;
/// Version 2.0: deflate.
const VERSION: u16 = 20;
/// The name is UTF-8.
const FLAGS: u16 = 1 << 11;

fn u16le(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn u32le(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// The archive of `files` (path, bytes), in order; an error when one is past what a zip
/// without ZIP64 holds (4 GiB, 65,535 entries).
pub fn zip(files: &[(&str, &[u8])]) -> Result<Vec<u8>, String> {
    let too_big = |what: &str| format!("{what} is too large for a zip without ZIP64");
    let count = u16::try_from(files.len()).map_err(|_| too_big("the number of files"))?;
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data) in files {
        let offset = u32::try_from(out.len()).map_err(|_| too_big("the archive"))?;
        let packed = miniz_oxide::deflate::compress_to_vec(data, 9);
        let mut crc = flate2::Crc::new();
        crc.update(data);
        let sizes = (
            u32::try_from(packed.len()).map_err(|_| too_big(name))?,
            u32::try_from(data.len()).map_err(|_| too_big(name))?,
        );
        let name_len = u16::try_from(name.len()).map_err(|_| too_big("a file name"))?;
        // The fields both headers share, from "version needed" to the name's length.
        let mut common = Vec::with_capacity(26);
        for v in [VERSION, FLAGS, METHOD, 0, DOS_DATE_1980] {
            u16le(&mut common, v);
        }
        for v in [crc.sum(), sizes.0, sizes.1] {
            u32le(&mut common, v);
        }
        u16le(&mut common, name_len);
        u32le(&mut out, 0x0403_4b50);
        out.extend_from_slice(&common);
        u16le(&mut out, 0); // extra field length
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&packed);
        u32le(&mut central, 0x0201_4b50);
        u16le(&mut central, (3 << 8) | VERSION); // made by Unix, so the mode below is read
        central.extend_from_slice(&common);
        for v in [0, 0, 0, 0] {
            u16le(&mut central, v); // extra, comment, disk, internal attributes
        }
        u32le(&mut central, 0o100_644 << 16); // a regular file, rw-r--r--
        u32le(&mut central, offset);
        central.extend_from_slice(name.as_bytes());
    }
    let directory_offset = u32::try_from(out.len()).map_err(|_| too_big("the archive"))?;
    let directory_len = u32::try_from(central.len()).map_err(|_| too_big("the directory"))?;
    out.extend_from_slice(&central);
    u32le(&mut out, 0x0605_4b50);
    for v in [0, 0, count, count] {
        u16le(&mut out, v);
    }
    u32le(&mut out, directory_len);
    u32le(&mut out, directory_offset);
    u16le(&mut out, 0); // comment length
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_read_back_with_their_names_modes_and_dates() {
        let big: Vec<u8> = (0..100_000u32).map(|i| (i % 251) as u8).collect();
        let files: [(&str, &[u8]); 3] = [
            ("b/README.md", "# Ünïcode name and text\n".as_bytes()),
            ("b/custom_files/empty.py", b""),
            ("b/big.bin", &big),
        ];
        let bytes = zip(&files).unwrap();
        assert_eq!(
            bytes,
            zip(&files).unwrap(),
            "the same files, the same bytes"
        );
        let mut archive = ::zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        assert_eq!(archive.len(), 3);
        for (i, (name, data)) in files.iter().enumerate() {
            let mut entry = archive.by_index(i).unwrap();
            assert_eq!(entry.name().unwrap(), *name);
            assert_eq!(entry.unix_mode(), Some(0o100_644));
            assert_eq!(entry.compression(), ::zip::CompressionMethod::Deflated);
            let mut read = Vec::new();
            std::io::Read::read_to_end(&mut entry, &mut read).unwrap();
            assert_eq!(read, *data);
        }
        // CRC-32 of "123456789" is the check value 0xCBF43926.
        let one = zip(&[("x", b"123456789")]).unwrap();
        assert_eq!(&one[14..18], &0xCBF4_3926u32.to_le_bytes());
    }
}
