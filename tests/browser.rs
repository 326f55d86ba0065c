//! The velocity graphs and the HTML index as a person sees them: headless
//! Chromium renders `report --plot` output to a PNG, and the picture must
//! show the page, the table and both curves of a comparison.
//!
//! Chromium is `$KEYSLERP_CHROMIUM` or /usr/bin/chromium (scripts/test.sh
//! installs Debian's package). Under `CI=true` a missing browser is a failure.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("KEYSLERP_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| "/usr/bin/chromium".into());
    if path.is_file() {
        return Some(path);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("Chromium not found at {}; scripts/test.sh installs it", path.display());
    }
    eprintln!(
        "note: Chromium not found at {}; browser test skipped outside CI",
        path.display()
    );
    None
}

/// Renders `page` to a PNG of `width` × `height` and decodes it to RGB.
fn screenshot(browser: &Path, page: &Path, width: u32, height: u32) -> (u32, u32, Vec<u8>) {
    let profile = tempfile::tempdir().unwrap();
    let shot = profile.path().join("shot.png");
    let status = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.path().join("profile").display()))
        .arg(format!("--window-size={width},{height}"))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf,
        png::ColorType::Rgba => buf.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    (info.width, info.height, rgb)
}

/// Pixels within `tol` of `rgb`.
fn count(pixels: &[u8], rgb: [u8; 3], tol: u8) -> usize {
    pixels
        .chunks_exact(3)
        .filter(|p| (0..3).all(|c| p[c].abs_diff(rgb[c]) <= tol))
        .count()
}

#[test]
fn the_report_page_shows_the_table_and_both_curves() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = common::keyslerp()
        .arg("report")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/sign-flips.gltf"))
        .args([
            "--space",
            "minkowski",
            "--timelike-axis",
            "x",
            "--on-invalid",
            "euclidean",
            "--compare",
            "--plot",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // The graph alone: both series drawn in their colours.
    let (w, h, px) = screenshot(&browser, &dir.path().join("anim0-channel0.svg"), 900, 380);
    assert_eq!((w, h), (900, 380));
    let blue = count(&px, [31, 102, 181], 40);
    let orange = count(&px, [214, 96, 28], 40);
    assert!(blue > 500, "Minkowski curve: {blue} pixels");
    assert!(orange > 200, "Euclidean curve: {orange} pixels");
    let dark = count(&px, [0, 0, 0], 60);
    assert!(dark > 500, "axes and labels: {dark} pixels");

    // The page: the title and table text, and the graph inside it.
    let (_, _, page) = screenshot(&browser, &dir.path().join("index.html"), 1000, 900);
    let white = count(&page, [255, 255, 255], 0);
    let total = page.len() / 3;
    assert!(white < total * 97 / 100, "the page is blank");
    assert!(count(&page, [31, 102, 181], 40) > 300, "the graph is not on the page");
    assert!(
        count(&page, [255, 244, 224], 3) > 1000,
        "the table row of a channel with findings is not highlighted"
    );
}
