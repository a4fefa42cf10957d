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

/// The most one archive or file may unpack to, unless the caller sets another limit
/// ([`Unpacker::with_limit`]): 2 GiB natively, 512 MiB in the page (a tab's memory is smaller).
/// Everything inflated counts — kept members, members read past, tar headers — so a bomb is
/// stopped at the limit whatever its shape.
pub const DEFAULT_UNPACK_LIMIT_BYTES: u64 = if cfg!(target_arch = "wasm32") {
    512 << 20
} else {
    2 << 30
};

/// The most a tar PAX record or GNU long name may hold (a path is a few hundred bytes).
pub const METADATA_LIMIT_BYTES: u64 = 1 << 20;

/// The head of a member that its filter looks at.
const HEAD_BYTES: usize = 64 << 10;

/// `2 GiB`, `512 MiB`, `1.5 MiB`, `300 bytes`: sizes in messages.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [(u64, &str); 3] = [(1 << 30, "GiB"), (1 << 20, "MiB"), (1 << 10, "KiB")];
    for (size, unit) in UNITS {
        if bytes >= size {
            let value = bytes as f64 / size as f64;
            return if bytes.is_multiple_of(size) {
                format!("{} {unit}", bytes / size)
            } else {
                format!("{value:.1} {unit}")
            };
        }
    }
    format!("{bytes} bytes")
}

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

/// What one call of [`Unpacker::advance`] came to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unpacked {
    /// A whole member.
    Member(Member),
    /// A member the filter turned down ([`Unpacker::keeping`]): its path. Its bytes were read
    /// past (and counted), not kept.
    Skipped(String),
    /// The budget ran out inside a member: call again.
    Partial,
    /// The archive cannot be read further; it reads as ended after this.
    Failed(ArchiveError),
    End,
}

/// Which members to keep, from the path and the first bytes (at most 64 KiB): a member turned
/// down is never held in memory.
pub type Filter = fn(path: &str, head: &[u8]) -> bool;

/// The members of an archive, read a piece at a time ([`Unpacker::advance`]) or one at a time
/// ([`Unpacker::next_member`]), never unpacking more than its limit.
pub struct Unpacker {
    name: String,
    kind: ArchiveKind,
    inner: Inner,
    /// The member being read.
    entry: Option<Entry>,
    filter: Option<Filter>,
    limit_bytes: u64,
    /// Bytes inflated (or, for a plain file, given) so far.
    unpacked_bytes: u64,
    /// Compressed bytes consumed so far, and in all.
    consumed: Arc<AtomicU64>,
    total: u64,
}

enum Inner {
    Tar(TarWalk),
    Zip {
        archive: Box<zip::ZipArchive<Cursor<SharedBytes>>>,
        bytes: SharedBytes,
        next: usize,
    },
    /// One gzipped file: its member's path and the decoder, until it is read.
    Gz(Option<(String, Box<dyn Read + Send>)>),
    Plain(Option<Member>),
    Done,
}

/// The archive's bytes, shared by the zip reader and the readers of its entries (no copy).
#[derive(Clone)]
struct SharedBytes(Arc<Vec<u8>>);

impl AsRef<[u8]> for SharedBytes {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

/// A member being read.
struct Entry {
    path: String,
    source: Source,
    /// Bytes of the member still to come, when the archive says (tar); else read to the end.
    left: Option<u64>,
    /// What the filter said of its head; `None` until the head is read.
    keep: Option<bool>,
    /// Its bytes, when kept.
    data: Vec<u8>,
    read_bytes: u64,
    /// A member of tar's own (a directory, a link, a PAX record): read past, never reported.
    silent: bool,
}

enum Source {
    /// From the tar stream; this many bytes of padding follow the member.
    Tar { padding: u64 },
    /// A zip entry: its inflated stream, and what the archive says it holds.
    Zip {
        reader: Box<dyn Read + Send>,
        size: u64,
        crc32: u32,
        crc: flate2::Crc,
    },
    /// One gzipped file's stream.
    Own(Box<dyn Read + Send>),
}

const TAR_BLOCK: usize = 512;

impl Unpacker {
    /// Open `bytes`, named `name` (the file name, used for messages and for a plain or
    /// gzipped member's path), with [`DEFAULT_UNPACK_LIMIT_BYTES`].
    pub fn open(name: &str, bytes: Vec<u8>) -> Result<Self, ArchiveError> {
        Self::with_limit(name, bytes, DEFAULT_UNPACK_LIMIT_BYTES)
    }

