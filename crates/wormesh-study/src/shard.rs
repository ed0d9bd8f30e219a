//! Sharded sweeps: a sweep split into `N` shards that run apart (the tasks of a cluster's
//! job array, docs/cluster.md), and their merge into exactly what one run would have
//! written.
//!
//! Shard `K` of `N` owns the grid's rows `i` with `i mod N = K - 1` (round robin): the
//! shards get the same number of rows give or take one, and each a spread of the whole
//! grid, so that an expensive corner of the grid (large amplitudes, slow rapier runs) is
//! shared rather than given to one shard. It writes `OUT/shard-K-of-N/sweep.csv` (its rows,
//! with their grid indices) and `run.json` (the sweep's settings, the grid, the shard), so
//! that the shards of a sweep share one `--out` without touching each other's files, and a
//! rerun of a shard resumes from its finished rows. [`merge`] checks that every shard is
//! there, finished, whole and made with the same settings, then writes `sweep.csv`, the
//! map and a `run.json` with the settings of the un-sharded sweep: a later un-sharded run
//! into the same folder finds every row done.
//!
//! ```
//! use wormesh_study::shard::Shard;
//!
//! let s = Shard::parse("2/4", &|_| None).unwrap();
//! assert_eq!(s.rows(10).collect::<Vec<_>>(), [1, 5, 9]);
//! // The index from the batch system, counted from 0 (`sbatch --array=0-3`).
//! let env = |v: &str| (v == "SLURM_ARRAY_TASK_ID").then(|| "3".to_string());
//! assert_eq!(Shard::parse("SLURM_ARRAY_TASK_ID+1/4", &env).unwrap().folder(), "shard-4-of-4");
//! ```

use crate::error::StudyError;
use crate::outputs::{differences, Rerun, RunFolder, RunRecord, Status, RECORD};
use crate::sweep::{self, Param, SweepResult, MAX_GRID, MAX_STEPS};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wormesh_export::summary::Provenance;

/// Most shards of one sweep.
pub const MAX_SHARDS: usize = 10_000;

/// The keys a shard's record adds to the sweep's settings: its grid, its map's title and
/// which shard it is.
const SHARD_KEYS: [&str; 3] = ["grid", "map", "shard"];

/// One shard of a sweep: `index` (from 1) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    index: usize,
    count: usize,
}

/// How `--shard` is written, for its errors.
const GRAMMAR: &str = "K/N (e.g. 2/4: the second of four shards) or VAR/N, VAR+1/N (K from the environment variable VAR, e.g. SLURM_ARRAY_TASK_ID/4; add +1 for an array counted from 0)";

/// A whole number `text` for `field`, in `1..=max`.
fn whole(field: &str, text: &str, max: usize, allowed: &str) -> Result<usize, StudyError> {
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err(StudyError::Invalid(format!(
            "`{field}` = {text:?} is not a whole number"
        )));
    }
    // All digits: only too large a number fails to parse.
    match text.parse::<usize>() {
        Ok(v) if (1..=max).contains(&v) => Ok(v),
        _ => Err(StudyError::out_of_range(field, text, allowed)),
    }
}

