//! Opening a run as it was downloaded: a `.tar.gz` / `.tgz` / `.tar` (the console's "download
//! logs", DeepRacer-on-AWS), a `.zip`, one gzipped file, or a plain file; the member files one
//! at a time, so that a large archive is read as a stream with progress and never held
//! decompressed as a whole.
//!
//! The kind is read from the bytes, not the name: gzip's `1f 8b`, zip's `PK\x03\x04`, tar's
//! `ustar` at offset 257 (inside a gzip stream too). Anything else is one plain member.
//!
//! ```
//! use reward_studio::deepracer::archive::Unpacker;
//! let mut files = Unpacker::open("notes.txt", b"hello".to_vec()).unwrap();
//! let member = files.next_member().unwrap().unwrap();
//! assert_eq!((member.path.as_str(), member.bytes.as_slice()), ("notes.txt", &b"hello"[..]));
//! assert!(files.next_member().is_none());
//! ```

use std::fmt;
use std::io::{Cursor, Read};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// One file of an archive: its path inside it (`/`-separated) and its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    pub path: String,
    pub bytes: Vec<u8>,
}

/// Why an archive could not be read (further); the members before it were read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArchiveError {
    /// The archive's name as given to [`Unpacker::open`].
    pub archive: String,
    pub problem: String,
}

impl fmt::Display for ArchiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.archive, self.problem)
    }
}

impl std::error::Error for ArchiveError {}

/// Which container the bytes were.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArchiveKind {
    TarGz,
    Tar,
    Zip,
    /// One gzipped file (`name.csv.gz`): its member is the name less `.gz`.
    Gz,
    Plain,
}

/// The members of an archive, read one at a time ([`Unpacker::next_member`]).
pub struct Unpacker {
    name: String,
    kind: ArchiveKind,
    inner: Inner,
    /// Compressed bytes consumed so far, and in all.
    consumed: Arc<AtomicU64>,
    total: u64,
}

enum Inner {
    Tar(TarWalk),
    Zip {
        archive: Box<zip::ZipArchive<Cursor<Vec<u8>>>>,
        next: usize,
    },
    One(Option<Member>),
    Done,
}

const TAR_BLOCK: usize = 512;

