//! `index.html`: one self-contained page per run with `--out` — the run's inputs and
//! settings, the measured figures next to the criteria (and the paper's numbers where
//! there are some), every figure inline (SVG) and tables.
//!
//! The page loads nothing: no external script, font, style sheet or image. Its one inline
//! script checks the page after load — every `<svg>` of a figure has a non-zero size and
//! drawn content, and no script error happened (`window.onerror`) — and writes the result
//! into `<div id="selfcheck" data-status="ok|failed" ...>`, which a browser test reads
//! (`chromium --headless --dump-dom`).

/// Escape text for HTML.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A verdict cell of a criteria table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// The criterion is met.
    Pass,
    /// It is not.
    Fail,
    /// Informational, no criterion.
    Info,
}

impl Check {
    /// From a boolean.
    pub fn of(ok: bool) -> Check {
        if ok { Check::Pass } else { Check::Fail }
    }

    fn cell(self) -> &'static str {
        match self {
            Check::Pass => "<td class=\"pass\">met</td>",
            Check::Fail => "<td class=\"fail\">NOT met</td>",
            Check::Info => "<td class=\"info\">—</td>",
        }
    }
}

/// One row of a criteria table: what, measured, criterion, paper, verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Criterion {
    /// What is measured.
    pub what: String,
    /// The measured value (with unit).
    pub measured: String,
    /// The criterion (e.g. `<= 3 mm`).
    pub criterion: String,
    /// The paper's number, if it gives one.
    pub paper: String,
    /// Verdict.
    pub check: Check,
}

impl Criterion {
    /// A row.
    pub fn new(
        what: impl Into<String>,
        measured: impl Into<String>,
        criterion: impl Into<String>,
        check: Check,
    ) -> Self {
        Criterion {
            what: what.into(),
            measured: measured.into(),
            criterion: criterion.into(),
            paper: String::new(),
            check,
        }
    }

    /// With the paper's number.
    pub fn paper(mut self, p: impl Into<String>) -> Self {
        self.paper = p.into();
        self
    }
}

/// A part of the page.
#[derive(Debug, Clone, PartialEq)]
enum Block {
    Heading(String),
    Paragraph(String),
    KeyValues(Vec<(String, String)>),
    Table(Vec<String>, Vec<Vec<String>>),
    Criteria(Vec<Criterion>),
    Figure(String, String),
    Pre(String),
    Raw(String),
    Files(Vec<(String, String)>),
}

/// A report page being built.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    title: String,
    blocks: Vec<Block>,
}

impl Page {
    /// A page with a title.
    pub fn new(title: impl Into<String>) -> Self {
        Page {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// A section heading.
    pub fn heading(&mut self, h: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Heading(h.into()));
        self
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, p: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Paragraph(p.into()));
        self
    }

    /// A two-column table of names and values (inputs and settings).
    pub fn key_values(&mut self, kv: Vec<(String, String)>) -> &mut Self {
        self.blocks.push(Block::KeyValues(kv));
        self
    }

    /// A table with a header row (plain text cells).
    pub fn table(&mut self, header: Vec<String>, rows: Vec<Vec<String>>) -> &mut Self {
        self.blocks.push(Block::Table(header, rows));
        self
    }

    /// The measured figures next to the criteria (and the paper's numbers).
    pub fn criteria(&mut self, rows: Vec<Criterion>) -> &mut Self {
        self.blocks.push(Block::Criteria(rows));
        self
    }

