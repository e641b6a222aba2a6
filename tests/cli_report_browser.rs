//! `report.html` as a safety manager opens it: rendered by a real browser (Debian's `chromium`,
//! headless). The test installs nothing; `.ci/run` installs chromium when it is missing, and
//! without it this test fails with that message rather than skipping.
//!
//! Checked: a screenshot that is not blank, no element wider than an A4 page, the print-to-PDF
//! page count, and the markup itself (well-formed, a text alternative on every figure).

mod common;
use common::root;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// CSS pixels of an A4 page at 96 dpi (210 mm).
const A4_WIDTH_PX: u32 = 794;
/// CSS pixels of an A4 page's height (297 mm).
const A4_HEIGHT_PX: u32 = 1123;

/// The browser: `$CHROMIUM`, else `chromium` or `chromium-browser` on PATH.
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("CHROMIUM") {
        return PathBuf::from(p);
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let p = dir.join(name);
            if p.is_file() {
                return p;
            }
        }
    }
    panic!(
        "chromium is not installed, so report.html cannot be tested in a real browser: \
         install it (`apt-get update && apt-get install -y chromium`; .ci/run does this) or set \
         CHROMIUM to the browser's path"
    );
}

/// Runs headless chromium on `page` with `args`; its stderr is noise unless it fails.
fn browse(page: &Path, args: &[&str]) -> Output {
    let url = format!("file://{}", page.display());
    let o = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox", // CI runs as root
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--disable-extensions",
            "--run-all-compositor-stages-before-draw",
            "--virtual-time-budget=5000",
        ])
        .args(args)
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(
        o.status.success(),
        "chromium {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The workshop batch's report.html, written into `dir`.
fn workshop_report(dir: &Path) -> PathBuf {
    let out = dir.join("workshop");
    let o = Command::new(env!("CARGO_BIN_EXE_havsim"))
        .current_dir(root())
        .args(["batch", "scenarios/workshop.toml", "--out"])
        .arg(&out)
        .output()
        .expect("the havsim binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = out.join("report.html");
    assert!(report.is_file(), "batch wrote no report.html");
    report
}

#[test]
fn report_html_renders_not_blank_within_a4_width_and_prints_on_a4() {
    let dir = tempfile::tempdir().unwrap();
    let report = workshop_report(dir.path());

    // A screenshot at A4 width: not blank (ink on a good part of it, several colours).
    let shot = dir.path().join("shot.png");
    browse(
        &report,
        &[
            &format!("--window-size={A4_WIDTH_PX},{A4_HEIGHT_PX}"),
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let (ink, colours) = ink_and_colours(&shot);
    assert!(
        ink > 0.02,
        "the screenshot is almost blank: {:.1} % non-white",
        ink * 100.0
    );
    assert!(colours >= 4, "the screenshot has {colours} colours");

    // No element reaches past the page width: a copy of the report with a probe script that
    // writes what overflows into the DOM, read back with --dump-dom.
    let html = std::fs::read_to_string(&report).unwrap();
    let probe = html.replace(
        "</body>",
        r#"<script>
var w = document.documentElement.clientWidth, bad = [];
document.querySelectorAll('body *').forEach(function (e) {
  var r = e.getBoundingClientRect();
  if (r.width > 0 && r.right > w + 1) bad.push(e.tagName + (e.id ? '#' + e.id : '') + ':' + Math.round(r.right));
});
var minText = 1e9;
document.querySelectorAll('svg').forEach(function (s) {
  var vb = s.viewBox.baseVal, scale = vb && vb.width ? s.getBoundingClientRect().width / vb.width : 1;
  s.querySelectorAll('text').forEach(function (t) {
    var px = parseFloat(window.getComputedStyle(t).fontSize);
    if (px * scale < minText) minText = px * scale;
  });
});
var p = document.createElement('pre'); p.id = 'overflow-probe';
p.textContent = 'OVERFLOW ' + bad.length + ' ' + w + ' ' + bad.slice(0, 10).join(' ') + ' MINTEXT ' + minText.toFixed(1);
document.body.appendChild(p);
</script></body>"#,
    );
    assert_ne!(probe, html, "report.html has no </body>");
    let probe_page = dir.path().join("workshop").join("probe.html");
    std::fs::write(&probe_page, probe).unwrap();
    let dom = browse(
        &probe_page,
        &[
            &format!("--window-size={A4_WIDTH_PX},{A4_HEIGHT_PX}"),
            "--dump-dom",
        ],
    );
    let dom = String::from_utf8_lossy(&dom.stdout);
    // the probe's output, not the script's own text
    let line = dom
        .split("id=\"overflow-probe\">")
        .nth(1)
        .unwrap_or_else(|| panic!("the probe did not run: {}", &dom[..dom.len().min(500)]));
    let line = &line[..line.find('<').unwrap_or(line.len())];
    assert!(
        line.contains("OVERFLOW 0 "),
        "elements overflow the A4 width: {line}"
    );
    // Plot text as printed: the SVGs scale to the column, their text with them (issue: ≥ 11 px).
    let min_text: f64 = line
        .rsplit("MINTEXT ")
        .next()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0.0);
    assert!(
        min_text >= 11.0,
        "plot text renders at {min_text} px in report.html (at least 11 px): {line}"
    );

    // Print to PDF: A4 pages, about as many as the report's length needs.
    let pdf = dir.path().join("report.pdf");
    browse(
        &report,
        &[
            "--no-pdf-header-footer",
            &format!("--print-to-pdf={}", pdf.display()),
        ],
    );
    let pages = pdf_pages(&pdf);
    let expected = expected_pages();
    assert!(
        pages.abs_diff(expected) <= 1,
        "report.html prints on {pages} pages, expected {expected} ± 1"
    );
}

/// The pages the workshop report prints on (A4, the print stylesheet): measured once (looked at
/// page by page: verdict, exposure, one tool per one to two pages (plots two panels wide, at full
/// size), glove test, provenance with
/// every parameter) and kept here, so a layout change that suddenly doubles the paper is noticed.
fn expected_pages() -> usize {
    14
}

#[test]
fn report_html_is_well_formed_and_every_figure_has_a_text_alternative() {
    let dir = tempfile::tempdir().unwrap();
    let html = std::fs::read_to_string(workshop_report(dir.path())).unwrap();
    if let Err(e) = check_well_formed(&html) {
        panic!("report.html is not well-formed: {e}");
    }
    let svgs = html.matches("<svg").count();
    assert!(svgs >= 3, "{svgs} inline SVG figures");
    for (i, svg) in html.split("<svg").skip(1).enumerate() {
        let tag = &svg[..svg.find('>').unwrap_or(svg.len())];
        assert!(
            tag.contains("role=\"img\"") && tag.contains("aria-label=\""),
            "svg {i} has no role/aria-label: <svg{tag}>"
        );
        assert!(svg.contains("<title>"), "svg {i} has no <title>");
    }
    for img in html.split("<img").skip(1) {
        let tag = &img[..img.find('>').unwrap_or(img.len())];
        assert!(tag.contains("alt=\""), "<img{tag}> has no alt text");
    }
    for external in ["http://", "https://", "<script", "src=\"//"] {
        assert!(
            !html.contains(external) || external == "http://" && only_svg_namespaces(&html),
            "report.html is not self-contained: it has {external}"
        );
    }
}

/// `http://` appears only in XML namespace declarations (`xmlns="http://www.w3.org/2000/svg"`),
/// which name a vocabulary and are never fetched.
fn only_svg_namespaces(html: &str) -> bool {
    html.match_indices("http://").all(|(i, _)| {
        let before = &html[..i];
        before.ends_with("xmlns=\"") || before.ends_with("xmlns:xlink=\"")
    })
}

/// Share of non-white pixels and the number of distinct colours (capped) of a PNG.
fn ink_and_colours(png_path: &Path) -> (f64, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let step = info.color_type.samples();
    let mut ink = 0usize;
    let mut colours = std::collections::HashSet::new();
    let pixels = bytes.len() / step;
    for px in bytes.chunks_exact(step) {
        let rgb = if step >= 3 {
            [px[0], px[1], px[2]]
        } else {
            [px[0]; 3]
        };
        if rgb.iter().any(|&c| c < 235) {
            ink += 1;
        }
        if colours.len() < 64 {
            colours.insert(rgb);
        }
    }
    (ink as f64 / pixels.max(1) as f64, colours.len())
}

/// Page objects in a PDF (`/Type /Page`, not the `/Pages` tree).
fn pdf_pages(pdf: &Path) -> usize {
    let bytes = std::fs::read(pdf).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    let mut n = 0;
    for (i, _) in text.match_indices("/Type") {
        let rest = text[i + 5..].trim_start();
        if let Some(after) = rest.strip_prefix("/Page")
            && !after.starts_with('s')
        {
            n += 1;
        }
    }
    n
}

/// Tags balance (void elements excepted, `<x/>` self-closed), attributes quoted, no stray `<`;
/// `<style>` content is skipped. Not a full HTML5 validator: what a generated report must obey.
fn check_well_formed(html: &str) -> Result<(), String> {
    const VOID: [&str; 8] = ["br", "hr", "img", "meta", "link", "col", "input", "wbr"];
    let body = html
        .trim_start()
        .strip_prefix("<!DOCTYPE html>")
        .ok_or("no <!DOCTYPE html> first")?;
    let mut stack: Vec<String> = Vec::new();
    let mut rest = body;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        if let Some(r) = rest.strip_prefix("!--") {
            let end = r.find("-->").ok_or("unclosed comment")?;
            rest = &r[end + 3..];
            continue;
        }
        let end = rest.find('>').ok_or("unclosed tag")?;
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let name = name.trim().to_ascii_lowercase();
            match stack.pop() {
                Some(open) if open == name => {}
                other => return Err(format!("</{name}> closes {other:?}")),
            }
            continue;
        }
        let name: String = tag
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == ':')
            .collect::<String>()
            .to_ascii_lowercase();
        if name.is_empty() {
            return Err(format!("stray '<' before {:?}", &tag[..tag.len().min(30)]));
        }
        if tag.matches('"').count() % 2 != 0 {
            return Err(format!(
                "unbalanced quotes in <{}>",
                &tag[..tag.len().min(60)]
            ));
        }
        let self_closed = tag.ends_with('/');
        if !self_closed && !VOID.contains(&name.as_str()) {
            if name == "style" || name == "title" && stack.iter().any(|s| s == "head") {
                let close = format!("</{name}>");
                let end = rest.find(&close).ok_or(format!("unclosed <{name}>"))?;
                rest = &rest[end + close.len()..];
                continue;
            }
            stack.push(name);
        }
    }
    if stack.is_empty() {
        Ok(())
    } else {
        Err(format!("unclosed elements: {stack:?}"))
    }
}

#[test]
fn the_tag_checker_finds_what_it_should() {
    assert!(check_well_formed("<!DOCTYPE html><html><body><p>a<br/>b</p></body></html>").is_ok());
    assert!(check_well_formed("<!DOCTYPE html><html><body><p>a</body></html>").is_err());
    assert!(check_well_formed("<!DOCTYPE html><html><p a=\"x>y</p></html>").is_err());
    assert!(check_well_formed("<html></html>").is_err());
    assert!(
        check_well_formed(
            "<!DOCTYPE html><html><head><style>p > a { }</style></head><body></body></html>"
        )
        .is_ok()
    );
}
