//! `shoal sweep-merge`: shard directories joined into one sweep's tables,
//! only when every run of the sweep is there. Each shard directory holds
//! `shard.json` (`{"shard": I, "of": N}`, written when a shard starts), so
//! that a merge that finds runs missing says which shards to resubmit.

use super::{figures, read_records, write_atomic, write_tables, RunRecord, Sweep};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Records that `dir` holds shard `i` of `n`; refuses a directory that
/// holds another shard.
pub(super) fn write_shard(dir: &Path, (i, n): (usize, usize)) -> anyhow::Result<()> {
    if let Some((j, m)) = read_shard(dir)? {
        if (j, m) != (i, n) {
            return Err(super::BadRequest(format!(
                "{} holds shard {j}/{m}, not {i}/{n}; use another --out",
                dir.display()
            ))
            .into());
        }
    }
    let v = serde_json::json!({"shard": i, "of": n});
    write_atomic(
        &dir.join("shard.json"),
        &(serde_json::to_string_pretty(&v)? + "\n"),
    )?;
    Ok(())
}

/// The shard `dir` holds, from its `shard.json` (`None` without one: an
/// unsharded sweep, or one written before shards recorded themselves).
fn read_shard(dir: &Path) -> anyhow::Result<Option<(usize, usize)>> {
    let path = dir.join("shard.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a shard record ({e})", path.display()))?;
    match (v["shard"].as_u64(), v["of"].as_u64()) {
        (Some(i), Some(n)) if i < n => Ok(Some((i as usize, n as usize))),
        _ => anyhow::bail!("{}: expected {{\"shard\": I, \"of\": N}}", path.display()),
    }
}

/// Which shards the `missing` runs belong to (run `k` is shard `k mod N`'s),
/// as a clause for the error: how many of its runs each has, where it is,
/// and that resubmitting it resumes it.
fn incomplete_shards(
    shards: &[(usize, usize, PathBuf)],
    missing: &[usize],
    total: usize,
) -> String {
    let Some(&(_, n, _)) = shards.first() else {
        return String::new();
    };
    let mut by_shard: BTreeMap<usize, usize> = BTreeMap::new();
    for k in missing {
        *by_shard.entry(k % n).or_default() += 1;
    }
    let parts: Vec<String> = by_shard
        .iter()
        .map(|(&i, &lost)| {
            let of = (0..total).filter(|k| k % n == i).count();
            match shards.iter().find(|(j, _, _)| *j == i) {
                Some((_, _, d)) => format!(
                    "shard {i}/{n} ({}) has {} of its {of} runs",
                    d.display(),
                    of - lost
                ),
                None => format!("shard {i}/{n}: no directory given"),
            }
        })
        .collect();
    let ids: Vec<String> = by_shard.keys().map(|i| i.to_string()).collect();
    format!(
        ": {}; resubmit {} (a shard resumes: contrib/slurm/sweep-array.sh with --array={}), then merge again",
        parts.join("; "),
        if ids.len() == 1 { "it" } else { "them" },
        ids.join(",")
    )
}

/// Joins shard directories: refuses overlapping or missing runs, then writes
/// the tables into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let mut manifest: Option<(serde_json::Value, PathBuf)> = None;
    let mut all: BTreeMap<usize, (RunRecord, PathBuf)> = BTreeMap::new();
    let mut shards: Vec<(usize, usize, PathBuf)> = Vec::new();
    for d in dirs {
        if let Some((i, n)) = read_shard(d)? {
            shards.push((i, n, d.clone()));
        }
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("sweep.json"))
                .map_err(|e| anyhow::anyhow!("{}: no sweep.json ({e})", d.display()))?,
        )?;
        match &manifest {
            None => manifest = Some((m, d.clone())),
            Some((m0, d0)) if *m0 != m => {
                anyhow::bail!("{} and {} hold different sweeps", d0.display(), d.display())
            }
            _ => {}
        }
        for r in read_records(d)? {
            if let Some((_, other)) = all.get(&r.index) {
                anyhow::bail!(
                    "run {} appears in both {} and {}",
                    r.index,
                    other.display(),
                    d.display()
                );
            }
            all.insert(r.index, (r, d.clone()));
        }
    }
    let (m, _) = manifest.ok_or_else(|| anyhow::anyhow!("no shard directories given"))?;
    let total = m["total_runs"].as_u64().unwrap_or(0) as usize;
    let missing: Vec<usize> = (0..total).filter(|i| !all.contains_key(i)).collect();
    if !missing.is_empty() {
        anyhow::bail!(
            "{} of {total} runs are missing (first: {:?}){}; nothing merged",
            missing.len(),
            &missing[..missing.len().min(10)],
            incomplete_shards(&shards, &missing, total)
        );
    }
    let sweep = Sweep {
        name: m["sweep"].as_str().unwrap_or("sweep").to_string(),
        path: PathBuf::new(),
        base: PathBuf::from(m["base"].as_str().unwrap_or("")),
        set: Vec::new(),
        axes: m["axes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|x| {
                        (
                            x["key"].as_str().unwrap_or("").to_string(),
                            x["values"]
                                .as_array()
                                .map(|v| {
                                    v.iter()
                                        .filter_map(|s| s.as_str().map(String::from))
                                        .collect()
                                })
                                .unwrap_or_default(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default(),
        seeds: m["seeds"]
            .as_array()
            .map(|a| a.iter().filter_map(|s| s.as_u64()).collect())
            .unwrap_or_default(),
        metrics: m["metrics"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|s| s.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default(),
    };
    std::fs::create_dir_all(out.join("runs"))?;
    write_atomic(
        &out.join("sweep.json"),
        &(serde_json::to_string_pretty(&m)? + "\n"),
    )?;
    let records: Vec<RunRecord> = all.into_values().map(|(r, _)| r).collect();
    for r in &records {
        write_atomic(
            &out.join("runs").join(format!("{}.json", r.index)),
            &serde_json::to_string(r)?,
        )?;
    }
    write_tables(&sweep, out, &records)?;
    figures::plots(out, &sweep, &records)
        .map_err(|e| anyhow::anyhow!("drawing sweep plots: {e}"))?;
    Ok(())
}
