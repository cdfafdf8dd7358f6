//! Damaged logs: a log that comes back from another machine may have any of
//! its bytes wrong. Whatever is done to a real log (bytes flipped, cut off,
//! a range cut out, garbage inserted, a huge value in a length field, with
//! or without the CRCs that catch most of it, with the CRCs made right again
//! after a length inside a chunk was changed), `smcplan check` and
//! `smcplan render` end with exit 0, 1 or 2, never a panic or a signal, and
//! exit 2 names the file; `Log::from_bytes` returns.

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::RngSeed;
use smcplan::log::{Log, LogError, RECORD_LIMIT};
use std::ops::Range;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

/// MCAP opcodes (the MCAP specification's record types).
const HEADER: u8 = 0x01;
const FOOTER: u8 = 0x02;
const SCHEMA: u8 = 0x03;
const CHANNEL: u8 = 0x04;
const CHUNK: u8 = 0x06;
const ATTACHMENT: u8 = 0x09;
const ATTACHMENT_INDEX: u8 = 0x0a;
const METADATA: u8 = 0x0c;
const METADATA_INDEX: u8 = 0x0d;
const DATA_END: u8 = 0x0f;

/// A small real log: the reach-strip world run by the binary, read once.
fn real_log() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let log = dir.path().join("reach-strip.mcap");
        let world = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/worlds/expect/reach-strip.toml"
        );
        let out = Command::new(env!("CARGO_BIN_EXE_smcplan"))
            .arg("run")
            .arg(world)
            .arg("--log")
            .arg(&log)
            .current_dir(dir.path())
            .output()
            .expect("smcplan runs");
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read(&log).expect("the log")
    })
}

/// A top-level record of an MCAP file: where it starts, its opcode and the
/// length of its body.
#[derive(Debug, Clone, Copy)]
struct RecordAt {
    at: usize,
    opcode: u8,
    len: usize,
}

/// The top-level records of an undamaged file, from the header to the footer.
fn records(bytes: &[u8]) -> Vec<RecordAt> {
    let mut out = vec![];
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let opcode = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8 bytes")) as usize;
        out.push(RecordAt { at, opcode, len });
        at += 9 + len;
        if opcode == FOOTER {
            break;
        }
    }
    out
}

/// The log with every CRC set to 0 (chunks, attachments, data and summary
/// sections), as a writer that computes none would leave it: damage then
/// reaches the parsers behind the CRC checks.
fn without_crcs(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for r in records(bytes) {
        let body = r.at + 9;
        let crc_at = match r.opcode {
            CHUNK => body + 24,
            ATTACHMENT => body + r.len - 4,
            DATA_END => body,
            FOOTER => body + 16,
            _ => continue,
        };
        out[crc_at..crc_at + 4].copy_from_slice(&[0; 4]);
    }
    out
}

/// CRC-32 (IEEE), as MCAP uses it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A zstd frame of stored (uncompressed) blocks holding `content`.
fn stored_zstd_frame(content: &[u8]) -> Vec<u8> {
    // The magic number, a frame header without content size or checksum,
    // and a 128 KiB window (the largest block).
    let mut frame = vec![0x28, 0xb5, 0x2f, 0xfd, 0x00, 7 << 3];
    let blocks: Vec<&[u8]> = if content.is_empty() {
        vec![content]
    } else {
        content.chunks(128 * 1024).collect()
    };
    for (i, block) in blocks.iter().enumerate() {
        // Block header: last-block bit, type 0 (raw), size.
        let header = (block.len() << 3) | usize::from(i + 1 == blocks.len());
        frame.extend_from_slice(&header.to_le_bytes()[..3]);
        frame.extend_from_slice(block);
    }
    frame
}

