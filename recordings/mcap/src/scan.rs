//! A bounded, streaming MCAP reader for hostile files (issue #14).
//!
//! The `mcap` crate's readers trust a chunk's `uncompressed_size` and allocate it before decompressing: a
//! flipped byte there aborts the process (`memory allocation of 2360009818253320621 bytes failed`) or
//! spins for minutes. This reader parses the records itself, from a buffered file (never the whole file in
//! memory), and bounds every allocation by the file's own sizes and [`Limits`]:
//!
//! - a record's length must fit in what is left of the file and in [`Limits::max_record`];
//! - a chunk's uncompressed size must be ≤ [`Limits::max_chunk_uncompressed`] and ≤
//!   [`MAX_COMPRESSION_RATIO`] × its compressed size (`none`: equal to it), checked before decompressing;
//!   the decompressor's output is read through `take(uncompressed_size + 1)` into a buffer that grows with
//!   what it actually produces, then its length and CRC are checked;
//! - every string, map and byte field inside a record must fit in that record.
//!
//! A defect whose record framing is intact (a bad chunk: CRC mismatch, undecodable compressed data, a bad
//! inner record) is skipped and reported as a [`Problem::Corrupt`] naming the chunk's byte offset; reading
//! goes on with the next record. A defect in the framing itself ends the scan: a record that runs past the
//! end of the file is [`Problem::Truncated`] when the file does not end with the MCAP magic (a killed
//! recorder), else [`Problem::Corrupt`] (a closed file whose length field was damaged).
//!
//! Self-contained (std, zstd, lz4, crc32fast, thiserror): the recorder's checks, `hmc info`, `hmc report`, the
//! studies and the tests all read through it.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// One recorded message.
#[derive(Debug, Clone)]
pub struct RecordedMessage {
    /// Channel id.
    pub channel: u16,
    /// Per-channel MCAP sequence number written by the recorder.
    pub sequence: u32,
    /// Receive time at the recorder, ns since the UNIX epoch.
    pub log_time: u64,
    /// Simulation time of the payload in ns (`sim_time`), else the receive time.
    pub publish_time: u64,
    /// The payload, as it crossed Zenoh (JSON bytes).
    pub data: Vec<u8>,
}

/// MCAP magic bytes, at the start and the end of a closed file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Largest ratio of uncompressed to compressed chunk size accepted. zstd's densest encoding is an RLE
/// block: a 3-byte block header and one byte for up to 128 KiB (RFC 8878 §3.1.1.2), a ratio ≤ 131072/4 =
/// 32768; LZ4's densest is ≈ 255 (one extra length byte per 255 repeated bytes). A header claiming more
/// cannot be true.
pub const MAX_COMPRESSION_RATIO: u64 = 32_768;

/// Size limits of a read.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Largest record read into memory \[bytes\]. The recorder finishes a chunk at 4 MiB
    /// (`sink::CHUNK_SIZE`) or 0.5 s; one oversized message makes one large chunk. 1 GiB admits any
    /// message the bus could carry while keeping a damaged length field from reserving the machine.
    pub max_record: u64,
    /// Largest uncompressed chunk \[bytes\] (same reasoning).
    pub max_chunk_uncompressed: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_record: 1 << 30, max_chunk_uncompressed: 1 << 30 }
    }
}

/// What is wrong with a file, at which byte offset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Problem {
    /// The file ends inside a record (and does not end with the MCAP magic): a recorder killed mid-write.
    Truncated { offset: u64, detail: String },
    /// The bytes are damaged: a length, a CRC, compressed data or a record does not hold together.
    Corrupt { offset: u64, detail: String },
}

impl Problem {
    /// Byte offset of the record concerned.
    pub fn offset(&self) -> u64 {
        match self {
            Problem::Truncated { offset, .. } | Problem::Corrupt { offset, .. } => *offset,
        }
    }
    /// True for a truncation (file ends early), false for damage.
    pub fn is_truncation(&self) -> bool {
        matches!(self, Problem::Truncated { .. })
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Problem::Truncated { offset, detail } if detail.starts_with("the file ends") => {
                write!(f, "{detail} (offset {offset})")
            }
            Problem::Truncated { offset, detail } => {
                write!(f, "the file ends inside the record at offset {offset} ({detail})")
            }
            // Every corrupt detail names its offset: "chunk at offset N: …", "record at offset N: …".
            Problem::Corrupt { detail, .. } => write!(f, "corrupt {detail}"),
        }
    }
}

