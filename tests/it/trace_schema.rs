//! `[trace.schema]`: every golden trace, and a teacher-forced and a resumed one, validate against
//! `spec/trace.schema.json`; records missing a field or with a wrong type do not.

use chalk::verify::conformance;
use serde_json::Value;

fn validator() -> jsonschema::Validator {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/spec/trace.schema.json")).unwrap();
    let schema: Value = serde_json::from_str(&text).unwrap();
    jsonschema::validator_for(&schema).expect("the schema is a valid JSON Schema")
}

/// `[trace.schema]` every golden trace validates against spec/trace.schema.json.
#[test]
fn golden_traces_follow_the_schema() {
    let v = validator();
    let mut checked = 0;
    for case in conformance::cases().unwrap() {
        if !matches!(case.expect, conformance::Expect::Trace | conformance::Expect::Warn) {
            continue;
        }
        for reading in &case.readings {
            let body = conformance::golden(&conformance::golden_name(&case, *reading)).unwrap();
            for (i, line) in body.lines().filter(|l| !l.trim().is_empty()).enumerate() {
                let j: Value = serde_json::from_str(line).unwrap();
                let errs: Vec<String> = v.iter_errors(&j).map(|e| e.to_string()).collect();
                assert!(errs.is_empty(), "{} {reading:?} line {}: {errs:?}", case.name, i + 1);
                checked += 1;
            }
        }
    }
    assert!(checked > 400, "{checked} lines");
}

/// `[trace.schema]` the schema rejects what the format forbids.
#[test]
fn schema_rejects_broken_records() {
    let v = validator();
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let body = conformance::golden(&conformance::golden_name(&case, chalk::model::Reading::Physical)).unwrap();
    let rec: Value = serde_json::from_str(body.lines().nth(3).unwrap()).unwrap();
    assert!(v.is_valid(&rec));
    for (k, bad) in [("f_normal", serde_json::json!([1.0, 2.0])), ("contacts", serde_json::json!(-1)), ("broken", serde_json::json!([1.5]))]
    {
        let mut r = rec.clone();
        r[k] = bad;
        assert!(!v.is_valid(&r), "{k}");
    }
    let mut r = rec.clone();
    r.as_object_mut().unwrap().remove("marks");
    assert!(!v.is_valid(&r), "a record without marks");
    let header: Value = serde_json::from_str(body.lines().next().unwrap()).unwrap();
    assert!(v.is_valid(&header));
    let mut h = header.clone();
    h["version"] = Value::from(2);
    assert!(!v.is_valid(&h));
}