impl Unpacker {
    /// Open `bytes`, named `name` (the file name, used for messages and for a plain or
    /// gzipped member's path).
    pub fn open(name: &str, bytes: Vec<u8>) -> Result<Self, ArchiveError> {
        let err = |problem: String| ArchiveError {
            archive: name.to_owned(),
            problem,
        };
        let total = bytes.len() as u64;
        let consumed = Arc::new(AtomicU64::new(0));
        let (kind, inner) = if bytes.starts_with(&[0x1f, 0x8b]) {
            let counted = Counting {
                inner: Cursor::new(bytes),
                count: consumed.clone(),
            };
            let mut decoder = flate2::read::MultiGzDecoder::new(counted);
            let mut first = Vec::with_capacity(TAR_BLOCK);
            (&mut decoder)
                .take(TAR_BLOCK as u64)
                .read_to_end(&mut first)
                .map_err(|e| err(format!("not a readable gzip file: {e}")))?;
            let reader: Box<dyn Read + Send> = Box::new(Cursor::new(first.clone()).chain(decoder));
            if is_tar_header(&first) {
                (ArchiveKind::TarGz, Inner::Tar(TarWalk { reader }))
            } else {
                let mut bytes = Vec::new();
                let mut reader = reader;
                reader
                    .read_to_end(&mut bytes)
                    .map_err(|e| err(format!("not a readable gzip file: {e}")))?;
                let path = gz_member_name(name);
                (ArchiveKind::Gz, Inner::One(Some(Member { path, bytes })))
            }
        } else if bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06") {
            consumed.store(total, Ordering::Relaxed);
            let archive = zip::ZipArchive::new(Cursor::new(bytes))
                .map_err(|e| err(format!("not a readable zip file: {e}")))?;
            let archive = Box::new(archive);
            (ArchiveKind::Zip, Inner::Zip { archive, next: 0 })
        } else if is_tar_header(&bytes) {
            let counted = Counting {
                inner: Cursor::new(bytes),
                count: consumed.clone(),
            };
            let reader: Box<dyn Read + Send> = Box::new(counted);
            (ArchiveKind::Tar, Inner::Tar(TarWalk { reader }))
        } else {
            let path = name.to_owned();
            (ArchiveKind::Plain, Inner::One(Some(Member { path, bytes })))
        };
        Ok(Self {
            name: name.to_owned(),
            kind,
            inner,
            consumed,
            total,
        })
    }

    pub fn kind(&self) -> ArchiveKind {
        self.kind
    }

    /// The next file (directories, links and tar's metadata entries are skipped), `None` at
    /// the end. After an error the archive reads as ended.
    pub fn next_member(&mut self) -> Option<Result<Member, ArchiveError>> {
        let result = match &mut self.inner {
            Inner::Tar(walk) => walk.next(),
            Inner::Zip { archive, next } => zip_next(archive, next),
            Inner::One(member) => {
                let member = member.take();
                self.consumed.store(self.total, Ordering::Relaxed);
                member.map(Ok)
            }
            Inner::Done => None,
        };
        match result {
            Some(Err(problem)) => {
                self.inner = Inner::Done;
                Some(Err(ArchiveError {
                    archive: self.name.clone(),
                    problem,
                }))
            }
            None => {
                self.inner = Inner::Done;
                self.consumed.store(self.total, Ordering::Relaxed);
                None
            }
            Some(Ok(member)) => Some(Ok(member)),
        }
    }

    /// [`Unpacker::next_member`] with the member's path under the archive's name
    /// (`run.tar.gz/logs/training/…`): members of several archives stay apart, and a plain
    /// file keeps its own name.
    pub fn next_member_under_name(&mut self) -> Option<Result<Member, ArchiveError>> {
        let archive = self.kind != ArchiveKind::Plain;
        self.next_member().map(|member| {
            member.map(|mut member| {
                if archive {
                    member.path = format!("{}/{}", self.name, member.path);
                }
                member
            })
        })
    }

    /// The share of the archive's bytes read so far, 0–1 (for a progress bar).
    pub fn progress(&self) -> f64 {
        if self.total == 0 {
            return 1.0;
        }
        (self.consumed.load(Ordering::Relaxed) as f64 / self.total as f64).min(1.0)
    }
}

/// `run.csv.gz` → `run.csv`; a `.tgz` or other name keeps its name.
fn gz_member_name(name: &str) -> String {
    name.strip_suffix(".gz")
        .or_else(|| name.strip_suffix(".GZ"))
        .unwrap_or(name)
        .to_owned()
}

/// A ustar or GNU tar header: the magic at 257 and a checksum that adds up.
fn is_tar_header(block: &[u8]) -> bool {
    block.len() >= TAR_BLOCK && &block[257..262] == b"ustar" && checksum_holds(&block[..TAR_BLOCK])
}

/// The header's checksum: the sum of its bytes with the checksum field read as spaces.
fn checksum_holds(block: &[u8]) -> bool {
    let header = tar::Header::from_byte_slice(block);
    let Ok(stored) = header.cksum() else {
        return false;
    };
    let sum: u32 = block
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            if (148..156).contains(&i) {
                32
            } else {
                u32::from(b)
            }
        })
        .sum();
    sum == stored
}

