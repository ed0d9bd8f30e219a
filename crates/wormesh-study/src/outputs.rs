//! Output folders that say what made them. Every study writes into a folder that it
//! first claims: `run.json` records the command, the settings that decide its results
//! (the resolved gait, formation, terrain, engine, run length, wormesh version), the
//! provenance, the status (`running`, `finished`, `failed`, `interrupted`) and the files
//! written. A rerun with other settings refuses to touch the folder, naming what differs,
//! unless forced; a rerun with the same settings replaces the old files (or, for a
//! sweep, keeps its finished rows), so that no stale file stays beside new ones.

use crate::error::StudyError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};
use wormesh_export::summary::Provenance;

/// The record's file name in an output folder.
pub const RECORD: &str = "run.json";

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Started, not finished (or killed).
    Running,
    /// Finished; its files are its results.
    Finished,
    /// Stopped by an error; the files are what it wrote before (see `error`).
    Failed,
    /// Stopped on request; the files hold what was finished.
    Interrupted,
}

/// The record of a run in its folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The command (`simulate`, `sweep`, ...).
    pub command: String,
    /// Where the run stands.
    pub status: Status,
    /// Why it failed.
    pub error: Option<String>,
    /// The settings that decide its results.
    pub settings: Value,
    /// What made it.
    pub provenance: Provenance,
    /// The files it wrote, relative to the folder.
    pub files: Vec<String>,
}

/// What a rerun with the same settings does with the old files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rerun {
    /// Removes them (the results are made anew).
    Replace,
    /// Keeps them (a sweep resumes from its finished rows).
    Resume,
}

/// A claimed output folder.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    record: RunRecord,
    /// Whether an earlier run with the same settings left its files to resume from.
    pub resumed: bool,
}

