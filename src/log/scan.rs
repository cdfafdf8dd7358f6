//! One pass over the records of an MCAP file that may be damaged or come
//! from another machine (a cluster's shard, a colleague's run). The mcap
//! crate trusts the lengths a file states: a damaged length field made it
//! reserve exabytes and abort the process. Here no length read from the file
//! makes the reader allocate more than [`RECORD_LIMIT`] (records, chunks,
//! what a chunk decompresses to) or more than the record holds (strings),
//! and every CRC the file carries is checked (chunks before their records
//! are used, the data and summary sections, attachments), so a damaged file
//! is an error that names it, never a crash.

use super::LogError;
use mcap::read::ChannelAccumulator;
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{Channel, McapError};
use std::path::Path;
use std::sync::Arc;

/// The longest record a log may hold, and the most one chunk may
/// decompress to (256 MiB). Bounding by the file's size would not do: a
/// chunk decompresses to several times its compressed size. A run log's
/// chunks close at [`super::writer::CHUNK_BYTES`] (1 MiB) of messages, and
/// its largest records are the embedded plan and the plan's scene message,
/// which grow with the plan (a few hundred KiB for a team of four); no plan
/// the planner can solve for comes near 256 MiB, and an allocation of that
/// size is one a machine survives.
pub const RECORD_LIMIT: usize = 256 * 1024 * 1024;

/// What a log's reader needs from one record.
pub(super) enum Item<'a> {
    /// An attachment: its name and bytes.
    Attachment { name: String, data: &'a [u8] },
    /// A metadata record.
    Metadata(mcap::records::Metadata),
    /// A message, linked to its channel.
    Message {
        channel: Arc<Channel<'static>>,
        sequence: u32,
        data: &'a [u8],
    },
}

/// The reader's options: the length bound and every CRC check.
fn options() -> LinearReaderOptions {
    LinearReaderOptions::default()
        .with_record_length_limit(RECORD_LIMIT)
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true)
}

/// Reads every record of `bytes` in file order (the records inside chunks
/// in place of the chunks) and hands attachments, metadata and messages to
/// `visit`. Schemas and channels are linked as the crate's message stream
/// links them; those after the data end record (the summary's copies) are
/// not checked again. `path` names the file in errors.
pub(super) fn scan(
    path: &Path,
    bytes: &[u8],
    mut visit: impl FnMut(Item<'_>) -> Result<(), LogError>,
) -> Result<(), LogError> {
    let corrupt = |message: String| LogError::Corrupt {
        path: path.to_path_buf(),
        message,
    };
    let mut reader = LinearReader::new_with_options(options());
    let mut links = ChannelAccumulator::default();
    let mut past_data_end = false;
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| corrupt(e.to_string()))? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                strings_fit(opcode, data).map_err(corrupt)?;
                let record =
                    mcap::parse_record(opcode, data).map_err(|e| corrupt(e.to_string()))?;
                let linked: Result<(), McapError> = match record {
                    Record::DataEnd(_) => {
                        past_data_end = true;
                        Ok(())
                    }
                    Record::Schema { header, data } if !past_data_end => {
                        links.add_schema_from_slice(header, &data)
                    }
                    Record::Channel(channel) if !past_data_end => links.add_channel(channel),
                    Record::Attachment { header, data, .. } => {
                        visit(Item::Attachment {
                            name: header.name,
                            data: &data,
                        })?;
                        Ok(())
                    }
                    Record::Metadata(m) => {
                        visit(Item::Metadata(m))?;
                        Ok(())
                    }
                    Record::Message { header, data } => match links.get(header.channel_id) {
                        Some(channel) => {
                            visit(Item::Message {
                                channel,
                                sequence: header.sequence,
                                data: &data,
                            })?;
                            Ok(())
                        }
                        None => Err(McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        )),
                    },
                    _ => Ok(()),
                };
                linked.map_err(|e| corrupt(e.to_string()))?;
            }
        }
    }
    Ok(())
}

/// A record's fields up to its last string, as the crate parses them.
#[derive(Clone, Copy)]
enum Field {
    /// Fixed-size fields of this many bytes.
    Skip(usize),
    /// A string: its length (u32), then its bytes.
    Str,
    /// A map of strings to strings: its length in bytes (u32), then pairs.
    StrMap,
    /// A map of fixed-size pairs of this many bytes: its length (u32), then pairs.
    FixedMap(usize),
}

