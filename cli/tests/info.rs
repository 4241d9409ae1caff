//! `cadto3d info` as a user runs it: text and JSON on the bundled example, and a clean failure
//! on a malformed file.

mod common;

use std::process::Command;

fn cadto3d() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cadto3d"))
}

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step");

#[test]
fn info_json_has_versioned_totals() -> Result<(), Box<dyn std::error::Error>> {
    let out = cadto3d().args(["info", "--json", EXAMPLE]).output()?;
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    assert_eq!(v["schema"], "cadto3d.info/1");
    assert_eq!(v["faces"], 26);
    assert_eq!(v["shells"], 1);
    assert_eq!(v["solids"], 1);
    assert_eq!(v["units"]["length"], "millimetre");
    assert!(v["entities"].as_u64().unwrap_or(0) > 1000);
    assert!(v["surface_types"]["PLANE"].as_u64().unwrap_or(0) > 0);
    assert!(v["surface_types"]["CYLINDRICAL_SURFACE"].as_u64().unwrap_or(0) > 0);
    let bbox = &v["bbox"];
    assert!(bbox["max"][0].as_f64().unwrap_or(0.0) > bbox["min"][0].as_f64().unwrap_or(0.0));
    assert_eq!(v["parts"].as_array().map(Vec::len), Some(1));
    assert_eq!(v["assembly"].as_array().map(Vec::len), Some(1));
    assert_eq!(v["num_warnings"], 0);
    Ok(())
}

#[test]
fn info_text_lists_totals_and_assembly() -> Result<(), Box<dyn std::error::Error>> {
    let out = cadto3d().args(["info", EXAMPLE]).output()?;
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout)?;
    assert!(text.contains("1 solids, 1 shells, 26 faces"), "{text}");
    assert!(text.contains("units:       millimetre"), "{text}");
    assert!(text.contains("assembly:"), "{text}");
    Ok(())
}

#[test]
fn info_fails_cleanly_on_bad_input() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::temp_dir().join(format!("cadto3d-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let bad = dir.join("bad.step");
    std::fs::write(
        &bad,
        "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=CARTESIAN_POINT('',(0.,0.,0.));\n#2=FOO('oops);\n",
    )?;
    let out = cadto3d().args(["info", bad.to_str().ok_or("path")?]).output()?;
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr)?;
    assert!(err.contains("line 6") && err.contains("unterminated string"), "{err}");
    let missing = cadto3d().args(["info", "/nonexistent/x.step"]).output()?;
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8(missing.stderr)?.contains("cannot read"));
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

/// Regression: `cadto3d info x.step | head -1` must not panic on the closed pipe.
#[test]
fn info_survives_a_closed_pipe() -> Result<(), Box<dyn std::error::Error>> {
    use std::io::Read;
    let mut child = cadto3d()
        .args(["info", "--all-warnings", EXAMPLE])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()?;
    let mut first = [0u8; 8];
    child.stdout.take().ok_or("no stdout")?.read_exact(&mut first)?; // then the pipe closes
    let out = child.wait_with_output()?;
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    Ok(())
}

#[test]
fn info_parts_lists_names_and_assembly_paths() -> Result<(), Box<dyn std::error::Error>> {
    let Some(fixture) = common::fixture("assembly_colours.step") else { return Ok(()) };
    let out = cadto3d().args(["info", "--parts", "--json"]).arg(&fixture).output()?;
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let pin = v.as_array().and_then(|ps| ps.iter().find(|p| p["name"] == "pin_1")).cloned().unwrap_or_default();
    assert_eq!(pin["paths"], serde_json::json!(["/pinned_plate/pin_1", "/pinned_plate/pin_2"]));
    let text = cadto3d().args(["info", "--parts"]).arg(&fixture).output()?;
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("/pinned_plate/plate"), "{text}");
    Ok(())
}