/// The paths (`gait.w_rad_s`) at which two settings differ, at most `max` of them.
pub fn differences(old: &Value, new: &Value, max: usize) -> Vec<String> {
    fn walk(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    match (x.get(k), y.get(k)) {
                        (Some(a), Some(b)) => walk(&p, a, b, out),
                        _ => out.push(p),
                    }
                }
            }
            (a, b) if a != b => out.push(if path.is_empty() {
                "settings".into()
            } else {
                path.to_string()
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", old, new, &mut out);
    out.truncate(max);
    out
}

impl RunFolder {
    /// Claims `dir` for `command` with `settings` (the settings record the wormesh
    /// version too). A folder whose record names another command or other settings is
    /// refused (naming the differences) unless `force`; with the same settings (or
    /// forced) the old run's files are removed, or kept with [`Rerun::Resume`] when the
    /// settings are the same.
    pub fn claim(
        dir: &Path,
        command: &str,
        settings: Value,
        provenance: Provenance,
        rerun: Rerun,
        force: bool,
    ) -> Result<Self, StudyError> {
        let mut settings = match settings {
            Value::Object(map) => map,
            other => [("value".to_string(), other)].into_iter().collect(),
        };
        settings.insert("wormesh".into(), Value::String(provenance.wormesh.clone()));
        let settings = Value::Object(settings);
        let path = dir.join(RECORD);
        let mut resumed = false;
        if path.is_file() {
            let text = std::fs::read_to_string(&path).map_err(|error| StudyError::Read {
                path: path.clone(),
                error,
            })?;
            let old: Option<RunRecord> = serde_json::from_str(&text).ok();
            let same = old
                .as_ref()
                .is_some_and(|o| o.command == command && o.settings == settings);
            if !same && !force {
                let what = match &old {
                    None => format!("{} is not a run record of this wormesh", path.display()),
                    Some(o) if o.command != command => format!(
                        "{} holds the results of `wormesh {}`",
                        dir.display(),
                        o.command
                    ),
                    Some(o) => format!(
                        "{} holds a run with other settings ({} differ)",
                        dir.display(),
                        differences(&o.settings, &settings, 6).join(", ")
                    ),
                };
                return Err(StudyError::Invalid(format!(
                    "{what}: choose another --out, or add --force to replace it"
                )));
            }
            if let Some(old) = old {
                if same && rerun == Rerun::Resume {
                    resumed = true;
                } else {
                    for f in &old.files {
                        // Only files inside the folder, as the record names them.
                        if !f.contains("..") && !Path::new(f).is_absolute() {
                            let _ = std::fs::remove_file(dir.join(f));
                        }
                    }
                }
            }
        }
        let folder = Self {
            dir: dir.to_path_buf(),
            record: RunRecord {
                command: command.to_string(),
                status: Status::Running,
                error: None,
                settings,
                provenance,
                files: Vec::new(),
            },
            resumed,
        };
        folder.write()?;
        Ok(folder)
    }

    fn write(&self) -> Result<(), StudyError> {
        Ok(wormesh_export::summary::write_json(
            &self.dir.join(RECORD),
            &self.record,
        )?)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Removes `names` from the folder where they exist (the outputs the run is about to
    /// write, so that none from an earlier run stays beside a failed one).
    pub fn clear(&self, names: &[&str]) {
        for name in names {
            let _ = std::fs::remove_file(self.dir.join(name));
        }
    }

    /// Records that the run wrote `file` (a path inside the folder).
    pub fn wrote(&mut self, file: &Path) -> Result<(), StudyError> {
        let rel = file
            .strip_prefix(&self.dir)
            .unwrap_or(file)
            .display()
            .to_string();
        if !self.record.files.contains(&rel) {
            self.record.files.push(rel);
            self.write()?;
        }
        Ok(())
    }

    /// Records how the run ended.
    pub fn end(&mut self, status: Status, error: Option<String>) -> Result<(), StudyError> {
        self.record.status = status;
        self.record.error = error;
        self.write()
    }

    /// Ends the run by `result`: finished, or failed with its error (which it passes on).
    pub fn close<T>(&mut self, result: Result<T, StudyError>) -> Result<T, StudyError> {
        match &result {
            Ok(_) => self.end(Status::Finished, None)?,
            Err(StudyError::Interrupted(why)) => {
                self.end(Status::Interrupted, Some(why.clone()))?
            }
            Err(e) => self.end(Status::Failed, Some(e.to_string()))?,
        }
        result
    }
}

/// A file name made of `name`: letters, digits and `._+=-` kept, every other run of
/// characters one `_`, no leading dot, at most 80 characters (`gait` if nothing is left).
/// A gait's name never becomes a path outside the output folder.
pub fn safe_name(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() || "._+=-".contains(c) {
            out.push(c);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches(|c| c == '_' || c == '.').to_string();
    let out: String = out.chars().take(80).collect();
    if out.is_empty() {
        "gait".into()
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_never_leave_the_folder() {
        assert_eq!(safe_name("table4"), "table4");
        assert_eq!(safe_name("../../x"), "x");
        assert_eq!(safe_name("/etc/passwd"), "etc_passwd");
        assert_eq!(safe_name("a\nb"), "a_b");
        assert_eq!(safe_name("table4 (sigma=1.5pi)"), "table4_sigma=1.5pi");
        assert_eq!(safe_name(".."), "gait");
        assert_eq!(safe_name(&"x".repeat(200)).len(), 80);
    }

    #[test]
    fn an_identical_rerun_is_not_refused_whatever_its_numbers() {
        // Was: `calibrate model` refused its own identical rerun (`calibration.grid.a_h
        // differ`): run.json's numbers read back one bit off without exact float parsing.
        let dir = std::env::temp_dir().join(format!("wormesh-rerun-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let p = Provenance::new(vec!["test".into()]);
        let numbers: Vec<f64> = (1..2000)
            .map(|k| 0.12 * std::f64::consts::PI * k as f64 / 7.0 + 1e-9 / k as f64)
            .collect();
        let settings = json!({ "values": numbers });
        for _ in 0..2 {
            let mut f = RunFolder::claim(
                &dir,
                "calibrate model",
                settings.clone(),
                p.clone(),
                Rerun::Replace,
                false,
            )
            .unwrap();
            f.end(Status::Finished, None).unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_rerun_with_other_settings_is_refused_naming_what_differs() {
        let dir = std::env::temp_dir().join(format!("wormesh-runfolder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let p = Provenance::new(vec!["test".into()]);
        let a = json!({"gait": {"w": 1.0, "beta": 2.0}, "cycles": 5});
        let mut f = RunFolder::claim(
            &dir,
            "simulate",
            a.clone(),
            p.clone(),
            Rerun::Replace,
            false,
        )
        .unwrap();
        std::fs::write(dir.join("summary.json"), "{}").unwrap();
        f.wrote(&dir.join("summary.json")).unwrap();
        f.end(Status::Finished, None).unwrap();
        // Other settings: refused, naming the field.
        let b = json!({"gait": {"w": 1.0, "beta": 3.0}, "cycles": 5});
        let err = RunFolder::claim(
            &dir,
            "simulate",
            b.clone(),
            p.clone(),
            Rerun::Replace,
            false,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("gait.beta") && err.contains("--force"),
            "{err}"
        );
        assert!(dir.join("summary.json").is_file());
        // Another command: refused.
        let err = RunFolder::claim(&dir, "sweep", a.clone(), p.clone(), Rerun::Resume, false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("wormesh simulate"), "{err}");
        // Forced: the old files go.
        RunFolder::claim(&dir, "simulate", b, p.clone(), Rerun::Replace, true).unwrap();
        assert!(!dir.join("summary.json").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
