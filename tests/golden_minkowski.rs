//! The high-precision golden vectors of ../shared/docs/golden-minkowski.json
//! (60-digit reference values), reproduced to 1e-12 through the public API.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

use std::path::Path;

use glam::DQuat;
use keyslerp::math::MathError;
use keyslerp::math::minkowski::{Axis, Hemisphere, minkowski_info};
use keyslerp::math::split::{MinkowskiSegment, SplitHemisphere, SplitQuat};
use serde_json::Value;

const TOL: f64 = 1e-12;

fn golden() -> Option<Value> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/docs/golden-minkowski.json");
    match std::fs::read(&path) {
        Ok(bytes) => Some(serde_json::from_slice(&bytes).unwrap()),
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => panic!("{}: {e}", path.display()),
        Err(_) => {
            eprintln!("note: {} not found; golden tests skipped outside CI", path.display());
            None
        }
    }
}

fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) => s.parse().unwrap(),
        v => v.as_f64().unwrap(),
    }
}

fn four(v: &Value) -> [f64; 4] {
    let a = v.as_array().unwrap();
    [num(&a[0]), num(&a[1]), num(&a[2]), num(&a[3])]
}

fn error_name(e: MathError) -> &'static str {
    match e {
        MathError::LightlikeKey { .. } => "LightlikeError",
        MathError::MixedSign { .. } => "MixedSignError",
        MathError::NoGeodesic { .. } => "NoGeodesicError",
        _ => "other",
    }
}

#[test]
fn split_cases() {
    let Some(g) = golden() else { return };
    let ts: Vec<f64> = g["t"].as_array().unwrap().iter().map(num).collect();
    let cases = g["split"].as_array().unwrap();
    assert_eq!(cases.len(), 14);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (p, q) = (
            SplitQuat::from_array(four(&case["p"])),
            SplitQuat::from_array(four(&case["q"])),
        );
        let hemisphere = match case["hemisphere"].as_str().unwrap() {
            "none" => SplitHemisphere::None,
            "lorentz" => SplitHemisphere::Lorentz,
            other => panic!("{other}"),
        };
        let result = MinkowskiSegment::new(p, q, hemisphere);
        if let Some(err) = case.get("error") {
            assert_eq!(result.map_err(error_name).err(), Some(err.as_str().unwrap()), "{name}");
            continue;
        }
        let seg = result.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!((seg.c - num(&case["c"])).abs() < TOL, "{name}: c = {}", seg.c);
        for (t, row) in ts.iter().zip(case["out"].as_array().unwrap()) {
            let got = seg.eval(*t).to_array();
            let want = four(row);
            for k in 0..4 {
                assert!((got[k] - want[k]).abs() < TOL, "{name} t={t}: {got:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn gltf_cases() {
    let Some(g) = golden() else { return };
    let ts: Vec<f64> = g["t"].as_array().unwrap().iter().map(num).collect();
    let cases = g["gltf"].as_array().unwrap();
    assert_eq!(cases.len(), 10);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (h0, h1) = (
            DQuat::from_array(four(&case["h0"])),
            DQuat::from_array(four(&case["h1"])),
        );
        let axis = match case["axis"].as_str().unwrap() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            other => panic!("{other}"),
        };
        let hemisphere = match case["hemisphere"].as_str().unwrap() {
            "euclidean" => Hemisphere::Euclidean,
            "lorentz" => Hemisphere::Lorentz,
            other => panic!("{other}"),
        };
        let result = minkowski_info(h0, h1, axis, hemisphere);
        if let Some(err) = case.get("error") {
            assert_eq!(result.map_err(error_name).err(), Some(err.as_str().unwrap()), "{name}");
            continue;
        }
        let info = result.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            (info.segment.c - num(&case["c"])).abs() < TOL,
            "{name}: c = {}",
            info.segment.c
        );
        for (t, row) in ts.iter().zip(case["out"].as_array().unwrap()) {
            let got = info.segment.eval(*t).to_array();
            let want = four(row);
            for k in 0..4 {
                assert!((got[k] - want[k]).abs() < TOL, "{name} t={t}: {got:?} vs {want:?}");
            }
        }
    }
}