/// One record of interest.
#[derive(Debug, Clone)]
pub enum Entry {
    /// A schema (id, name, encoding).
    Schema { id: u16, name: String, encoding: String },
    /// A channel.
    Channel { id: u16, schema_id: u16, topic: String, message_encoding: String },
    /// A message.
    Message(RecordedMessage),
    /// A metadata record.
    Metadata { name: String, metadata: BTreeMap<String, String> },
    /// The footer: the file was closed properly.
    Footer,
}

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const METADATA: u8 = 0x0C;
}

/// A record body being parsed: every field must fit in what is left.
struct Body<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Body<'a> {
    fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = (self.buf.len() - self.pos) as u64;
        if n > left {
            return Err(format!("{what}: {n} bytes declared, {left} left in the record"));
        }
        let s = &self.buf[self.pos..self.pos + n as usize];
        self.pos += n as usize;
        Ok(s)
    }
    fn u16(&mut self, what: &str) -> Result<u16, String> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)?;
        let b = self.take(u64::from(n), what)?;
        String::from_utf8(b.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }
    fn string_map(&mut self, what: &str) -> Result<BTreeMap<String, String>, String> {
        let n = self.u32(what)?;
        let mut inner = Body::new(self.take(u64::from(n), what)?);
        let mut out = BTreeMap::new();
        while inner.pos < inner.buf.len() {
            let k = inner.string(what)?;
            let v = inner.string(what)?;
            if out.insert(k.clone(), v).is_some() {
                return Err(format!("{what}: duplicate key `{k}`"));
            }
        }
        Ok(out)
    }
    fn rest(&mut self) -> &'a [u8] {
        let s = &self.buf[self.pos..];
        self.pos = self.buf.len();
        s
    }
}

/// Parse one record body of interest; `None` for records the readers do not need.
fn parse(opcode: u8, body: &[u8]) -> Result<Option<Entry>, String> {
    let mut b = Body::new(body);
    Ok(Some(match opcode {
        op::SCHEMA => {
            let id = b.u16("schema id")?;
            let name = b.string("schema name")?;
            let encoding = b.string("schema encoding")?;
            let n = b.u32("schema data")?;
            b.take(u64::from(n), "schema data")?;
            Entry::Schema { id, name, encoding }
        }
        op::CHANNEL => {
            let id = b.u16("channel id")?;
            let schema_id = b.u16("channel schema id")?;
            let topic = b.string("channel topic")?;
            let message_encoding = b.string("channel message encoding")?;
            b.string_map("channel metadata")?;
            Entry::Channel { id, schema_id, topic, message_encoding }
        }
        op::MESSAGE => {
            let channel = b.u16("message channel id")?;
            let sequence = b.u32("message sequence")?;
            let log_time = b.u64("message log time")?;
            let publish_time = b.u64("message publish time")?;
            Entry::Message(RecordedMessage { channel, sequence, log_time, publish_time, data: b.rest().to_vec() })
        }
        op::METADATA => {
            let name = b.string("metadata name")?;
            let metadata = b.string_map("metadata map")?;
            Entry::Metadata { name, metadata }
        }
        op::FOOTER => Entry::Footer,
        0x00 => return Err("record with opcode 0x00 (not an MCAP opcode)".into()),
        _ => return Ok(None),
    }))
}