/// The real log with every chunk's data rewritten as a zstd frame of stored
/// blocks: the same records, but those inside the chunks lie open in the
/// file, so their length fields can be damaged (and the CRCs made right
/// again). The summary's offsets are left as they were; a linear reader
/// does not use them.
struct Stored {
    bytes: Vec<u8>,
    /// Each chunk's uncompressed CRC field and its records' range.
    chunks: Vec<(usize, Range<usize>)>,
    /// The length field of each record inside a chunk, with its chunk.
    lengths: Vec<(usize, usize)>,
    /// Where the data end record starts.
    data_end: usize,
}

fn stored() -> &'static Stored {
    static STORED: OnceLock<Stored> = OnceLock::new();
    STORED.get_or_init(|| {
        let bytes = real_log();
        let top = records(bytes);
        let body = |r: &RecordAt| &bytes[r.at + 9..r.at + 9 + r.len];
        // Every record in file order, those inside chunks in place of the chunks.
        let mut reader = mcap::sans_io::LinearReader::new();
        let mut yielded: Vec<(u8, Vec<u8>)> = vec![];
        let mut rest = bytes;
        while let Some(event) = reader.next_event() {
            match event.expect("the real log reads") {
                mcap::sans_io::LinearReadEvent::ReadRequest(need) => {
                    let n = need.min(rest.len());
                    reader.insert(n).copy_from_slice(&rest[..n]);
                    reader.notify_read(n);
                    rest = &rest[n..];
                }
                mcap::sans_io::LinearReadEvent::Record { opcode, data } => {
                    yielded.push((opcode, data.to_vec()))
                }
            }
        }
        let mut yielded = yielded.into_iter().peekable();
        let mut out = bytes[..8].to_vec();
        let mut stored = Stored {
            bytes: vec![],
            chunks: vec![],
            lengths: vec![],
            data_end: 0,
        };
        for (t, r) in top.iter().enumerate() {
            if r.opcode != CHUNK {
                let (opcode, data) = yielded.next().expect("a record");
                assert!(opcode == r.opcode && data == body(r), "record {t}");
                if r.opcode == DATA_END {
                    stored.data_end = out.len();
                }
                out.extend_from_slice(&bytes[r.at..r.at + 9 + r.len]);
                continue;
            }
            // The chunk's records: up to the next top-level record.
            let next = top.get(t + 1).map(|n| (n.opcode, body(n)));
            let mut content = vec![];
            let mut offsets = vec![];
            while let Some((opcode, data)) = yielded.peek() {
                if next == Some((*opcode, data.as_slice())) {
                    break;
                }
                offsets.push(content.len() + 1);
                content.push(*opcode);
                content.extend_from_slice(&(data.len() as u64).to_le_bytes());
                content.extend_from_slice(data);
                yielded.next();
            }
            // Times, uncompressed size and CRC, "zstd", compressed size.
            let header = &bytes[r.at + 9..r.at + 9 + 44];
            assert_eq!(&header[28..36], b"\x04\0\0\0zstd", "a zstd chunk");
            let uncompressed = u64::from_le_bytes(header[16..24].try_into().expect("8"));
            assert_eq!(uncompressed, content.len() as u64, "chunk {t}");
            let frame = stored_zstd_frame(&content);
            out.push(CHUNK);
            out.extend_from_slice(&(44 + frame.len() as u64).to_le_bytes());
            let crc_at = out.len() + 24;
            out.extend_from_slice(&header[..36]);
            out.extend_from_slice(&(frame.len() as u64).to_le_bytes());
            let frame_at = out.len();
            out.extend_from_slice(&frame);
            // The records start after the frame header and first block header.
            let start = frame_at + 9;
            let chunk = stored.chunks.len();
            stored.chunks.push((crc_at, start..start + content.len()));
            for o in offsets {
                // Within the first block: the chunks of a small log are
                // well under 128 KiB.
                assert!(o + 8 <= 128 * 1024);
                stored.lengths.push((chunk, start + o));
            }
        }
        out.extend_from_slice(&bytes[bytes.len() - 8..]);
        assert!(stored.data_end > 0 && !stored.lengths.is_empty());
        stored.bytes = out;
        fix_data_crc(&mut stored.bytes, stored.data_end);
        stored
    })
}

