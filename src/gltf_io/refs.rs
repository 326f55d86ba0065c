//! Where a glTF document refers to accessors and buffer views by index:
//! the places the resampler renumbers, and so the places that must hold
//! valid indices before it may.

use serde_json::{Map, Value};

use super::member::Member;
use crate::json_path::JsonPath;

/// What an index refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// An element of `accessors`.
    Accessor,
    /// An element of `bufferViews`.
    BufferView,
}

impl Target {
    /// The top-level array the index points into.
    pub(crate) fn array(self) -> &'static str {
        match self {
            Target::Accessor => "accessors",
            Target::BufferView => "bufferViews",
        }
    }

    /// The word messages use: `accessor`, `bufferView`.
    pub(crate) fn word(self) -> &'static str {
        match self {
            Target::Accessor => "accessor",
            Target::BufferView => "bufferView",
        }
    }
}

/// `value` as an index, when it is one that fits `len`.
pub(crate) fn index_in(value: &Value, len: usize) -> Option<usize> {
    value
        .as_u64()
        .and_then(|i| usize::try_from(i).ok())
        .filter(|&i| i < len)
}

/// Hands every reference to `target` in the document to `visit`, in
/// document order, with a function that makes its path (most callers need
/// no path, or only a few, and a document of many objects has thousands
/// of references):
///
/// - accessors: mesh attributes, indices and morph targets, skins'
///   inverse bind matrices, animation samplers' input and output, and
///   `EXT_mesh_gpu_instancing` attributes;
/// - buffer views: accessors and their sparse parts, images, and
///   `KHR_draco_mesh_compression` primitives.
///
/// A member that is absent is no reference; a member of any other type
/// than an array or object where one is expected holds none.
pub(crate) fn each_site<'a>(
    root: &'a Map<String, Value>,
    target: Target,
    mut visit: impl FnMut(&dyn Fn() -> JsonPath, &'a Value),
) {
    let mut push = |path: &dyn Fn() -> JsonPath, value: Option<&'a Value>| {
        if let Some(value) = value {
            visit(path, value);
        }
    };
    match target {
        Target::Accessor => {
            for (m, mesh) in items(root.member("meshes")) {
                for (p, prim) in items(mesh.member("primitives")) {
                    let path = JsonPath::item("meshes", m).field("primitives").index(p);
                    for (k, v) in members(prim.member("attributes")) {
                        push(&|| path.field("attributes").field(k.clone()), Some(v));
                    }
                    push(&|| path.field("indices"), prim.member("indices"));
                    for (t, target) in items(prim.member("targets")) {
                        for (k, v) in members(Some(target)) {
                            push(&|| path.field("targets").index(t).field(k.clone()), Some(v));
                        }
                    }
                }
            }
            for (i, skin) in items(root.member("skins")) {
                push(
                    &|| JsonPath::item("skins", i).field("inverseBindMatrices"),
                    skin.member("inverseBindMatrices"),
                );
            }
            for (a, anim) in items(root.member("animations")) {
                for (s, sampler) in items(anim.member("samplers")) {
                    let path = JsonPath::item("animations", a).field("samplers").index(s);
                    push(&|| path.field("input"), sampler.member("input"));
                    push(&|| path.field("output"), sampler.member("output"));
                }
            }
            for (n, node) in items(root.member("nodes")) {
                let Some(attributes) = node.pointer("/extensions/EXT_mesh_gpu_instancing/attributes") else {
                    continue;
                };
                let path = JsonPath::item("nodes", n)
                    .field("extensions")
                    .field("EXT_mesh_gpu_instancing")
                    .field("attributes");
                for (k, v) in members(Some(attributes)) {
                    push(&|| path.field(k.clone()), Some(v));
                }
            }
        }
        Target::BufferView => {
            for (i, acc) in items(root.member("accessors")) {
                let path = JsonPath::item("accessors", i);
                push(&|| path.field("bufferView"), acc.member("bufferView"));
                if let Some(sparse) = acc.member("sparse") {
                    for part in ["indices", "values"] {
                        push(
                            &|| path.field("sparse").field(part).field("bufferView"),
                            sparse.member(part).and_then(|p| p.member("bufferView")),
                        );
                    }
                }
            }
            for (i, image) in items(root.member("images")) {
                push(
                    &|| JsonPath::item("images", i).field("bufferView"),
                    image.member("bufferView"),
                );
            }
            for (m, mesh) in items(root.member("meshes")) {
                for (p, prim) in items(mesh.member("primitives")) {
                    push(
                        &|| {
                            JsonPath::item("meshes", m)
                                .field("primitives")
                                .index(p)
                                .field("extensions")
                                .field("KHR_draco_mesh_compression")
                                .field("bufferView")
                        },
                        prim.pointer("/extensions/KHR_draco_mesh_compression/bufferView"),
                    );
                }
            }
        }
    }
}

/// Which of the `len` elements of `target`'s array some reference uses.
pub(crate) fn used(root: &Map<String, Value>, target: Target, len: usize) -> Vec<bool> {
    let mut used = vec![false; len];
    each_site(root, target, |_, value| {
        if let Some(i) = index_in(value, len) {
            used[i] = true;
        }
    });
    used
}

