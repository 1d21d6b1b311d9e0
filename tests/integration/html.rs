//! `prsviz html`: the page's data are export's rows and the frames' scenes, read back from the
//! page itself; its size is bounded; bad input writes nothing. The page in a browser is
//! tests/browser (pytest, headless Chromium).

use base64::Engine;
use prsviz_core::export::ExportRecord;
use prsviz_core::model::{Mechanism, Pose};
use prsviz_core::trajectory::{self, Trajectory};
use prsviz_render::frames::{self, FrameStyle};

use crate::binary::{fails, ok};

/// The JSON inside the page's `#prsviz-data` script.
fn page_data(page: &str) -> serde_json::Value {
    let start = page
        .find("<script type=\"application/json\" id=\"prsviz-data\">")
        .expect("the data script");
    let body = &page[start..];
    let body = &body[body.find('>').unwrap() + 1..];
    let end = body.find("</script>").unwrap();
    serde_json::from_str(&body[..end].replace("<\\/", "</")).unwrap()
}

/// The page of tilt-circle: within 2 MB, with a policy that allows no request; every sample's
/// numbers are export's rows to the bit; every part's transform at a sample is the scene the
/// frames draw at that sample.
#[test]
fn the_page_holds_exports_rows_and_the_frames_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tilt.html");
    ok(&[
        "html",
        "--trajectory",
        "tilt-circle",
        "--out",
        out.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&out).unwrap();
    assert!(page.len() <= 2_000_000, "{} bytes", page.len());
    assert!(page.contains("Content-Security-Policy\" content=\"default-src 'none';"));
    let data = page_data(&page);
    // The colour bar's ticks are round, every tenth from 0.0 to 0.6 labelled so (0.3 among
    // them), as the overlay's are.
    let ticks = data["colormap"]["ticks"].as_array().unwrap();
    let labels: Vec<&str> = ticks.iter().map(|t| t[1].as_str().unwrap()).collect();
    assert_eq!(labels, ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6"]);
    for (k, t) in ticks.iter().enumerate() {
        assert!(
            (t[0].as_f64().unwrap() - 0.1 * k as f64).abs() < 1e-12,
            "{t}"
        );
    }
    let mech = Mechanism::paper();
    let traj = trajectory::resolve("tilt-circle").unwrap();
    let times = traj.sample_times(801);
    let s = &data["samples"];
    assert_eq!(s["t"].as_array().unwrap().len(), 801);
    let value = |v: &serde_json::Value| v.as_f64().unwrap();
    let rows: Vec<ExportRecord> = times
        .iter()
        .map(|&t| ExportRecord::at(&mech, &traj, t).unwrap())
        .collect();
    for (k, r) in rows.iter().enumerate() {
        for (name, want) in [("t", r.t), ("alpha", r.alpha), ("beta", r.beta), ("z", r.z)] {
            assert_eq!(value(&s[name][k]).to_bits(), want.to_bits(), "{name}[{k}]");
        }
        for (i, (h, ici)) in [(r.h1, r.ici1), (r.h2, r.ici2), (r.h3, r.ici3)]
            .into_iter()
            .enumerate()
        {
            assert_eq!(value(&s["h"][i][k]).to_bits(), h.to_bits());
            assert_eq!(value(&s["ici"][i][k]).to_bits(), ici.to_bits());
        }
    }
    // The parts: those that move carry a transform a sample, the scene's as f32.
    let moving: Vec<usize> = data["moving"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let parts = data["parts"].as_array().unwrap();
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(data["transforms"].as_str().unwrap())
        .unwrap();
    assert_eq!(bytes.len(), 801 * moving.len() * 12 * 4);
    let highest = rows
        .iter()
        .flat_map(|r| [r.h1, r.h2, r.h3])
        .fold(f64::MIN, f64::max);
    let style = FrameStyle {
        highest_slider_m: Some(highest),
        ..Default::default()
    };
    for k in [0, 137, 800] {
        let r = &rows[k];
        let (scene, _) =
            frames::compose(&mech, Pose::new(r.alpha, r.beta, r.z), Some(r.t), &style).unwrap();
        assert_eq!(scene.parts.len(), parts.len());
        for (j, &p) in moving.iter().enumerate() {
            let c = scene.parts[p].world_from_part.to_cols_array();
            let want = [
                c[0], c[1], c[2], c[4], c[5], c[6], c[8], c[9], c[10], c[12], c[13], c[14],
            ];
            let at = (k * moving.len() + j) * 48;
            let got: Vec<f32> = bytes[at..at + 48]
                .chunks(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                .collect();
            assert_eq!(got, want, "sample {k}, part {p}");
        }
        // The parts that do not move are where every scene has them.
        for (p, part) in parts.iter().enumerate() {
            if !part["moving"].as_bool().unwrap() {
                let c = scene.parts[p].world_from_part.to_cols_array();
                let a: Vec<f32> = part["affine"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap() as f32)
                    .collect();
                assert_eq!(a[9..], [c[12], c[13], c[14]], "part {p}");
            }
        }
    }
    assert_eq!(data["map"]["cells"], 61);
}

/// Bad arguments and inputs: named, nothing written.
#[test]
fn html_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.html");
    let o = out.to_str().unwrap();
    let err = fails(&[
        "html",
        "--trajectory",
        "tilt-circle",
        "--samples",
        "1",
        "--out",
        o,
    ]);
    assert!(err.contains("--samples"), "{err}");
    let err = fails(&["html", "--trajectory", "no-such.toml", "--out", o]);
    assert!(err.contains("no-such.toml"), "{err}");
    let err = fails(&[
        "html",
        "--trajectory",
        "tilt-circle",
        "--ghost",
        "missing.toml",
        "--out",
        o,
    ]);
    assert!(
        err.contains("--ghost") && err.contains("missing.toml"),
        "{err}"
    );
    let far = crate::binary::unreachable_trajectory(dir.path());
    let err = fails(&["html", "--trajectory", far.to_str().unwrap(), "--out", o]);
    assert!(err.contains("t ="), "{err}");
    let err = fails(&[
        "html",
        "--trajectory",
        far.to_str().unwrap(),
        "--out",
        far.to_str().unwrap(),
    ]);
    assert!(err.contains("same file"), "{err}");
    assert!(!out.exists());
}
