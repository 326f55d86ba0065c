//! Paths to places inside a glTF document, as errors and findings name them.

use std::borrow::Cow;
use std::fmt;

/// A path from the document root to a member, such as
/// `animations[0].samplers[2].output`.
///
/// Built from the root with [`JsonPath::field`] and [`JsonPath::index`];
/// displays in the dotted form above and converts to an RFC 6901 JSON
/// pointer (`/animations/0/samplers/2/output`) for [`serde_json::Value::pointer`].
///
/// Paths are made on every read of an object, not only for errors, so they
/// are cheap: a member name known when the program is built (`"output"`) is
/// borrowed, not copied, and each step makes one allocation of the exact size.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JsonPath(Vec<Step>);

#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Step {
    Field(Cow<'static, str>),
    Index(usize),
}

impl JsonPath {
    /// The document root (displays as the empty string).
    pub fn root() -> JsonPath {
        JsonPath(Vec::new())
    }

    /// The member `name` of the object at this path. A `&'static str` is
    /// kept as it is; a name read from a document is given as a `String`.
    pub fn field(&self, name: impl Into<Cow<'static, str>>) -> JsonPath {
        self.then(Step::Field(name.into()))
    }

    /// Element `i` of the array at this path.
    pub fn index(&self, i: usize) -> JsonPath {
        self.then(Step::Index(i))
    }

    /// `root[i]`: element `i` of the top-level array `array`.
    pub fn item(array: &'static str, i: usize) -> JsonPath {
        JsonPath(vec![Step::Field(Cow::Borrowed(array)), Step::Index(i)])
    }

    fn then(&self, step: Step) -> JsonPath {
        let mut steps = Vec::with_capacity(self.0.len() + 1);
        steps.extend_from_slice(&self.0);
        steps.push(step);
        JsonPath(steps)
    }

    /// The RFC 6901 JSON pointer to the same place.
    pub fn to_pointer(&self) -> String {
        let mut out = String::new();
        for step in &self.0 {
            out.push('/');
            match step {
                Step::Field(name) => out.push_str(&name.replace('~', "~0").replace('/', "~1")),
                Step::Index(i) => out.push_str(&i.to_string()),
            }
        }
        out
    }

    /// Whether this is the root.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }
}

impl fmt::Display for JsonPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, step) in self.0.iter().enumerate() {
            match step {
                Step::Field(name) if k == 0 => f.write_str(name)?,
                Step::Field(name) => write!(f, ".{name}")?,
                Step::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

impl serde::Serialize for JsonPath {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A top-level member, e.g. `"extensionsUsed".into()`.
impl From<&'static str> for JsonPath {
    fn from(name: &'static str) -> JsonPath {
        JsonPath::root().field(name)
    }
}

impl From<&JsonPath> for JsonPath {
    fn from(p: &JsonPath) -> JsonPath {
        p.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displays_dotted_and_points_by_rfc_6901() {
        let p = JsonPath::item("meshes", 0)
            .field("primitives")
            .index(1)
            .field("attributes")
            .field("a/b~c");
        assert_eq!(p.to_string(), "meshes[0].primitives[1].attributes.a/b~c");
        assert_eq!(p.to_pointer(), "/meshes/0/primitives/1/attributes/a~1b~0c");
        let doc = serde_json::json!({ "meshes": [{ "primitives": [{}, { "attributes": { "a/b~c": 7 } }] }] });
        assert_eq!(doc.pointer(&p.to_pointer()), Some(&serde_json::json!(7)));
        assert_eq!(JsonPath::root().to_string(), "");
        // A name read from a document is the same step as one the program holds.
        let owned = JsonPath::root()
            .field(String::from("meshes"))
            .index(0)
            .field("a/b~c".to_owned());
        assert_eq!(owned, JsonPath::item("meshes", 0).field("a/b~c"));
        assert_eq!(owned.to_pointer(), "/meshes/0/a~1b~0c");
        assert_eq!(
            JsonPath::from("extensionsUsed").index(2).to_string(),
            "extensionsUsed[2]"
        );
    }
}
