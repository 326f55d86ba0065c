//! `KHR_animation_pointer` targets: what a channel's JSON pointer animates,
//! from the extension's list of animatable properties.

use serde_json::{Map, Value};

use super::member::Member;
use crate::track::Property;

/// What a pointer channel animates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointerTarget {
    /// A node's translation, rotation, scale or weights: resampled exactly
    /// like a channel that targets the node.
    Node {
        /// The node.
        node: usize,
        /// Its property.
        property: Property,
    },
    /// A mesh's default morph weights, one per morph target.
    MeshWeights {
        /// The mesh.
        mesh: usize,
    },
    /// A float or a vector of `width` floats (material factors, texture
    /// transforms, camera and light values), interpolated component-wise.
    Vector {
        /// Floats per value, 1 to 4.
        width: usize,
    },
    /// An animatable property that is not interpolated (a boolean): kept as
    /// it is.
    Discrete,
    /// A well-formed pointer to nothing the extension lists: kept as it is.
    Unknown,
}

/// The tokens of an RFC 6901 pointer (`/a/b~1c` → `a`, `b/c`); `None` when
/// it is not one.
fn tokens(pointer: &str) -> Option<Vec<String>> {
    let rest = pointer.strip_prefix('/')?;
    rest.split('/')
        .map(|t| {
            if t.replace("~0", "").replace("~1", "").contains('~') {
                return None;
            }
            Some(t.replace("~1", "/").replace("~0", "~"))
        })
        .collect()
}

/// The width of a `KHR_materials_*` property (`extension`, then the path
/// inside it), when the extension lists it as animatable.
fn material_extension(extension: &str, path: &[&str]) -> Option<usize> {
    let width = match (extension, path) {
        ("KHR_materials_emissive_strength", ["emissiveStrength"]) => 1,
        ("KHR_materials_transmission", ["transmissionFactor"]) => 1,
        ("KHR_materials_volume", ["thicknessFactor" | "attenuationDistance"]) => 1,
        ("KHR_materials_volume", ["attenuationColor"]) => 3,
        ("KHR_materials_ior", ["ior"]) => 1,
        ("KHR_materials_clearcoat", ["clearcoatFactor" | "clearcoatRoughnessFactor"]) => 1,
        ("KHR_materials_clearcoat", ["clearcoatNormalTexture", "scale"]) => 1,
        ("KHR_materials_sheen", ["sheenColorFactor"]) => 3,
        ("KHR_materials_sheen", ["sheenRoughnessFactor"]) => 1,
        ("KHR_materials_specular", ["specularFactor"]) => 1,
        ("KHR_materials_specular", ["specularColorFactor"]) => 3,
        (
            "KHR_materials_iridescence",
            ["iridescenceFactor" | "iridescenceIor" | "iridescenceThicknessMinimum" | "iridescenceThicknessMaximum"],
        ) => 1,
        ("KHR_materials_anisotropy", ["anisotropyStrength" | "anisotropyRotation"]) => 1,
        ("KHR_materials_dispersion", ["dispersion"]) => 1,
        ("KHR_materials_diffuse_transmission", ["diffuseTransmissionFactor"]) => 1,
        ("KHR_materials_diffuse_transmission", ["diffuseTransmissionColorFactor"]) => 3,
        _ => return None,
    };
    Some(width)
}

/// The width of a material property (the path below `/materials/N`).
fn material(path: &[&str]) -> Option<usize> {
    let width = match path {
        ["pbrMetallicRoughness", "baseColorFactor"] => 4,
        ["pbrMetallicRoughness", "metallicFactor" | "roughnessFactor"] => 1,
        ["alphaCutoff"] => 1,
        ["emissiveFactor"] => 3,
        ["normalTexture", "scale"] | ["occlusionTexture", "strength"] => 1,
        // KHR_texture_transform on any texture reference of the material.
        [.., "extensions", "KHR_texture_transform", "offset" | "scale"] => 2,
        [.., "extensions", "KHR_texture_transform", "rotation"] => 1,
        ["extensions", extension, rest @ ..] => return material_extension(extension, rest),
        _ => return None,
    };
    Some(width)
}