    /// [`Unpacker::open`], unpacking at most `limit_bytes` in all.
    pub fn with_limit(name: &str, bytes: Vec<u8>, limit_bytes: u64) -> Result<Self, ArchiveError> {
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
            // The head is read again from the chained copy, and counted then.
            let reader: Box<dyn Read + Send> = Box::new(Cursor::new(first.clone()).chain(decoder));
            if is_tar_header(&first) {
                (ArchiveKind::TarGz, Inner::Tar(TarWalk::new(reader)))
            } else {
                let path = gz_member_name(name);
                (ArchiveKind::Gz, Inner::Gz(Some((path, reader))))
            }
        } else if bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06") {
            let bytes = SharedBytes(Arc::new(bytes));
            let archive = zip::ZipArchive::new(Cursor::new(bytes.clone()))
                .map_err(|e| err(format!("not a readable zip file: {e}")))?;
            let archive = Box::new(archive);
            (
                ArchiveKind::Zip,
                Inner::Zip {
                    archive,
                    bytes,
                    next: 0,
                },
            )
        } else if is_tar_header(&bytes) {
            let counted = Counting {
                inner: Cursor::new(bytes),
                count: consumed.clone(),
            };
            (
                ArchiveKind::Tar,
                Inner::Tar(TarWalk::new(Box::new(counted))),
            )
        } else {
            let path = name.to_owned();
            (
                ArchiveKind::Plain,
                Inner::Plain(Some(Member { path, bytes })),
            )
        };
        Ok(Self {
            name: name.to_owned(),
            kind,
            inner,
            entry: None,
            filter: None,
            limit_bytes,
            unpacked_bytes: 0,
            consumed,
            total,
        })
    }

    /// Keep only the members `filter` accepts; the others are [`Unpacked::Skipped`].
    pub fn keeping(mut self, filter: Filter) -> Self {
        self.filter = Some(filter);
        self
    }

    pub fn kind(&self) -> ArchiveKind {
        self.kind
    }

    /// Bytes unpacked so far.
    pub fn unpacked_bytes(&self) -> u64 {
        self.unpacked_bytes
    }

    /// Read on, about `budget_bytes` of unpacked bytes (at least one piece), to the end of the
    /// next member or of the budget. Directories, links and tar's metadata entries are read
    /// past without a word.
    pub fn advance(&mut self, budget_bytes: u64) -> Unpacked {
        let result = self.advance_inner(budget_bytes);
        match result {
            Ok(Some(done)) => done,
            Ok(None) => {
                self.inner = Inner::Done;
                self.consumed.store(self.total, Ordering::Relaxed);
                Unpacked::End
            }
            Err(problem) => {
                self.inner = Inner::Done;
                self.entry = None;
                Unpacked::Failed(ArchiveError {
                    archive: self.name.clone(),
                    problem,
                })
            }
        }
    }

    /// The next file, `None` at the end: [`Unpacker::advance`] without a budget, members the
    /// filter turned down passed over. After an error the archive reads as ended.
    pub fn next_member(&mut self) -> Option<Result<Member, ArchiveError>> {
        loop {
            match self.advance(u64::MAX) {
                Unpacked::Member(member) => return Some(Ok(member)),
                Unpacked::Failed(e) => return Some(Err(e)),
                Unpacked::End => return None,
                Unpacked::Skipped(_) | Unpacked::Partial => {}
            }
        }
    }

    /// The path under the archive's name (`run.tar.gz/logs/training/…`): members of several
    /// archives stay apart, and a plain file keeps its own name.
    fn path_under_name(&self, path: &str) -> String {
        if self.kind == ArchiveKind::Plain {
            path.to_owned()
        } else {
            format!("{}/{path}", self.name)
        }
    }

    /// [`Unpacker::advance`] with each path under the archive's name (`run.tar.gz/logs/…`; a
    /// plain file keeps its own).
    pub fn advance_under_name(&mut self, budget_bytes: u64) -> Unpacked {
        match self.advance(budget_bytes) {
            Unpacked::Member(mut member) => {
                member.path = self.path_under_name(&member.path);
                Unpacked::Member(member)
            }
            Unpacked::Skipped(path) => Unpacked::Skipped(self.path_under_name(&path)),
            other => other,
        }
    }

    /// The share of the archive's bytes read so far, 0–1 (for a progress bar).
    pub fn progress(&self) -> f64 {
        if self.total == 0 {
            return 1.0;
        }
        (self.consumed.load(Ordering::Relaxed) as f64 / self.total as f64).min(1.0)
    }

    /// `Ok(None)` at the end.
    fn advance_inner(&mut self, budget_bytes: u64) -> Result<Option<Unpacked>, String> {
        let until = self.unpacked_bytes.saturating_add(budget_bytes);
        loop {
            if self.entry.is_none() {
                self.entry = self.start_entry()?;
                if self.entry.is_none() {
                    return Ok(None);
                }
            }
            if let Some(done) = self.read_entry(until)? {
                return Ok(Some(done));
            }
            if self.unpacked_bytes >= until {
                return Ok(Some(Unpacked::Partial));
            }
        }
    }

    /// The next entry to read, `None` at the end.
    fn start_entry(&mut self) -> Result<Option<Entry>, String> {
        let limit_bytes = self.limit_bytes;
        let left = limit_bytes.saturating_sub(self.unpacked_bytes);
        let over = |path: &str, declared: u64| {
            format!(
                "{}: it declares {declared} bytes",
                over_limit(path, limit_bytes)
            )
        };
        match &mut self.inner {
            Inner::Tar(walk) => {
                let Some(header) = walk.next_header()? else {
                    return Ok(None);
                };
                self.unpacked_bytes += TAR_BLOCK as u64;
                let path = header
                    .path
                    .clone()
                    .unwrap_or_else(|| "a tar entry".to_owned());
                if self.unpacked_bytes > limit_bytes {
                    return Err(over_limit(&path, limit_bytes));
                }
                let metadata = header.long_name || header.pax;
                if metadata && header.size > METADATA_LIMIT_BYTES {
                    return Err(format!(
                        "a tar {} record of {} bytes, more than the {} one may hold",
                        if header.pax { "PAX" } else { "long-name" },
                        header.size,
                        format_bytes(METADATA_LIMIT_BYTES)
                    ));
                }
                if header.size > left.saturating_sub(TAR_BLOCK as u64) {
                    return Err(over(&path, header.size));
                }
                let padding =
                    (TAR_BLOCK as u64 - header.size % TAR_BLOCK as u64) % TAR_BLOCK as u64;
                let keep = if metadata {
                    // Small (checked above), and read as records once whole.
                    Some(true)
                } else if header.is_file {
                    None
                } else {
                    // Directories, links, devices: read past.
                    Some(false)
                };
                let entry = Entry {
                    path: header.path.clone().unwrap_or_default(),
                    source: Source::Tar { padding },
                    left: Some(header.size),
                    keep,
                    data: Vec::new(),
                    read_bytes: 0,
                    silent: !header.is_file,
                };
                walk.pending = Some(header);
                Ok(Some(entry))
            }
            Inner::Zip {
                archive,
                bytes,
                next,
            } => loop {
                if *next >= archive.len() {
                    return Ok(None);
                }
                let index = *next;
                *next += 1;
                let file = archive
                    .by_index_raw(index)
                    .map_err(|e| format!("zip entry {index}: {e}"))?;
                if file.is_dir() {
                    continue;
                }
                let path = match file.name() {
                    Ok(name) => clean_path(&name),
                    Err(e) => return Err(format!("zip entry {index} has no readable name: {e}")),
                };
                if file.encrypted() {
                    return Err(format!("{path}: encrypted zip entries are not read"));
                }
                let size = file.size();
                if size > left {
                    return Err(over(&path, size));
                }
                let start = file
                    .data_start()
                    .ok_or_else(|| format!("{path}: the entry's data cannot be found"))?;
                let end = start
                    .checked_add(file.compressed_size())
                    .filter(|&end| end <= bytes.0.len() as u64)
                    .ok_or_else(|| format!("{path}: the entry runs past the end of the archive"))?;
                let raw = Slice {
                    bytes: bytes.clone(),
                    at: start,
                    end,
                };
                let reader: Box<dyn Read + Send> = match file.compression() {
                    zip::CompressionMethod::Stored => Box::new(raw),
                    zip::CompressionMethod::Deflated => {
                        Box::new(flate2::read::DeflateDecoder::new(raw))
                    }
                    other => {
                        return Err(format!(
                            "{path}: compression {other:?} is not read (stored and deflate are)"
                        ));
                    }
                };
                let crc32 = file.crc32();
                self.consumed.store(end, Ordering::Relaxed);
                return Ok(Some(Entry {
                    path,
                    source: Source::Zip {
                        reader,
                        size,
                        crc32,
                        crc: flate2::Crc::new(),
                    },
                    left: None,
                    keep: None,
                    data: Vec::new(),
                    read_bytes: 0,
                    silent: false,
                }));
            },
            Inner::Gz(gz) => Ok(gz.take().map(|(path, reader)| Entry {
                path,
                source: Source::Own(reader),
                left: None,
                keep: None,
                data: Vec::new(),
                read_bytes: 0,
                silent: false,
            })),
            Inner::Plain(member) => {
                let Some(member) = member.take() else {
                    return Ok(None);
                };
                let size = member.bytes.len() as u64;
                if size > left {
                    return Err(over_limit(&member.path, limit_bytes));
                }
                self.unpacked_bytes += size;
                self.consumed.store(self.total, Ordering::Relaxed);
                let head = &member.bytes[..member.bytes.len().min(HEAD_BYTES)];
                let keep = self.filter.is_none_or(|keep| keep(&member.path, head));
                // Whole already: its read finds the end at once.
                Ok(Some(Entry {
                    path: member.path,
                    source: Source::Own(Box::new(std::io::empty())),
                    left: None,
                    keep: Some(keep),
                    data: if keep { member.bytes } else { Vec::new() },
                    read_bytes: size,
                    silent: false,
                }))
            }
            Inner::Done => Ok(None),
        }
    }

    /// Read the entry on until `until` bytes are unpacked in all; what it came to once it is
    /// read (`None` for tar's own entries, and while it is not whole).
    fn read_entry(&mut self, until: u64) -> Result<Option<Unpacked>, String> {
        let Some(entry) = self.entry.as_mut() else {
            return Ok(None);
        };
        let mut buf = [0u8; 8192];
        loop {
            let want = match entry.left {
                Some(left) => left.min(buf.len() as u64) as usize,
                None => buf.len(),
            };
            let n = if want == 0 {
                0
            } else {
                let reader: &mut dyn Read = match (&mut entry.source, &mut self.inner) {
                    (Source::Tar { .. }, Inner::Tar(walk)) => &mut walk.reader,
                    (Source::Zip { reader, .. } | Source::Own(reader), _) => reader,
                    (Source::Tar { .. }, _) => return Err("the tar stream is gone".to_owned()),
                };
                read_some(reader, &mut buf[..want])
                    .map_err(|e| format!("{}: could not read it: {e}", entry.path))?
            };
            if n == 0 {
                if let Some(left) = entry.left.filter(|&left| left > 0) {
                    return Err(format!(
                        "the archive ends inside an entry ({} of its {} bytes)",
                        entry.read_bytes,
                        entry.read_bytes + left
                    ));
                }
                break;
            }
            let chunk = &buf[..n];
            self.unpacked_bytes += n as u64;
            if self.unpacked_bytes > self.limit_bytes {
                return Err(over_limit(&entry.path, self.limit_bytes));
            }
            entry.read_bytes += n as u64;
            if let Some(left) = entry.left.as_mut() {
                *left -= n as u64;
            }
            if let Source::Zip { size, crc, .. } = &mut entry.source {
                if entry.read_bytes > *size {
                    return Err(format!(
                        "{}: inflates to more than the {size} bytes the archive declares",
                        entry.path
                    ));
                }
                crc.update(chunk);
            }
            if entry.keep.is_none() && entry.data.len() + n >= HEAD_BYTES {
                // The head is here: the filter decides whether to hold the rest.
                let mut head = std::mem::take(&mut entry.data);
                head.extend_from_slice(chunk);
                let keep = self
                    .filter
                    .is_none_or(|keep| keep(&entry.path, &head[..HEAD_BYTES]));
                entry.keep = Some(keep);
                if keep {
                    entry.data = head;
                }
            } else if entry.keep != Some(false) {
                entry.data.extend_from_slice(chunk);
            }
            if self.unpacked_bytes >= until {
                return Ok(None);
            }
        }
        // The whole member is read.
        let entry = self.entry.take().expect("read above");
        let keep = entry.keep.unwrap_or_else(|| {
            self.filter
                .is_none_or(|keep| keep(&entry.path, &entry.data))
        });
        match entry.source {
            Source::Tar { padding } => {
                let Inner::Tar(walk) = &mut self.inner else {
                    return Err("the tar stream is gone".to_owned());
                };
                skip(&mut walk.reader, padding)
                    .map_err(|e| format!("could not read a tar entry: {e}"))?;
                self.unpacked_bytes += padding;
                let header = walk.pending.take().unwrap_or_default();
                if header.long_name {
                    let name = entry.data.split(|&b| b == 0).next().unwrap_or_default();
                    walk.long_name = Some(String::from_utf8_lossy(name).into_owned());
                    return Ok(None);
                }
                if header.pax {
                    for extension in tar::PaxExtensions::new(&entry.data).flatten() {
                        if extension.key() == Ok("path")
                            && let Ok(path) = extension.value()
                        {
                            walk.long_name = Some(path.to_owned());
                        }
                    }
                    return Ok(None);
                }
            }
            Source::Zip {
                size, crc32, crc, ..
            } => {
                if entry.read_bytes != size {
                    return Err(format!(
                        "{}: inflates to {} bytes, the archive declares {size}",
                        entry.path, entry.read_bytes
                    ));
                }
                if crc.sum() != crc32 {
                    return Err(format!(
                        "{}: its checksum does not match (the archive is damaged)",
                        entry.path
                    ));
                }
            }
            Source::Own(_) => {}
        }
        if entry.silent {
            return Ok(None);
        }
        Ok(Some(if keep {
            Unpacked::Member(Member {
                path: entry.path,
                bytes: entry.data,
            })
        } else {
            Unpacked::Skipped(entry.path)
        }))
    }
}

