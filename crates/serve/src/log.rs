//! The event log: every accepted input, appended and made durable before it is acknowledged.
//!
//! `DIR/events.log` is a sequence of frames `[length: u32 LE][crc32 of payload: u32 LE]
//! [payload: JSON]`. [`EventLog::append`] writes one frame and `fsync`s it (`sync_data`)
//! before returning, so an input the service answered 2xx for survives `kill -9` and power
//! loss. [`EventLog::open`] reads every frame back; a *last* frame that is incomplete or fails
//! its checksum is the trace of a crash during a write that was never acknowledged: it is
//! reported, cut off the file, and never replayed. A bad frame followed by good ones is not a
//! torn write but damage, and opening fails rather than guessing.

use crate::ServeError;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Largest payload accepted in a frame (a guard against reading a garbage length).
const MAX_FRAME: u32 = 16 << 20;

/// What was cut off the end of the log at open.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TornTail {
    /// Byte offset where the good records end.
    pub offset: u64,
    /// Bytes removed.
    pub bytes: u64,
    /// Why the tail was not a record.
    pub why: String,
}

/// What [`EventLog::open`] finds.
pub struct Opened {
    /// The log, ready to append.
    pub log: EventLog,
    /// The payloads of its records, in order.
    pub records: Vec<Vec<u8>>,
    /// What was cut off a torn end, if anything.
    pub torn: Option<TornTail>,
}

/// An open event log.
pub struct EventLog {
    file: File,
    path: PathBuf,
    records: u64,
}

impl EventLog {
    /// The records of `dir/events.log` without changing the file (offline replay): a torn
    /// tail is left in place and reported.
    pub fn read(dir: &Path) -> Result<(Vec<Vec<u8>>, Option<TornTail>), ServeError> {
        let path = dir.join("events.log");
        let bytes = std::fs::read(&path).map_err(|e| ServeError::io(&path, e))?;
        let (payloads, good_end, why) =
            frames(&bytes).map_err(|(offset, problem)| ServeError::CorruptLog {
                path: path.clone(),
                offset,
                problem,
            })?;
        let torn = why.map(|why| TornTail {
            offset: good_end as u64,
            bytes: (bytes.len() - good_end) as u64,
            why,
        });
        Ok((payloads, torn))
    }

    /// Opens (or creates) `dir/events.log`, cutting a torn tail off the file.
    pub fn open(dir: &Path) -> Result<Opened, ServeError> {
        std::fs::create_dir_all(dir).map_err(|e| ServeError::io(dir, e))?;
        let path = dir.join("events.log");
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(|e| ServeError::io(&path, e))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)
            .map_err(|e| ServeError::io(&path, e))?;
        let (payloads, good_end, torn_why) =
            frames(&bytes).map_err(|(offset, why)| ServeError::CorruptLog {
                path: path.clone(),
                offset,
                problem: why,
            })?;
        let torn = torn_why.map(|why| TornTail {
            offset: good_end as u64,
            bytes: (bytes.len() - good_end) as u64,
            why,
        });
        if torn.is_some() {
            file.set_len(good_end as u64)
                .and_then(|_| file.sync_all())
                .map_err(|e| ServeError::io(&path, e))?;
        }
        file.seek(SeekFrom::End(0))
            .map_err(|e| ServeError::io(&path, e))?;
        let records = payloads.len() as u64;
        Ok(Opened {
            log: EventLog {
                file,
                path,
                records,
            },
            records: payloads,
            torn,
        })
    }

    /// Appends one record and makes it durable; returns its 0-based sequence number.
    pub fn append(&mut self, payload: &[u8]) -> Result<u64, ServeError> {
        let len = u32::try_from(payload.len())
            .ok()
            .filter(|&l| l <= MAX_FRAME)
            .ok_or_else(|| ServeError::io(&self.path, "record too large"))?;
        let mut frame = Vec::with_capacity(payload.len() + 8);
        frame.extend_from_slice(&len.to_le_bytes());
        frame.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        frame.extend_from_slice(payload);
        self.file
            .write_all(&frame)
            .and_then(|_| self.file.sync_data())
            .map_err(|e| ServeError::io(&self.path, e))?;
        self.records += 1;
        Ok(self.records - 1)
    }

    /// Records in the log.
    pub fn len(&self) -> u64 {
        self.records
    }

    /// Whether the log has no record.
    pub fn is_empty(&self) -> bool {
        self.records == 0
    }
}