/// A reader that counts the bytes read through it.
struct Counting<R> {
    inner: R,
    count: Arc<AtomicU64>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

/// Tar entries walked one at a time over an owned reader (the tar crate's `Entries` borrows
/// its archive, which a job that reads a little each frame cannot hold). Headers are the tar
/// crate's; GNU long names (`L`) and PAX `path` records name the entry after them.
struct TarWalk {
    reader: Box<dyn Read + Send>,
}

impl TarWalk {
    fn next(&mut self) -> Option<Result<Member, String>> {
        let mut long_name: Option<String> = None;
        loop {
            let mut block = [0u8; TAR_BLOCK];
            match read_block(&mut self.reader, &mut block) {
                Ok(false) => return None,
                Ok(true) => {}
                Err(e) => return Some(Err(e)),
            }
            if block.iter().all(|&b| b == 0) {
                return None;
            }
            if !checksum_holds(&block) {
                return Some(Err(
                    "a tar header's checksum does not add up (the archive is \
                                 damaged or cut short)"
                        .to_owned(),
                ));
            }
            let header = tar::Header::from_byte_slice(&block);
            let size = match header.entry_size() {
                Ok(size) => size,
                Err(e) => return Some(Err(format!("a tar header has no readable size: {e}"))),
            };
            let mut data = Vec::new();
            if let Err(e) = (&mut self.reader).take(size).read_to_end(&mut data) {
                return Some(Err(format!("could not read a tar entry: {e}")));
            }
            if (data.len() as u64) < size {
                return Some(Err(format!(
                    "the archive ends inside an entry ({} of its {size} bytes)",
                    data.len()
                )));
            }
            let padding = (TAR_BLOCK as u64 - size % TAR_BLOCK as u64) % TAR_BLOCK as u64;
            if let Err(e) =
                std::io::copy(&mut (&mut self.reader).take(padding), &mut std::io::sink())
            {
                return Some(Err(format!("could not read a tar entry: {e}")));
            }
            let kind = header.entry_type();
            if kind.is_gnu_longname() {
                let name = data.split(|&b| b == 0).next().unwrap_or_default();
                long_name = Some(String::from_utf8_lossy(name).into_owned());
                continue;
            }
            if kind.is_pax_local_extensions() {
                for extension in tar::PaxExtensions::new(&data).flatten() {
                    if extension.key() == Ok("path")
                        && let Ok(path) = extension.value()
                    {
                        long_name = Some(path.to_owned());
                    }
                }
                continue;
            }
            if !(kind.is_file() || kind.is_contiguous()) {
                continue;
            }
            let path = match long_name.take() {
                Some(path) => path,
                None => match header.path() {
                    Ok(path) => path.to_string_lossy().into_owned(),
                    Err(e) => return Some(Err(format!("a tar entry has no readable name: {e}"))),
                },
            };
            return Some(Ok(Member {
                path: clean_path(&path),
                bytes: data,
            }));
        }
    }
}

/// A whole block, or `false` at a clean end of input.
fn read_block(reader: &mut dyn Read, block: &mut [u8; TAR_BLOCK]) -> Result<bool, String> {
    let mut filled = 0;
    while filled < TAR_BLOCK {
        match reader.read(&mut block[filled..]) {
            Ok(0) if filled == 0 => return Ok(false),
            Ok(0) => return Err("the archive ends inside a tar header".to_owned()),
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(format!("could not read the archive: {e}")),
        }
    }
    Ok(true)
}

fn zip_next(
    archive: &mut zip::ZipArchive<Cursor<Vec<u8>>>,
    next: &mut usize,
) -> Option<Result<Member, String>> {
    while *next < archive.len() {
        let index = *next;
        *next += 1;
        let mut file = match archive.by_index(index) {
            Ok(file) => file,
            Err(e) => return Some(Err(format!("zip entry {index}: {e}"))),
        };
        if file.is_dir() {
            continue;
        }
        let path = match file.name() {
            Ok(name) => clean_path(&name),
            Err(e) => return Some(Err(format!("zip entry {index} has no readable name: {e}"))),
        };
        let mut bytes = Vec::with_capacity(file.size().min(1 << 28) as usize);
        if let Err(e) = file.read_to_end(&mut bytes) {
            return Some(Err(format!("{path}: {e}")));
        }
        return Some(Ok(Member { path, bytes }));
    }
    None
}

/// `./a\b` → `a/b`.
fn clean_path(path: &str) -> String {
    let path = path.replace('\\', "/");
    path.trim_start_matches("./").to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tar_of(files: &[(&str, &[u8])]) -> Vec<u8> {
        let mut builder = tar::Builder::new(Vec::new());
        for (path, bytes) in files {
            let mut header = tar::Header::new_gnu();
            header.set_size(bytes.len() as u64);
            header.set_mode(0o644);
            header.set_cksum();
            builder.append_data(&mut header, path, *bytes).unwrap();
        }
        builder.into_inner().unwrap()
    }

    fn gzip(bytes: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        encoder.write_all(bytes).unwrap();
        encoder.finish().unwrap()
    }

    fn members(name: &str, bytes: Vec<u8>) -> (ArchiveKind, Vec<Member>) {
        let mut unpacker = Unpacker::open(name, bytes).unwrap();
        let mut out = Vec::new();
        while let Some(member) = unpacker.next_member() {
            out.push(member.unwrap());
        }
        assert_eq!(unpacker.progress(), 1.0);
        (unpacker.kind(), out)
    }

    #[test]
    fn tar_gz_members_with_long_names_in_order() {
        let long = format!("{}/sim-trace/training/0-iteration.csv", "d".repeat(120));
        let tar = tar_of(&[("a.txt", b"one"), (&long, b"two"), ("empty", b"")]);
        let (kind, files) = members("run.tar.gz", gzip(&tar));
        assert_eq!(kind, ArchiveKind::TarGz);
        let paths: Vec<&str> = files.iter().map(|m| m.path.as_str()).collect();
        assert_eq!(paths, ["a.txt", long.as_str(), "empty"]);
        assert_eq!(files[1].bytes, b"two");
        let (kind, plain) = members("run.tar", tar);
        assert_eq!((kind, plain), (ArchiveKind::Tar, files));
    }

    #[test]
    fn one_gzipped_file_and_a_zip() {
        let (kind, files) = members("0-iteration.csv.gz", gzip(b"episode,steps\n"));
        assert_eq!(kind, ArchiveKind::Gz);
        assert_eq!(files[0].path, "0-iteration.csv");
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default();
        zip.add_directory("logs/", options).unwrap();
        zip.start_file("logs/a.log", options).unwrap();
        std::io::Write::write_all(&mut zip, b"SIM_TRACE_LOG:").unwrap();
        let bytes = zip.finish().unwrap().into_inner();
        let (kind, files) = members("run.zip", bytes);
        assert_eq!(kind, ArchiveKind::Zip);
        assert_eq!(files.len(), 1);
        assert_eq!(
            (files[0].path.as_str(), files[0].bytes.as_slice()),
            ("logs/a.log", &b"SIM_TRACE_LOG:"[..])
        );
    }

    #[test]
    fn a_cut_archive_keeps_what_was_read_and_says_why_it_stopped() {
        let tar = tar_of(&[("a.txt", b"one"), ("b.txt", &[7u8; 3000])]);
        let cut = gzip(&tar[..TAR_BLOCK * 3 + 100]);
        let mut unpacker = Unpacker::open("cut.tgz", cut).unwrap();
        assert_eq!(unpacker.next_member().unwrap().unwrap().path, "a.txt");
        let error = unpacker.next_member().unwrap().unwrap_err();
        assert_eq!(
            error.to_string(),
            "cut.tgz: the archive ends inside an entry (100 of its 3000 bytes)"
        );
        assert!(unpacker.next_member().is_none());
        let mut broken = tar.clone();
        broken[TAR_BLOCK * 2 + 10] ^= 0xff; // b.txt's header
        let mut unpacker = Unpacker::open("broken.tar", broken).unwrap();
        assert!(unpacker.next_member().unwrap().is_ok());
        assert!(
            unpacker
                .next_member()
                .unwrap()
                .unwrap_err()
                .problem
                .contains("checksum")
        );
        let garbage = [0x1f, 0x8b, 1, 2, 3];
        assert!(Unpacker::open("x.gz", garbage.to_vec()).is_err());
    }
}