/// An environment variable's name: a letter or `_`, then letters, digits and `_`.
fn is_variable(name: &str) -> bool {
    let mut c = name.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Shard {
    /// Shard `index` (from 1) of `count`: `count` in `1..=MAX_SHARDS`, `index` in
    /// `1..=count`.
    pub fn new(index: usize, count: usize) -> Result<Self, StudyError> {
        if !(1..=MAX_SHARDS).contains(&count) {
            return Err(StudyError::out_of_range(
                "--shard: N",
                count,
                &format!("1..={MAX_SHARDS}"),
            ));
        }
        if !(1..=count).contains(&index) {
            return Err(StudyError::out_of_range(
                "--shard: K",
                index,
                &format!("1..={count}"),
            ));
        }
        Ok(Self { index, count })
    }

    /// Parses `--shard`: `K/N` with K counted from 1, or `VAR/N` / `VAR+M/N`, K the value
    /// of the environment variable VAR (plus M: `+1` for an array index counted from 0),
    /// read by `env`; a leading `$` on VAR is allowed (`'$SLURM_ARRAY_TASK_ID/16'`).
    /// Every error names `--shard`, the value and what is allowed.
    pub fn parse(s: &str, env: &dyn Fn(&str) -> Option<String>) -> Result<Self, StudyError> {
        let field = format!("--shard {s}");
        let bad = || StudyError::Invalid(format!("`{field}` is not {GRAMMAR}"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n) = (k.trim(), n.trim());
        if k.is_empty() {
            return Err(bad());
        }
        let count = whole(
            &format!("{field}: N"),
            n,
            MAX_SHARDS,
            &format!("1..={MAX_SHARDS}"),
        )?;
        let allowed = format!("1..={count} (shards count from 1)");
        if k.bytes().all(|b| b.is_ascii_digit()) {
            let index = whole(&format!("{field}: K"), k, count, &allowed)?;
            return Ok(Self { index, count });
        }
        let k = k.strip_prefix('$').unwrap_or(k);
        let (var, plus) = match k.split_once('+') {
            Some((var, m)) => (var, Some(m)),
            None => (k, None),
        };
        if !is_variable(var) {
            return Err(bad());
        }
        let offset = match plus {
            Some(m) if !m.is_empty() && m.bytes().all(|b| b.is_ascii_digit()) => m
                .parse::<usize>()
                .ok()
                .filter(|&m| m <= MAX_SHARDS)
                .ok_or_else(|| {
                    StudyError::out_of_range(
                        &format!("{field}: M"),
                        m,
                        &format!("0..={MAX_SHARDS}"),
                    )
                })?,
            Some(_) => return Err(bad()),
            None => 0,
        };
        let value = env(var).ok_or_else(|| {
            StudyError::Invalid(format!(
                "`{field}`: the environment variable {var} is not set (it holds the array index in an array job; outside one give K as a number)"
            ))
        })?;
        let value = value.trim();
        if value.is_empty() || !value.bytes().all(|b| b.is_ascii_digit()) {
            return Err(StudyError::Invalid(format!(
                "`{field}`: {var} = {value:?} is not a whole number"
            )));
        }
        let index = value
            .parse::<usize>()
            .ok()
            .and_then(|v| v.checked_add(offset))
            .filter(|v| (1..=count).contains(v))
            .ok_or_else(|| {
                let hint = if value == "0" && offset == 0 {
                    format!("; an array counted from 0 takes {var}+1/{count}")
                } else {
                    String::new()
                };
                StudyError::out_of_range(
                    &format!("{field}: K ({var} = {value})"),
                    if offset > 0 {
                        format!("{value}+{offset}")
                    } else {
                        value.to_string()
                    },
                    &format!("{allowed}{hint}"),
                )
            })?;
        Ok(Self { index, count })
    }

    /// [`Shard::parse`] with the index's variable read from this process's environment.
    pub fn parse_env(s: &str) -> Result<Self, StudyError> {
        Self::parse(s, &|var| std::env::var(var).ok())
    }

    /// The shard's number, from 1.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The number of shards.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether this shard runs the row of grid index `row` (round robin: `row mod N = K - 1`).
    pub fn owns(&self, row: usize) -> bool {
        row % self.count == self.index - 1
    }

    /// The grid indices this shard runs on a grid of `total` gaits, in order.
    pub fn rows(&self, total: usize) -> impl Iterator<Item = usize> {
        (self.index - 1..total).step_by(self.count)
    }

    /// The number of rows this shard runs on a grid of `total` gaits.
    pub fn len(&self, total: usize) -> usize {
        (total + self.count - self.index) / self.count
    }

    /// The shard's folder inside the sweep's output folder: `shard-K-of-N`.
    pub fn folder(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// The shard whose folder is named `name`, None for any other name.
    pub fn of_folder(name: &str) -> Option<Self> {
        let (k, n) = name.strip_prefix("shard-")?.split_once("-of-")?;
        let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
        if !digits(k) || !digits(n) || k.starts_with('0') || n.starts_with('0') {
            return None;
        }
        Self::new(k.parse().ok()?, n.parse().ok()?).ok()
    }

    /// Adds to a sweep's `settings` what the shard's record holds beside them: the grid's
    /// values (`params`), the map's title (the base `gait`'s name, the `source`'s label)
    /// and the shard.
    pub(crate) fn mark(&self, settings: &mut Value, params: &[Param], gait: &str, source: &str) {
        let grid: Vec<Value> = params
            .iter()
            .map(|p| json!({ "name": p.name, "values": p.values }))
            .collect();
        if let Value::Object(map) = settings {
            map.insert("grid".into(), Value::Array(grid));
            map.insert("map".into(), json!({ "gait": gait, "engine": source }));
            map.insert(
                "shard".into(),
                json!({ "index": self.index, "count": self.count }),
            );
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A merge of a sweep's shards (or of an optimisation's restarts,
/// [`crate::optimise::merge`]).
#[derive(Debug, Clone)]
pub struct Merge {
    /// The folder holding the shards' folders (`shard-K-of-N`): the sharded run's `--out`.
    pub dir: PathBuf,
    /// Where the merged files go (a sweep's sweep.csv, map.png / map.svg; run.json).
    pub out: PathBuf,
    /// Replace the results of another run in `out`.
    pub force: bool,
    /// What asked for it.
    pub provenance: Provenance,
}

impl Merge {
    /// Claims `out` for the merge's `command` with the shards' common `settings` (the
    /// version they record is dropped: the claim records this one's), replacing an earlier
    /// merge's files.
    pub(crate) fn claim(
        &self,
        command: &str,
        mut settings: Value,
    ) -> Result<RunFolder, StudyError> {
        if let Value::Object(map) = &mut settings {
            map.remove("wormesh");
        }
        RunFolder::claim(
            &self.out,
            command,
            settings,
            self.provenance.clone(),
            Rerun::Replace,
            self.force,
        )
    }
}

/// A merged sweep.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The shards merged.
    pub shards: usize,
    /// The sweep, as one run would have left it.
    pub sweep: SweepResult,
}

/// A list of at most 10 items, then how many more.
fn list(items: &[String]) -> String {
    let mut text = items
        .iter()
        .take(10)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > 10 {
        text.push_str(&format!(" and {} more", items.len() - 10));
    }
    text
}

/// The shards' folders of a `command` run in `dir` by shard; refused unless they are one
/// complete split.
fn shard_folders(dir: &Path, command: &str) -> Result<BTreeMap<Shard, PathBuf>, StudyError> {
    let entries = std::fs::read_dir(dir).map_err(|error| StudyError::Read {
        path: dir.to_path_buf(),
        error,
    })?;
    let mut found = BTreeMap::new();
    for entry in entries {
        let entry = entry.map_err(|error| StudyError::Read {
            path: dir.to_path_buf(),
            error,
        })?;
        let name = entry.file_name();
        if let Some(s) = name.to_str().and_then(Shard::of_folder) {
            if entry.path().is_dir() {
                found.insert(s, entry.path());
            }
        }
    }
    let mut counts: Vec<usize> = found.keys().map(|s| s.count).collect();
    counts.sort_unstable();
    counts.dedup();
    match counts[..] {
        [] => Err(StudyError::Invalid(format!(
            "{} holds no shards (folders shard-K-of-N, written by `wormesh {command} --shard K/N --out {}`)",
            dir.display(),
            dir.display()
        ))),
        [n] => {
            let missing: Vec<String> = (1..=n)
                .filter(|&k| !found.contains_key(&Shard { index: k, count: n }))
                .map(|k| format!("{k}/{n}"))
                .collect();
            if missing.is_empty() {
                Ok(found)
            } else {
                Err(StudyError::Invalid(format!(
                    "{}: {} of {n} shards missing ({}): run them with `wormesh {command} ... --shard K/{n} --out {}`",
                    dir.display(),
                    missing.len(),
                    list(&missing),
                    dir.display()
                )))
            }
        }
        _ => Err(StudyError::Invalid(format!(
            "{} holds shards of {} splits (into {} shards): keep the folders of one split",
            dir.display(),
            counts.len(),
            counts
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// The finished record of `command`'s shard `s` in `folder`.
fn shard_record(s: Shard, folder: &Path, command: &str) -> Result<RunRecord, StudyError> {
    let path = folder.join(RECORD);
    if !path.is_file() {
        return Err(StudyError::Invalid(format!(
            "shard {s} has not started ({} is missing): run it",
            path.display()
        )));
    }
    let text = std::fs::read_to_string(&path).map_err(|error| StudyError::Read {
        path: path.clone(),
        error,
    })?;
    let record: RunRecord = serde_json::from_str(&text)
        .map_err(|e| StudyError::Invalid(format!("{} is not a run record: {e}", path.display())))?;
    let recorded = &record.settings["shard"];
    if record.command != command
        || recorded["index"] != json!(s.index)
        || recorded["count"] != json!(s.count)
    {
        return Err(StudyError::Invalid(format!(
            "{} is not the record of {command} shard {s} (it records `wormesh {}`{})",
            path.display(),
            record.command,
            match (recorded["index"].as_u64(), recorded["count"].as_u64()) {
                (Some(k), Some(n)) => format!(", shard {k}/{n}"),
                _ => String::new(),
            }
        )));
    }
    if record.status != Status::Finished {
        let status = serde_json::to_value(record.status).unwrap_or_default();
        return Err(StudyError::Invalid(format!(
            "shard {s} is {}{}: rerun it with the same command to finish it (its finished work is kept)",
            status.as_str().unwrap_or("unfinished"),
            record
                .error
                .as_ref()
                .map(|e| format!(" ({e})"))
                .unwrap_or_default()
        )));
    }
    Ok(record)
}

/// The map's title a shard's record names: the base gait's name and the source's label.
fn title(settings: &Value, at: &Path) -> Result<[String; 2], StudyError> {
    let get = |key: &str| {
        settings["map"][key]
            .as_str()
            .map(String::from)
            .ok_or_else(|| {
                StudyError::Invalid(format!(
                    "{}: the shard's map.{key} is missing",
                    at.join(RECORD).display()
                ))
            })
    };
    Ok([get("gait")?, get("engine")?])
}

/// The swept parameters a shard's record names (bounded as `--param` and the grid are).
fn grid(settings: &Value, at: &Path) -> Result<Vec<Param>, StudyError> {
    let bad = |what: &str| {
        StudyError::Invalid(format!(
            "{}: the shard's grid {what}",
            at.join(RECORD).display()
        ))
    };
    let params: Vec<Param> = settings["grid"]
        .as_array()
        .ok_or_else(|| bad("is missing"))?
        .iter()
        .map(|p| {
            let name = p["name"]
                .as_str()
                .ok_or_else(|| bad("has a nameless parameter"))?;
            let values = p["values"]
                .as_array()
                .filter(|v| (1..=MAX_STEPS).contains(&v.len()))
                .and_then(|v| v.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                .ok_or_else(|| bad(&format!("has no 1..={MAX_STEPS} numbers for {name}")))?;
            Ok(Param::of(name, values))
        })
        .collect::<Result<_, StudyError>>()?;
    let total = params
        .iter()
        .try_fold(1usize, |n, p| n.checked_mul(p.values.len()))
        .filter(|&n| n <= MAX_GRID && !params.is_empty());
    if total.is_none() {
        return Err(bad(&format!("is not 1 to {MAX_GRID} gaits")));
    }
    Ok(params)
}

/// A finished shard: its number, folder and record.
pub(crate) type ShardRun = (Shard, PathBuf, RunRecord);

/// The finished shards of a run of `command` in `dir` (each shard's number, folder and
/// record, in order) and the settings they share (without `shard`). Refused, naming
/// what is wrong, unless they are one complete split, all finished, made with the same
/// settings and by this wormesh (`provenance`).
pub(crate) fn shard_runs(
    dir: &Path,
    command: &str,
    provenance: &Provenance,
) -> Result<(Vec<ShardRun>, Value), StudyError> {
    let folders = shard_folders(dir, command)?;
    let mut records = Vec::new();
    for (s, folder) in folders {
        let record = shard_record(s, &folder, command)?;
        records.push((s, folder, record));
    }
    // Every shard's settings but its number are the first's.
    let common = |r: &RunRecord| {
        let mut v = r.settings.clone();
        if let Value::Object(map) = &mut v {
            map.remove("shard");
        }
        v
    };
    let (first, _, first_record) = &records[0];
    let settings = common(first_record);
    for (s, _, r) in &records[1..] {
        let differ = differences(&settings, &common(r), 6);
        if !differ.is_empty() {
            return Err(StudyError::Invalid(format!(
                "shard {s} was made with other settings than shard {first} ({} differ): rerun it with the {command}'s settings (and --force)",
                differ.join(", ")
            )));
        }
    }
    let made_by = settings["wormesh"].as_str().unwrap_or("unknown");
    if made_by != provenance.wormesh {
        return Err(StudyError::Invalid(format!(
            "the shards were made by wormesh {made_by} and this is wormesh {}: merge them with wormesh {made_by}",
            provenance.wormesh
        )));
    }
    Ok((records, settings))
}

/// Merges the shards of a sweep in `job.dir` into `job.out`: the same sweep.csv (rows,
/// order, bytes) and map as one un-sharded run of the sweep, and a run.json with its
/// settings. Refused, before anything is written, when a shard is missing, unfinished or
/// torn, or when the shards differ in their settings (naming what differs).
pub fn merge(job: &Merge) -> Result<Merged, StudyError> {
    let (records, settings) = shard_runs(&job.dir, "sweep", &job.provenance)?;
    let first_dir = &records[0].1;
    let params = grid(&settings, first_dir)?;
    let [gait, source] = title(&settings, first_dir)?;
    let total: usize = params.iter().map(|p| p.values.len()).product();
    let header = sweep::header(&params);
    let mut rows = BTreeMap::new();
    for (s, folder, _) in &records {
        let csv = folder.join("sweep.csv");
        if !csv.is_file() {
            return Err(StudyError::Invalid(format!(
                "shard {s} has no rows ({} is missing): rerun it",
                csv.display()
            )));
        }
        let (mut got, torn) = sweep::read_rows(&csv, &header)?;
        if let Some(line) = torn {
            return Err(StudyError::Invalid(format!(
                "shard {s}: {} has a torn last row (line {line}): rerun the shard to finish it",
                csv.display()
            )));
        }
        if let Some((&i, _)) = got
            .iter()
            .find(|(&i, row)| !s.owns(i) || !sweep::on_grid(&params, total, i, row))
        {
            return Err(StudyError::Invalid(format!(
                "shard {s}: {} holds row {i}, which is not the shard's row of this grid: rerun the shard with --force",
                csv.display()
            )));
        }
        let lacking: Vec<String> = s
            .rows(total)
            .filter(|i| !got.contains_key(i))
            .map(|i| i.to_string())
            .collect();
        if !lacking.is_empty() {
            return Err(StudyError::Invalid(format!(
                "shard {s} is incomplete: {} lacks {} of its {} rows (index {}): rerun the shard to finish it",
                csv.display(),
                lacking.len(),
                s.len(total),
                list(&lacking)
            )));
        }
        rows.append(&mut got);
    }
    // The un-sharded sweep's settings: what a single run into `out` records.
    let mut single = settings.clone();
    if let Value::Object(map) = &mut single {
        for key in SHARD_KEYS {
            map.remove(key);
        }
    }
    let mut folder = job.claim("sweep", single)?;
    let csv = job.out.join("sweep.csv");
    let result = (|| -> Result<SweepResult, StudyError> {
        sweep::write_rows(&csv, &header, &rows)?;
        folder.wrote(&csv)?;
        let mut result = SweepResult {
            header,
            failed: sweep::failed(&rows),
            rows,
            total,
            done_before: 0,
            interrupted: false,
            csv: csv.clone(),
            plot: None,
            repaired: None,
        };
        sweep::draw(&mut folder, &params, &gait, &source, &mut result)?;
        Ok(result)
    })();
    let sweep = folder.close(result)?;
    Ok(Merged {
        shards: records.len(),
        sweep,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Shard, String> {
        let env = |v: &str| match v {
            "SLURM_ARRAY_TASK_ID" => Some("0".to_string()),
            "TASK" => Some(" 3 ".to_string()),
            "WORD" => Some("three".to_string()),
            _ => None,
        };
        Shard::parse(s, &env).map_err(|e| e.to_string())
    }

    #[test]
    fn round_robin_gives_every_row_to_exactly_one_shard_and_balances_them() {
        for total in [0, 1, 5, 12, 97, 1000] {
            for n in [1, 2, 3, 4, 7, 13] {
                let shards: Vec<Shard> = (1..=n).map(|k| Shard::new(k, n).unwrap()).collect();
                let mut seen = vec![0; total];
                for s in &shards {
                    let rows: Vec<usize> = s.rows(total).collect();
                    assert_eq!(rows.len(), s.len(total), "{s} of {total}");
                    assert!(rows.windows(2).all(|w| w[0] < w[1]), "in order");
                    assert!(rows.iter().all(|&i| s.owns(i)));
                    for i in rows {
                        seen[i] += 1;
                    }
                    // Balanced: ceil or floor of total / n.
                    assert!(s.len(total) == total / n || s.len(total) == total.div_ceil(n));
                }
                assert!(seen.iter().all(|&c| c == 1), "{total} rows, {n} shards");
            }
        }
        let s = Shard::new(3, 4).unwrap();
        assert_eq!(s.rows(12).collect::<Vec<_>>(), [2, 6, 10]);
        assert!(s.owns(6) && !s.owns(7));
        assert_eq!(
            Shard::new(1, 1).unwrap().rows(3).collect::<Vec<_>>(),
            [0, 1, 2]
        );
    }

    #[test]
    fn shard_k_of_n_is_parsed_and_its_folder_named() {
        let s = parse("2/4").unwrap();
        assert_eq!((s.index(), s.count()), (2, 4));
        assert_eq!(s.folder(), "shard-2-of-4");
        assert_eq!(Shard::of_folder("shard-2-of-4"), Some(s));
        assert_eq!(s.to_string(), "2/4");
        assert_eq!(parse(" 1 / 1 ").unwrap(), Shard::new(1, 1).unwrap());
        assert_eq!(parse("10000/10000").unwrap().index(), 10_000);
        for name in [
            "shard-0-of-4",
            "shard-5-of-4",
            "shard-02-of-4",
            "shard-2-of-",
            "x",
            "shard-2-of-4x",
        ] {
            assert_eq!(Shard::of_folder(name), None, "{name}");
        }
    }

    #[test]
    fn the_index_comes_from_an_environment_variable_with_an_offset() {
        assert_eq!(parse("SLURM_ARRAY_TASK_ID+1/4").unwrap().index(), 1);
        assert_eq!(parse("$SLURM_ARRAY_TASK_ID+1/4").unwrap().index(), 1);
        assert_eq!(parse("TASK/4").unwrap().index(), 3);
        let err = parse("SLURM_ARRAY_TASK_ID/4").unwrap_err();
        assert!(
            err.contains("--shard SLURM_ARRAY_TASK_ID/4")
                && err.contains("SLURM_ARRAY_TASK_ID = 0")
                && err.contains("1..=4")
                && err.contains("SLURM_ARRAY_TASK_ID+1/4"),
            "{err}"
        );
        let err = parse("TASK+2/4").unwrap_err();
        assert!(err.contains("TASK = 3") && err.contains("1..=4"), "{err}");
        let err = parse("UNSET/4").unwrap_err();
        assert!(err.contains("UNSET is not set"), "{err}");
        let err = parse("WORD/4").unwrap_err();
        assert!(
            err.contains("WORD = \"three\" is not a whole number"),
            "{err}"
        );
        for bad in ["1-x/4", "TASK+/4", "TASK+x/4", "9TASK/4"] {
            assert!(parse(bad).unwrap_err().contains("is not K/N"), "{bad}");
        }
    }

    #[test]
    fn bad_shards_are_refused_naming_the_value_and_the_range() {
        for (s, wants) in [
            ("0/4", &["--shard 0/4: K", "= 0", "1..=4"][..]),
            ("5/4", &["--shard 5/4: K", "= 5", "1..=4"]),
            ("1/0", &["--shard 1/0: N", "= 0", "1..=10000"]),
            ("1/10001", &["N", "10001", "1..=10000"]),
            ("1/99999999999999999999999", &["N", "1..=10000"]),
            ("99999999999999999999999/4", &["K", "1..=4"]),
            ("3", &["--shard 3", "is not K/N"]),
            ("/4", &["--shard /4", "is not K/N"]),
            ("2/x", &["--shard 2/x: N", "not a whole number"]),
            ("2/-4", &["N", "not a whole number"]),
            ("-1/4", &["is not K/N"]),
            ("1.5/4", &["is not K/N"]),
        ] {
            let err = parse(s).unwrap_err();
            for want in wants {
                assert!(err.contains(want), "{s}: `{want}` not in {err}");
            }
        }
        assert!(
            Shard::new(0, 3).is_err() && Shard::new(4, 3).is_err() && Shard::new(1, 0).is_err()
        );
    }
}
