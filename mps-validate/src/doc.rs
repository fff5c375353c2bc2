//! A tiny document model rendered both as Markdown (`index.md`) and as a self-contained
//! HTML page (`index.html`, SVG figures inlined), so the two never disagree.

use std::fmt::Write as _;
use std::path::Path;

/// One block of the report.
pub enum Block {
    /// Heading of a level (1-3).
    Heading(u8, String),
    /// A paragraph (plain text; `code` spans allowed in Markdown only).
    Para(String),
    /// A bullet list.
    List(Vec<String>),
    /// A table: header and rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// An SVG figure file (relative to the report directory) and its caption.
    Figure(String, String),
}

/// The whole report.
#[derive(Default)]
pub struct Doc {
    /// Blocks in order.
    pub blocks: Vec<Block>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Doc {
    /// Appends a block.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// Markdown rendering.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        for b in &self.blocks {
            match b {
                Block::Heading(l, t) => {
                    let _ = writeln!(s, "{} {t}\n", "#".repeat(*l as usize));
                }
                Block::Para(t) => {
                    let _ = writeln!(s, "{t}\n");
                }
                Block::List(items) => {
                    for i in items {
                        let _ = writeln!(s, "* {i}");
                    }
                    s.push('\n');
                }
                Block::Table(h, rows) => {
                    let _ = writeln!(s, "| {} |", h.join(" | "));
                    let _ = writeln!(s, "|{}", "---|".repeat(h.len()));
                    for r in rows {
                        let _ = writeln!(s, "| {} |", r.join(" | "));
                    }
                    s.push('\n');
                }
                Block::Figure(f, c) => {
                    let _ = writeln!(s, "![{c}]({f})\n\n*{c}*\n");
                }
            }
        }
        s
    }

    /// Self-contained HTML: every SVG is read from `dir` and inlined.
    pub fn to_html(&self, dir: &Path, title: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #aaa;padding:2px 6px;font-size:13px}}th{{background:#eee}}figure{{margin:1em 0}}figcaption{{font-style:italic}}</style></head><body>",
            esc(title)
        );
        for b in &self.blocks {
            match b {
                Block::Heading(l, t) => {
                    let _ = writeln!(s, "<h{l}>{}</h{l}>", esc(t));
                }
                Block::Para(t) => {
                    let _ = writeln!(s, "<p>{}</p>", esc(&t.replace('`', "")));
                }
                Block::List(items) => {
                    s.push_str("<ul>");
                    for i in items {
                        let _ = write!(s, "<li>{}</li>", esc(&i.replace('`', "")));
                    }
                    s.push_str("</ul>\n");
                }
                Block::Table(h, rows) => {
                    s.push_str("<table><tr>");
                    for c in h {
                        let _ = write!(s, "<th>{}</th>", esc(c));
                    }
                    s.push_str("</tr>\n");
                    for r in rows {
                        s.push_str("<tr>");
                        for c in r {
                            let _ = write!(s, "<td>{}</td>", esc(&c.replace('`', "")));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</table>\n");
                }
                Block::Figure(f, c) => {
                    let svg = std::fs::read_to_string(dir.join(f))
                        .unwrap_or_else(|_| format!("<p><b>figure {} missing</b></p>", esc(f)));
                    let svg = match svg.find("<svg") {
                        Some(k) => &svg[k..],
                        None => &svg[..],
                    };
                    let _ = writeln!(
                        s,
                        "<figure>{svg}<figcaption>{}</figcaption></figure>",
                        esc(c)
                    );
                }
            }
        }
        s.push_str("</body></html>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_inlines_svg_and_escapes_text() {
        let dir = std::env::temp_dir().join(format!("mps-doc-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("f.svg"),
            "<?xml version=\"1.0\"?>\n<svg width=\"1\"></svg>",
        )
        .unwrap();
        let mut d = Doc::default();
        d.push(Block::Heading(1, "a < b".into()));
        d.push(Block::Figure("f.svg".into(), "cap".into()));
        let h = d.to_html(&dir, "t");
        assert!(h.contains("<svg width=\"1\"></svg>") && !h.contains("<?xml"));
        assert!(h.contains("a &lt; b"));
        assert!(d.to_markdown().contains("![cap](f.svg)"));
        let _ = std::fs::remove_dir_all(dir);
    }
}