/// Decompress a chunk body, every size checked first. Returns the uncompressed records. `partial`: the
/// body is the start of a chunk cut off by the end of the file (killed recorder): what decompresses is
/// returned, without the length and CRC checks.
fn decompress_chunk(body: &[u8], limits: &Limits, partial: bool) -> Result<Vec<u8>, String> {
    let mut b = Body::new(body);
    let _start = b.u64("chunk start time")?;
    let _end = b.u64("chunk end time")?;
    let size = b.u64("chunk uncompressed size")?;
    let crc = b.u32("chunk CRC")?;
    let compression = b.string("chunk compression")?;
    let n = b.u64("chunk records")?;
    let data = if partial { b.rest() } else { b.take(n, "chunk records")? };
    if partial {
        if size > limits.max_chunk_uncompressed || size > n.saturating_mul(MAX_COMPRESSION_RATIO) {
            return Err(format!("uncompressed size {size} bytes is implausible"));
        }
        let mut out = Vec::new();
        let _ = match compression.as_str() {
            "" => {
                out.extend_from_slice(data);
                Ok(0)
            }
            "zstd" => zstd::stream::read::Decoder::with_buffer(data).and_then(|d| d.take(size).read_to_end(&mut out)),
            "lz4" => lz4::Decoder::new(data).and_then(|d| d.take(size).read_to_end(&mut out)),
            other => return Err(format!("unsupported chunk compression `{other}`")),
        };
        return Ok(out);
    }
    let compressed = data.len() as u64;
    if size > limits.max_chunk_uncompressed {
        return Err(format!(
            "uncompressed size {size} bytes exceeds the limit of {} bytes",
            limits.max_chunk_uncompressed
        ));
    }
    let mut out = Vec::new();
    match compression.as_str() {
        "" => {
            if size != compressed {
                return Err(format!("uncompressed chunk of {compressed} bytes declares {size} bytes"));
            }
            out.extend_from_slice(data);
        }
        "zstd" | "lz4" => {
            if size > compressed.saturating_mul(MAX_COMPRESSION_RATIO) {
                return Err(format!(
                    "uncompressed size {size} bytes is more than {MAX_COMPRESSION_RATIO} × the {compressed} compressed bytes"
                ));
            }
            // Reserve at most what the compressed bytes could plausibly give at a typical ratio; the
            // buffer grows only with bytes the decompressor really produces, never to the header's value.
            out.reserve(size.min(compressed.saturating_mul(16)).min(64 << 20) as usize);
            let read = if compression == "zstd" {
                zstd::stream::read::Decoder::with_buffer(data).and_then(|d| d.take(size + 1).read_to_end(&mut out))
            } else {
                lz4::Decoder::new(data).and_then(|d| d.take(size + 1).read_to_end(&mut out))
            };
            read.map_err(|e| format!("{compression} data do not decompress: {e}"))?;
            if out.len() as u64 != size {
                return Err(format!(
                    "{compression} data decompress to {}{} bytes, the header says {size}",
                    if out.len() as u64 > size { "more than " } else { "" },
                    out.len().min(size as usize)
                ));
            }
        }
        other => return Err(format!("unsupported chunk compression `{other}`")),
    }
    if crc != 0 {
        let got = crc32fast::hash(&out);
        if got != crc {
            return Err(format!("CRC of the uncompressed records is {got:#010x}, the header says {crc:#010x}"));
        }
    }
    Ok(out)
}

struct OpenChunk {
    offset: u64,
    data: Vec<u8>,
    pos: usize,
    /// The start of a chunk cut off by the end of the file: its last record may be incomplete.
    partial: bool,
}

/// Streams the records of interest out of an MCAP file; see the module documentation.
pub struct Scanner {
    reader: BufReader<File>,
    /// Offset of the next top-level record.
    pos: u64,
    len: u64,
    /// The file ends with the MCAP magic (the recorder closed it).
    closed: bool,
    limits: Limits,
    chunk: Option<OpenChunk>,
    done: bool,
    /// Damaged parts skipped so far (framing intact, content not).
    pub skipped: Vec<Problem>,
    /// Why the scan ended before the footer, if it did.
    pub stopped: Option<Problem>,
    /// The footer was reached.
    pub footer: bool,
}

/// Why a file cannot be scanned at all.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// It cannot be opened or read.
    #[error("cannot read recording {path}: {source}")]
    Io { path: String, source: std::io::Error },
    /// It is not an MCAP file.
    #[error("{path} is not an MCAP file ({why})")]
    NotMcap { path: String, why: String },
}

impl Scanner {
    /// Open `path` with the default [`Limits`].
    pub fn open(path: &Path) -> Result<Self, OpenError> {
        Self::open_with(path, Limits::default())
    }

    /// Open `path`: a regular file that starts with the MCAP magic.
    pub fn open_with(path: &Path, limits: Limits) -> Result<Self, OpenError> {
        let p = path.display().to_string();
        let io = |source| OpenError::Io { path: p.clone(), source };
        let file = File::open(path).map_err(io)?;
        let meta = file.metadata().map_err(io)?;
        if !meta.is_file() {
            // A device or FIFO (`/dev/zero`, `/dev/full`) has no length to bound a read by.
            return Err(OpenError::NotMcap { path: p, why: "not a regular file".into() });
        }
        let len = meta.len();
        let mut reader = BufReader::with_capacity(1 << 16, file);
        let mut head = [0u8; 8];
        let got = read_up_to(&mut reader, &mut head).map_err(io)?;
        if got < 8 || &head != MAGIC {
            return Err(OpenError::NotMcap {
                path: p,
                why: format!("it does not start with the MCAP magic bytes; {len} bytes"),
            });
        }
        let mut closed = false;
        if len >= 16 {
            let mut tail = [0u8; 8];
            reader.seek(SeekFrom::Start(len - 8)).map_err(io)?;
            closed = read_up_to(&mut reader, &mut tail).map_err(io)? == 8 && &tail == MAGIC;
            reader.seek(SeekFrom::Start(8)).map_err(io)?;
        }
        Ok(Self {
            reader,
            pos: 8,
            len,
            closed,
            limits,
            chunk: None,
            done: false,
            skipped: Vec::new(),
            stopped: None,
            footer: false,
        })
    }

