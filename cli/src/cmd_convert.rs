//! `cadto3d convert`: options, progress, report and exit status around [`cadto3d::convert`].

use anyhow::{bail, Context};
use cadto3d::{ChordSetting, Format, Length, Options, Progress, Rule, Settings};
use clap::{Args, ValueEnum};
use mesher::Quality;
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
pub enum UvArg {
    /// A packed atlas per part mesh.
    Atlas,
    /// No UVs.
    Off,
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
    /// Default: medium, or the settings file's.
    #[arg(long, value_enum)]
    quality: Option<QualityArg>,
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
    /// Normals are split at edges sharper than this, degrees (default 30).
    #[arg(long)]
    crease: Option<f64>,
    /// Per-part settings, `PATTERN=key:value,...`, repeatable: keys quality, chord, chord_rel,
    /// angle, max_edge, crease, uv (on/off). PATTERN is a glob on the part name, or on its assembly paths when
    /// it starts with `/` (`cadto3d info --parts` lists both). The most specific match wins.
    #[arg(long = "part", value_name = "PATTERN=SETTINGS")]
    parts: Vec<String>,
    /// A TOML settings file: `[defaults]` and `[[part]]` rules (see the README). Flags on the
    /// command line override its defaults; --part rules come after its rules.
    #[arg(long, value_name = "FILE")]
    settings: Option<PathBuf>,
    /// Levels of detail by re-tessellation: chords finest first, like `0.05,0.5,2mm` (a unit on
    /// the last applies to bare numbers before it). Each instance becomes a group of
    /// `Name_LOD0..n` nodes.
    #[arg(long, value_name = "CHORDS", conflicts_with_all = ["chord", "chord_rel"])]
    lod: Option<String>,
    /// With --lod: one output file per level (`name_LOD0.glb`, ...) instead of LOD groups.
    #[arg(long, requires = "lod")]
    lod_files: bool,
    /// UVs: `atlas` gives every part mesh a packed, non-overlapping atlas in TEXCOORD_0 (charts
    /// along the B-rep faces, flattened with Boundary First Flattening); `off` writes none.
    /// A part's settings can switch it off with `uv:off`.
    #[arg(long, value_enum, default_value = "atlas")]
    uv: UvArg,
    /// The atlas resolution the padding is measured at, texels.
    #[arg(long, default_value_t = 1024)]
    uv_resolution: u32,
    /// The gutter between charts, texels at --uv-resolution (half of it to the border).
    #[arg(long, default_value_t = 4.0)]
    uv_padding: f64,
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

/// Why a face was meshed with a tangent tip straightened, for the note `convert` prints.
const TIP_NOTE: &str = "two of its edges leave a vertex closer together than their chords' sag";

/// Parses `--lod 0.05,0.5,2mm`: a unit on the last value applies to bare values before it.
fn parse_lods(s: &str) -> anyhow::Result<Vec<Length>> {
    let items: Vec<&str> = s.split(',').map(str::trim).filter(|x| !x.is_empty()).collect();
    if items.is_empty() {
        bail!("--lod {s:?}: give one chord per level, like 0.05,0.5,2mm");
    }
    // The unit of the last value (its trailing letters), for the bare values before it.
    let last = items[items.len() - 1];
    let unit: String =
        last.chars().rev().take_while(char::is_ascii_alphabetic).collect::<Vec<_>>().into_iter().rev().collect();
    let mut out = Vec::with_capacity(items.len());
    for it in &items {
        out.push(match Length::parse(it)? {
            Length::Model(_) if !unit.is_empty() => Length::parse(&format!("{it}{unit}"))?,
            l => l,
        });
    }
    for w in out.windows(2) {
        let m = |l: Length| match l {
            Length::Model(v) => (v, 0),
            Length::Metres(v) => (v, 1),
        };
        let ((a, ua), (b, ub)) = (m(w[0]), m(w[1]));
        if ua == ub && b <= a {
            bail!("--lod {s:?}: the chords must grow from level to level");
        }
    }
    Ok(out)
}

fn options(a: &ConvertArgs) -> anyhow::Result<Options> {
    let mut settings = match &a.settings {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
            Settings::from_toml(&text).with_context(|| format!("{}", path.display()))?
        }
        None => Settings::default(),
    };
    let d = &mut settings.defaults;
    if let Some(q) = a.quality {
        d.quality = Some(match q {
            QualityArg::Low => Quality::Low,
            QualityArg::Medium => Quality::Medium,
            QualityArg::High => Quality::High,
            QualityArg::Max => Quality::Max,
        });
        // A preset on the command line replaces the file's chord and angle.
        d.chord = None;
        d.angle = None;
    }
    if let Some(c) = &a.chord {
        d.chord = Some(ChordSetting::Length(Length::parse(c)?));
    }
    if let Some(r) = a.chord_rel {
        d.chord = Some(ChordSetting::Relative(r));
    }
    if let Some(deg) = a.angle {
        d.angle = Some(deg.to_radians());
    }
    if let Some(e) = &a.max_edge {
        d.max_edge = Some(Length::parse(e)?);
    }
    if let Some(c) = a.crease {
        d.crease_angle = Some(c.to_radians());
    }
    for p in &a.parts {
        settings.rules.push(Rule::parse(p).with_context(|| format!("--part {p:?}"))?);
    }
    settings.validate()?;
    let mut o = Options { settings, ..Options::default() };
    if let Some(l) = &a.lod {
        o.lods = parse_lods(l)?;
        o.lod_files = a.lod_files;
    }
    o.up = if a.up == UpArg::Z { export::Up::Z } else { export::Up::Y };
    o.output_unit_in_metres =
        cadto3d::unit_in_metres(&a.units).with_context(|| format!("--units {:?}: use mm, cm, m or in", a.units))?;
    o.read.strict = a.strict;
    o.uv = match a.uv {
        UvArg::Off => None,
        UvArg::Atlas => {
            if a.uv_resolution < 16 || !(a.uv_padding.is_finite() && a.uv_padding >= 0.0) {
                bail!("--uv-resolution must be at least 16 and --uv-padding a non-negative number of texels");
            }
            Some(uv::UvOptions { resolution: a.uv_resolution, padding: a.uv_padding, ..uv::UvOptions::default() })
        }
    };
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
    if converted.level_scenes.is_empty() {
        let written = cadto3d::write_scene(&converted.scene, &out, format, opts.output_unit_in_metres);
        reporter.finish();
        written.with_context(|| format!("cannot write {}", out.display()))?;
    } else {
        // One file per level: name_LOD0.glb, name_LOD1.glb, ...
        let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let ext = out.extension().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        for (i, scene) in converted.level_scenes.iter().enumerate() {
            let path = out.with_file_name(format!("{stem}_LOD{i}.{ext}"));
            let written = cadto3d::write_scene(scene, &path, format, opts.output_unit_in_metres);
            if written.is_err() {
                reporter.finish();
            }
            written.with_context(|| format!("cannot write {}", path.display()))?;
        }
        reporter.finish();
    }
    converted.report.timings.write_s = t.elapsed().as_secs_f64();
    let r = &converted.report;
    for p in &r.parts {
        for f in &p.failures {
            eprintln!("warning: part {:?}: face {} ({}) not meshed: {}", p.name, f.entity, f.surface, f.reason);
        }
        for f in &p.straightened_faces {
            eprintln!("note: part {:?}: face {f} meshed with a tangent tip straightened in (u,v) ({TIP_NOTE})", p.name);
        }
        if let Some(e) = p.uv.as_ref().and_then(|u| u.error.as_ref()) {
            eprintln!("warning: part {:?}: written without UVs: {e}", p.name);
        }
    }
    for e in &r.edge_failures {
        eprintln!("warning: {e}");
    }
    for l in r.levels.iter().skip(1) {
        for p in &l.parts {
            for f in &p.failures {
                eprintln!(
                    "warning: LOD{} part {:?}: face {} ({}) not meshed: {}",
                    l.level, p.name, f.entity, f.surface, f.reason
                );
            }
            for f in &p.straightened_faces {
                eprintln!(
                    "note: LOD{} part {:?}: face {f} meshed with a tangent tip straightened in (u,v) ({TIP_NOTE})",
                    l.level, p.name
                );
            }
        }
    }
    if r.faces == 0 {
        // A wireframe-only file (curves, no faces) or one without shapes: engines import such
        // a file as empty nodes, and some (assimp) refuse a scene without meshes.
        eprintln!(
            "warning: {} has no faces or tessellated shapes to mesh; the output holds the node hierarchy only",
            a.file.display()
        );
    }
    if r.read_warnings > 0 {
        // What the reader skipped or mended (a damaged record, triangles at 10³⁰⁰) is in the
        // report's count only, otherwise.
        eprintln!(
            "note: {} read warning{}; `cadto3d info --all-warnings {:?}` lists them",
            r.read_warnings,
            if r.read_warnings == 1 { "" } else { "s" },
            a.file.display()
        );
    }
    for l in &r.levels {
        eprintln!(
            "LOD{}: chord x{:.3}, {} triangles, {} faces meshed",
            l.level, l.chord_scale, l.triangles, l.faces_meshed
        );
    }
    let ti = &r.timings;
    eprintln!(
        "{}: {} parts, {}/{} faces, {} triangles ({} placed) in {:.2} s \
         (read {:.2}, mesh {:.2}, UVs {:.2}, write {:.2})",
        out.display(),
        r.parts.len(),
        r.faces_meshed,
        r.faces,
        r.triangles,
        r.triangles_placed,
        ti.read_s + ti.prepare_s + ti.edges_s + ti.faces_s + ti.weld_s + ti.scene_s + ti.write_s,
        ti.read_s,
        ti.prepare_s + ti.edges_s + ti.faces_s + ti.weld_s,
        ti.uv_s,
        ti.scene_s - ti.uv_s + ti.write_s
    );
    if let Some(path) = &a.report {
        let json = serde_json::to_vec_pretty(r)?;
        export::write_atomic(path, &json).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(!r.has_failures())
}

#[cfg(test)]
mod tests {
    use super::parse_lods;
    use cadto3d::Length;

    #[test]
    fn lod_lists_share_the_last_unit() -> anyhow::Result<()> {
        let l = parse_lods("0.05,0.5,2mm")?;
        assert_eq!(l.len(), 3);
        for (got, want) in l.iter().zip([0.05e-3, 0.5e-3, 2e-3]) {
            match got {
                Length::Metres(m) => assert!((m - want).abs() < 1e-15, "{m} vs {want}"),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(parse_lods("0.1,1")?, vec![Length::Model(0.1), Length::Model(1.0)]);
        assert!(parse_lods("0.5,0.05mm").is_err(), "levels must coarsen");
        assert!(parse_lods("").is_err());
        assert!(parse_lods("1,x").is_err());
        Ok(())
    }
}
