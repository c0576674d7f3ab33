//! `cosserat verify --quick --json` through the built binary: the JSON shape (every case with
//! its gate and rows, finite numbers, consistent verdicts) and the table's summary line.

use std::process::Command;

use serde_json::Value;

fn verify(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_cosserat"))
        .arg("verify")
        .args(args)
        .output()
        .expect("the cosserat binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn quick_json_lists_every_case_with_finite_rows() {
    let v: Value = serde_json::from_str(&verify(&["--quick", "--json"])).unwrap();
    let cases = v["cases"].as_array().unwrap();
    let ids: Vec<&str> = cases.iter().map(|c| c["id"].as_str().unwrap()).collect();
    for id in [
        "A13-xx",
        "A13-iso",
        "A13-xy",
        "A13φ-xx",
        "A13φ-iso",
        "A13φ-xy",
        "A10-rest",
        "A10-rigid",
        "A11",
        "A1",
        "A2",
        "VIBss",
        "CLsquare-c",
        "CLdisk-c",
        "SSdisk",
        "CLsquare",
        "CLdisk",
        "CANTwide",
        "CANTnarrow",
        "CYLbend",
        "A6",
    ] {
        assert!(ids.contains(&id), "{id} missing from {ids:?}");
    }
    for c in cases {
        let id = c["id"].as_str().unwrap();
        assert!(
            c["gate"]["text"].is_string() && c["gate"]["kind"].is_string(),
            "{id}"
        );
        let kind = c["error_kind"].as_str().unwrap();
        assert!(kind == "relative" || kind == "absolute", "{id}");
        let rows = c["rows"].as_array().unwrap();
        assert!(!rows.is_empty(), "{id}");
        let mut all_pass = true;
        for r in rows {
            for key in ["reference", "measured", "error"] {
                assert!(
                    r[key].as_f64().is_some_and(f64::is_finite),
                    "{id}: {key} in {r}"
                );
            }
            assert!(r["n"].as_u64().unwrap() >= 8 && r["vertices"].as_u64().unwrap() > 0);
            assert!(r["mesh"].is_string());
            if let Some(res) = r["residual"].as_f64() {
                assert!(res <= 1e-9, "{id}: {r}");
            }
            assert!(r["order"].is_null() || r["order"].as_f64().is_some());
            all_pass &= r["pass"].as_bool() != Some(false);
        }
        assert_eq!(c["pass"].as_bool().unwrap(), all_pass, "{id}");
    }
    // The membrane and rest checks pass today and must keep passing.
    for id in ["A10-rest", "A10-rigid", "A11"] {
        let c = cases.iter().find(|c| c["id"] == id).unwrap();
        assert_eq!(c["pass"], Value::Bool(true), "{id}");
    }
}