    /// A figure: its file name (the caption links to it) and its SVG text, inlined.
    pub fn figure(&mut self, name: impl Into<String>, svg: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Figure(name.into(), svg.into()));
        self
    }

    /// Preformatted text.
    pub fn pre(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Pre(text.into()));
        self
    }

    /// Markdown as written by the project's reports (headings, tables, lists, paragraphs,
    /// `**bold**` and `` `code` ``), converted to HTML.
    pub fn markdown(&mut self, md: &str) -> &mut Self {
        self.blocks.push(Block::Raw(markdown_to_html(md)));
        self
    }

    /// The files of the run, with what each holds (linked, relative to the page).
    pub fn files(&mut self, files: Vec<(String, String)>) -> &mut Self {
        self.blocks.push(Block::Files(files));
        self
    }

    /// Number of figures.
    pub fn figure_count(&self) -> usize {
        self.blocks
            .iter()
            .filter(|b| matches!(b, Block::Figure(..)))
            .count()
    }

    /// The HTML text.
    pub fn render(&self) -> String {
        let mut h = String::with_capacity(1 << 16);
        h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        h.push_str(&format!("<title>{}</title>\n", esc(&self.title)));
        h.push_str("<style>\n");
        h.push_str(CSS);
        h.push_str("</style>\n<script>\n");
        h.push_str(ERROR_HOOK);
        h.push_str("</script>\n</head>\n<body>\n");
        h.push_str(&format!("<h1>{}</h1>\n", esc(&self.title)));
        let mut toc = Vec::new();
        for b in &self.blocks {
            if let Block::Heading(t) = b {
                toc.push(t.clone());
            }
        }
        if toc.len() > 2 {
            h.push_str("<nav><ul>");
            for (k, t) in toc.iter().enumerate() {
                h.push_str(&format!("<li><a href=\"#s{k}\">{}</a></li>", esc(t)));
            }
            h.push_str("</ul></nav>\n");
        }
        let mut section = 0;
        for b in &self.blocks {
            match b {
                Block::Heading(t) => {
                    h.push_str(&format!("<h2 id=\"s{section}\">{}</h2>\n", esc(t)));
                    section += 1;
                }
                Block::Paragraph(p) => h.push_str(&format!("<p>{}</p>\n", esc(p))),
                Block::KeyValues(kv) => {
                    h.push_str("<table class=\"kv\">\n");
                    for (k, v) in kv {
                        h.push_str(&format!(
                            "<tr><th>{}</th><td>{}</td></tr>\n",
                            esc(k),
                            esc(v)
                        ));
                    }
                    h.push_str("</table>\n");
                }
                Block::Table(head, rows) => table(&mut h, head, rows),
                Block::Criteria(rows) => {
                    h.push_str("<table class=\"criteria\">\n<tr><th>measured</th><th>ours</th><th>criterion</th><th>paper</th><th>verdict</th></tr>\n");
                    for r in rows {
                        h.push_str(&format!(
                            "<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td>{}</tr>\n",
                            esc(&r.what),
                            esc(&r.measured),
                            esc(&r.criterion),
                            if r.paper.is_empty() { "—".to_string() } else { esc(&r.paper) },
                            r.check.cell()
                        ));
                    }
                    h.push_str("</table>\n");
                }
                Block::Figure(name, svg) => {
                    h.push_str(&format!(
                        "<figure class=\"plot\" data-name=\"{}\">\n",
                        esc(name)
                    ));
                    h.push_str(strip_prolog(svg));
                    h.push_str(&format!(
                        "\n<figcaption><a href=\"{0}\">{0}</a></figcaption>\n</figure>\n",
                        esc(name)
                    ));
                }
                Block::Pre(t) => h.push_str(&format!("<pre>{}</pre>\n", esc(t))),
                Block::Raw(r) => h.push_str(r),
                Block::Files(files) => {
                    h.push_str(
                        "<table class=\"files\">\n<tr><th>file</th><th>what it holds</th></tr>\n",
                    );
                    for (n, d) in files {
                        h.push_str(&format!(
                            "<tr><td><a href=\"{0}\">{0}</a></td><td>{1}</td></tr>\n",
                            esc(n),
                            esc(d)
                        ));
                    }
                    h.push_str("</table>\n");
                }
            }
        }
        h.push_str(&format!(
            "<div id=\"selfcheck\" data-status=\"pending\" data-figures=\"{}\"></div>\n",
            self.figure_count()
        ));
        h.push_str("<footer>Written by safegait. One file: no external scripts, fonts or style sheets; the figures are inline SVG (also beside this file).</footer>\n");
        h.push_str("<script>\n");
        h.push_str(SELF_CHECK);
        h.push_str("</script>\n</body>\n</html>\n");
        h
    }
}