/// What `pointer` animates in the document `root`. Fails, with the reason,
/// when it is not a JSON pointer or names an animatable property of an
/// object the document does not have.
pub fn resolve(pointer: &str, root: &Map<String, Value>) -> Result<PointerTarget, String> {
    let tokens = tokens(pointer).ok_or_else(|| format!("{pointer:?} is not a JSON pointer"))?;
    let t: Vec<&str> = tokens.iter().map(String::as_str).collect();
    // The element `index` of the top-level array `collection` (or of
    // `collection` inside `parent`), which must exist.
    let element = |parent: Option<&Value>, collection: &str, index: &str| -> Result<usize, String> {
        let array = match parent {
            Some(p) => p.member(collection),
            None => root.member(collection),
        }
        .and_then(Value::as_array);
        let i = index
            .parse::<usize>()
            .map_err(|_| format!("{pointer}: {index:?} is not an index"))?;
        match array {
            Some(a) if i < a.len() => Ok(i),
            Some(a) => Err(format!("{pointer}: index {i} out of range ({} {collection})", a.len())),
            None => Err(format!("{pointer}: the document has no {collection}")),
        }
    };
    let target = match t.as_slice() {
        ["nodes", n, property] => {
            let property = match *property {
                "translation" => Property::Translation,
                "rotation" => Property::Rotation,
                "scale" => Property::Scale,
                "weights" => Property::Weights,
                _ => return Ok(PointerTarget::Unknown),
            };
            PointerTarget::Node {
                node: element(None, "nodes", n)?,
                property,
            }
        }
        ["nodes", n, "extensions", "KHR_node_visibility", "visible"] => {
            element(None, "nodes", n)?;
            PointerTarget::Discrete
        }
        ["meshes", m, "weights"] => PointerTarget::MeshWeights {
            mesh: element(None, "meshes", m)?,
        },
        ["cameras", c, kind @ ("perspective" | "orthographic"), property] => {
            let known = match *kind {
                "perspective" => matches!(*property, "aspectRatio" | "yfov" | "zfar" | "znear"),
                _ => matches!(*property, "xmag" | "ymag" | "zfar" | "znear"),
            };
            if !known {
                return Ok(PointerTarget::Unknown);
            }
            let i = element(None, "cameras", c)?;
            if root["cameras"][i].get(*kind).is_none() {
                return Err(format!("{pointer}: cameras[{i}] has no {kind} projection"));
            }
            PointerTarget::Vector { width: 1 }
        }
        ["materials", m, rest @ ..] => {
            let Some(width) = material(rest) else {
                return Ok(PointerTarget::Unknown);
            };
            let i = element(None, "materials", m)?;
            // A texture transform needs its texture reference.
            if let Some(at) = rest.iter().position(|&s| s == "KHR_texture_transform") {
                let mut texture = &root["materials"][i];
                for key in &rest[..at - 1] {
                    texture = texture.get(*key).unwrap_or(&Value::Null);
                }
                if !texture.is_object() {
                    return Err(format!("{pointer}: materials[{i}] has no {}", rest[..at - 1].join(".")));
                }
            }
            PointerTarget::Vector { width }
        }
        ["extensions", "KHR_lights_punctual", "lights", l, rest @ ..] => {
            let width = match rest {
                ["color"] => 3,
                ["intensity" | "range"] | ["spot", "innerConeAngle" | "outerConeAngle"] => 1,
                _ => return Ok(PointerTarget::Unknown),
            };
            element(
                root.member("extensions").and_then(|e| e.member("KHR_lights_punctual")),
                "lights",
                l,
            )?;
            PointerTarget::Vector { width }
        }
        _ => PointerTarget::Unknown,
    };
    Ok(target)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn doc() -> Map<String, Value> {
        let v = json!({
            "nodes": [{}, {}],
            "meshes": [{}],
            "cameras": [{"perspective": {"yfov": 1.0, "znear": 0.1}}],
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point"}]}}
        });
        v.as_object().unwrap().clone()
    }

    #[test]
    fn node_properties_are_node_channels() {
        let d = doc();
        assert_eq!(
            resolve("/nodes/1/rotation", &d),
            Ok(PointerTarget::Node {
                node: 1,
                property: Property::Rotation
            })
        );
        assert_eq!(
            resolve("/nodes/0/weights", &d),
            Ok(PointerTarget::Node {
                node: 0,
                property: Property::Weights
            })
        );
        assert_eq!(
            resolve("/meshes/0/weights", &d),
            Ok(PointerTarget::MeshWeights { mesh: 0 })
        );
        assert!(
            resolve("/nodes/2/rotation", &d)
                .unwrap_err()
                .contains("index 2 out of range (2 nodes)")
        );
        assert!(resolve("/nodes/x/rotation", &d).is_err());
    }

    #[test]
    fn animatable_values_have_their_width() {
        let d = doc();
        let width = |p: &str| match resolve(p, &d) {
            Ok(PointerTarget::Vector { width }) => width,
            other => panic!("{p}: {other:?}"),
        };
        assert_eq!(width("/materials/0/pbrMetallicRoughness/baseColorFactor"), 4);
        assert_eq!(width("/materials/0/emissiveFactor"), 3);
        assert_eq!(width("/materials/0/pbrMetallicRoughness/metallicFactor"), 1);
        assert_eq!(
            width("/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset"),
            2
        );
        assert_eq!(
            width("/materials/0/extensions/KHR_materials_volume/attenuationColor"),
            3
        );
        assert_eq!(width("/cameras/0/perspective/yfov"), 1);
        assert_eq!(width("/extensions/KHR_lights_punctual/lights/0/color"), 3);
        assert_eq!(width("/extensions/KHR_lights_punctual/lights/0/spot/outerConeAngle"), 1);
    }

    #[test]
    fn missing_objects_are_errors_and_unknown_pointers_are_unknown() {
        let d = doc();
        for bad in [
            "/materials/1/emissiveFactor",
            "/cameras/0/orthographic/xmag",
            "/materials/0/normalTexture/extensions/KHR_texture_transform/rotation",
            "/extensions/KHR_lights_punctual/lights/3/intensity",
            "nodes/0/rotation",
            "/nodes/0/~2",
        ] {
            assert!(resolve(bad, &d).is_err(), "{bad}");
        }
        for unknown in [
            "/nodes/0/matrix",
            "/materials/0/extras/glow",
            "/asset/version",
            "/EXT_custom/x",
        ] {
            assert_eq!(resolve(unknown, &d), Ok(PointerTarget::Unknown), "{unknown}");
        }
        assert_eq!(
            resolve("/nodes/0/extensions/KHR_node_visibility/visible", &d),
            Ok(PointerTarget::Discrete)
        );
        // Escaped tokens: "~1" is "/", "~0" is "~".
        assert_eq!(
            resolve("/materials/0/extensions/a~1b/c", &d),
            Ok(PointerTarget::Unknown)
        );
    }
}
