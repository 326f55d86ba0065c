//! Writes a large animation for benchmarks: NODES nodes × KEYS rotation keys
//! at 24 fps, random axes, 10–170° per key, random sign per key (the asset
//! the peer comparison in the project docs uses). Deterministic.
//!
//!     cargo run --release --example make_large -- OUT.glb [NODES] [KEYS]

use serde_json::json;

/// SplitMix64: a small deterministic generator, enough for test data.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[allow(dead_code)]
fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().expect("usage: make_large OUT.glb [NODES] [KEYS]");
    let nodes: usize = args.next().map_or(200, |s| s.parse().unwrap());
    let keys: usize = args.next().map_or(2000, |s| s.parse().unwrap());
    std::fs::write(out, large_glb(nodes, keys)).unwrap();
}

/// The GLB of `nodes` nodes × `keys` rotation keys described above.
pub fn large_glb(nodes: usize, keys: usize) -> Vec<u8> {
    let mut rng = Rng(1);
    let mut bin: Vec<u8> = Vec::new();
    let times: Vec<f32> = (0..keys).map(|k| k as f32 / 24.0).collect();
    bin.extend(times.iter().flat_map(|t| t.to_le_bytes()));
    let mut views = vec![json!({ "buffer": 0, "byteLength": 4 * keys })];
    let mut accessors = vec![json!({
        "bufferView": 0, "componentType": 5126, "count": keys, "type": "SCALAR",
        "min": [times[0]], "max": [times[keys - 1]],
    })];
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    for n in 0..nodes {
        let offset = bin.len();
        let mut q = glam::DQuat::IDENTITY;
        for _ in 0..keys {
            let axis = glam::DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
            let angle = (10.0 + 160.0 * rng.next()).to_radians();
            // sin and cos from the libm crate: the same asset on every machine.
            let (sin, cos) = (libm::sin(angle / 2.0), libm::cos(angle / 2.0));
            let step = glam::DQuat::from_xyzw(axis.x * sin, axis.y * sin, axis.z * sin, cos);
            q = (step * q).normalize();
            let s = if rng.next() < 0.5 { -1.0 } else { 1.0 };
            for c in (q * s).to_array() {
                bin.extend((c as f32).to_le_bytes());
            }
        }
        views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": 16 * keys }));
        accessors.push(json!({ "bufferView": views.len() - 1, "componentType": 5126, "count": keys, "type": "VEC4" }));
        samplers.push(json!({ "input": 0, "output": accessors.len() - 1 }));
        channels.push(json!({ "sampler": n, "target": { "node": n, "path": "rotation" } }));
    }
    let root = json!({
        "asset": { "version": "2.0", "generator": "keyslerp make_large" },
        "scene": 0,
        "scenes": [{ "nodes": (0..nodes).collect::<Vec<_>>() }],
        "nodes": (0..nodes).map(|i| json!({ "name": format!("n{i}") })).collect::<Vec<_>>(),
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{ "byteLength": bin.len() }],
        "animations": [{ "name": "Large", "samplers": samplers, "channels": channels }],
    });
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: serde_json::to_vec(&root).unwrap().into(),
        bin: Some(bin.into()),
    };
    glb.to_vec().unwrap()
}
