//! `report.html`: a study's report as one self-contained page — the tables and claims of
//! `comparison.md` rendered as HTML, and every figure embedded as a data URI (SVG where the
//! study wrote one, PNG otherwise). No script, no stylesheet, font or image from elsewhere: the
//! page opens from a disk, a mail attachment or an archive as it is.
//!
//! The Markdown reader covers what the studies write: ATX headings, pipe tables, `-` lists,
//! paragraphs, `code`, **bold**, *emphasis* and `[text](target)` links (kept as text when the
//! target is not a figure of the report or a web address). Deterministic: the same markdown and
//! figures give the same bytes.

use std::fmt::Write as _;

/// A figure to embed: its file name (`case1_errors.svg`) and its bytes.
pub struct Figure {
    /// File name as written in the output directory.
    pub name: String,
    /// The file's contents.
    pub bytes: Vec<u8>,
}

/// Which figure files a report embeds, from the names of the files a study wrote: every SVG,
/// and every PNG without an SVG beside it; sorted by name.
pub fn figure_names(mut names: Vec<String>) -> Vec<String> {
    names.sort();
    let has = |n: &str| names.iter().any(|m| m == n);
    names
        .iter()
        .filter(|n| {
            n.ends_with(".svg")
                || n.strip_suffix(".png")
                    .is_some_and(|stem| !has(&format!("{stem}.svg")))
        })
        .cloned()
        .collect()
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,Arial,sans-serif;max-width:1200px;\
margin:2em auto;padding:0 1em;color:#222;line-height:1.4}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\
th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:left;vertical-align:top}\
th{background:#eee}code{background:#f3f3f3;padding:0 0.2em}\
figure{margin:1.5em 0;border-top:1px solid #ddd;padding-top:0.5em}\
figure img{max-width:100%;height:auto}figcaption{font-size:0.9em;color:#555}\
nav ul{columns:3}";

/// The page: `title`, the markdown rendered, then a contents list and every figure.
pub fn report(title: &str, markdown: &str, figures: &[Figure]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(title)
    );
    let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
    h.push_str(&markdown_to_html(markdown, &names));
    if !figures.is_empty() {
        h.push_str("<h2 id=\"figures\">Figures</h2>\n<nav><ul>\n");
        for f in figures {
            let _ = writeln!(
                h,
                "<li><a href=\"#{}\">{}</a></li>",
                anchor(&f.name),
                escape(&f.name)
            );
        }
        h.push_str("</ul></nav>\n");
        for f in figures {
            let mime = if f.name.ends_with(".svg") {
                "image/svg+xml"
            } else {
                "image/png"
            };
            let _ = write!(
                h,
                "<figure id=\"{}\"><img alt=\"{}\" src=\"data:{mime};base64,",
                anchor(&f.name),
                escape(&f.name)
            );
            base64(&f.bytes, &mut h);
            let _ = writeln!(
                h,
                "\"><figcaption>{}</figcaption></figure>",
                escape(&f.name)
            );
        }
    }
    h.push_str("</body>\n</html>\n");
    h
}

fn anchor(name: &str) -> String {
    let stem = name.rsplit_once('.').map_or(name, |(s, _)| s);
    format!(
        "fig-{}",
        stem.chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect::<String>()
    )
}

/// HTML-escapes text.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// Standard base64 (RFC 4648, with padding) of `bytes`, appended to `out`.
pub fn base64(bytes: &[u8], out: &mut String) {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    out.reserve(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(A[((n >> (18 - 6 * k)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
}

/// Inline markup: `code`, **bold**, *emphasis*, [text](target); the rest escaped. A link to a
/// figure of the report (by file name, `.png` or `.svg`) goes to it in the page.
fn inline(s: &str, figures: &[&str]) -> String {
    let c: Vec<char> = s.chars().collect();
    let mut o = String::new();
    let mut i = 0;
    let mut bold = false;
    let mut em = false;
    let find = |from: usize, ch: char| (from..c.len()).find(|&k| c[k] == ch);
    while i < c.len() {
        match c[i] {
            '`' => {
                if let Some(j) = find(i + 1, '`') {
                    let code: String = c[i + 1..j].iter().collect();
                    let _ = write!(o, "<code>{}</code>", escape(&code));
                    i = j + 1;
                    continue;
                }
            }
            '*' if i + 1 < c.len() && c[i + 1] == '*' => {
                o.push_str(if bold { "</strong>" } else { "<strong>" });
                bold = !bold;
                i += 2;
                continue;
            }
            '*' if em
                || (i + 1 < c.len() && !c[i + 1].is_whitespace() && find(i + 1, '*').is_some()) =>
            {
                o.push_str(if em { "</em>" } else { "<em>" });
                em = !em;
                i += 1;
                continue;
            }
            '[' => {
                if let Some(j) = find(i + 1, ']') {
                    if c.get(j + 1) == Some(&'(') {
                        if let Some(k) = find(j + 2, ')') {
                            let text: String = c[i + 1..j].iter().collect();
                            let target: String = c[j + 2..k].iter().collect();
                            let stem = target.rsplit_once('.').map_or(target.as_str(), |(s, _)| s);
                            let fig = figures
                                .iter()
                                .find(|f| f.rsplit_once('.').is_some_and(|(s, _)| s == stem));
                            if let Some(f) = fig {
                                let _ = write!(
                                    o,
                                    "<a href=\"#{}\">{}</a>",
                                    anchor(f),
                                    inline(&text, &[])
                                );
                            } else if target.starts_with("https://")
                                || target.starts_with("http://")
                            {
                                let _ = write!(
                                    o,
                                    "<a href=\"{}\">{}</a>",
                                    escape(&target),
                                    inline(&text, &[])
                                );
                            } else {
                                o.push_str(&inline(&text, &[]));
                            }
                            i = k + 1;
                            continue;
                        }
                    }
                }
            }
            _ => {}
        }
        o.push_str(&escape(&c[i].to_string()));
        i += 1;
    }
    if em {
        o.push_str("</em>");
    }
    if bold {
        o.push_str("</strong>");
    }
    o
}

fn cells(line: &str) -> Vec<&str> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(str::trim).collect()
}

fn is_separator(line: &str) -> bool {
    let cs = cells(line);
    !cs.is_empty()
        && cs
            .iter()
            .all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':' | ' ')))
}

/// The Markdown subset the studies write, as HTML.
pub fn markdown_to_html(md: &str, figures: &[&str]) -> String {
    let lines: Vec<&str> = md.lines().collect();
    let mut o = String::new();
    let mut para: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, o: &mut String| {
        if !para.is_empty() {
            let _ = writeln!(o, "<p>{}</p>", inline(&para.join(" "), figures));
            para.clear();
        }
    };
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        let t = l.trim_start();
        if t.is_empty() {
            flush(&mut para, &mut o);
            i += 1;
        } else if let Some(level) = t
            .strip_prefix('#')
            .map(|_| t.chars().take_while(|&c| c == '#').count())
            .filter(|&n| n <= 6 && t[n..].starts_with(' '))
        {
            flush(&mut para, &mut o);
            let _ = writeln!(
                o,
                "<h{level}>{}</h{level}>",
                inline(t[level..].trim(), figures)
            );
            i += 1;
        } else if t.starts_with('|') && i + 1 < lines.len() && is_separator(lines[i + 1]) {
            flush(&mut para, &mut o);
            o.push_str("<table>\n<thead><tr>");
            for c in cells(t) {
                let _ = write!(o, "<th>{}</th>", inline(c, figures));
            }
            o.push_str("</tr></thead>\n<tbody>\n");
            i += 2;
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                o.push_str("<tr>");
                for c in cells(lines[i]) {
                    let _ = write!(o, "<td>{}</td>", inline(c, figures));
                }
                o.push_str("</tr>\n");
                i += 1;
            }
            o.push_str("</tbody>\n</table>\n");
        } else if t.starts_with("- ") || t.starts_with("* ") {
            flush(&mut para, &mut o);
            o.push_str("<ul>\n");
            while i < lines.len() {
                let t = lines[i].trim_start();
                if let Some(item) = t.strip_prefix("- ").or_else(|| t.strip_prefix("* ")) {
                    // Continuation lines (indented, not a new item) join the item.
                    let mut text = item.to_string();
                    i += 1;
                    while i < lines.len()
                        && lines[i].starts_with("  ")
                        && !lines[i].trim_start().starts_with("- ")
                        && !lines[i].trim().is_empty()
                    {
                        text.push(' ');
                        text.push_str(lines[i].trim());
                        i += 1;
                    }
                    let _ = writeln!(o, "<li>{}</li>", inline(&text, figures));
                } else {
                    break;
                }
            }
            o.push_str("</ul>\n");
        } else {
            para.push(t);
            i += 1;
        }
    }
    flush(&mut para, &mut o);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64(i.as_bytes(), &mut s);
            assert_eq!(s, o, "{i}");
        }
    }

    #[test]
    fn markdown_subset() {
        let md = "# Title\n\nSome *text* with `code` and **bold** <b>.\n\n| a | b |\n|---|---:|\n| 1 | 2 |\n\n- one\n- two `x`\n\nsee [the errors](case1_errors.png) and [docs](docs/compare.md)\n";
        let h = markdown_to_html(md, &["case1_errors.svg"]);
        assert!(h.contains("<h1>Title</h1>"), "{h}");
        assert!(h.contains("<em>text</em>") && h.contains("<code>code</code>"));
        assert!(h.contains("<strong>bold</strong> &lt;b&gt;."));
        assert!(h.contains("<th>a</th><th>b</th>") && h.contains("<td>1</td><td>2</td>"));
        assert!(h.contains("<li>one</li>") && h.contains("<li>two <code>x</code></li>"));
        assert!(
            h.contains("<a href=\"#fig-case1-errors\">the errors</a>"),
            "{h}"
        );
        assert!(
            h.contains(" and docs</p>"),
            "a link to a file outside the page is text: {h}"
        );
    }

    #[test]
    fn page_embeds_figures_and_nothing_external() {
        let figs = vec![Figure {
            name: "a.svg".into(),
            bytes: b"<svg xmlns=\"http://www.w3.org/2000/svg\"/>".to_vec(),
        }];
        let h = report("T & co", "text", &figs);
        assert!(h.starts_with("<!DOCTYPE html>"));
        assert!(h.contains("<title>T &amp; co</title>"));
        assert!(h.contains("src=\"data:image/svg+xml;base64,"));
        assert!(!h.contains("src=\"http") && !h.contains("<script") && !h.contains("<link"));
        assert_eq!(
            figure_names(vec![
                "b.png".into(),
                "a.svg".into(),
                "a.png".into(),
                "x.json".into()
            ]),
            vec!["a.svg".to_string(), "b.png".to_string()]
        );
    }
}
