//! The campaign's result file (`validate --json` / `--out`), and the merge
//! of shard files into the file of the whole campaign.
//!
//! A shard of a campaign (`validate --shard I/N`) runs the trials whose
//! index is I−1 modulo N and writes the same file with only those records
//! and their summary. Shard files come back from other machines, so the
//! merge trusts nothing in them: every file must hold the same campaign
//! (world, mission, settings), the shards must be exactly 1..N of one N,
//! each record must belong to its shard and carry its trial's seed, the
//! indices must be exactly 0..trials, each shard file must match its
//! checksum, and each shard's summary must be the summary of its records. Then the merged file is the whole campaign's,
//! byte for byte: its summary is recomputed from the records, as the
//! unsharded run computes it.

use super::{lowest, summarize, trial_seed, Summary, TrialRecord};
use crate::shard::Shard;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A run log written by `--keep-worst`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeptLog {
    /// The trial's index.
    pub index: usize,
    /// Where its MCAP log was written.
    pub log: String,
}

/// What `smcplan validate` writes: the campaign's settings, its summary and
/// one record per trial, and nothing that depends on the machine or on
/// `--jobs`, so that the same campaign gives the same bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// The world's name.
    pub world: String,
    /// The world file, as given.
    pub world_file: String,
    /// ψ as written in the world file.
    pub mission: String,
    /// The campaign's settings (trials, seed, plan file, the uncertainty
    /// model, execution options, `keep_worst`): equal in every shard.
    pub campaign: serde_json::Value,
    /// `I/N` when this file holds one shard's trials; `None` for the whole.
    pub shard: Option<String>,
    /// The summary of `records`.
    pub summary: Summary,
    /// `--require P`, if given.
    pub require: Option<f64>,
    /// Whether the rate's lower bound met `require`.
    pub passed: Option<bool>,
    /// The trials, by index.
    pub records: Vec<TrialRecord>,
    /// CRC-32 of the file's JSON with this field 0 ([`CampaignFile::sealed`]):
    /// a file damaged on its way back from a cluster is refused even where
    /// the damage still parses.
    pub crc32: u32,
    /// The logs of the lowest-ρ trials (`--keep-worst`), lowest first.
    pub kept_logs: Vec<KeptLog>,
    /// The figure of ρ, if one was drawn.
    pub plot: Option<String>,
    /// The rounds of `--repair`, when it ran; the records and summary are
    /// then the last round's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repair: Option<Vec<super::repair::Round>>,
}

impl CampaignFile {
    /// The campaign's trial count and seed, from its settings.
    fn trials_and_seed(&self) -> Result<(usize, u64), String> {
        let get = |key: &str| {
            self.campaign
                .get(key)
                .and_then(serde_json::Value::as_u64)
                .ok_or_else(|| format!("`campaign.{key}` is missing or not a whole number"))
        };
        let trials =
            usize::try_from(get("trials")?).map_err(|_| "`campaign.trials` is too large")?;
        Ok((trials, get("seed")?))
    }

    /// How many lowest-ρ logs the campaign keeps.
    fn keep_worst(&self) -> usize {
        self.campaign
            .get("keep_worst")
            .and_then(serde_json::Value::as_u64)
            .map_or(0, |k| k as usize)
    }
}

impl CampaignFile {
    /// The CRC-32 of the file in compact JSON with `crc32` set to 0. It
    /// detects damage, not tampering: a campaign file is data, not a signature.
    pub fn checksum(&self) -> u32 {
        let unsealed = CampaignFile {
            crc32: 0,
            ..self.clone()
        };
        // Numbers, strings, lists and JSON values always serialise.
        let bytes = serde_json::to_vec(&unsealed).expect("a campaign file serialises");
        crc32fast::hash(&bytes)
    }

    /// The file with its checksum set, as it is written.
    pub fn sealed(self) -> CampaignFile {
        let crc32 = self.checksum();
        CampaignFile { crc32, ..self }
    }
}

/// One shard file given to the merge: where it came from (for errors) and
/// what it holds.
pub struct ShardFile {
    /// The path, as the user wrote it.
    pub name: String,
    /// Its contents, parsed.
    pub file: CampaignFile,
}

/// Parses a campaign or shard file, saying what is wrong with it.
pub fn parse(text: &[u8]) -> Result<CampaignFile, String> {
    serde_json::from_slice(text)
        .map_err(|e| format!("not a campaign file of `smcplan validate` ({e})"))
}

