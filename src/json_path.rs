//! Paths to places inside a glTF document, as errors and findings name them.

use std::fmt;

/// A path from the document root to a member, such as
/// `animations[0].samplers[2].output`.
///
/// Built from the root with [`JsonPath::field`] and [`JsonPath::index`];
/// displays in the dotted form above and converts to an RFC 6901 JSON
/// pointer (`/animations/0/samplers/2/output`) for [`serde_json::Value::pointer`].
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JsonPath(Vec<Step>);

#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Step {
    Field(String),
    Index(usize),
}

impl JsonPath {
    /// The document root (displays as the empty string).
    pub fn root() -> JsonPath {
        JsonPath(Vec::new())
    }

    /// The member `name` of the object at this path.
    pub fn field(&self, name: &str) -> JsonPath {
        let mut steps = self.0.clone();
        steps.push(Step::Field(name.to_string()));
        JsonPath(steps)
    }

    /// Element `i` of the array at this path.
    pub fn index(&self, i: usize) -> JsonPath {
        let mut steps = self.0.clone();
        steps.push(Step::Index(i));
        JsonPath(steps)
    }

    /// `root[i]`: element `i` of the top-level array `array`.
    pub fn item(array: &str, i: usize) -> JsonPath {
        JsonPath::root().field(array).index(i)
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
impl From<&str> for JsonPath {
    fn from(name: &str) -> JsonPath {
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
        assert_eq!(
            JsonPath::from("extensionsUsed").index(2).to_string(),
            "extensionsUsed[2]"
        );
    }
}