/// The string-bearing layout of each record type (none for the others).
fn layout(opcode: u8) -> &'static [Field] {
    use Field::{FixedMap, Skip, Str, StrMap};
    match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Skip(2), Str, Str],
        op::CHANNEL => &[Skip(4), Str, Str, StrMap],
        op::CHUNK => &[Skip(28), Str],
        op::CHUNK_INDEX => &[Skip(32), FixedMap(10), Skip(8), Str],
        op::ATTACHMENT => &[Skip(16), Str, Str],
        op::ATTACHMENT_INDEX => &[Skip(40), Str, Str],
        op::METADATA => &[Str, StrMap],
        op::METADATA_INDEX => &[Skip(16), Str],
        _ => &[],
    }
}

/// Checks that every string of a record fits in the record: the crate's
/// parser reserves a string's stated length (up to 4 GiB) before reading
/// it. A record that ends before a string's length field is left to the
/// parser, which reports it without a large allocation.
fn strings_fit(opcode: u8, body: &[u8]) -> Result<(), String> {
    let u32_at = |at: usize| {
        body.get(at..at.checked_add(4)?)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    // The end of the string at `at`, or `None` when the record ends first.
    let string = |at: usize| -> Result<Option<usize>, String> {
        let Some(len) = u32_at(at) else {
            return Ok(None);
        };
        let left = body.len() - (at + 4);
        if len > left {
            return Err(format!(
                "a record (opcode {opcode:#04x}) states a {len}-byte string with {left} bytes left in it"
            ));
        }
        Ok(Some(at + 4 + len))
    };
    let mut at = 0;
    for field in layout(opcode) {
        match *field {
            Field::Skip(n) => at += n,
            Field::Str => match string(at)? {
                Some(end) => at = end,
                None => return Ok(()),
            },
            Field::StrMap => {
                let Some(len) = u32_at(at) else {
                    return Ok(());
                };
                at += 4;
                let start = at;
                while at - start < len {
                    for _ in 0..2 {
                        match string(at)? {
                            Some(end) => at = end,
                            None => return Ok(()),
                        }
                    }
                }
            }
            Field::FixedMap(pair) => {
                let Some(len) = u32_at(at) else {
                    return Ok(());
                };
                at += 4 + len.div_ceil(pair) * pair;
            }
        }
        if at > body.len() {
            return Ok(());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &[u8]) -> Vec<u8> {
        let mut out = (s.len() as u32).to_le_bytes().to_vec();
        out.extend_from_slice(s);
        out
    }

    #[test]
    fn strings_that_fit_pass_and_an_overlong_one_is_refused() {
        let mut metadata = string(b"smcplan.run");
        let pairs = [string(b"world"), string(b"cross-2")].concat();
        metadata.extend_from_slice(&(pairs.len() as u32).to_le_bytes());
        metadata.extend_from_slice(&pairs);
        assert_eq!(strings_fit(op::METADATA, &metadata), Ok(()));
        // The map's first key states 4 GiB − 1.
        let mut long = metadata.clone();
        let key = 4 + 11 + 4;
        long[key..key + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let err = strings_fit(op::METADATA, &long).expect_err("refused");
        assert!(err.contains("4294967295-byte string"), "{err}");
        // The record's name states one byte more than the record has.
        let mut name = metadata.clone();
        name[..4].copy_from_slice(&(metadata.len() as u32 - 3).to_le_bytes());
        assert!(strings_fit(op::METADATA, &name).is_err());
        // Cut inside the name: refused; before its length ends: left to the parser.
        assert!(strings_fit(op::METADATA, &metadata[..6]).is_err());
        assert_eq!(strings_fit(op::METADATA, &metadata[..3]), Ok(()));
        assert_eq!(strings_fit(op::MESSAGE, &[0xff; 40]), Ok(()));
    }

    #[test]
    fn a_chunk_index_is_walked_past_its_offsets_map() {
        let mut index = vec![0u8; 32];
        index.extend_from_slice(&20u32.to_le_bytes());
        index.extend_from_slice(&[0; 20]);
        index.extend_from_slice(&[0; 8]);
        index.extend_from_slice(&string(b"zstd"));
        index.extend_from_slice(&[0; 16]);
        assert_eq!(strings_fit(op::CHUNK_INDEX, &index), Ok(()));
        let at = 32 + 4 + 20 + 8;
        index[at..at + 4].copy_from_slice(&1000u32.to_le_bytes());
        assert!(strings_fit(op::CHUNK_INDEX, &index).is_err());
    }
}