/// Combines shard files into the whole campaign's file (the caller sets
/// `plot` when it draws the figure). An `Err` names the file at fault.
pub fn merge(shards: &[ShardFile]) -> Result<CampaignFile, String> {
    let first = shards.first().ok_or("give at least one shard file")?;
    for s in shards {
        if s.file.checksum() != s.file.crc32 {
            return Err(format!(
                "{}: its contents do not match its checksum (`crc32`): the file is damaged",
                s.name
            ));
        }
    }
    let (trials, seed) = first
        .file
        .trials_and_seed()
        .map_err(|e| format!("{}: {e}", first.name))?;
    let mut by_shard: BTreeMap<usize, &ShardFile> = BTreeMap::new();
    let mut count = None;
    for s in shards {
        let f = &s.file;
        same_campaign(first, s)?;
        let shard: Shard = match &f.shard {
            Some(text) => text
                .parse()
                .map_err(|e| format!("{}: `shard`: {e}", s.name))?,
            None => Shard::WHOLE,
        };
        match count {
            None => count = Some(shard.count()),
            Some(n) if n != shard.count() => {
                return Err(format!(
                    "{}: shard {shard} is of {} shards, {} is of {n}",
                    s.name,
                    shard.count(),
                    first.name
                ))
            }
            Some(_) => {}
        }
        if let Some(other) = by_shard.insert(shard.index(), s) {
            return Err(format!(
                "{}: shard {shard} is also in {}; give each shard once",
                s.name, other.name
            ));
        }
        check_records(s, shard, trials, seed)?;
    }
    // `count` is set: `shards` is not empty.
    let count = count.unwrap_or(1);
    let missing: Vec<String> = (1..=count)
        .filter(|i| !by_shard.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "shard{} {} missing: the campaign has {count} shards",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        ));
    }
    let mut records: Vec<TrialRecord> =
        shards.iter().flat_map(|s| s.file.records.clone()).collect();
    records.sort_by_key(|r| r.index);
    if records.len() != trials || records.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(format!(
            "the shards hold {} records for a campaign of {trials} trials; every trial must be in exactly one shard",
            records.len()
        ));
    }
    let summary = summarize(&records);
    let kept_logs = kept_logs(shards, &records, first.file.keep_worst())?;
    Ok(CampaignFile {
        world: first.file.world.clone(),
        world_file: first.file.world_file.clone(),
        mission: first.file.mission.clone(),
        campaign: first.file.campaign.clone(),
        shard: None,
        passed: first.file.require.map(|p| summary.interval.low >= p),
        require: first.file.require,
        summary,
        records,
        crc32: 0,
        kept_logs,
        plot: None,
        repair: None,
    }
    .sealed())
}

/// `s` holds the same campaign as `first`.
fn same_campaign(first: &ShardFile, s: &ShardFile) -> Result<(), String> {
    let (a, b) = (&first.file, &s.file);
    let differs = if a.world != b.world || a.world_file != b.world_file {
        Some("world")
    } else if a.mission != b.mission {
        Some("mission")
    } else if a.campaign != b.campaign {
        Some("campaign settings")
    } else if a.require != b.require {
        Some("--require")
    } else {
        None
    };
    match differs {
        Some(what) => Err(format!(
            "{}: its {what} differ from {}'s: these are shards of different campaigns",
            s.name, first.name
        )),
        None => Ok(()),
    }
}

/// The records of shard file `s` belong to `shard` of a campaign of
/// `trials` trials seeded `seed`, and its summary is theirs.
fn check_records(s: &ShardFile, shard: Shard, trials: usize, seed: u64) -> Result<(), String> {
    for r in &s.file.records {
        if r.index >= trials || !shard.holds(r.index) {
            return Err(format!(
                "{}: trial {} is not in shard {shard} of a campaign of {trials} trials",
                s.name, r.index
            ));
        }
        if r.seed != trial_seed(seed, r.index) {
            return Err(format!(
                "{}: trial {} has seed {}, not the campaign's {}",
                s.name,
                r.index,
                r.seed,
                trial_seed(seed, r.index)
            ));
        }
    }
    if summarize(&s.file.records) != s.file.summary {
        return Err(format!(
            "{}: its summary is not the summary of its records: the file is damaged",
            s.name
        ));
    }
    Ok(())
}

/// The whole campaign's kept logs: the `k` lowest-ρ trials of all records,
/// each kept by the shard it ran in (a shard keeps its own `k` lowest, which
/// hold every one of the whole's `k` lowest that it ran).
fn kept_logs(
    shards: &[ShardFile],
    records: &[TrialRecord],
    k: usize,
) -> Result<Vec<KeptLog>, String> {
    let kept: BTreeMap<usize, &KeptLog> = shards
        .iter()
        .flat_map(|s| s.file.kept_logs.iter())
        .map(|l| (l.index, l))
        .collect();
    lowest(records, k)
        .into_iter()
        .map(|r| {
            kept.get(&r.index).map(|l| (*l).clone()).ok_or_else(|| {
                format!(
                    "trial {} is among the {k} lowest ρ but no shard kept its log",
                    r.index
                )
            })
        })
        .collect()
}