/// The payloads, the end of the last good frame and, if the bytes after it are a torn
/// frame, why; `Err((offset, why))` for a bad frame that is not the last.
#[allow(clippy::type_complexity)]
fn frames(bytes: &[u8]) -> Result<(Vec<Vec<u8>>, usize, Option<String>), (u64, String)> {
    let mut out = Vec::new();
    let mut at = 0usize;
    while at < bytes.len() {
        let rest = &bytes[at..];
        if rest.len() < 8 {
            return Ok((
                out,
                at,
                Some(format!("{} bytes of a frame header", rest.len())),
            ));
        }
        let len = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let crc = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]);
        let end = 8 + len as usize;
        if len > MAX_FRAME || rest.len() < end {
            if len > MAX_FRAME && rest.len() >= 8 + MAX_FRAME as usize {
                return Err((at as u64, format!("frame length {len} is impossible")));
            }
            return Ok((
                out,
                at,
                Some(format!(
                    "frame of {len} bytes with {} present",
                    rest.len() - 8
                )),
            ));
        }
        let payload = &rest[8..end];
        if crc32fast::hash(payload) != crc {
            if at + end == bytes.len() {
                return Ok((out, at, Some("the last frame fails its checksum".into())));
            }
            return Err((at as u64, "a frame fails its checksum".into()));
        }
        out.push(payload.to_vec());
        at += end;
    }
    Ok((out, at, None))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_survive_reopening_and_a_torn_tail_is_cut() {
        let d = tempfile::tempdir().expect("tmp");
        {
            let Opened {
                mut log,
                records: old,
                torn,
            } = EventLog::open(d.path()).expect("open");
            assert!(old.is_empty() && torn.is_none());
            assert_eq!(log.append(b"{\"a\":1}").expect("append"), 0);
            assert_eq!(log.append(b"{\"b\":2}").expect("append"), 1);
        }
        let path = d.path().join("events.log");
        let good = std::fs::metadata(&path).expect("meta").len();
        // A crash in the middle of a third write: header and half a payload.
        let mut f = OpenOptions::new().append(true).open(&path).expect("f");
        f.write_all(&20u32.to_le_bytes()).expect("w");
        f.write_all(&7u32.to_le_bytes()).expect("w");
        f.write_all(b"{\"c\":").expect("w");
        drop(f);
        let (read_only, _) = EventLog::read(d.path()).expect("read");
        assert_eq!(read_only.len(), 2);
        assert!(
            std::fs::metadata(&path).expect("meta").len() > good,
            "read changes nothing"
        );
        let Opened {
            mut log,
            records: recs,
            torn,
        } = EventLog::open(d.path()).expect("reopen");
        assert_eq!(recs, vec![b"{\"a\":1}".to_vec(), b"{\"b\":2}".to_vec()]);
        let torn = torn.expect("torn tail reported");
        assert_eq!(torn.offset, good);
        assert_eq!(torn.bytes, 13);
        assert_eq!(std::fs::metadata(&path).expect("meta").len(), good);
        assert_eq!(log.append(b"{\"c\":3}").expect("append"), 2);
        drop(log);
        let o = EventLog::open(d.path()).expect("reopen");
        let (recs, torn) = (o.records, o.torn);
        assert_eq!(recs.len(), 3);
        assert!(torn.is_none());
    }

    #[test]
    fn a_flipped_byte_is_torn_at_the_end_and_damage_before_it() {
        let d = tempfile::tempdir().expect("tmp");
        {
            let mut log = EventLog::open(d.path()).expect("open").log;
            log.append(b"first").expect("a");
            log.append(b"second").expect("a");
        }
        let path = d.path().join("events.log");
        let mut bytes = std::fs::read(&path).expect("read");
        let last = bytes.len() - 1;
        bytes[last] ^= 1;
        std::fs::write(&path, &bytes).expect("write");
        let o = EventLog::open(d.path()).expect("open");
        let (recs, torn) = (o.records, o.torn);
        assert_eq!(recs, vec![b"first".to_vec()]);
        assert!(torn.expect("torn").why.contains("checksum"));
        // Damage in the first of two frames is not a torn write.
        {
            let mut log = EventLog::open(d.path()).expect("open").log;
            log.append(b"again").expect("a");
        }
        let mut bytes = std::fs::read(&path).expect("read");
        bytes[9] ^= 1;
        std::fs::write(&path, &bytes).expect("write");
        assert!(matches!(
            EventLog::open(d.path()),
            Err(ServeError::CorruptLog { offset: 0, .. })
        ));
    }
}
