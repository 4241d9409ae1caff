//! The `cadto3d` command.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "cadto3d", version, about = "STEP (AP203/AP214/AP242) to game-engine meshes")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Info { file, json, all_warnings } => {
            let bytes = std::fs::read(&file).with_context(|| format!("cannot read {}", file.display()))?;
            let read =
                cadto3d::read(&bytes).with_context(|| format!("{} is not a readable STEP file", file.display()))?;
            let s = cadto3d::summarize(&read);
            if json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                print_text(&file, &s, &read, all_warnings);
            }
            Ok(())
        }
    }
}

fn print_text(file: &std::path::Path, s: &cadto3d::Summary, read: &cadto3d::StepModel, all_warnings: bool) {
    println!(
        "{}  ({:.1} kB, {} entities, {} complex)",
        file.display(),
        s.bytes as f64 / 1e3,
        s.entities,
        s.complex_entities
    );
    println!("schema:      {}", s.step_schemas.join(", "));
    println!("system:      {} | {}", s.originating_system, s.preprocessor);
    println!(
        "units:       {} ({} m{}), angles {}",
        s.units.length,
        s.units.length_in_metres,
        if s.units.length_declared { "" } else { ", assumed" },
        s.units.plane_angle
    );
    println!(
        "totals:      {} instances, {} solids, {} shells, {} faces (per placed instance)",
        s.instances, s.solids, s.shells, s.faces
    );
    if s.tessellated_triangles > 0 {
        println!("tessellated: {} triangles", s.tessellated_triangles);
    }
    if let Some(b) = &s.bbox {
        println!(
            "bbox:        [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
            b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]
        );
    }
    println!("surfaces:    {}", s.surface_types.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" "));
    println!("assembly:");
    for n in &s.assembly {
        print_node(n, s, 1);
    }
    println!("parts:");
    for p in &s.parts {
        println!(
            "  [{}] {:<32} x{:<3} solids {:<3} shells {:<3} faces {:<5}{}",
            p.index,
            p.name,
            p.instances,
            p.solids,
            p.shells,
            p.faces,
            if p.invisible_items > 0 { format!(" ({} hidden)", p.invisible_items) } else { String::new() }
        );
    }
    if !s.colours.is_empty() {
        println!("colours:");
        for c in &s.colours {
            println!(
                "  rgb({:.3}, {:.3}, {:.3}) transparency {:.2} {}",
                c.rgb[0], c.rgb[1], c.rgb[2], c.transparency, c.name
            );
        }
    }
    if !s.layers.is_empty() {
        println!(
            "layers:      {}",
            s.layers
                .iter()
                .map(|l| format!("{}({}{})", l.name, l.items, if l.invisible { ", hidden" } else { "" }))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    if !s.unsupported.is_empty() {
        println!(
            "unsupported: {}",
            s.unsupported.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" ")
        );
    }
    let ignored: usize = s.ignored.values().sum();
    if ignored > 0 {
        println!("ignored:     {ignored} records of {} metadata/PMI types", s.ignored.len());
    }
    println!("warnings:    {}", s.num_warnings);
    let limit = if all_warnings { usize::MAX } else { 20 };
    for w in read.report.warnings.iter().take(limit) {
        println!("  {w}");
    }
    if read.report.warnings.len() > limit {
        println!("  … {} more (--all-warnings)", read.report.warnings.len() - limit);
    }
}

fn print_node(n: &cadto3d::NodeSummary, s: &cadto3d::Summary, depth: usize) {
    let p = &s.parts[n.part];
    println!("{}{}  [part {}: {} faces]", "  ".repeat(depth), n.name, n.part, p.faces);
    for c in &n.children {
        print_node(c, s, depth + 1);
    }
}
