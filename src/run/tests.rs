use super::timeseries::ROWS_PER_TASK;
use super::*;

#[test]
fn summary_json_is_what_serde_json_pretty_prints_for_the_whole_object() {
    // Enough followers for several parallel chunks; values with
    // fractions, NaN and infinity (null), -0 and a missing settling
    // time.
    let per_agent: Vec<shoal_sim::ErrorStats> = (0..2 * ROWS_PER_TASK + 17)
        .map(|i| shoal_sim::ErrorStats {
            rms_error: i as f64 / 7.0,
            max_error: 1e-9 * i as f64,
            final_error: if i % 5 == 0 { f64::NAN } else { 0.25 },
            settling_time: (i % 3 != 0).then_some(12.5),
            strayed_at: None,
            effort: 1e6 + i as f64,
            chattering: if i % 7 == 0 { f64::INFINITY } else { 0.0 },
            saturation_time: -0.0,
            rate_limited_time: 0.0,
        })
        .collect();
    let json = json!({
        "agent_steps_per_s": 1.5e8,
        "conditions": {"nested": [1, 2, {"deep": "a\nb"}], "empty": [], "obj": {}},
        "metrics": {"rms_error": 0.1},
        "zeta": null,
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("summary.json");
    write_summary(&path, &json, &per_agent).unwrap();
    let mut whole = json.as_object().unwrap().clone();
    let entries: Vec<Value> = per_agent
        .iter()
        .enumerate()
        .map(|(i, a)| serde_json::to_value(AgentEntry(i + 1, a)).unwrap())
        .collect();
    whole.insert("per_agent".into(), Value::Array(entries));
    let want = serde_json::to_string_pretty(&Value::Object(whole)).unwrap() + "\n";
    assert!(std::fs::read_to_string(&path).unwrap() == want);
}
