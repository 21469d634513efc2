//! `report.md` and `report.html`, with every table read back from the CSV files the items wrote.

use anyhow::{Context, Result};
use std::fmt::Write as _;

use super::table::Table;
use super::{Args, Ctx, DEFAULT_OUT, ItemDoc, TableRef};

/// The command that makes one item alone.
pub fn item_command(args: &Args, id: &str) -> String {
    let mut c = format!("softswitch reproduce --only {id}");
    if args.out != std::path::Path::new(DEFAULT_OUT) {
        let _ = write!(c, " --out {}", args.out.display());
    }
    if let Some(p) = &args.presets {
        let _ = write!(c, " --presets {}", p.display());
    }
    if let Some(p) = &args.measured {
        let _ = write!(c, " --measured {}", p.display());
    }
    c
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn md_table(t: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", t.header.iter().map(|h| md_cell(h)).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(s, "|{}|", t.header.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
    for r in &t.rows {
        let _ = writeln!(s, "| {} |", r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | "));
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Escape for HTML and turn `code` spans into <code> elements.
fn html_text(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in esc(s).split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            out.push_str(part);
        }
    }
    out
}

fn html_table(t: &Table) -> String {
    let mut s = String::from("<table>\n<thead><tr>");
    for h in &t.header {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for r in &t.rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", esc(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
    s
}

fn read(ctx: &Ctx, t: &TableRef) -> Result<Table> {
    Table::read_csv(&ctx.out.join(&t.csv)).with_context(|| format!("report: reading back {}", t.csv))
}

/// Read a table back from its CSV and append it, captioned, to both reports.
fn push_table(ctx: &Ctx, md: &mut String, html: &mut String, t: &TableRef) -> Result<()> {
    let table = read(ctx, t)?;
    let _ = writeln!(md, "**{}** (from `{}`)\n", t.caption, t.csv);
    md.push_str(&md_table(&table));
    md.push('\n');
    let _ = writeln!(html, "<p><b>{}</b> (from <code>{}</code>)</p>", esc(&t.caption), esc(&t.csv));
    html.push_str(&html_table(&table));
    Ok(())
}

const CSS: &str = "body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}\
td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}\
th{background:#eee}img{max-width:100%;border:1px solid #ddd}code{background:#f4f4f4;padding:0 0.2em}";

/// Write `report.md` and `report.html` into the output folder.
pub fn write(ctx: &Ctx, args: &Args, docs: &[ItemDoc], provenance: &[TableRef]) -> Result<()> {
    let title = "Thesis figures and tables from the softswitch model";
    let intro = [
        format!(
            "Every item below is the model's version of a figure or table of the thesis, computed from the \
             presets in `{}/`. The thesis' measured (experiment) numbers shown beside ours are read \
             from `{}`, which names the table, row and column of each. The thesis' \
             own model results that are withheld are not reproduced or guessed: the numbers here are what \
             this model gives, with no parameter fitted to the measurements.",
            super::provenance::display_path(&ctx.inputs.presets).trim_end_matches('/'),
            super::provenance::display_path(&ctx.inputs.measured_path)
        ),
        "Pressures are absolute unless a column says otherwise; efficiencies are Eq 4.1 with pressures \
         measured from the tank line (model-notes). Every table is read back from the CSV file named \
         above it."
            .to_string(),
    ];
    let mut md = String::new();
    let mut html = String::new();
    let _ = writeln!(md, "# {title}\n");
    let _ = writeln!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>",
        esc(title),
        esc(title)
    );
    for p in &intro {
        let _ = writeln!(md, "{p}\n");
        let _ = writeln!(html, "<p>{}</p>", html_text(p));
    }
    let _ = writeln!(md, "Items:\n");
    html.push_str("<ul>\n");
    for d in docs {
        let _ = writeln!(md, "- [`{}`](#{}): {}", d.id, d.id.replace('.', ""), d.title);
        let _ =
            writeln!(html, "<li><a href=\"#{}\"><code>{}</code></a>: {}</li>", esc(&d.id), esc(&d.id), esc(&d.title));
    }
    md.push('\n');
    html.push_str("</ul>\n");

    for d in docs {
        let _ = writeln!(md, "## {}\n", d.id);
        let _ = writeln!(md, "{}\n", d.title);
        let _ = writeln!(html, "<h2 id=\"{}\">{}</h2>\n<p>{}</p>", esc(&d.id), esc(&d.id), esc(&d.title));
        let files: Vec<String> = d.preset_files.iter().map(|f| super::provenance::display_path(f)).collect();
        let presets = format!("{} (files: {})", d.presets.join(", "), files.join(", "));
        let cmd = item_command(args, &d.id);
        let _ = writeln!(md, "- Presets: {presets}");
        let _ = writeln!(md, "- Command: `{cmd}`");
        let _ = writeln!(md, "- Wall time: {:.2} s", d.wall_s);
        html.push_str("<ul>\n");
        let _ = writeln!(html, "<li>Presets: {}</li>", esc(&presets));
        let _ = writeln!(html, "<li>Command: <code>{}</code></li>", esc(&cmd));
        let _ = writeln!(html, "<li>Wall time: {:.2} s</li>", d.wall_s);
        if !d.data.is_empty() {
            let list = d.data.iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(", ");
            let _ = writeln!(md, "- Data: {list}");
            let _ = writeln!(html, "<li>Data: {}</li>", html_text(&list));
        }
        md.push('\n');
        html.push_str("</ul>\n");
        for p in &d.text {
            let _ = writeln!(md, "{p}\n");
            let _ = writeln!(html, "<p>{}</p>", html_text(p));
        }
        for img in &d.images {
            let svg = std::path::Path::new(img).with_extension("svg").display().to_string();
            let _ = writeln!(md, "![{}]({img})\n\n(vector: [{svg}]({svg}))\n", d.id);
            let _ = writeln!(
                html,
                "<p><img src=\"{}\" alt=\"{}\"><br><a href=\"{}\">SVG</a></p>",
                esc(img),
                esc(&d.id),
                esc(&svg)
            );
        }
        for t in &d.tables {
            push_table(ctx, &mut md, &mut html, t)?;
        }
    }

    let _ = writeln!(md, "## Provenance\n");
    let _ = writeln!(html, "<h2 id=\"provenance\">Provenance</h2>");
    for t in provenance {
        push_table(ctx, &mut md, &mut html, t)?;
    }
    html.push_str("</body>\n</html>\n");
    std::fs::write(ctx.out.join("report.md"), md)?;
    std::fs::write(ctx.out.join("report.html"), html)?;
    Ok(())
}
