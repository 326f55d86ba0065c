//! Buffer views compressed with `EXT_meshopt_compression` or its ratified
//! successor `KHR_meshopt_compression`, decoded by meshoptimizer's
//! reference decoder (the `meshopt` crate), which is safe on untrusted
//! input: it fails, or produces garbage, but never reads or writes out of
//! bounds.

use serde_json::Value;

use super::member::Member;
use crate::error::{Error, Result};
use crate::json_path::JsonPath;

/// The two names of the extension.
pub const EXTENSIONS: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// The largest decoded view accepted, in bytes (1 GiB), checked before
/// anything is allocated.
pub const MAX_DECODED_BYTES: u64 = 1 << 30;

/// A view may decode to at most this many times its encoded size (and 1 MiB
/// in any case): meshopt rarely compresses beyond 30:1, and a small hostile
/// file must not make the decoder allocate a gigabyte.
pub const MAX_RATIO: u64 = 256;

/// How a view's bytes were encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Vertex attributes (`meshopt_encodeVertexBuffer`).
    Attributes,
    /// Triangle indices (`meshopt_encodeIndexBuffer`).
    Triangles,
    /// Other indices (`meshopt_encodeIndexSequence`).
    Indices,
}

/// The filter applied after decoding attributes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filter {
    /// None.
    None,
    /// Octahedral normals and tangents.
    Octahedral,
    /// Quaternions.
    Quaternion,
    /// Exponential (shared exponent) floats.
    Exponential,
    /// YCoCg colours (`KHR_meshopt_compression` only).
    Color,
}

/// A compressed view: where its encoded bytes are and how to decode them.
#[derive(Debug, Clone, PartialEq)]
pub struct Compressed {
    /// The extension's name on this view.
    pub extension: &'static str,
    /// The buffer holding the encoded bytes.
    pub buffer: usize,
    /// Their offset in it.
    pub offset: u64,
    /// Their length.
    pub length: u64,
    /// Bytes per decoded element.
    pub stride: u64,
    /// Decoded elements.
    pub count: u64,
    /// The encoding.
    pub mode: Mode,
    /// The filter.
    pub filter: Filter,
}

