//! The index of a finished bag: its channels, the log time of every message and the metadata
//! records, read from the summary section and the message indexes without decompressing a
//! chunk ([`Bag::index`]).
//!
//! A replay needs the bag's clock before its first tick; reading it from the index saves a
//! pass that decompresses the whole bag (for a bag of VLP-16 clouds, about 0.15 s per 40 MB).
//! The index is what the writer said it wrote: the chunks themselves are checked (CRC,
//! records) only when their messages are read.

use crate::error::BagError;
use crate::reader::{Bag, ChannelInfo, MAGIC, Messages, RECORD_PREFIX, parse, record_at};
use mcap::records::{self, Record, op};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Body of a footer record: summary start, summary offset start, CRC, bytes.
const FOOTER_BODY: usize = 8 + 8 + 4;

/// A channel of a bag and when its messages were logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndexedChannel {
    /// The channel.
    pub channel: Arc<ChannelInfo>,
    /// The log time of each of its messages, ns, ascending.
    pub log_times: Vec<u64>,
}

/// What the summary section of a finished bag says it holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagIndex {
    /// Chunks.
    pub chunks: usize,
    /// The channels with messages or defined in the summary, by channel id.
    pub channels: Vec<IndexedChannel>,
    /// The metadata records: name and key/value pairs.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

/// What the summary section lists.
#[derive(Default)]
struct SummaryRecords {
    statistics: Option<records::Statistics>,
    chunks: Vec<records::ChunkIndex>,
    metadata: Vec<records::MetadataIndex>,
}

impl Bag {
    /// The index of this bag, from its summary section and message indexes, nothing
    /// decompressed.
    ///
    /// `Ok(None)` when the bag has no usable index: it is unfinished, it has no summary or no
    /// statistics record, or the message indexes do not account for every message the
    /// statistics count (messages outside chunks, or indexes not written). Then
    /// [`Bag::messages`] is the way to read it. An index that points outside the file or at
    /// the wrong kind of record, or that lists a log time outside the span its chunk index
    /// gives the chunk's messages, is [`BagError::Corrupted`] (a replay paced by such a time
    /// would wait for it: one damaged `/clock` entry of `u64::MAX` ns is 584 years away).
    pub fn index(&self) -> Result<Option<BagIndex>, BagError> {
        if !self.is_complete() {
            return Ok(None);
        }
        let buf = self.bytes();
        let corrupted = |what: &'static str, offset: usize, reason: String| BagError::Corrupted {
            path: self.path().to_path_buf(),
            what,
            offset: offset as u64,
            reason,
        };
        let footer_at = buf
            .len()
            .checked_sub(MAGIC.len() + RECORD_PREFIX + FOOTER_BODY)
            .ok_or_else(|| corrupted("footer", 0, "file too short for a footer".to_owned()))?;
        let footer = match expect(buf, footer_at, op::FOOTER) {
            Ok(Record::Footer(footer)) => footer,
            Ok(_) => return Err(corrupted("footer", footer_at, "not a footer".to_owned())),
            Err(reason) => return Err(corrupted("footer", footer_at, reason)),
        };
        let Ok(summary_start) = usize::try_from(footer.summary_start) else {
            return Err(corrupted(
                "footer",
                footer_at,
                "summary start beyond the file".to_owned(),
            ));
        };
        if summary_start == 0 {
            return Ok(None);
        }
        let mut table = self.messages();
        let mut summary = SummaryRecords::default();
        let mut pos = summary_start;
        while pos < footer_at {
            let (opcode, body) = record_at(buf, pos).ok_or_else(|| {
                corrupted("summary", pos, "record runs past the footer".to_owned())
            })?;
            let at = pos;
            pos += RECORD_PREFIX + body.len();
            if !matches!(
                opcode,
                op::SCHEMA | op::CHANNEL | op::STATISTICS | op::CHUNK_INDEX | op::METADATA_INDEX
            ) {
                continue;
            }
            match parse(opcode, body).map_err(|reason| corrupted("summary", at, reason))? {
                Record::Statistics(statistics) => summary.statistics = Some(statistics),
                Record::ChunkIndex(chunk) => summary.chunks.push(chunk),
                Record::MetadataIndex(metadata) => summary.metadata.push(metadata),
                record => Messages::take(&mut table, record)
                    .map_err(|reason| corrupted("summary", at, reason))?,
            }
        }
        let Some(statistics) = summary.statistics else {
            return Ok(None);
        };
        if statistics.chunk_count as usize != summary.chunks.len() {
            return Ok(None);
        }
        let mut times: BTreeMap<u16, Vec<u64>> = BTreeMap::new();
        for chunk in &summary.chunks {
            for (&id, &offset) in &chunk.message_index_offsets {
                let at = usize::try_from(offset).unwrap_or(usize::MAX);
                let index = match expect(buf, at, op::MESSAGE_INDEX) {
                    Ok(Record::MessageIndex(index)) if index.channel_id == id => index,
                    Ok(_) => {
                        return Err(corrupted(
                            "message index",
                            at,
                            format!("not the index of channel {id} that the chunk index names"),
                        ));
                    }
                    Err(reason) => return Err(corrupted("message index", at, reason)),
                };
                let span = chunk.message_start_time..=chunk.message_end_time;
                if let Some(entry) = index.records.iter().find(|e| !span.contains(&e.log_time)) {
                    return Err(corrupted(
                        "message index",
                        at,
                        format!(
                            "log time {} ns outside its chunk's messages ({}..={} ns)",
                            entry.log_time,
                            span.start(),
                            span.end()
                        ),
                    ));
                }
                times
                    .entry(id)
                    .or_default()
                    .extend(index.records.iter().map(|entry| entry.log_time));
            }
        }
        let counted = |id: &u16| statistics.channel_message_counts.get(id).copied();
        let indexed: u64 = times.values().map(|t| t.len() as u64).sum();
        if indexed != statistics.message_count
            || times
                .iter()
                .any(|(id, t)| counted(id) != Some(t.len() as u64))
        {
            return Ok(None);
        }
        let channels = times
            .into_iter()
            .map(|(id, mut log_times)| {
                let channel = table.channel(id).ok_or_else(|| {
                    corrupted(
                        "summary",
                        summary_start,
                        format!("messages are indexed on channel {id}, which it does not define"),
                    )
                })?;
                log_times.sort_unstable();
                Ok(IndexedChannel {
                    channel: Arc::clone(channel),
                    log_times,
                })
            })
            .collect::<Result<_, BagError>>()?;
        let metadata = summary
            .metadata
            .iter()
            .map(|index| {
                let at = usize::try_from(index.offset).unwrap_or(usize::MAX);
                match expect(buf, at, op::METADATA) {
                    Ok(Record::Metadata(records::Metadata { name, metadata })) => {
                        Ok((name, metadata))
                    }
                    Ok(_) => Err(corrupted("metadata record", at, "not metadata".to_owned())),
                    Err(reason) => Err(corrupted("metadata record", at, reason)),
                }
            })
            .collect::<Result<_, BagError>>()?;
        Ok(Some(BagIndex {
            chunks: summary.chunks.len(),
            channels,
            metadata,
        }))
    }
}

/// The record at `pos` of `buf`, parsed, if it is one of `opcode`.
fn expect(buf: &[u8], pos: usize, opcode: u8) -> Result<Record<'static>, String> {
    match record_at(buf, pos) {
        None => Err("runs past the end of the file".to_owned()),
        Some((found, _)) if found != opcode => {
            Err(format!("record of opcode {found:#04x}, not {opcode:#04x}"))
        }
        Some((_, body)) => parse(opcode, body),
    }
}