/// What every error of the unpack limit says (a UI can offer to change the limit).
pub const LIMIT_PHRASE: &str = "the limit on what one archive or file may unpack to";

/// "… would unpack to more than 2 GiB (the limit on what one archive or file may unpack to)".
fn over_limit(what: &str, limit_bytes: u64) -> String {
    format!(
        "{what} would unpack to more than {} ({LIMIT_PHRASE})",
        format_bytes(limit_bytes)
    )
}

/// Read into `buf` until it is full or the input ends, retrying interruptions.
fn read_some(reader: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match reader.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

fn skip(reader: &mut dyn Read, bytes: u64) -> std::io::Result<u64> {
    std::io::copy(&mut reader.take(bytes), &mut std::io::sink())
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

/// Bytes `at..end` of the archive: one zip entry's compressed data.
struct Slice {
    bytes: SharedBytes,
    at: u64,
    end: u64,
}

impl Read for Slice {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = (self.end - self.at).min(buf.len() as u64) as usize;
        let bytes = self.bytes.as_ref();
        let start = self.at as usize;
        buf[..left].copy_from_slice(&bytes[start..start + left]);
        self.at += left as u64;
        Ok(left)
    }
}

/// A tar header, as much of it as the walk needs.
#[derive(Clone, Debug, Default)]
struct TarHeader {
    /// The entry's name: a long name or PAX path before it, else its own.
    path: Option<String>,
    size: u64,
    /// A regular (or contiguous) file: a member.
    is_file: bool,
    /// A GNU long name (`L`) or PAX local record: read as such, never a member.
    long_name: bool,
    pax: bool,
}

/// Tar entries walked one at a time over an owned reader (the tar crate's `Entries` borrows
/// its archive, which a job that reads a little each frame cannot hold). Headers are the tar
/// crate's; GNU long names (`L`) and PAX `path` records name the entry after them.
struct TarWalk {
    reader: Box<dyn Read + Send>,
    /// A name read from a long-name or PAX record, for the next entry.
    long_name: Option<String>,
    /// The header of the entry being read.
    pending: Option<TarHeader>,
}

impl TarWalk {
    fn new(reader: Box<dyn Read + Send>) -> Self {
        Self {
            reader,
            long_name: None,
            pending: None,
        }
    }

    /// The next header, `None` at the end of the archive.
    fn next_header(&mut self) -> Result<Option<TarHeader>, String> {
        let mut block = [0u8; TAR_BLOCK];
        if !read_block(&mut self.reader, &mut block)? || block.iter().all(|&b| b == 0) {
            return Ok(None);
        }
        if !checksum_holds(&block) {
            return Err(
                "a tar header's checksum does not add up (the archive is damaged or cut short)"
                    .to_owned(),
            );
        }
        let header = tar::Header::from_byte_slice(&block);
        let size = header
            .entry_size()
            .map_err(|e| format!("a tar header has no readable size: {e}"))?;
        let kind = header.entry_type();
        let long_name = kind.is_gnu_longname();
        let pax = kind.is_pax_local_extensions();
        let is_file = !long_name && !pax && (kind.is_file() || kind.is_contiguous());
        if !is_file && !long_name && !pax {
            // A directory's or a link's long name is used up by it.
            self.long_name = None;
        }
        let path = if is_file {
            Some(match self.long_name.take() {
                Some(path) => path,
                None => match header.path() {
                    Ok(path) => path.to_string_lossy().into_owned(),
                    Err(e) => return Err(format!("a tar entry has no readable name: {e}")),
                },
            })
            .map(|p| clean_path(&p))
        } else {
            None
        };
        Ok(Some(TarHeader {
            path,
            size,
            is_file,
            long_name,
            pax,
        }))
    }
}

/// A whole block, or `false` at a clean end of input.
fn read_block(reader: &mut dyn Read, block: &mut [u8; TAR_BLOCK]) -> Result<bool, String> {
    match read_some(reader, block) {
        Ok(0) => Ok(false),
        Ok(TAR_BLOCK) => Ok(true),
        Ok(_) => Err("the archive ends inside a tar header".to_owned()),
        Err(e) => Err(format!("could not read the archive: {e}")),
    }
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
    /// Binary members are read past, as the run reader's filter does.
    fn text_only(_: &str, head: &[u8]) -> bool {
        !head.contains(&0)
    }

    /// Every member to the end, or the first error's problem.
    fn unpack_all(unpacker: &mut Unpacker) -> Result<Vec<Unpacked>, String> {
        let mut out = Vec::new();
        loop {
            match unpacker.advance(u64::MAX) {
                Unpacked::End => return Ok(out),
                Unpacked::Failed(e) => return Err(e.problem),
                Unpacked::Partial => unreachable!("no budget was set"),
                done => out.push(done),
            }
        }
    }

    fn tar_header_only(kind: tar::EntryType, path: &str, size: u64) -> Vec<u8> {
        let mut header = tar::Header::new_ustar();
        header.set_path(path).unwrap();
        header.set_entry_type(kind);
        header.set_size(size);
        header.set_mode(0o644);
        header.set_cksum();
        header.as_bytes().to_vec()
    }

    #[test]
    fn a_gzipped_file_past_the_limit_is_refused_kept_or_read_past() {
        let zeros = gzip(&vec![0u8; 3 << 20]);
        for filter in [None, Some(text_only as Filter)] {
            let mut unpacker = Unpacker::with_limit("zeros.gz", zeros.clone(), 1 << 20).unwrap();
            unpacker.filter = filter;
            assert_eq!(
                unpack_all(&mut unpacker).unwrap_err(),
                "zeros would unpack to more than 1 MiB (the limit on what one archive or file \
                 may unpack to)"
            );
            assert!(unpacker.unpacked_bytes() <= (1 << 20) + 8192);
        }
        // Within the limit: kept, or read past when binary.
        let mut unpacker = Unpacker::with_limit("zeros.gz", zeros, 3 << 20).unwrap();
        unpacker.filter = Some(text_only);
        assert_eq!(
            unpack_all(&mut unpacker).unwrap(),
            [Unpacked::Skipped("zeros".to_owned())]
        );
    }

    #[test]
    fn declared_sizes_past_the_limit_are_refused_before_reading() {
        // A tar member that declares 4 GiB, gzipped: refused at its header.
        let tar = tar_header_only(tar::EntryType::Regular, "big.log", 4 << 30);
        let mut unpacker = Unpacker::open("big.tar.gz", gzip(&tar)).unwrap();
        assert_eq!(
            unpack_all(&mut unpacker).unwrap_err(),
            "big.log would unpack to more than 2 GiB (the limit on what one archive or file \
             may unpack to): it declares 4294967296 bytes"
        );
        // A PAX record of 1 GiB: more than a record may hold.
        let pax = tar_header_only(tar::EntryType::XHeader, "PaxHeaders/a", 1 << 30);
        let mut unpacker = Unpacker::open("pax.tar", pax).unwrap();
        assert_eq!(
            unpack_all(&mut unpacker).unwrap_err(),
            "a tar PAX record of 1073741824 bytes, more than the 1 MiB one may hold"
        );
        // A zip entry whose central record says 0xffff_fff0 bytes.
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file("a.log", stored).unwrap();
        std::io::Write::write_all(&mut zip, b"hello").unwrap();
        let mut bytes = zip.finish().unwrap().into_inner();
        let central = bytes.windows(4).position(|w| w == b"PK\x01\x02").unwrap();
        bytes[central + 24..central + 28].copy_from_slice(&0xffff_fff0u32.to_le_bytes());
        let mut unpacker = Unpacker::open("big.zip", bytes).unwrap();
        assert_eq!(
            unpack_all(&mut unpacker).unwrap_err(),
            "a.log would unpack to more than 2 GiB (the limit on what one archive or file may \
             unpack to): it declares 4294967280 bytes"
        );
    }

    #[test]
    fn many_zip_entries_stop_at_the_limit_in_all() {
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let options = zip::write::SimpleFileOptions::default();
        for k in 0..100 {
            zip.start_file(format!("{k}.bin"), options).unwrap();
            std::io::Write::write_all(&mut zip, &[0u8; 64 << 10]).unwrap();
        }
        let bytes = zip.finish().unwrap().into_inner();
        let mut unpacker = Unpacker::with_limit("bomb.zip", bytes, 1 << 20)
            .unwrap()
            .keeping(text_only);
        let mut skipped = 0;
        let problem = loop {
            match unpacker.advance(u64::MAX) {
                Unpacked::Skipped(_) => skipped += 1,
                Unpacked::Failed(e) => break e.problem,
                other => panic!("{other:?}"),
            }
        };
        // Sixteen entries of 64 KiB fill the limit; the seventeenth would pass it.
        assert_eq!(skipped, 16);
        assert_eq!(
            problem,
            "16.bin would unpack to more than 1 MiB (the limit on what one archive or file may \
             unpack to): it declares 65536 bytes"
        );
    }

    /// The budget counts bytes inflated: a large member comes over several calls, and the
    /// call that ends it gives it whole.
    #[test]
    fn a_budget_reads_a_large_member_in_pieces() {
        let text: Vec<u8> = (0..300_000u32)
            .flat_map(|k| format!("{k}\n").into_bytes())
            .collect();
        let tar = tar_of(&[("a.log", &text), ("b.log", b"two")]);
        let mut unpacker = Unpacker::open("run.tgz", gzip(&tar)).unwrap();
        let mut partials = 0;
        let member = loop {
            let before = unpacker.unpacked_bytes();
            match unpacker.advance(256 << 10) {
                Unpacked::Partial => {
                    partials += 1;
                    assert!(unpacker.unpacked_bytes() - before < (256 << 10) + 8192 + 512);
                }
                Unpacked::Member(member) => break member,
                other => panic!("{other:?}"),
            }
        };
        assert_eq!(
            (member.path.as_str(), member.bytes.len()),
            ("a.log", text.len())
        );
        assert_eq!(member.bytes, text);
        assert!(partials >= text.len() / (256 << 10) - 1, "{partials}");
        assert_eq!(unpacker.next_member().unwrap().unwrap().bytes, b"two");
    }

    #[test]
    fn a_zip_entry_that_inflates_past_its_declared_size_or_checksum_is_refused() {
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file("a.log", stored).unwrap();
        std::io::Write::write_all(&mut zip, b"hello world").unwrap();
        let good = zip.finish().unwrap().into_inner();
        let central = good.windows(4).position(|w| w == b"PK\x01\x02").unwrap();
        let mut small = good.clone();
        small[central + 24..central + 28].copy_from_slice(&5u32.to_le_bytes());
        let mut unpacker = Unpacker::open("small.zip", small).unwrap();
        assert_eq!(
            unpack_all(&mut unpacker).unwrap_err(),
            "a.log: inflates to more than the 5 bytes the archive declares"
        );
        let mut damaged = good;
        let at = damaged
            .windows(11)
            .position(|w| w == b"hello world")
            .unwrap();
        damaged[at] = b'j';
        let mut unpacker = Unpacker::open("damaged.zip", damaged).unwrap();
        assert_eq!(
            unpack_all(&mut unpacker).unwrap_err(),
            "a.log: its checksum does not match (the archive is damaged)"
        );
    }
}
