//! Looking up a member of a JSON object by name.
//!
//! The document keeps its member order, so each object is an ordered hash
//! map, and a lookup by [`Map::get`] hashes the name with SipHash. glTF's
//! objects are small (an accessor has about seven members) and are looked
//! up many times each, so comparing the names in order costs less than
//! hashing one; larger objects (a long `extras`) are still looked up by hash.

use serde_json::{Map, Value};

/// Objects with at most this many members are searched in order.
const SCAN_LIMIT: usize = 16;

/// [`Map::get`] and [`Value::get`] for a member name, by a scan of a small
/// object's members. The same answer: member names in a map are unique, and
/// a value that is not an object has no members.
pub(crate) trait Member {
    /// The member named `key`, if there is one.
    fn member(&self, key: &str) -> Option<&Value>;
}

impl Member for Map<String, Value> {
    fn member(&self, key: &str) -> Option<&Value> {
        if self.len() <= SCAN_LIMIT {
            self.iter().find_map(|(k, v)| (k == key).then_some(v))
        } else {
            self.get(key)
        }
    }
}

impl Member for Value {
    fn member(&self, key: &str) -> Option<&Value> {
        self.as_object()?.member(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every name, present or not, in objects of every size around the
        /// limit, finds what a lookup by hash finds.
        #[test]
        fn a_member_is_what_a_lookup_by_hash_finds(
            names in proptest::collection::vec("[a-e]{0,3}", 0..(3 * SCAN_LIMIT)),
            probe in "[a-e]{0,3}",
        ) {
            let map: Map<String, Value> =
                names.iter().enumerate().map(|(i, n)| (n.clone(), Value::from(i))).collect();
            let value = Value::Object(map.clone());
            for key in names.iter().chain([&probe]) {
                prop_assert_eq!(map.member(key), map.get(key));
                prop_assert_eq!(value.member(key), value.get(key));
            }
            let number = Value::from(3);
            let array = Value::Array(vec![value.clone()]);
            prop_assert_eq!(number.member(&probe), None);
            prop_assert_eq!(array.member(&probe), None);
        }
    }
}