    /// File size \[bytes\].
    pub fn file_len(&self) -> u64 {
        self.len
    }

    fn stop(&mut self, p: Problem) -> Option<Entry> {
        self.done = true;
        self.stopped = Some(p);
        None
    }

    fn framing(&self, offset: u64, detail: String) -> Problem {
        if self.closed {
            Problem::Corrupt { offset, detail: format!("record at offset {offset}: {detail}") }
        } else {
            Problem::Truncated { offset, detail }
        }
    }

    /// The next record of interest; `None` at the footer, at the end of the file or at a defect that ends
    /// the scan (then [`Scanner::stopped`] says which).
    pub fn next_entry(&mut self) -> Option<Entry> {
        loop {
            if let Some(c) = &mut self.chunk {
                if c.pos >= c.data.len() {
                    self.chunk = None;
                    continue;
                }
                let at = c.pos;
                let left = c.data.len() - at;
                let res = (|| {
                    if left < 9 {
                        return Err(format!("{left} stray bytes after the last record"));
                    }
                    let opcode = c.data[at];
                    let mut l = [0u8; 8];
                    l.copy_from_slice(&c.data[at + 1..at + 9]);
                    let n = u64::from_le_bytes(l);
                    if n > (left - 9) as u64 {
                        return Err(format!("record length {n} exceeds the {} bytes left", left - 9));
                    }
                    c.pos = at + 9 + n as usize;
                    match opcode {
                        op::FOOTER | op::CHUNK | op::HEADER => Err(format!("opcode {opcode:#04x} inside a chunk")),
                        _ => parse(opcode, &c.data[at + 9..c.pos]),
                    }
                })();
                match res {
                    Ok(Some(e)) => return Some(e),
                    Ok(None) => continue,
                    Err(_) if c.partial => {
                        // The incomplete last record of a cut-off chunk: the truncation is reported already.
                        self.chunk = None;
                        continue;
                    }
                    Err(detail) => {
                        let offset = c.offset;
                        self.chunk = None;
                        self.skipped.push(Problem::Corrupt {
                            offset,
                            detail: format!("chunk at offset {offset}: byte {at} of its records: {detail}"),
                        });
                        continue;
                    }
                }
            }
            if self.done {
                return None;
            }
            let offset = self.pos;
            let left = self.len.saturating_sub(offset);
            if left == 0 {
                if self.closed {
                    return self.stop(Problem::Corrupt {
                        offset,
                        detail: format!("file: no footer before the end at offset {offset}"),
                    });
                }
                return self.stop(Problem::Truncated { offset, detail: "the file ends before the MCAP footer".into() });
            }
            let mut head = [0u8; 9];
            match read_up_to(&mut self.reader, &mut head) {
                Ok(9) => {}
                Ok(n) => {
                    let p = self.framing(offset, format!("only {n} of the 9 bytes of a record header"));
                    return self.stop(p);
                }
                Err(e) => {
                    return self
                        .stop(Problem::Corrupt { offset, detail: format!("file: read error at offset {offset}: {e}") })
                }
            }
            let opcode = head[0];
            let mut l = [0u8; 8];
            l.copy_from_slice(&head[1..]);
            let n = u64::from_le_bytes(l);
            let room = left - 9;
            if n > room {
                let p = self
                    .framing(offset, format!("opcode {opcode:#04x}, length {n} bytes, but only {room} bytes follow"));
                if opcode == op::CHUNK && p.is_truncation() && room <= self.limits.max_record {
                    // A killed recorder's last chunk: recover the records that decompress from its start.
                    let mut body = Vec::new();
                    if (&mut self.reader).take(room).read_to_end(&mut body).is_ok() {
                        if let Ok(data) = decompress_chunk(&body, &self.limits, true) {
                            self.chunk = Some(OpenChunk { offset, data, pos: 0, partial: true });
                        }
                    }
                    self.pos = self.len;
                    self.done = true;
                    self.stopped = Some(p);
                    continue;
                }
                return self.stop(p);
            }
            self.pos = offset + 9 + n;
            let wanted =
                matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE | op::CHUNK | op::METADATA | op::FOOTER | 0x00);
            if !wanted {
                // Indexes, statistics, attachments, summary records: not needed, not read.
                if let Err(e) = self.reader.seek_relative(n as i64) {
                    return self.stop(Problem::Corrupt {
                        offset,
                        detail: format!("file: seek error at offset {offset}: {e}"),
                    });
                }
                continue;
            }
            if n > self.limits.max_record {
                return self.stop(Problem::Corrupt {
                    offset,
                    detail: format!(
                        "record at offset {offset}: length {n} bytes exceeds the limit of {} bytes",
                        self.limits.max_record
                    ),
                });
            }
            let mut body = Vec::new();
            match (&mut self.reader).take(n).read_to_end(&mut body) {
                Ok(k) if k as u64 == n => {}
                Ok(k) => {
                    let p = self.framing(offset, format!("{k} of {n} bytes readable"));
                    return self.stop(p);
                }
                Err(e) => {
                    return self
                        .stop(Problem::Corrupt { offset, detail: format!("file: read error at offset {offset}: {e}") })
                }
            }
            if opcode == op::CHUNK {
                match decompress_chunk(&body, &self.limits, false) {
                    Ok(data) => self.chunk = Some(OpenChunk { offset, data, pos: 0, partial: false }),
                    Err(detail) => self
                        .skipped
                        .push(Problem::Corrupt { offset, detail: format!("chunk at offset {offset}: {detail}") }),
                }
                continue;
            }
            match parse(opcode, &body) {
                Ok(Some(Entry::Footer)) => {
                    self.footer = true;
                    self.done = true;
                    return Some(Entry::Footer);
                }
                Ok(Some(e)) => return Some(e),
                Ok(None) => continue,
                Err(detail) => {
                    self.skipped
                        .push(Problem::Corrupt { offset, detail: format!("record at offset {offset}: {detail}") });
                    if opcode == 0x00 {
                        // Not a record boundary at all: the framing is lost.
                        self.done = true;
                        self.stopped = self.skipped.pop();
                        return None;
                    }
                }
            }
        }
    }
}