fn table(h: &mut String, head: &[String], rows: &[Vec<String>]) {
    h.push_str("<table>\n<tr>");
    for c in head {
        h.push_str(&format!("<th>{}</th>", esc(c)));
    }
    h.push_str("</tr>\n");
    for r in rows {
        h.push_str("<tr>");
        for c in r {
            let num = c
                .trim()
                .trim_start_matches(['-', '+'])
                .chars()
                .next()
                .is_some_and(|ch| ch.is_ascii_digit());
            if num {
                h.push_str(&format!("<td class=\"num\">{}</td>", esc(c)));
            } else {
                h.push_str(&format!("<td>{}</td>", esc(c)));
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The SVG element without an XML prolog or doctype.
fn strip_prolog(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// Inline Markdown: escape, then `**bold**` and `` `code` ``.
fn inline(s: &str) -> String {
    let e = esc(s);
    let mut out = String::with_capacity(e.len());
    let mut bold = false;
    let mut code = false;
    let mut rest = e.as_str();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = r;
        } else if let Some(r) = rest.strip_prefix('`') {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
            rest = r;
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    if code {
        out.push_str("</code>");
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// The Markdown of the project's reports as HTML: `#` headings, `|` tables (the second row
/// is the separator), `-` lists and paragraphs.
pub fn markdown_to_html(md: &str) -> String {
    let mut h = String::new();
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    let cells = |l: &str| -> Vec<String> {
        let t = l.trim().trim_start_matches('|').trim_end_matches('|');
        t.split('|').map(|c| c.trim().to_string()).collect()
    };
    while i < lines.len() {
        let l = lines[i].trim_end();
        if l.trim().is_empty() {
            i += 1;
        } else if l.starts_with('#') {
            let level = l.chars().take_while(|c| *c == '#').count().clamp(1, 4) + 1;
            let text = l.trim_start_matches('#').trim();
            h.push_str(&format!("<h{level}>{}</h{level}>\n", inline(text)));
            i += 1;
        } else if l.trim_start().starts_with('|') {
            let head = cells(l);
            i += 1;
            if i < lines.len() && lines[i].contains("---") {
                i += 1;
            }
            h.push_str("<table>\n<tr>");
            for c in &head {
                h.push_str(&format!("<th>{}</th>", inline(c)));
            }
            h.push_str("</tr>\n");
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                h.push_str("<tr>");
                for c in cells(lines[i]) {
                    h.push_str(&format!("<td>{}</td>", inline(&c)));
                }
                h.push_str("</tr>\n");
                i += 1;
            }
            h.push_str("</table>\n");
        } else if l.trim_start().starts_with("- ") {
            h.push_str("<ul>\n");
            while i < lines.len() && lines[i].trim_start().starts_with("- ") {
                let item = lines[i].trim_start().trim_start_matches("- ");
                h.push_str(&format!("<li>{}</li>\n", inline(item)));
                i += 1;
            }
            h.push_str("</ul>\n");
        } else {
            let mut para = Vec::new();
            while i < lines.len() {
                let m = lines[i].trim();
                if m.is_empty() || m.starts_with('#') || m.starts_with('|') || m.starts_with("- ") {
                    break;
                }
                para.push(m);
                i += 1;
            }
            h.push_str(&format!("<p>{}</p>\n", inline(&para.join(" "))));
        }
    }
    h
}

const CSS: &str = "body{font-family:'DejaVu Sans',Arial,Helvetica,sans-serif;color:#1e1e1e;max-width:1560px;margin:0 auto;padding:12px 24px;background:#fff}
h1{font-size:26px;margin:8px 0 4px}h2{font-size:20px;margin:28px 0 8px;border-bottom:1px solid #ddd;padding-bottom:3px}h3{font-size:17px}
nav ul{list-style:none;padding:0;margin:4px 0 12px;display:flex;flex-wrap:wrap;gap:14px;font-size:14px}
table{border-collapse:collapse;margin:6px 0 14px;font-size:14px}th,td{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f2f2f2}td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.pass{background:#e3f4ea;color:#0a5c2e;font-weight:bold}td.fail{background:#fbe3e3;color:#8a1010;font-weight:bold}td.info{color:#777}
table.kv th{width:260px}
figure.plot{margin:16px 0;border:1px solid #e4e4e4;padding:6px;overflow-x:auto}figure.plot svg{display:block;max-width:100%;height:auto}
figcaption{font-size:13px;color:#555;margin-top:4px}pre{background:#f7f7f7;padding:8px;overflow-x:auto;font-size:13px}
code{background:#f2f2f2;padding:0 3px}footer{margin:30px 0 10px;font-size:12px;color:#777}
#selfcheck{display:none}
";

const ERROR_HOOK: &str = "window.__errors=[];window.onerror=function(m,s,l){window.__errors.push(String(m)+' at line '+l);};
";

const SELF_CHECK: &str = "(function(){
function check(){
var figs=document.querySelectorAll('figure.plot');var ok=0;var bad=[];
for(var i=0;i<figs.length;i++){var s=figs[i].querySelector('svg');
var r=s?s.getBoundingClientRect():null;
var drawn=s?s.querySelectorAll('path,polyline,line,rect,circle,polygon,text').length:0;
if(s&&r.width>0&&r.height>0&&drawn>0){ok++;}else{bad.push(figs[i].getAttribute('data-name'));}}
var el=document.getElementById('selfcheck');
el.setAttribute('data-rendered',String(ok));
el.setAttribute('data-bad',bad.join(' '));
el.setAttribute('data-errors',window.__errors.join(' | '));
el.setAttribute('data-status',(ok===figs.length&&window.__errors.length===0)?'ok':'failed');}
if(document.readyState==='complete'){check();}else{window.addEventListener('load',check);}
})();
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_is_self_contained_and_escaped() {
        let mut p = Page::new("a <b> & c");
        p.heading("inputs")
            .key_values(vec![("robot".into(), "walker2".into())])
            .figure(
                "x.svg",
                "<?xml version=\"1.0\"?><svg width=\"10\" height=\"10\"></svg>",
            )
            .markdown("### T\n\n| a | b |\n|---|---|\n| **1** | `2` |\n\n- item\n");
        let h = p.render();
        assert!(h.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(!h.contains("<?xml"));
        assert!(!h.contains("src=\"http") && !h.contains("href=\"http"));
        assert!(h.contains("<td><strong>1</strong></td><td><code>2</code></td>"));
        assert!(h.contains("data-figures=\"1\""));
    }
}
