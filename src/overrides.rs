//! `--set key=value` overrides on dotted keys (`law.beta=2.5`,
//! `time.h=0.1`, `leader.kind="circle"`), shared by `run` and sweeps.
//!
//! The value is parsed as a TOML value; a bare word that is not valid TOML
//! (`law.kind=B`) is taken as a string. Intermediate tables are created as
//! needed; setting through a non-table is an error.

/// Parses the right-hand side of `key=value`.
pub fn parse_value(text: &str) -> Result<toml::Value, String> {
    let text = text.trim();
    if text.is_empty() {
        return Err("empty value".into());
    }
    let doc = format!("v = {text}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => Ok(t.remove("v").expect("parsed a `v` key")),
        Err(_)
            if text
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '-') =>
        {
            Ok(toml::Value::String(text.into()))
        }
        Err(e) => Err(format!(
            "`{text}` is not a TOML value: {}",
            e.message().trim()
        )),
    }
}

/// Sets `path` (dotted) to `value` in `table`.
pub fn set(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').map(str::trim).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("`{path}` is not a dotted key"));
    }
    let mut t = table;
    for (k, part) in parts.iter().enumerate() {
        if k + 1 == parts.len() {
            t.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match entry {
            toml::Value::Table(inner) => inner,
            _ => return Err(format!("`{}` is not a table", parts[..=k].join("."))),
        };
    }
    unreachable!("loop returns at the last part")
}

/// Applies one `key=value` override.
pub fn apply(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| format!("`{assignment}` is not of the form key=value"))?;
    set(table, key.trim(), parse_value(value)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_set_dotted_keys() {
        let mut t: toml::Table = toml::from_str("[law]\nbeta = 1.0\n").unwrap();
        apply(&mut t, "law.beta=2.5").unwrap();
        apply(&mut t, "law.kind=B").unwrap();
        apply(&mut t, "channel.loss = 0.2").unwrap();
        apply(&mut t, "followers.positions=[[1, 2], [3, 4]]").unwrap();
        assert_eq!(t["law"]["beta"].as_float(), Some(2.5));
        assert_eq!(t["law"]["kind"].as_str(), Some("B"));
        assert_eq!(t["channel"]["loss"].as_float(), Some(0.2));
        assert!(apply(&mut t, "law.beta.x=1").is_err());
        assert!(apply(&mut t, "nokey").is_err());
        assert!(apply(&mut t, "law.beta=[1,").is_err());
    }
}
