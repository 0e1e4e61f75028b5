//! Minimal SVG charts: line plots (linear or log y) and heat maps.
//!
//! Hand-written rather than plotters: plotters lays out text with system fonts (font-kit,
//! fontconfig) or a bundled font file, which a fresh machine does not have; SVG leaves text
//! to the viewer, so a few hundred lines of plain output need no fonts and no C libraries.

use std::fmt::Write;

const W: f64 = 720.0;
const H: f64 = 440.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
const PALETTE: [&str; 6] = [
    "#2f6fd6", "#f07f19", "#3a9a4a", "#9b4fb8", "#c23b3b", "#555555",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.0e}")
    } else {
        // Three significant digits.
        let decimals = if v == 0.0 {
            0
        } else {
            (2 - v.abs().log10().floor() as i32).max(0) as usize
        };
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

fn header(out: &mut String, title: &str) {
    let _ = write!(
        out,
        concat!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" "#,
            r#"viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#,
            r#"<rect width="100%" height="100%" fill="white"/>"#,
            r#"<text x="{}" y="24" font-size="15" text-anchor="middle">{}</text>"#,
        ),
        LEFT + (W - LEFT - RIGHT) / 2.0,
        esc(title),
        W = W,
        H = H,
    );
}

fn axis_labels(out: &mut String, x_label: &str, y_label: &str, pw: f64, ph: f64) {
    let _ = write!(
        out,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text><text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
        LEFT + pw / 2.0,
        H - 18.0,
        esc(x_label),
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
}

/// A line chart with a dot per sample. Non-finite samples are skipped (the line joins
/// their neighbours); on a log axis non-positive values break the line.
#[allow(clippy::too_many_arguments)]
pub fn line_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    x: &[f64],
    series: &[(String, Vec<f64>)],
    log_y: bool,
    thresholds: &[(String, f64)],
) -> String {
    let ok = |v: f64| v.is_finite() && (!log_y || v > 0.0);
    let ty = |v: f64| if log_y { v.log10() } else { v };
    let xs: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|(_, y)| y.iter().copied())
        .chain(thresholds.iter().map(|t| t.1))
        .filter(|v| ok(*v))
        .map(ty)
        .collect();
    let (mut y0, mut y1) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if y1 - y0 < 1e-12 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 0.5, x0 + 0.5)
    };
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let px = |v: f64| LEFT + (v - x0) / (x1 - x0) * pw;
    let py = |v: f64| TOP + (1.0 - (v - y0) / (y1 - y0)) * ph;
    let mut out = String::new();
    header(&mut out, title);
    let _ = write!(
        out,
        r##"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="#888"/>"##
    );
    for t in nice_ticks(x0, x1, 8) {
        let _ = write!(
            out,
            r##"<line x1="{0}" y1="{TOP}" x2="{0}" y2="{1}" stroke="#eee"/><text x="{0}" y="{2}" text-anchor="middle">{3}</text>"##,
            px(t),
            TOP + ph,
            TOP + ph + 16.0,
            fmt_tick(t)
        );
    }
    let yticks: Vec<f64> = if log_y {
        (y0.ceil() as i32..=y1.floor() as i32)
            .map(f64::from)
            .collect()
    } else {
        nice_ticks(y0, y1, 6)
    };
    for t in yticks {
        let label = if log_y {
            fmt_tick(10f64.powf(t))
        } else {
            fmt_tick(t)
        };
        let _ = write!(
            out,
            r##"<line x1="{LEFT}" y1="{0}" x2="{1}" y2="{0}" stroke="#eee"/><text x="{2}" y="{3}" text-anchor="end">{label}</text>"##,
            py(t),
            LEFT + pw,
            LEFT - 6.0,
            py(t) + 4.0
        );
    }
    axis_labels(&mut out, x_label, y_label, pw, ph);
    for (label, v) in thresholds {
        if ok(*v) {
            let y = py(ty(*v));
            let _ = write!(
                out,
                r##"<line x1="{LEFT}" y1="{y}" x2="{}" y2="{y}" stroke="#999" stroke-dasharray="5 4"/><text x="{}" y="{}" fill="#777">{}</text>"##,
                LEFT + pw,
                LEFT + pw + 4.0,
                y + 4.0,
                esc(label)
            );
        }
    }
    for (k, (label, y)) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let mut d = String::new();
        let mut pen_down = false;
        let mut dots = String::new();
        for (xv, yv) in x.iter().zip(y) {
            if !yv.is_finite() || !xv.is_finite() {
                // A missing sample: the line joins its neighbours.
                continue;
            }
            if ok(*yv) {
                let (cx, cy) = (px(*xv), py(ty(*yv)));
                let pen = if pen_down { "L" } else { "M" };
                let _ = write!(d, "{pen}{cx:.2},{cy:.2} ");
                let _ = write!(
                    dots,
                    r#"<circle cx="{cx:.2}" cy="{cy:.2}" r="2.5" fill="{color}"/>"#
                );
                pen_down = true;
            } else {
                // Not drawable on a log axis (≤ 0): the line breaks.
                pen_down = false;
            }
        }
        let _ = write!(
            out,
            r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="2"/>{dots}"#
        );
        let ly = TOP + 14.0 + 18.0 * k as f64;
        let _ = write!(
            out,
            r#"<line x1="{0}" y1="{ly}" x2="{1}" y2="{ly}" stroke="{color}" stroke-width="3"/><text x="{2}" y="{3}">{4}</text>"#,
            LEFT + pw + 40.0,
            LEFT + pw + 60.0,
            LEFT + pw + 64.0,
            ly + 4.0,
            esc(label)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// A heat map of `z[i][j]` over the grid `x[j]` (columns) × `y[i]` (rows).
pub fn heat_map(
    title: &str,
    x_label: &str,
    y_label: &str,
    x: &[f64],
    y: &[f64],
    z: &[Vec<f64>],
) -> String {
    let vals: Vec<f64> = z
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = (
        vals.iter().copied().fold(f64::INFINITY, f64::min),
        vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let (nx, ny) = (x.len().max(1), y.len().max(1));
    let (cw, chh) = (pw / nx as f64, ph / ny as f64);
    let color = |v: f64| {
        if !v.is_finite() {
            return "#dddddd".to_string();
        }
        // White → blue.
        let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
        let r = (255.0 * (1.0 - 0.82 * t)) as u8;
        let g = (255.0 * (1.0 - 0.58 * t)) as u8;
        let b = (255.0 * (1.0 - 0.16 * t)) as u8;
        format!("#{r:02x}{g:02x}{b:02x}")
    };
    let mut out = String::new();
    header(&mut out, title);
    for (i, row) in z.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let _ = write!(
                out,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}"><title>{} = {}, {} = {}: {}</title></rect>"#,
                LEFT + j as f64 * cw,
                TOP + (ny - 1 - i) as f64 * chh,
                cw + 0.5,
                chh + 0.5,
                color(*v),
                esc(x_label),
                x[j],
                esc(y_label),
                y[i],
                v
            );
        }
    }
    let every_x = nx.div_ceil(7).max(1);
    for (j, xv) in x.iter().enumerate().filter(|(j, _)| j % every_x == 0) {
        let _ = write!(
            out,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
            LEFT + (j as f64 + 0.5) * cw,
            TOP + ph + 16.0,
            fmt_tick(*xv)
        );
    }
    let every_y = ny.div_ceil(10).max(1);
    for (i, yv) in y.iter().enumerate().filter(|(i, _)| i % every_y == 0) {
        let _ = write!(
            out,
            r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#,
            LEFT - 6.0,
            TOP + (ny as f64 - i as f64 - 0.5) * chh + 4.0,
            fmt_tick(*yv)
        );
    }
    axis_labels(&mut out, x_label, y_label, pw, ph);
    for (k, (label, v)) in [("max", hi), ("min", lo)].iter().enumerate() {
        let yy = TOP + 10.0 + 22.0 * k as f64;
        let _ = write!(
            out,
            r##"<rect x="{}" y="{}" width="16" height="16" fill="{}" stroke="#888"/><text x="{}" y="{}">{label} {}</text>"##,
            LEFT + pw + 20.0,
            yy,
            color(*v),
            LEFT + pw + 42.0,
            yy + 12.0,
            fmt_tick(*v)
        );
    }
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_are_well_formed_svg() {
        let x = [1.0, 2.0, 3.0];
        let s = line_chart(
            "t<1>",
            "x",
            "y",
            &x,
            &[("a".into(), vec![0.1, 1.0, f64::NAN])],
            true,
            &[("10%".into(), 0.1)],
        );
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert!(s.contains("t&lt;1&gt;"));
        let h = heat_map(
            "h",
            "x",
            "y",
            &x,
            &[0.0, 1.0],
            &[vec![0.0, 1.0, 0.5], vec![1.0, 1.0, f64::NAN]],
        );
        assert_eq!(h.matches("<rect x=").count(), 6 + 2);
    }

    #[test]
    fn ticks_cover_the_range() {
        let t = nice_ticks(0.0, 47.0, 8);
        assert_eq!(t.first(), Some(&0.0));
        assert!(*t.last().unwrap() <= 47.0 && *t.last().unwrap() >= 40.0);
    }
}
