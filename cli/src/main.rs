//! The `cadto3d` command.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

mod cmd_convert;
use cmd_convert::ConvertArgs;

#[derive(Parser)]
#[command(name = "cadto3d", version, about = "STEP (AP203/AP214/AP242) to game-engine meshes")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Convert a STEP file to GLB (default), glTF, OBJ or STL, chosen by the output's extension.
    ///
    /// Exit codes: 0 written cleanly, 3 written but some faces failed (listed on stderr and in
    /// the report), 1 nothing written (unreadable input, bad options, write error), 2 usage.
    Convert(Box<ConvertArgs>),
    /// Describe a STEP file: schema, units, entity counts, assembly, faces, colours, box, warnings.
    Info {
        /// The STEP file.
        file: PathBuf,
        /// Print the versioned JSON summary (schema `cadto3d.info/1`) instead of text.
        #[arg(long)]
        json: bool,
        /// List every warning instead of the first 20.
        #[arg(long)]
        all_warnings: bool,
        /// List only the parts: index, name and assembly paths, which `convert --part` and the
        /// settings file's patterns match against.
        #[arg(long)]
        parts: bool,
    },
}

/// Exit code for "written, but some faces failed".
const EXIT_WITH_FAILURES: u8 = 3;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Convert(args) => cmd_convert::run(*args).map(|clean| if clean { 0 } else { EXIT_WITH_FAILURES }),
        Command::Info { file, json, all_warnings, parts } => info(&file, json, all_warnings, parts).map(|()| 0),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            // A closed pipe (`cadto3d info x.step | head`) is not a failure.
            if e.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn info(file: &std::path::Path, json: bool, all_warnings: bool, parts: bool) -> anyhow::Result<()> {
    {
        {
            let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
            let read =
                cadto3d::read(&bytes).with_context(|| format!("{} is not a readable STEP file", file.display()))?;
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            if parts {
                print_parts(&mut out, &read.model, json)?;
                out.flush()?;
                return Ok(());
            }
            let s = cadto3d::summarize(&read);
            if json {
                serde_json::to_writer_pretty(&mut out, &s)?;
                writeln!(out)?;
            } else {
                print_text(&mut out, file, &s, &read, all_warnings)?;
            }
            out.flush()?;
            Ok(())
        }
    }
}

/// The parts with their assembly paths, as text or JSON.
fn print_parts(out: &mut impl Write, model: &cadto3d::nurbs::Model, json: bool) -> anyhow::Result<()> {
    let paths = cadto3d::assembly_paths(model);
    if json {
        let list: Vec<serde_json::Value> = model
            .parts
            .iter()
            .zip(&paths)
            .enumerate()
            .map(|(i, (p, paths))| serde_json::json!({ "index": i, "name": p.name, "paths": paths }))
            .collect();
        serde_json::to_writer_pretty(&mut *out, &list)?;
        writeln!(out)?;
        return Ok(());
    }
    for (i, (p, paths)) in model.parts.iter().zip(&paths).enumerate() {
        writeln!(out, "[{i}] {}", p.name)?;
        for path in paths {
            writeln!(out, "    {path}")?;
        }
    }
    Ok(())
}

fn print_text(
    out: &mut impl Write,
    file: &std::path::Path,
    s: &cadto3d::Summary,
    read: &cadto3d::StepModel,
    all_warnings: bool,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{}  ({:.1} kB, {} entities, {} complex)",
        file.display(),
        s.bytes as f64 / 1e3,
        s.entities,
        s.complex_entities
    )?;
    writeln!(out, "schema:      {}", s.step_schemas.join(", "))?;
    writeln!(out, "system:      {} | {}", s.originating_system, s.preprocessor)?;
    writeln!(
        out,
        "units:       {} ({} m{}), angles {}",
        s.units.length,
        s.units.length_in_metres,
        if s.units.length_declared { "" } else { ", assumed" },
        s.units.plane_angle
    )?;
    writeln!(
        out,
        "totals:      {} instances, {} solids, {} shells, {} faces (per placed instance)",
        s.instances, s.solids, s.shells, s.faces
    )?;
    if s.tessellated_triangles > 0 {
        writeln!(out, "tessellated: {} triangles", s.tessellated_triangles)?;
    }
    if let Some(b) = &s.bbox {
        writeln!(
            out,
            "bbox:        [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
            b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]
        )?;
    }
    writeln!(
        out,
        "surfaces:    {}",
        s.surface_types.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" ")
    )?;
    writeln!(out, "assembly:")?;
    for n in &s.assembly {
        print_node(out, n, s, 1)?;
    }
    writeln!(out, "parts:")?;
    for p in &s.parts {
        writeln!(
            out,
            "  [{}] {:<32} x{:<3} solids {:<3} shells {:<3} faces {:<5}{}",
            p.index,
            p.name,
            p.instances,
            p.solids,
            p.shells,
            p.faces,
            if p.invisible_items > 0 { format!(" ({} hidden)", p.invisible_items) } else { String::new() }
        )?;
    }
    if !s.colours.is_empty() {
        writeln!(out, "colours:")?;
        for c in &s.colours {
            writeln!(
                out,
                "  rgb({:.3}, {:.3}, {:.3}) transparency {:.2} {}",
                c.rgb[0], c.rgb[1], c.rgb[2], c.transparency, c.name
            )?;
        }
    }
    if !s.layers.is_empty() {
        writeln!(
            out,
            "layers:      {}",
            s.layers
                .iter()
                .map(|l| format!("{}({}{})", l.name, l.items, if l.invisible { ", hidden" } else { "" }))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
    }
    if !s.unsupported.is_empty() {
        writeln!(
            out,
            "unsupported: {}",
            s.unsupported.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" ")
        )?;
    }
    let ignored: usize = s.ignored.values().sum();
    if ignored > 0 {
        writeln!(out, "ignored:     {ignored} records of {} metadata/PMI types", s.ignored.len())?;
    }
    writeln!(out, "warnings:    {}", s.num_warnings)?;
    let limit = if all_warnings { usize::MAX } else { 20 };
    for w in read.report.warnings.iter().take(limit) {
        writeln!(out, "  {w}")?;
    }
    if read.report.warnings.len() > limit {
        writeln!(out, "  … {} more (--all-warnings)", read.report.warnings.len() - limit)?;
    }
    Ok(())
}

fn print_node(
    out: &mut impl Write,
    n: &cadto3d::NodeSummary,
    s: &cadto3d::Summary,
    depth: usize,
) -> std::io::Result<()> {
    let p = &s.parts[n.part];
    writeln!(out, "{}{}  [part {}: {} faces]", "  ".repeat(depth), n.name, n.part, p.faces)?;
    for c in &n.children {
        print_node(out, c, s, depth + 1)?;
    }
    Ok(())
}
