//! `cadto3d convert`: options, progress, report and exit status around [`cadto3d::convert`].

use anyhow::{bail, Context};
use cadto3d::{Format, Options, Progress};
use clap::{Args, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum QualityArg {
    Low,
    Medium,
    High,
    Max,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum UpArg {
    Z,
    Y,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ProgressArg {
    /// A progress bar when stderr is a terminal, nothing otherwise.
    Auto,
    /// One JSON object per line on stderr, for tools.
    Json,
    /// Nothing.
    Off,
}

#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// The STEP file.
    file: PathBuf,
    /// Output file; its extension picks the format: .glb (default), .gltf (+ .bin), .obj
    /// (+ .mtl), .stl. Default: the input's name with .glb.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Preset for chord and angle (relative chord 0.2 % / 0.05 % / 0.01 % / 0.002 % of each part's
    /// diagonal, 30° / 20° / 12° / 6°).
    #[arg(long, value_enum, default_value = "medium")]
    quality: QualityArg,
    /// Absolute chord: the largest distance from mesh to surface. A number with an optional unit
    /// (mm, cm, m, in); a bare number is in the file's unit.
    #[arg(long, conflicts_with = "chord_rel")]
    chord: Option<String>,
    /// Relative chord: a fraction of each part's bounding-box diagonal.
    #[arg(long)]
    chord_rel: Option<f64>,
    /// Largest angle between neighbouring normals, degrees.
    #[arg(long)]
    angle: Option<f64>,
    /// Longest triangle edge, with an optional unit like --chord.
    #[arg(long)]
    max_edge: Option<String>,
    /// Normals are split at edges sharper than this, degrees.
    #[arg(long, default_value_t = mesher::DEFAULT_CREASE_DEGREES)]
    crease: f64,
    /// The STEP data's up axis; the output is always +Y up.
    #[arg(long, value_enum, default_value = "z")]
    up: UpArg,
    /// Unit of OBJ and STL output (glTF is always metres).
    #[arg(long, default_value = "m")]
    units: String,
    /// Write a JSON report (per part: faces, triangles, achieved chord error, failures; timings).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Progress display.
    #[arg(long, value_enum, default_value = "auto")]
    progress: ProgressArg,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Stop at the first malformed record instead of skipping it with a warning.
    #[arg(long)]
    strict: bool,
}

/// Metres per unit name.
fn unit_in_metres(unit: &str) -> Option<f64> {
    Some(match unit {
        "mm" => 1e-3,
        "cm" => 1e-2,
        "m" => 1.0,
        "in" => 0.0254,
        _ => return None,
    })
}

/// A length with an optional unit: `Ok((value, Some(metres per unit)))`, or `None` for a bare
/// number in the file's unit.
fn parse_length(s: &str) -> anyhow::Result<(f64, Option<f64>)> {
    let s = s.trim();
    // A known unit suffix, so that exponents (`1e-3mm`, `2.5E-2`) stay with the number.
    let unit = ["mm", "cm", "in", "m"].into_iter().find(|u| s.ends_with(u) && !s.ends_with(&format!("e{u}")));
    let (num, unit) = match unit {
        Some(u) => (&s[..s.len() - u.len()], u),
        None if s.ends_with(|c: char| c.is_ascii_alphabetic()) => {
            let i = s.rfind(|c: char| !c.is_ascii_alphabetic()).map_or(0, |i| i + 1);
            (&s[..i], &s[i..])
        }
        None => (s, ""),
    };
    let v: f64 = num.trim().parse().with_context(|| format!("{s:?} is not a length (like 0.05mm or 0.1)"))?;
    if !(v.is_finite() && v > 0.0) {
        bail!("{s:?}: a length must be positive");
    }
    if unit.is_empty() {
        return Ok((v, None));
    }
    let m = unit_in_metres(unit.trim()).with_context(|| format!("{s:?}: unknown unit {unit:?} (mm, cm, m, in)"))?;
    Ok((v, Some(m)))
}

fn options(a: &ConvertArgs) -> anyhow::Result<Options> {
    use mesher::{Chord, MeshOptions, Quality};
    let q = match a.quality {
        QualityArg::Low => Quality::Low,
        QualityArg::Medium => Quality::Medium,
        QualityArg::High => Quality::High,
        QualityArg::Max => Quality::Max,
    };
    let mut o = Options { mesh: MeshOptions::preset(q), ..Options::default() };
    if let Some(c) = &a.chord {
        match parse_length(c)? {
            (v, Some(m)) => o.chord_in_metres = Some(v * m),
            (v, None) => o.mesh.chord = Chord::Absolute(v),
        }
    }
    if let Some(r) = a.chord_rel {
        o.mesh.chord = Chord::Relative(r);
    }
    if let Some(d) = a.angle {
        o.mesh.angle = d.to_radians();
    }
    if let Some(e) = &a.max_edge {
        match parse_length(e)? {
            (v, Some(m)) => o.max_edge_in_metres = Some(v * m),
            (v, None) => o.mesh.max_edge = Some(v),
        }
    }
    o.mesh.crease_angle = a.crease.to_radians();
    o.up = if a.up == UpArg::Z { export::Up::Z } else { export::Up::Y };
    o.output_unit_in_metres =
        unit_in_metres(&a.units).with_context(|| format!("--units {:?}: use mm, cm, m or in", a.units))?;
    o.read.strict = a.strict;
    o.mesh.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(o)
}

/// Shows progress on stderr: a bar on a terminal, JSON lines for tools.
struct Reporter {
    mode: ProgressArg,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl Reporter {
    fn new(mode: ProgressArg) -> Reporter {
        let mode = if mode == ProgressArg::Auto && !std::io::stderr().is_terminal() { ProgressArg::Off } else { mode };
        Reporter { mode, bar: Mutex::new(None) }
    }

    fn json(&self, phase: &str, done: usize, total: usize) {
        let line = serde_json::json!({ "phase": phase, "done": done, "total": total });
        let mut e = std::io::stderr().lock();
        let _ = writeln!(e, "{line}");
    }

    fn event(&self, p: Progress) {
        match self.mode {
            ProgressArg::Off => {}
            ProgressArg::Json => match p {
                Progress::Reading => self.json("read", 0, 1),
                Progress::Meshing(m) => self.json("mesh", m.done, m.total),
                Progress::Writing => self.json("write", 0, 1),
            },
            ProgressArg::Auto => {
                let Ok(mut bar) = self.bar.lock() else { return };
                match p {
                    Progress::Reading => {
                        let b = indicatif::ProgressBar::new_spinner();
                        b.set_message("reading");
                        b.enable_steady_tick(std::time::Duration::from_millis(120));
                        *bar = Some(b);
                    }
                    Progress::Meshing(m) => {
                        if bar.as_ref().is_none_or(|b| b.length() != Some(m.total as u64)) {
                            if let Some(b) = bar.take() {
                                b.finish_and_clear();
                            }
                            let b = indicatif::ProgressBar::new(m.total as u64);
                            if let Ok(style) = indicatif::ProgressStyle::with_template(
                                "meshing {bar:40} {pos}/{len} faces {elapsed_precise} eta {eta}",
                            ) {
                                b.set_style(style);
                            }
                            *bar = Some(b);
                        }
                        if let Some(b) = bar.as_ref() {
                            b.set_position(m.done as u64);
                        }
                    }
                    Progress::Writing => {
                        if let Some(b) = bar.take() {
                            b.finish_and_clear();
                        }
                        let b = indicatif::ProgressBar::new_spinner();
                        b.set_message("writing");
                        b.enable_steady_tick(std::time::Duration::from_millis(120));
                        *bar = Some(b);
                    }
                }
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut bar) = self.bar.lock() {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
        }
    }
}

/// Runs the conversion; `Ok(true)` when every face was meshed.
pub fn run(a: ConvertArgs) -> anyhow::Result<bool> {
    let opts = options(&a)?;
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global().context("cannot set up the threads")?;
    }
    let out = a.output.clone().unwrap_or_else(|| a.file.with_extension("glb"));
    let format = Format::from_path(&out)
        .with_context(|| format!("{}: unknown output format (use .glb, .gltf, .obj or .stl)", out.display()))?;
    let bytes = std::fs::read(&a.file).with_context(|| format!("cannot read {}", a.file.display()))?;
    let reporter = Reporter::new(a.progress);
    let converted = cadto3d::convert_with_progress(&bytes, &opts, &|p| reporter.event(p));
    let mut converted = match converted {
        Ok(c) => c,
        Err(e) => {
            reporter.finish();
            return Err(anyhow::anyhow!(e)).with_context(|| format!("{} was not converted", a.file.display()));
        }
    };
    let t = Instant::now();
    let written = cadto3d::write_scene(&converted.scene, &out, format, opts.output_unit_in_metres);
    reporter.finish();
    written.with_context(|| format!("cannot write {}", out.display()))?;
    converted.report.timings.write_s = t.elapsed().as_secs_f64();
    let r = &converted.report;
    for p in &r.parts {
        for f in &p.failures {
            eprintln!("warning: part {:?}: face {} ({}) not meshed: {}", p.name, f.entity, f.surface, f.reason);
        }
    }
    for e in &r.edge_failures {
        eprintln!("warning: {e}");
    }
    let ti = &r.timings;
    eprintln!(
        "{}: {} parts, {}/{} faces, {} triangles ({} placed) in {:.2} s (read {:.2}, mesh {:.2}, write {:.2})",
        out.display(),
        r.parts.len(),
        r.faces_meshed,
        r.faces,
        r.triangles,
        r.triangles_placed,
        ti.read_s + ti.edges_s + ti.faces_s + ti.weld_s + ti.scene_s + ti.write_s,
        ti.read_s,
        ti.edges_s + ti.faces_s + ti.weld_s,
        ti.scene_s + ti.write_s
    );
    if let Some(path) = &a.report {
        let json = serde_json::to_vec_pretty(r)?;
        export::write_atomic(path, &json).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(!r.has_failures())
}

#[cfg(test)]
mod tests {
    use super::parse_length;

    #[test]
    fn lengths_take_units_and_exponents() -> anyhow::Result<()> {
        assert_eq!(parse_length("0.05mm")?, (0.05, Some(1e-3)));
        assert_eq!(parse_length("1e-3mm")?, (1e-3, Some(1e-3)));
        assert_eq!(parse_length("2.5E-2")?, (2.5e-2, None));
        assert_eq!(parse_length("2in")?, (2.0, Some(0.0254)));
        assert_eq!(parse_length("0.5 m")?, (0.5, Some(1.0)));
        assert!(parse_length("5 parsecs").is_err());
        assert!(parse_length("-1mm").is_err());
        assert!(parse_length("mm").is_err());
        Ok(())
    }
}