impl Compressed {
    /// The compression of `bufferViews[index]` (`view`), if it has one;
    /// fails when the extension object is malformed or does not fit the
    /// view's own `byteLength`.
    pub fn of_view(view: &Value, path: &JsonPath) -> Result<Option<Compressed>> {
        let Some((extension, ext)) = EXTENSIONS.iter().find_map(|&name| {
            view.member("extensions")
                .and_then(|e| e.member(name))
                .map(|ext| (name, ext))
        }) else {
            return Ok(None);
        };
        let path = path.field("extensions").field(extension);
        let uint = |key: &'static str| -> Result<u64> {
            match ext.member(key) {
                None if key == "byteOffset" => Ok(0),
                Some(v) => v
                    .as_u64()
                    .ok_or_else(|| Error::invalid(path.field(key), "must be a non-negative integer")),
                None => Err(Error::invalid(path.field(key), "missing")),
            }
        };
        let word = |key: &str| ext.member(key).and_then(Value::as_str);
        let mode = match word("mode") {
            Some("ATTRIBUTES") => Mode::Attributes,
            Some("TRIANGLES") => Mode::Triangles,
            Some("INDICES") => Mode::Indices,
            _ => {
                return Err(Error::invalid(
                    path.field("mode"),
                    "must be ATTRIBUTES, TRIANGLES or INDICES",
                ));
            }
        };
        let filter = match word("filter") {
            None | Some("NONE") => Filter::None,
            Some("OCTAHEDRAL") => Filter::Octahedral,
            Some("QUATERNION") => Filter::Quaternion,
            Some("EXPONENTIAL") => Filter::Exponential,
            Some("COLOR") if extension == "KHR_meshopt_compression" => Filter::Color,
            Some(other) => {
                return Err(Error::invalid(
                    path.field("filter"),
                    format!("unknown filter {other:?}"),
                ));
            }
        };
        let c = Compressed {
            extension,
            buffer: uint("buffer")? as usize,
            offset: uint("byteOffset")?,
            length: uint("byteLength")?,
            stride: uint("byteStride")?,
            count: uint("count")?,
            mode,
            filter,
        };
        let stride_ok = match (c.mode, c.filter) {
            (Mode::Attributes, Filter::None | Filter::Exponential) => {
                c.stride.is_multiple_of(4) && (4..=256).contains(&c.stride)
            }
            (Mode::Attributes, Filter::Octahedral | Filter::Color) => c.stride == 4 || c.stride == 8,
            (Mode::Attributes, Filter::Quaternion) => c.stride == 8,
            (Mode::Triangles | Mode::Indices, Filter::None) => c.stride == 2 || c.stride == 4,
            _ => false,
        };
        if !stride_ok {
            return Err(Error::invalid(
                path.field("byteStride"),
                format!(
                    "{} does not suit mode {:?} with filter {:?}",
                    c.stride, c.mode, c.filter
                ),
            ));
        }
        if c.mode == Mode::Triangles && !c.count.is_multiple_of(3) {
            return Err(Error::invalid(
                path.field("count"),
                "must be a multiple of 3 for TRIANGLES",
            ));
        }
        let decoded = c.count.saturating_mul(c.stride);
        let view_length = view.member("byteLength").and_then(Value::as_u64).unwrap_or(0);
        if decoded > (MAX_RATIO * c.length).max(1 << 20) {
            return Err(Error::invalid(
                path.field("count"),
                format!(
                    "{} elements of {} bytes from {} encoded bytes: more than {MAX_RATIO} times their size",
                    c.count, c.stride, c.length
                ),
            ));
        }
        if decoded > MAX_DECODED_BYTES || decoded > view_length {
            return Err(Error::invalid(
                path.field("count"),
                format!(
                    "{} elements of {} bytes do not fit the view's {view_length} bytes (at most {MAX_DECODED_BYTES})",
                    c.count, c.stride
                ),
            ));
        }
        Ok(Some(c))
    }

    /// Decodes `encoded` (the `length` bytes at `offset` of `buffer`).
    pub fn decode(&self, encoded: &[u8], path: &JsonPath) -> Result<Vec<u8>> {
        let (count, stride) = (self.count as usize, self.stride as usize);
        let mut out = vec![0u8; count * stride];
        // SAFETY: `out` holds exactly `count × stride` bytes and `encoded`
        // is a valid slice; the decoders read and write within these bounds
        // whatever the encoded bytes hold, and fail on malformed input.
        let status = unsafe {
            let dst = out.as_mut_ptr().cast::<std::ffi::c_void>();
            match self.mode {
                Mode::Attributes => {
                    ::meshopt::ffi::meshopt_decodeVertexBuffer(dst, count, stride, encoded.as_ptr(), encoded.len())
                }
                Mode::Triangles => {
                    ::meshopt::ffi::meshopt_decodeIndexBuffer(dst, count, stride, encoded.as_ptr(), encoded.len())
                }
                Mode::Indices => {
                    ::meshopt::ffi::meshopt_decodeIndexSequence(dst, count, stride, encoded.as_ptr(), encoded.len())
                }
            }
        };
        if status != 0 {
            return Err(Error::invalid(
                path.field("extensions").field(self.extension),
                format!("the compressed data does not decode (meshopt error {status})"),
            ));
        }
        // SAFETY: as above; each filter works in place on `count` elements
        // of `stride` bytes, strides checked in `of_view`.
        unsafe {
            let dst = out.as_mut_ptr().cast::<std::ffi::c_void>();
            match self.filter {
                Filter::None => {}
                Filter::Octahedral => ::meshopt::ffi::meshopt_decodeFilterOct(dst, count, stride),
                Filter::Quaternion => ::meshopt::ffi::meshopt_decodeFilterQuat(dst, count, stride),
                Filter::Exponential => ::meshopt::ffi::meshopt_decodeFilterExp(dst, count, stride),
                Filter::Color => ::meshopt::ffi::meshopt_decodeFilterColor(dst, count, stride),
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn attributes_round_trip_through_the_reference_encoder() {
        let values: Vec<f32> = (0..300).map(|i| (i as f32 * 0.37).sin()).collect();
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        // 75 elements of 16 bytes (VEC4 floats).
        #[derive(Clone, Copy, Default)]
        #[repr(C)]
        struct Vec4([f32; 4]);
        let elements: Vec<Vec4> = values.chunks(4).map(|c| Vec4([c[0], c[1], c[2], c[3]])).collect();
        let encoded = ::meshopt::encoding::encode_vertex_buffer(&elements).unwrap();
        let view = json!({
            "buffer": 1, "byteLength": 1200,
            "extensions": {"EXT_meshopt_compression": {
                "buffer": 0, "byteLength": encoded.len(), "byteStride": 16, "count": 75, "mode": "ATTRIBUTES"
            }}
        });
        let path = JsonPath::item("bufferViews", 0);
        let c = Compressed::of_view(&view, &path).unwrap().unwrap();
        assert_eq!(c.decode(&encoded, &path).unwrap(), bytes);
        // Damaged data is an error, not garbage in bounds.
        let err = c.decode(&encoded[..encoded.len() / 2], &path).unwrap_err();
        assert!(err.to_string().contains("does not decode"), "{err}");
    }

    #[test]
    fn malformed_extension_objects_are_refused_before_decoding() {
        let path = JsonPath::item("bufferViews", 3);
        for (ext, want) in [
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 6, "count": 1, "mode": "ATTRIBUTES"}),
                "byteStride",
            ),
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 2, "count": 4, "mode": "TRIANGLES"}),
                "count",
            ),
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 4, "count": 1000, "mode": "ATTRIBUTES"}),
                "count",
            ),
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 16, "count": 1 << 20, "mode": "ATTRIBUTES"}),
                "count",
            ),
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 4, "count": 1, "mode": "LINES"}),
                "mode",
            ),
            (
                json!({"byteLength": 8, "byteStride": 4, "count": 1, "mode": "ATTRIBUTES"}),
                "buffer",
            ),
            (
                json!({"buffer": 0, "byteLength": 8, "byteStride": 4, "count": 1, "mode": "ATTRIBUTES", "filter": "COLOR"}),
                "filter",
            ),
        ] {
            let view = json!({"buffer": 1, "byteLength": 16, "extensions": {"EXT_meshopt_compression": ext}});
            let e = Compressed::of_view(&view, &path).unwrap_err();
            let at = e.pointer.unwrap().to_string();
            assert!(at.ends_with(want), "{at} for {want}");
        }
        assert_eq!(
            Compressed::of_view(&json!({"buffer": 0, "byteLength": 4}), &path).unwrap(),
            None
        );
    }
}