/// Replaces every valid reference `i` to `target` (below `new_index.len()`)
/// by `new_index[i]`; references mapped to `None` are left as they are.
pub(crate) fn renumber(root: &mut Map<String, Value>, target: Target, new_index: &[Option<usize>]) {
    // A reference that keeps its index is left as it is: the same integer.
    let mut moves: Vec<(String, usize)> = Vec::new();
    each_site(root, target, |path, value| {
        if let Some(from) = index_in(value, new_index.len())
            && let Some(to) = new_index[from].filter(|&to| to != from)
        {
            moves.push((path().to_pointer(), to));
        }
    });
    let mut doc = Value::Object(std::mem::take(root));
    for (pointer, to) in moves {
        if let Some(v) = doc.pointer_mut(&pointer) {
            *v = Value::from(to);
        }
    }
    if let Value::Object(map) = doc {
        *root = map;
    }
}

fn items(v: Option<&Value>) -> impl Iterator<Item = (usize, &Value)> {
    v.and_then(Value::as_array).into_iter().flatten().enumerate()
}

fn members(v: Option<&Value>) -> impl Iterator<Item = (&String, &Value)> {
    v.and_then(Value::as_object).into_iter().flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn doc() -> Map<String, Value> {
        let v = json!({
            "meshes": [{ "primitives": [{
                "attributes": { "POSITION": 0, "NORMAL": 2 },
                "indices": 1,
                "targets": [{ "POSITION": 2 }],
                "extensions": { "KHR_draco_mesh_compression": { "bufferView": 1 } },
            }] }],
            "skins": [{ "inverseBindMatrices": 3 }],
            "animations": [{ "samplers": [{ "input": 4, "output": "x" }] }],
            "nodes": [{ "extensions": { "EXT_mesh_gpu_instancing": { "attributes": { "TRANSLATION": 0 } } } }],
            "accessors": [{ "bufferView": 0, "sparse": { "indices": { "bufferView": 2 }, "values": { "bufferView": 0 } } }],
            "images": [{ "bufferView": 3 }],
        });
        v.as_object().unwrap().clone()
    }

    #[test]
    fn finds_every_reference_with_its_path() {
        let root = doc();
        let paths = |t| {
            let mut paths = Vec::new();
            each_site(&root, t, |path, _| paths.push(path().to_string()));
            paths
        };
        assert_eq!(
            paths(Target::Accessor),
            [
                "meshes[0].primitives[0].attributes.POSITION",
                "meshes[0].primitives[0].attributes.NORMAL",
                "meshes[0].primitives[0].indices",
                "meshes[0].primitives[0].targets[0].POSITION",
                "skins[0].inverseBindMatrices",
                "animations[0].samplers[0].input",
                "animations[0].samplers[0].output",
                "nodes[0].extensions.EXT_mesh_gpu_instancing.attributes.TRANSLATION",
            ]
        );
        assert_eq!(
            paths(Target::BufferView),
            [
                "accessors[0].bufferView",
                "accessors[0].sparse.indices.bufferView",
                "accessors[0].sparse.values.bufferView",
                "images[0].bufferView",
                "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression.bufferView",
            ]
        );
        // A value that is no index is a site, but uses nothing.
        assert_eq!(used(&root, Target::Accessor, 5), [true, true, true, true, true]);
        assert_eq!(used(&root, Target::Accessor, 3), [true, true, true]);
        assert_eq!(used(&root, Target::BufferView, 4), [true, true, true, true]);
    }

    #[test]
    fn renumbers_every_reference_and_nothing_else() {
        let mut root = doc();
        renumber(
            &mut root,
            Target::Accessor,
            &[Some(10), None, Some(12), Some(13), Some(14)],
        );
        let v = Value::Object(root.clone());
        assert_eq!(
            v["meshes"][0]["primitives"][0]["attributes"],
            json!({ "POSITION": 10, "NORMAL": 12 })
        );
        assert_eq!(v["meshes"][0]["primitives"][0]["indices"], 1, "mapped to None: kept");
        assert_eq!(v["meshes"][0]["primitives"][0]["targets"][0]["POSITION"], 12);
        assert_eq!(v["skins"][0]["inverseBindMatrices"], 13);
        assert_eq!(v["animations"][0]["samplers"][0], json!({ "input": 14, "output": "x" }));
        assert_eq!(
            v["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"],
            10
        );
        // Buffer view indices are another kind: untouched.
        assert_eq!(v["accessors"][0]["bufferView"], 0);
        assert_eq!(v["images"][0]["bufferView"], 3);
        renumber(&mut root, Target::BufferView, &[Some(1), Some(0), Some(2), Some(3)]);
        let v = Value::Object(root);
        assert_eq!(v["accessors"][0]["bufferView"], 1);
        assert_eq!(v["accessors"][0]["sparse"]["values"]["bufferView"], 1);
        assert_eq!(v["accessors"][0]["sparse"]["indices"]["bufferView"], 2);
        assert_eq!(
            v["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"],
            0
        );
    }
}