impl Iterator for Scanner {
    type Item = Entry;
    fn next(&mut self) -> Option<Entry> {
        self.next_entry()
    }
}

/// Read until `buf` is full or the reader ends; the number of bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk_body(size: u64, compression: &str, data: &[u8]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&0u64.to_le_bytes());
        b.extend_from_slice(&0u64.to_le_bytes());
        b.extend_from_slice(&size.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        b.extend_from_slice(&(compression.len() as u32).to_le_bytes());
        b.extend_from_slice(compression.as_bytes());
        b.extend_from_slice(&(data.len() as u64).to_le_bytes());
        b.extend_from_slice(data);
        b
    }

    fn decompress_chunk_(body: &[u8], l: &Limits) -> Result<Vec<u8>, String> {
        decompress_chunk(body, l, false)
    }

    #[test]
    fn a_chunk_claiming_more_than_its_bytes_can_hold_is_refused_before_decompressing() {
        let z = zstd::encode_all(&b"hello hello hello"[..], 3).unwrap();
        let l = Limits::default();
        assert_eq!(decompress_chunk_(&chunk_body(17, "zstd", &z), &l).unwrap(), b"hello hello hello");
        for size in [1u64 << 31, 1 << 50, u64::MAX] {
            let e = decompress_chunk_(&chunk_body(size, "zstd", &z), &l).unwrap_err();
            assert!(e.contains("exceeds the limit") || e.contains("more than"), "{size}: {e}");
        }
        // Within the ratio but not what the data hold: decompressed and refused on the length.
        let e = decompress_chunk_(&chunk_body(1000, "zstd", &z), &l).unwrap_err();
        assert!(e.contains("decompress to 17 bytes, the header says 1000"), "{e}");
        let e = decompress_chunk_(&chunk_body(5, "zstd", &z), &l).unwrap_err();
        assert!(e.contains("more than 5"), "{e}");
        let e = decompress_chunk_(&chunk_body(4, "", b"abc"), &l).unwrap_err();
        assert!(e.contains("declares 4"), "{e}");
        let mut body = chunk_body(17, "zstd", &z);
        let n = body.len();
        body.truncate(n - 3);
        assert!(decompress_chunk_(&body, &l).unwrap_err().contains("left in the record"));
    }
}