/// Sets the data section's CRC to what the bytes before it hash to.
fn fix_data_crc(bytes: &mut [u8], data_end: usize) {
    let crc = crc32(&bytes[..data_end]);
    bytes[data_end + 9..data_end + 13].copy_from_slice(&crc.to_le_bytes());
}

/// The stored-chunk log with a huge `value` in the length field of the
/// `which`-th record inside a chunk: with every CRC made right again (so
/// only the length bound can refuse it), or with none.
fn huge_inner_length(which: usize, value: u64, zero_crcs: bool) -> Vec<u8> {
    let s = stored();
    let mut out = s.bytes.clone();
    let (chunk, at) = s.lengths[which];
    out[at..at + 8].copy_from_slice(&value.to_le_bytes());
    if zero_crcs {
        return without_crcs(&out);
    }
    let (crc_at, range) = s.chunks[chunk].clone();
    let crc = crc32(&out[range]);
    out[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
    fix_data_crc(&mut out, s.data_end);
    out
}

/// Where a huge value goes.
#[derive(Debug, Clone, Copy)]
enum LengthField {
    /// A record's length (u64).
    Record,
    /// A chunk's uncompressed size (u64): what it decompresses to.
    ChunkUncompressed,
    /// A chunk's compressed size (u64).
    ChunkCompressed,
    /// The length (u32) of a record's first string.
    FirstString,
    /// The length (u64) of a record inside a chunk.
    InsideChunk,
}

/// One way of damaging a file.
#[derive(Debug, Clone)]
enum Damage {
    /// Bytes set to other values at random offsets.
    Flips(Vec<(Index, u8)>),
    /// The file cut off.
    Truncate(Index),
    /// A range cut out.
    CutOut(Index, usize),
    /// Garbage inserted.
    Insert(Index, Vec<u8>),
    /// A huge value written into a length field of a record.
    HugeLength(Index, LengthField, u64),
}

fn damage() -> impl Strategy<Value = Damage> {
    let huge = prop_oneof![
        Just(u64::MAX),
        Just(1u64 << 63),
        // ASCII in a length field, as a misread record gives.
        Just(0x3535_3535_3535_3535),
        Just(RECORD_LIMIT as u64 + 1),
        any::<u64>(),
    ];
    // A length inside a chunk is what made the crate abort; it gets more cases.
    let field = prop_oneof![
        1 => Just(LengthField::Record),
        1 => Just(LengthField::ChunkUncompressed),
        1 => Just(LengthField::ChunkCompressed),
        1 => Just(LengthField::FirstString),
        2 => Just(LengthField::InsideChunk),
    ];
    prop_oneof![
        2 => proptest::collection::vec((any::<Index>(), any::<u8>()), 1..6).prop_map(Damage::Flips),
        1 => any::<Index>().prop_map(Damage::Truncate),
        1 => (any::<Index>(), 1usize..2000).prop_map(|(i, n)| Damage::CutOut(i, n)),
        1 => (
            any::<Index>(),
            proptest::collection::vec(any::<u8>(), 1..100)
        )
            .prop_map(|(i, g)| Damage::Insert(i, g)),
        3 => (any::<Index>(), field, huge).prop_map(|(i, f, v)| Damage::HugeLength(i, f, v)),
    ]
}

/// Where the first string of a record of this type starts in its body.
fn first_string(opcode: u8) -> Option<usize> {
    match opcode {
        HEADER | METADATA => Some(0),
        SCHEMA => Some(2),
        CHANNEL => Some(4),
        ATTACHMENT | METADATA_INDEX => Some(16),
        ATTACHMENT_INDEX => Some(40),
        _ => None,
    }
}

/// The real log, with its CRCs or without, damaged.
fn damaged(zero_crcs: bool, damage: &Damage) -> Vec<u8> {
    if let Damage::HugeLength(which, LengthField::InsideChunk, value) = damage {
        let which = which.index(stored().lengths.len());
        return huge_inner_length(which, *value, zero_crcs);
    }
    if zero_crcs {
        apply(&without_crcs(real_log()), damage)
    } else {
        apply(real_log(), damage)
    }
}

fn apply(bytes: &[u8], damage: &Damage) -> Vec<u8> {
    let mut out = bytes.to_vec();
    match damage {
        Damage::Flips(flips) => {
            for (at, value) in flips {
                let at = at.index(out.len());
                // Never the same value: every flip changes the file.
                out[at] = if out[at] == *value { !value } else { *value };
            }
        }
        Damage::Truncate(at) => out.truncate(at.index(bytes.len())),
        Damage::CutOut(at, n) => {
            let at = at.index(out.len());
            out.drain(at..(at + n).min(out.len()));
        }
        Damage::Insert(at, garbage) => {
            let at = at.index(out.len() + 1);
            out.splice(at..at, garbage.iter().copied());
        }
        Damage::HugeLength(which, field, value) => {
            let all = records(bytes);
            let chosen: Vec<(RecordAt, usize, bool)> = match field {
                LengthField::Record => all.iter().map(|r| (*r, r.at + 1, true)).collect(),
                LengthField::ChunkUncompressed | LengthField::ChunkCompressed => all
                    .iter()
                    .filter(|r| r.opcode == CHUNK)
                    .map(|r| {
                        let body = r.at + 9;
                        let compression =
                            u32::from_le_bytes(out[body + 28..body + 32].try_into().expect("4"));
                        match field {
                            LengthField::ChunkUncompressed => (*r, body + 16, true),
                            _ => (*r, body + 32 + compression as usize, true),
                        }
                    })
                    .collect(),
                LengthField::FirstString => all
                    .iter()
                    .filter_map(|r| first_string(r.opcode).map(|s| (*r, r.at + 9 + s, false)))
                    .collect(),
                LengthField::InsideChunk => unreachable!("damaged() writes these"),
            };
            let (_, at, wide) = chosen[which.index(chosen.len())];
            if wide {
                out[at..at + 8].copy_from_slice(&value.to_le_bytes());
            } else {
                // At least 2 GiB: far more than any record holds.
                let value = (*value as u32) | 1 << 31;
                out[at..at + 4].copy_from_slice(&value.to_le_bytes());
            }
        }
    }
    out
}

/// Whether `Log::from_bytes`'s error names the file.
fn names(e: &LogError, path: &Path) -> bool {
    e.to_string().contains(&path.display().to_string())
}

/// Runs `smcplan ARGS` and checks how it ended: exit 0, 1 or 2, no signal,
/// no panic, the file named on exit 2.
fn ends_well(args: &[&str], file: &Path, cwd: &Path) -> Result<(), TestCaseError> {
    let out = Command::new(env!("CARGO_BIN_EXE_smcplan"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("smcplan runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let code = out.status.code();
    prop_assert!(
        matches!(code, Some(0..=2)),
        "{args:?}: ended with {:?}: {stderr}",
        out.status
    );
    prop_assert!(
        !stderr.contains("panicked") && !stdout.contains("panicked"),
        "{args:?}: {stderr}"
    );
    if code == Some(2) {
        prop_assert!(
            stderr.contains(&file.display().to_string()),
            "{args:?}: exit 2 without the file's name: {stderr}"
        );
    }
    Ok(())
}

#[test]
fn the_undamaged_log_reads_with_and_without_crcs() {
    let path = Path::new("reach-strip.mcap");
    for bytes in [
        real_log().to_vec(),
        without_crcs(real_log()),
        stored().bytes.clone(),
        without_crcs(&stored().bytes),
    ] {
        let log = Log::from_bytes(path, &bytes).expect("a complete log");
        assert!(log.verdict().expect("a verdict").satisfied());
    }
}

#[test]
fn huge_lengths_are_refused_before_anything_is_allocated() {
    let path = Path::new("huge.mcap");
    let bytes = real_log();
    let chunk = records(bytes)
        .into_iter()
        .find(|r| r.opcode == CHUNK)
        .expect("a chunk");
    let body = chunk.at + 9;
    for crcs in [true, false] {
        let base = if crcs {
            bytes.to_vec()
        } else {
            without_crcs(bytes)
        };
        for (at, value) in [
            (chunk.at + 1, 0x3535_3535_3535_3535u64),
            (chunk.at + 1, RECORD_LIMIT as u64 + 1),
            (body + 16, u64::MAX),
            (body + 16, RECORD_LIMIT as u64 + 1),
        ] {
            let mut damaged = base.clone();
            damaged[at..at + 8].copy_from_slice(&value.to_le_bytes());
            match Log::from_bytes(path, &damaged) {
                Err(e @ LogError::Corrupt { .. }) => assert!(names(&e, path), "{e}"),
                // A chunk's stated uncompressed size without its CRC is only
                // a count the decompressor is held to.
                Err(e) if !crcs => assert!(names(&e, path), "{e}"),
                Ok(_) if !crcs && at == body + 16 => {}
                other => panic!("{value} at {at} (CRCs {crcs}): {other:?}"),
            }
        }
    }
    // A record inside a chunk, the chunk's CRC right: only the bound refuses it.
    for value in [u64::MAX, 0x3535_3535_3535_3535, RECORD_LIMIT as u64 + 1] {
        for which in [0, 1, 5] {
            let e = Log::from_bytes(path, &huge_inner_length(which, value, false))
                .expect_err("refused");
            assert!(
                e.to_string().contains("exceeds limit") && names(&e, path),
                "{e}"
            );
        }
    }
    // A string that states 4 GiB − 1 bytes: the attachment's name.
    let attachment = records(bytes)
        .into_iter()
        .find(|r| r.opcode == ATTACHMENT)
        .expect("an attachment");
    let mut damaged = bytes.to_vec();
    let at = attachment.at + 9 + 16;
    damaged[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = Log::from_bytes(path, &damaged).expect_err("refused");
    assert!(e.to_string().contains("4294967295-byte string"), "{e}");
}

/// The fixed configuration of a property: its case count and seed (so the
/// suite is the same on every run), no regression files, a short shrink.
fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(1024, 37))]

    /// The library on a damaged log: an answer or an error naming the file,
    /// never a panic; and the same for the verdict of what it read.
    #[test]
    fn reading_a_damaged_log_returns(zero_crcs in any::<bool>(), damage in damage()) {
        let damaged = damaged(zero_crcs, &damage);
        let path = Path::new("damaged.mcap");
        match Log::from_bytes(path, &damaged) {
            Ok(log) => {
                if let Err(e) = log.verdict() {
                    prop_assert!(names(&e, path), "{e}");
                }
            }
            Err(e) => prop_assert!(names(&e, path), "{e}"),
        }
    }
}

proptest! {
    #![proptest_config(config(48, 6))]

    /// The binary on a damaged log: `check` and `render` end with 0, 1 or 2.
    #[test]
    fn check_and_render_survive_a_damaged_log(zero_crcs in any::<bool>(), damage in damage()) {
        let dir = tempfile::tempdir().expect("temporary directory");
        let file = dir.path().join("damaged.mcap");
        std::fs::write(&file, damaged(zero_crcs, &damage)).expect("write");
        let name = file.to_str().expect("a UTF-8 path");
        let figure = dir.path().join("damaged.svg");
        ends_well(&["check", name], &file, dir.path())?;
        ends_well(
            &["render", name, "-o", figure.to_str().expect("a UTF-8 path")],
            &file,
            dir.path(),
        )?;
    }
}
