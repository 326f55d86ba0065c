//! Loading glTF 2.0 assets: the JSON document, its buffers, and accessor data.
//!
//! The document is kept as a [`serde_json::Value`] with its member order, so
//! everything the resampler does not rewrite (extensions this crate does not
//! know, extras on any object, `KHR_animation_pointer` channels) survives
//! unchanged. Accessors are decoded here rather than through a typed model,
//! with every count and range checked against the bytes behind it before
//! anything is allocated.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use serde_json::{Map, Value};

use super::member::Member;
use crate::error::{Error, ErrorKind, Result};
use crate::json_path::JsonPath;

/// Largest number of elements accepted for an accessor that has no
/// bufferView (all zeros plus sparse substitutions), since no data bounds it.
pub const MAX_UNBACKED_ELEMENTS: u64 = 1 << 24;

/// A loaded glTF asset: the JSON document plus the bytes of every buffer.
#[derive(Debug, Clone)]
pub struct Asset {
    pub(crate) root: Map<String, Value>,
    buffers: Vec<Buffer>,
    /// The GLB file, whose binary chunk is a buffer (empty otherwise).
    glb: FileBytes,
    pub(crate) source: Option<PathBuf>,
    pub(crate) base_dir: Option<PathBuf>,
    /// Files the asset references (external buffers), resolved.
    pub(crate) buffer_files: Vec<PathBuf>,
    /// The decoded bytes of each meshopt-compressed buffer view, made when
    /// first read.
    decoded: Vec<std::sync::OnceLock<std::result::Result<Vec<u8>, Error>>>,
}

/// The folders an asset's buffer files may be read from: the folder of
/// the asset itself, and any others allowed. Assets may come from people a
/// pipeline cannot trust, and a buffer URI such as `../../etc/passwd` or
/// `file:///home/user/.ssh/id_rsa` would copy that file into the output.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadRoots {
    /// Folders, canonical (absolute, symbolic links resolved).
    extra: Vec<PathBuf>,
}

impl ReadRoots {
    /// Only the asset's own folder.
    pub fn asset_folder() -> ReadRoots {
        ReadRoots::default()
    }

    /// The asset's folder and every folder in `allowed` (which must exist).
    pub fn allowing(allowed: &[PathBuf]) -> std::result::Result<ReadRoots, Error> {
        let extra = allowed
            .iter()
            .map(|dir| match dir.canonicalize() {
                Ok(c) if c.is_dir() => Ok(c),
                Ok(_) => Err(Error::new(ErrorKind::Usage(format!(
                    "{} is not a folder",
                    dir.display()
                )))),
                Err(e) => Err(Error::new(ErrorKind::Usage(format!("{}: {e}", dir.display())))),
            })
            .collect::<std::result::Result<_, _>>()?;
        Ok(ReadRoots { extra })
    }

    /// The folders for an asset whose folder is `base` (canonical when it exists).
    fn with_base(&self, base: Option<&Path>) -> Vec<PathBuf> {
        let mut roots: Vec<PathBuf> = base.and_then(|b| b.canonicalize().ok()).into_iter().collect();
        roots.extend(self.extra.iter().cloned());
        roots
    }
}

/// Where a buffer's bytes are.
#[derive(Debug, Clone)]
enum Buffer {
    /// In the GLB file's binary chunk: this range of the file.
    Glb(std::ops::Range<usize>),
    /// Loaded from a `data:` URI or a file.
    Owned(FileBytes),
    /// A meshopt fallback buffer: this many bytes, with no data, which only
    /// compressed views refer to.
    Fallback(u64),
}

/// How many more scalars accessor reads may decode, shared by the reads
/// of one pass over an asset so that a small file cannot make many
/// samplers decode one large accessor again and again.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeBudget {
    left: u64,
    total: u64,
}

impl DecodeBudget {
    /// The budget for one pass over `asset`: 2²⁴ plus four scalars per byte
    /// of its buffer data.
    pub fn for_asset(asset: &Asset) -> DecodeBudget {
        let total = MAX_UNBACKED_ELEMENTS + 4 * asset.buffers().map(|b| b.len() as u64).sum::<u64>();
        DecodeBudget { left: total, total }
    }

    fn charge(&mut self, scalars: u64, path: &JsonPath) -> Result<()> {
        if scalars > self.left {
            return Err(Error::invalid(
                path,
                format!(
                    "decoding it would exceed {} scalars for the whole asset (accessors reused too often?)",
                    self.total
                ),
            ));
        }
        self.left -= scalars;
        Ok(())
    }
}

impl Asset {
    /// Reads a `.gltf` (with external or `data:` buffers) or a `.glb`.
    /// Errors name `path`.
    ///
    /// Buffer files are read only from the asset's own folder
    /// ([`Asset::open_within`] allows others).
    pub fn open(path: impl AsRef<Path>) -> Result<Asset> {
        Asset::open_within(path, &ReadRoots::asset_folder())
    }

    /// [`Asset::open`] reading buffer files from the folders of `roots`:
    /// a buffer URI that is a path (relative, absolute or `file:`) must,
    /// after percent-decoding and following symbolic links, lie inside one
    /// of them, or the asset is refused before anything is read from it.
    pub fn open_within(path: impl AsRef<Path>, roots: &ReadRoots) -> Result<Asset> {
        let path = path.as_ref();
        let bytes = read_file(path).map_err(|e| Error::new(ErrorKind::Io(e)).in_file(path))?;
        let base = path
            .parent()
            .map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
        let mut asset = Asset::parse(bytes, base, roots).map_err(|e| e.in_file(path))?;
        asset.source = Some(path.to_path_buf());
        Ok(asset)
    }

    /// Parses an asset held in memory. External buffer URIs resolve against
    /// `base_dir`, and only files inside it are read; without one only
    /// embedded buffers are accepted.
    pub fn from_slice(bytes: &[u8], base_dir: Option<&Path>) -> Result<Asset> {
        Asset::from_vec(bytes.to_vec(), base_dir)
    }

    /// [`Asset::from_slice`] taking the bytes: a GLB's binary chunk is used
    /// where it lies, not copied.
    pub fn from_vec(bytes: Vec<u8>, base_dir: Option<&Path>) -> Result<Asset> {
        Asset::parse(FileBytes::Heap(bytes), base_dir, &ReadRoots::asset_folder())
    }

    fn parse(bytes: FileBytes, base_dir: Option<&Path>, roots: &ReadRoots) -> Result<Asset> {
        let (json, bin) = split_container(&bytes)?;
        let root = parse_json(json)?;
        // Where the binary chunk lies in the file.
        let bin = bin.map(|b| {
            let start = b.as_ptr() as usize - bytes.as_ptr() as usize;
            start..start + b.len()
        });
        let mut asset = Asset {
            root,
            buffers: Vec::new(),
            glb: FileBytes::Heap(Vec::new()),
            source: None,
            base_dir: base_dir.map(Path::to_path_buf),
            buffer_files: Vec::new(),
            decoded: Vec::new(),
        };
        asset.check_version()?;
        asset.load_buffers(bin, bytes.len(), &roots.with_base(base_dir))?;
        let views = array(&asset.root, "bufferViews").map_or(0, <[Value]>::len);
        asset.decoded = (0..views).map(|_| std::sync::OnceLock::new()).collect();
        if asset.buffers.iter().any(|b| matches!(b, Buffer::Glb(_))) {
            asset.glb = bytes;
        }
        Ok(asset)
    }

    /// The bytes of buffer `i`, cut to its `byteLength`.
    pub(crate) fn buffer(&self, i: usize) -> Option<&[u8]> {
        match self.buffers.get(i)? {
            Buffer::Glb(range) => self.glb.get(range.clone()),
            Buffer::Owned(data) => Some(data),
            Buffer::Fallback(_) => Some(&[]),
        }
    }

    /// Whether buffer `i` is a meshopt fallback buffer (no data of its own).
    pub(crate) fn is_fallback(&self, i: usize) -> bool {
        matches!(self.buffers.get(i), Some(Buffer::Fallback(_)))
    }

    /// The JSON document's root object.
    pub fn json(&self) -> &Map<String, Value> {
        &self.root
    }

    /// The bytes of every buffer, in document order, each cut to its
    /// `byteLength`.
    pub fn buffers(&self) -> impl Iterator<Item = &[u8]> {
        (0..self.buffers.len()).filter_map(|i| self.buffer(i))
    }

    /// The buffer files the asset was read from, as resolved from its
    /// folder, in document order.
    pub fn buffer_files(&self) -> &[PathBuf] {
        &self.buffer_files
    }

    /// The path the asset was opened from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    fn check_version(&self) -> Result<()> {
        let version = self
            .root
            .member("asset")
            .and_then(|a| a.member("version"))
            .and_then(Value::as_str)
            .ok_or_else(|| {
                Error::invalid(
                    JsonPath::from("asset").field("version"),
                    "missing; not a glTF 2.0 document",
                )
            })?;
        if !version.starts_with("2.") {
            return Err(
                Error::new(ErrorKind::Unsupported(format!("glTF version {version:?} (only 2.x)")))
                    .at(JsonPath::from("asset").field("version")),
            );
        }
        Ok(())
    }

    /// Loads every buffer; `bin` is where a GLB's binary chunk lies in its
    /// file of `file_len` bytes.
    fn load_buffers(
        &mut self,
        mut bin: Option<std::ops::Range<usize>>,
        file_len: usize,
        roots: &[PathBuf],
    ) -> Result<()> {
        let buffers = array(&self.root, "buffers")?;
        let base_dir = self.base_dir.as_deref();
        let mut files = Vec::new();
        let mut loaded = Vec::with_capacity(buffers.len());
        for (i, buffer) in buffers.iter().enumerate() {
            let path = JsonPath::item("buffers", i);
            let byte_length = req_u64(buffer, "byteLength", &path)?;
            let fallback = super::compression::EXTENSIONS.iter().any(|name| {
                buffer
                    .pointer(&format!("/extensions/{name}/fallback"))
                    .and_then(Value::as_bool)
                    == Some(true)
            });
            if fallback && buffer.member("uri").is_none() {
                loaded.push(Buffer::Fallback(byte_length));
                continue;
            }
            let data = match buffer.member("uri") {
                None => match (i, bin.take()) {
                    (0, Some(range)) if range.end <= file_len => {
                        let len = range.len() as u64;
                        if len < byte_length {
                            return Err(Error::invalid(
                                path.field("byteLength"),
                                format!("is {byte_length} but the buffer holds only {len} bytes"),
                            ));
                        }
                        loaded.push(Buffer::Glb(range.start..range.start + byte_length as usize));
                        continue;
                    }
                    _ => {
                        return Err(Error::invalid(
                            path,
                            "has no uri and there is no GLB binary chunk for it",
                        ));
                    }
                },
                Some(Value::String(uri)) => {
                    let (data, file) = load_uri(uri, base_dir, roots, byte_length, &path.field("uri"))?;
                    files.extend(file);
                    data
                }
                Some(_) => return Err(Error::invalid(path.field("uri"), "must be a string")),
            };
            if (data.len() as u64) < byte_length {
                return Err(Error::invalid(
                    path.field("byteLength"),
                    format!("is {byte_length} but the buffer holds only {} bytes", data.len()),
                ));
            }
            let mut data = data;
            data.truncate(byte_length as usize);
            loaded.push(Buffer::Owned(data));
        }
        self.buffers = loaded;
        self.buffer_files = files;
        Ok(())
    }

    /// Decodes accessor `index` into f64 scalars, `count × components`,
    /// with a budget of its own ([`DecodeBudget::for_asset`]).
    ///
    /// Handles every component type, normalised integers (divided as the
    /// glTF specification says, e.g. `max(c/32767, −1)`), byte strides, and
    /// sparse substitution with or without a base bufferView. `user` is the
    /// JSON path that refers to the accessor; it is named in errors.
    pub fn read_accessor(&self, index: usize, user: &JsonPath) -> Result<AccessorData> {
        self.read_accessor_within(index, user, &mut DecodeBudget::for_asset(self))
    }

    /// [`Asset::read_accessor`] charging the scalars decoded to `budget`.
    pub fn read_accessor_within(
        &self,
        index: usize,
        user: &JsonPath,
        budget: &mut DecodeBudget,
    ) -> Result<AccessorData> {
        Ok(self.accessor_within(index, user, budget, false)?.0)
    }

    /// [`Asset::read_accessor_within`], but tightly packed float data with
    /// no sparse part is not decoded: its little-endian bytes are given
    /// instead, 4 per scalar, and the values are empty. The same checks and
    /// the same charge to `budget`.
    pub(crate) fn view_accessor_within(
        &self,
        index: usize,
        user: &JsonPath,
        budget: &mut DecodeBudget,
    ) -> Result<(AccessorData, Option<&[[u8; 4]]>)> {
        self.accessor_within(index, user, budget, true)
    }

    fn accessor_within(
        &self,
        index: usize,
        user: &JsonPath,
        budget: &mut DecodeBudget,
        view_floats: bool,
    ) -> Result<(AccessorData, Option<&[[u8; 4]]>)> {
        let accessors = array(&self.root, "accessors")?;
        let path = JsonPath::item("accessors", index);
        let acc = accessors.get(index).ok_or_else(|| {
            Error::invalid(
                user,
                format!("accessor index {index} out of range ({} accessors)", accessors.len()),
            )
        })?;
        let ctx = |e: Error| {
            let msg = format!("{} (read for {user})", e.kind);
            Error {
                kind: ErrorKind::Invalid(msg),
                ..e
            }
        };
        self.decode_accessor(acc, &path, budget, view_floats).map_err(ctx)
    }

    /// The accessor's data, checked; with `view_floats`, tightly packed
    /// float data with no sparse part is given as its bytes, not decoded.
    fn decode_accessor(
        &self,
        acc: &Value,
        path: &JsonPath,
        budget: &mut DecodeBudget,
        view_floats: bool,
    ) -> Result<(AccessorData, Option<&[[u8; 4]]>)> {
        let component = ComponentType::from_code(req_u64(acc, "componentType", path)?)
            .ok_or_else(|| Error::invalid(path.field("componentType"), "is not a glTF component type"))?;
        let type_name = acc
            .member("type")
            .and_then(Value::as_str)
            .ok_or_else(|| Error::invalid(path.field("type"), "missing or not a string"))?;
        let components = match type_name {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT2" | "MAT3" | "MAT4" => {
                return Err(Error::new(ErrorKind::Unsupported(format!(
                    "{type_name} accessor in animation data"
                )))
                .at(path.field("type")));
            }
            other => {
                return Err(Error::invalid(
                    path.field("type"),
                    format!("unknown accessor type {other:?}"),
                ));
            }
        };
        let count = req_u64(acc, "count", path)?;
        if count == 0 {
            return Err(Error::invalid(path.field("count"), "must be at least 1"));
        }
        let normalized = acc.member("normalized").and_then(Value::as_bool).unwrap_or(false);
        if normalized && matches!(component, ComponentType::F32 | ComponentType::U32) {
            return Err(Error::invalid(
                path.field("normalized"),
                "must not be true for FLOAT or UNSIGNED_INT components",
            ));
        }
        let elem_size = components as u64 * component.size();
        let view = opt_index(acc, "bufferView", path)?;
        if view.is_none() && count > MAX_UNBACKED_ELEMENTS {
            return Err(Error::invalid(
                path.field("count"),
                format!("{count} elements with no bufferView exceeds the limit of {MAX_UNBACKED_ELEMENTS}"),
            ));
        }
        let mut floats = None;
        let mut values = match view {
            Some(view) => {
                let offset = opt_u64(acc, "byteOffset", path)?.unwrap_or(0);
                let (bytes, stride) = self.view_bytes(view)?;
                let stride = stride.unwrap_or(elem_size);
                if stride < elem_size {
                    return Err(Error::invalid(
                        path,
                        format!(
                            "bufferViews[{view}].byteStride {stride} is smaller than an element ({elem_size} bytes)"
                        ),
                    ));
                }
                let needed = offset
                    .checked_add(stride.saturating_mul(count - 1))
                    .and_then(|n| n.checked_add(elem_size))
                    .unwrap_or(u64::MAX);
                if needed > bytes.len() as u64 {
                    return Err(Error::invalid(
                        path,
                        format!(
                            "{count} elements at offset {offset} need {needed} bytes but bufferViews[{view}] has {}",
                            bytes.len()
                        ),
                    ));
                }
                budget.charge(count * components as u64, path)?;
                let mut out = Vec::new();
                if component == ComponentType::F32 && stride == elem_size {
                    // Tightly packed floats, the common case.
                    let data = &bytes[offset as usize..(offset + count * elem_size) as usize];
                    let (packed, _) = data.as_chunks::<4>();
                    if view_floats && acc.member("sparse").is_none() {
                        floats = Some(packed);
                    } else {
                        out.reserve_exact(packed.len());
                        out.extend(packed.iter().map(|&b| f32::from_le_bytes(b) as f64));
                    }
                } else {
                    out.reserve_exact(count as usize * components);
                    for e in 0..count as usize {
                        let start = offset as usize + e * stride as usize;
                        for c in 0..components {
                            let at = start + c * component.size() as usize;
                            out.push(component.decode(&bytes[at..], normalized));
                        }
                    }
                }
                out
            }
            None => {
                budget.charge(count * components as u64, path)?;
                vec![0.0; count as usize * components]
            }
        };
        if let Some(sparse) = acc.member("sparse") {
            let element = Element {
                count,
                components,
                component,
                normalized,
            };
            self.apply_sparse(sparse, &path.field("sparse"), element, &mut values)?;
        }
        let data = AccessorData {
            count: count as usize,
            components,
            component_type: component,
            normalized,
            values,
        };
        Ok((data, floats))
    }

    fn apply_sparse(&self, sparse: &Value, path: &JsonPath, element: Element, values: &mut [f64]) -> Result<()> {
        let Element {
            count,
            components,
            component,
            normalized,
        } = element;
        let n = req_u64(sparse, "count", path)?;
        if n == 0 || n > count {
            return Err(Error::invalid(
                path.field("count"),
                format!("{n} is not between 1 and the accessor count {count}"),
            ));
        }
        let ipath = path.field("indices");
        let indices = sparse
            .member("indices")
            .ok_or_else(|| Error::invalid(&ipath, "missing"))?;
        let itype = ComponentType::from_code(req_u64(indices, "componentType", &ipath)?)
            .filter(|t| matches!(t, ComponentType::U8 | ComponentType::U16 | ComponentType::U32))
            .ok_or_else(|| {
                Error::invalid(
                    ipath.field("componentType"),
                    "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
                )
            })?;
        let ibytes = self.sparse_bytes(indices, &ipath, n * itype.size())?;
        let vpath = path.field("values");
        let vals = sparse
            .member("values")
            .ok_or_else(|| Error::invalid(&vpath, "missing"))?;
        let elem = components as u64 * component.size();
        let vbytes = self.sparse_bytes(vals, &vpath, n * elem)?;
        let mut previous: Option<u64> = None;
        for k in 0..n as usize {
            let index = itype.decode(&ibytes[k * itype.size() as usize..], false) as u64;
            if index >= count || previous.is_some_and(|p| index <= p) {
                return Err(Error::invalid(
                    &ipath,
                    format!("index {index} at position {k} is out of range or not increasing"),
                ));
            }
            previous = Some(index);
            for c in 0..components {
                let at = k * elem as usize + c * component.size() as usize;
                values[index as usize * components + c] = component.decode(&vbytes[at..], normalized);
            }
        }
        Ok(())
    }

    fn sparse_bytes(&self, part: &Value, path: &JsonPath, len: u64) -> Result<&[u8]> {
        let view =
            opt_index(part, "bufferView", path)?.ok_or_else(|| Error::invalid(path.field("bufferView"), "missing"))?;
        let offset = opt_u64(part, "byteOffset", path)?.unwrap_or(0);
        let (bytes, _) = self.view_bytes(view)?;
        let end = offset.saturating_add(len);
        if end > bytes.len() as u64 {
            return Err(Error::invalid(
                path,
                format!("needs {end} bytes but bufferViews[{view}] has {}", bytes.len()),
            ));
        }
        Ok(&bytes[offset as usize..end as usize])
    }

    /// The bytes of bufferView `view` and its stride, after checking
    /// everything the view says against its buffer.
    pub(crate) fn view_bytes(&self, view: usize) -> Result<(&[u8], Option<u64>)> {
        let (bytes, stride, compressed) = self.view_parts(view)?;
        let Some(c) = compressed else {
            return Ok((bytes, stride));
        };
        let path = JsonPath::item("bufferViews", view);
        let decoded = self.decoded[view].get_or_init(|| c.decode(bytes, &path));
        match decoded {
            Ok(d) => Ok((d, stride)),
            Err(e) => Err(e.clone()),
        }
    }

    /// Checks buffer view `view` without decoding it.
    pub(crate) fn check_view(&self, view: usize) -> Result<()> {
        self.view_parts(view).map(|_| ())
    }

    /// The encoded bytes of buffer view `view` and its compression, when it
    /// is meshopt-compressed.
    pub(crate) fn compressed_view(&self, view: usize) -> Result<Option<(&[u8], super::compression::Compressed)>> {
        let (bytes, _, compressed) = self.view_parts(view)?;
        Ok(compressed.map(|c| (bytes, c)))
    }

    /// The bytes of buffer view `view` as stored (for a compressed view,
    /// its encoded bytes), its byte stride, and its compression.
    fn view_parts(&self, view: usize) -> Result<(&[u8], Option<u64>, Option<super::compression::Compressed>)> {
        let views = array(&self.root, "bufferViews")?;
        let path = JsonPath::item("bufferViews", view);
        let v = views
            .get(view)
            .ok_or_else(|| Error::invalid(&path, format!("index out of range ({} bufferViews)", views.len())))?;
        if !v.is_object() {
            return Err(Error::invalid(&path, "must be an object"));
        }
        let compressed = super::compression::Compressed::of_view(v, &path)?;
        let mut buffer =
            opt_index(v, "buffer", &path)?.ok_or_else(|| Error::invalid(path.field("buffer"), "missing"))?;
        if compressed.is_none() && self.is_fallback(buffer) {
            return Err(Error::invalid(
                path.field("buffer"),
                format!("buffers[{buffer}] is a meshopt fallback buffer, with no data"),
            ));
        }
        // The fallback range must lie in its buffer too, though it is never
        // read: the encoded bytes are read instead.
        let mut path = path;
        let mut range = None;
        if let Some(c) = &compressed {
            let own = self.buffers.get(buffer).map_or(0, |b| match b {
                Buffer::Fallback(n) => *n,
                _ => u64::MAX,
            });
            let end = opt_u64(v, "byteOffset", &path)?
                .unwrap_or(0)
                .saturating_add(req_u64(v, "byteLength", &path)?);
            if own != u64::MAX && end > own {
                return Err(Error::invalid(
                    &path,
                    format!("bytes ..{end} lie outside buffers[{buffer}] ({own} bytes)"),
                ));
            }
            buffer = c.buffer;
            path = path.field("extensions").field(c.extension);
            range = Some((c.offset, c.length));
        }
        let data = self.buffer(buffer).ok_or_else(|| {
            Error::invalid(
                path.field("buffer"),
                format!("index {buffer} out of range ({} buffers)", self.buffers.len()),
            )
        })?;
        let (offset, length) = match range {
            Some(r) => r,
            None => (
                opt_u64(v, "byteOffset", &path)?.unwrap_or(0),
                req_u64(v, "byteLength", &path)?,
            ),
        };
        let end = offset.saturating_add(length);
        if end > data.len() as u64 {
            return Err(Error::invalid(
                &path,
                format!(
                    "bytes {offset}..{end} lie outside buffers[{buffer}] ({} bytes)",
                    data.len()
                ),
            ));
        }
        let vpath = JsonPath::item("bufferViews", view);
        let stride = opt_u64(v, "byteStride", &vpath)?;
        if let Some(s) = stride
            && !(4..=252).contains(&s)
        {
            return Err(Error::invalid(
                vpath.field("byteStride"),
                format!("{s} is not between 4 and 252"),
            ));
        }
        Ok((&data[offset as usize..end as usize], stride, compressed))
    }
}

/// The shape of an accessor's elements.
#[derive(Debug, Clone, Copy)]
struct Element {
    count: u64,
    components: usize,
    component: ComponentType,
    normalized: bool,
}

/// Decoded accessor contents.
#[derive(Debug, Clone, PartialEq)]
pub struct AccessorData {
    /// Number of elements.
    pub count: usize,
    /// Scalars per element.
    pub components: usize,
    /// The stored component type.
    pub component_type: ComponentType,
    /// Whether integers were normalised.
    pub normalized: bool,
    /// `count × components` scalars.
    pub values: Vec<f64>,
}

/// glTF accessor component types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComponentType {
    /// BYTE (5120).
    I8,
    /// UNSIGNED_BYTE (5121).
    U8,
    /// SHORT (5122).
    I16,
    /// UNSIGNED_SHORT (5123).
    U16,
    /// UNSIGNED_INT (5125).
    U32,
    /// FLOAT (5126).
    F32,
}

impl ComponentType {
    fn from_code(code: u64) -> Option<ComponentType> {
        Some(match code {
            5120 => ComponentType::I8,
            5121 => ComponentType::U8,
            5122 => ComponentType::I16,
            5123 => ComponentType::U16,
            5125 => ComponentType::U32,
            5126 => ComponentType::F32,
            _ => return None,
        })
    }

    fn size(self) -> u64 {
        match self {
            ComponentType::I8 | ComponentType::U8 => 1,
            ComponentType::I16 | ComponentType::U16 => 2,
            ComponentType::U32 | ComponentType::F32 => 4,
        }
    }

    /// Decodes one little-endian component from the start of `b`.
    fn decode(self, b: &[u8], normalized: bool) -> f64 {
        match self {
            ComponentType::I8 => {
                let v = b[0] as i8 as f64;
                if normalized { (v / 127.0).max(-1.0) } else { v }
            }
            ComponentType::U8 => {
                let v = b[0] as f64;
                if normalized { v / 255.0 } else { v }
            }
            ComponentType::I16 => {
                let v = i16::from_le_bytes([b[0], b[1]]) as f64;
                if normalized { (v / 32767.0).max(-1.0) } else { v }
            }
            ComponentType::U16 => {
                let v = u16::from_le_bytes([b[0], b[1]]) as f64;
                if normalized { v / 65535.0 } else { v }
            }
            ComponentType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            ComponentType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        }
    }
}

/// The bytes of a file read whole: on the heap, or, for a large file on
/// Linux, in memory of their own ([`read_file`]).
pub(crate) enum FileBytes {
    Heap(Vec<u8>),
    #[cfg(target_os = "linux")]
    Mapped(Aligned),
}

/// Bytes in an anonymous mapping of their own, from its first 2 MiB
/// boundary on ([`read_large`]).
#[cfg(target_os = "linux")]
pub(crate) struct Aligned {
    map: memmap2::MmapMut,
    start: usize,
    len: usize,
}

/// The size of a transparent huge page on x86_64 and on aarch64 with 4 KiB
/// pages. Elsewhere aligning to it costs nothing but the unused part of
/// the mapping, which is never touched.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

#[cfg(target_os = "linux")]
impl Aligned {
    /// `len` bytes of zeros, starting at a [`HUGE_PAGE`] boundary and
    /// advised for transparent huge pages: the kernel places a mapping
    /// whose length is not a multiple of 2 MiB anywhere, and only the huge
    /// pages that lie whole inside it can be huge (a 6.4 MB mapping had
    /// kept 2.2 MB of it, 550 pages, faulted in one by one). The pages of
    /// the last partial huge page are ordinary ones, so the memory used is
    /// `len` rounded up to a page.
    fn zeroed(len: usize) -> std::io::Result<Aligned> {
        let map = memmap2::MmapOptions::new()
            .len(len.checked_add(HUGE_PAGE).ok_or(std::io::ErrorKind::OutOfMemory)?)
            .map_anon()?;
        let start = (map.as_ptr() as usize).next_multiple_of(HUGE_PAGE) - map.as_ptr() as usize;
        // Advice only: without huge pages, the pages are faulted in one by
        // one as usual.
        let _ = map.advise_range(memmap2::Advice::HugePage, start, len);
        Ok(Aligned { map, start, len })
    }
}

#[cfg(target_os = "linux")]
impl std::ops::Deref for Aligned {
    type Target = [u8];

    fn deref(&self) -> &[u8] {
        &self.map[self.start..self.start + self.len]
    }
}

#[cfg(target_os = "linux")]
impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [u8] {
        &mut self.map[self.start..self.start + self.len]
    }
}

impl FileBytes {
    /// Keeps the first `len` bytes (all of them if there are fewer).
    fn truncate(&mut self, len: usize) {
        match self {
            FileBytes::Heap(bytes) => bytes.truncate(len),
            #[cfg(target_os = "linux")]
            FileBytes::Mapped(bytes) => bytes.len = bytes.len.min(len),
        }
    }
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];

    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Heap(bytes) => bytes,
            #[cfg(target_os = "linux")]
            FileBytes::Mapped(bytes) => bytes,
        }
    }
}

impl Clone for FileBytes {
    fn clone(&self) -> FileBytes {
        FileBytes::Heap(self.to_vec())
    }
}

impl std::fmt::Debug for FileBytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FileBytes({} bytes)", self.len())
    }
}

/// Files at least this large are read into fresh memory of their own
/// ([`read_file`]).
const LARGE_READ: u64 = 4 << 20;

/// Files at least this large are read in parallel pieces ([`read_file`]).
const PARALLEL_READ: u64 = 8 << 20;

/// The whole file, as `std::fs::read` reads it.
fn read_file(path: &Path) -> std::io::Result<FileBytes> {
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    match read_large(&file, len)? {
        // A file that grew meanwhile is read again, whole.
        Some((bytes, false)) => Ok(bytes),
        _ => std::fs::read(path).map(FileBytes::Heap),
    }
}

/// The first `len` bytes of `file`, if `len` is large and the file has at
/// least so many bytes, and whether it has more; `None` otherwise, and the
/// caller reads it as usual.
///
/// Most of the time of reading a large file that is in the page cache goes
/// to faulting in the fresh pages that receive it, and to copying it. So on
/// Linux a large file is read into an anonymous mapping of its own, aligned
/// and advised for transparent huge pages (one fault per 2 MiB instead of
/// 512, where the system allows them: [`Aligned`]), and a larger one in
/// pieces of whole huge pages on up to four threads at once, so that faults
/// and copies happen on every core.
#[cfg(target_os = "linux")]
fn read_large(file: &std::fs::File, len: u64) -> std::io::Result<Option<(FileBytes, bool)>> {
    use std::os::unix::fs::FileExt;
    let Ok(size) = usize::try_from(len) else {
        return Ok(None);
    };
    if len < LARGE_READ {
        return Ok(None);
    }
    let mut bytes = Aligned::zeroed(size)?;
    let threads = if len >= PARALLEL_READ {
        crate::ordered::machine_threads().min(4)
    } else {
        1
    };
    // Pieces of whole huge pages, so that no two threads fault in the same.
    let piece = size.div_ceil(HUGE_PAGE).div_ceil(threads) * HUGE_PAGE;
    let read = |(i, chunk): (usize, &mut [u8])| file.read_exact_at(chunk, (i * piece) as u64);
    let read = if threads == 1 {
        read((0, &mut bytes))
    } else {
        std::thread::scope(|scope| {
            let reads: Vec<_> = bytes
                .chunks_mut(piece)
                .enumerate()
                .map(|piece| scope.spawn(move || read(piece)))
                .collect();
            reads
                .into_iter()
                .try_for_each(|r| r.join().unwrap_or_else(|_| Err(std::io::Error::other("a read failed"))))
        })
    };
    match read {
        Ok(()) => Ok(Some((FileBytes::Mapped(bytes), file.read_at(&mut [0], len)? != 0))),
        // Shorter than `len`: it shrank meanwhile.
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Ok(None),
        Err(e) => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn read_large(_: &std::fs::File, _: u64) -> std::io::Result<Option<(FileBytes, bool)>> {
    Ok(None)
}

/// Loads a buffer URI: a base64 `data:` URI, or a regular file (a path
/// relative to `base_dir`, an absolute path or a `file:` URI) inside one of
/// `roots`, of which at most `byte_length` bytes are read (devices, pipes
/// and folders are refused).
fn load_uri(
    uri: &str,
    base_dir: Option<&Path>,
    roots: &[PathBuf],
    byte_length: u64,
    path: &JsonPath,
) -> Result<(FileBytes, Option<PathBuf>)> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest
            .split_once(";base64,")
            .ok_or_else(|| Error::new(ErrorKind::Unsupported("data: URI that is not base64".into())).at(path))?;
        let data = base64::engine::general_purpose::STANDARD
            .decode(payload.trim_end())
            .map_err(|e| Error::invalid(path, format!("bad base64 in data: URI: {e}")))?;
        return Ok((FileBytes::Heap(data), None));
    }
    let file = resolve_file_uri(uri, base_dir).ok_or_else(|| {
        Error::new(ErrorKind::Unsupported(format!(
            "buffer URI {uri:?} is not a file reference"
        )))
        .at(path)
    })?;
    let cannot = |e: std::io::Error| Error::invalid(path, format!("cannot read buffer file {}: {e}", file.display()));
    // Where the file is, before anything is opened: only files inside the
    // roots are read. The name is checked first as written (`..` taken
    // lexically), so that a file outside cannot be probed for existence,
    // then with symbolic links followed.
    let inside = |p: &Path| roots.iter().any(|root| p.starts_with(root));
    let written = lexical_absolute(&file, base_dir);
    let real = match written.as_deref().filter(|w| inside(w)) {
        Some(_) => file.canonicalize().map_err(cannot)?,
        None => written.unwrap_or_else(|| file.clone()),
    };
    if !inside(&real) {
        let folder = roots.first().map_or("none".to_string(), |r| r.display().to_string());
        return Err(Error::new(ErrorKind::Forbidden(format!(
            "buffer file {} is outside the folders that may be read (the asset's folder {folder}{})",
            real.display(),
            if roots.len() > 1 {
                " and the folders allowed"
            } else {
                ""
            }
        )))
        .at(path));
    }
    // Look before opening: opening a named pipe would block.
    // The place checked is the place opened.
    let meta = std::fs::metadata(&real).map_err(cannot)?;
    if !meta.is_file() {
        return Err(Error::invalid(
            path,
            format!("buffer {} is not a regular file", file.display()),
        ));
    }
    let f = std::fs::File::open(&real).map_err(cannot)?;
    let len = meta.len().min(byte_length);
    // At most `byte_length` bytes: with a file as long as `len` said, or
    // longer than `byte_length`, the large read is all there is to read.
    match read_large(&f, len).map_err(cannot)? {
        Some((data, more)) if !more || len == byte_length => return Ok((data, Some(file))),
        _ => {}
    }
    let mut data = Vec::with_capacity(len as usize);
    std::io::Read::read_to_end(&mut std::io::Read::take(&f, byte_length), &mut data).map_err(cannot)?;
    Ok((FileBytes::Heap(data), Some(file)))
}

/// Splits a file into its JSON text and, for GLB, the binary chunk.
fn split_container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>)> {
    if bytes.starts_with(b"glTF") {
        if bytes.len() < 20 {
            return Err(ErrorKind::Glb(format!("file is {} bytes, shorter than a GLB header", bytes.len())).into());
        }
        let declared = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        if declared < 20 || declared > bytes.len() {
            return Err(ErrorKind::Glb(format!(
                "header declares {declared} bytes but the file has {} (truncated?)",
                bytes.len()
            ))
            .into());
        }
        let glb = gltf::binary::Glb::from_slice(&bytes[..declared]).map_err(|e| ErrorKind::Glb(e.to_string()))?;
        // `from_slice` borrows both chunks from `bytes`.
        let (Cow::Borrowed(json), bin) = (glb.json, glb.bin) else {
            return Err(ErrorKind::Glb("unexpected copy of the JSON chunk".into()).into());
        };
        let bin = match bin {
            Some(Cow::Borrowed(b)) => Some(b),
            Some(Cow::Owned(_)) => return Err(ErrorKind::Glb("unexpected copy of the BIN chunk".into()).into()),
            None => None,
        };
        return Ok((json, bin));
    }
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if first != Some(&b'{') {
        return Err(ErrorKind::NotGltf("neither glTF JSON nor a binary glTF (GLB) file".into()).into());
    }
    Ok((bytes, None))
}

fn parse_json(json: &[u8]) -> Result<Map<String, Value>> {
    match serde_json::from_slice::<Value>(json) {
        Ok(Value::Object(map)) => Ok(map),
        Ok(_) => Err(ErrorKind::NotGltf("the JSON document is not an object".into()).into()),
        Err(e) => Err(ErrorKind::Json(e.to_string()).into()),
    }
}

/// `path` made absolute, `..` and `.` taken away lexically: a path below
/// `base` continues from `base`'s canonical form (so a linked asset folder
/// stays itself), any other relative path from the current folder's; `None`
/// when that folder cannot be resolved.
fn lexical_absolute(path: &Path, base: Option<&Path>) -> Option<PathBuf> {
    use std::path::Component;
    let (mut out, rest) = match base.and_then(|b| Some((b.canonicalize().ok()?, path.strip_prefix(b).ok()?))) {
        Some((base, rest)) => (base, rest),
        None if path.is_absolute() => (PathBuf::new(), path),
        None => (std::env::current_dir().ok()?.canonicalize().ok()?, path),
    };
    for c in rest.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    Some(out)
}

/// The file a buffer URI names: a relative reference resolved against
/// `base`, an absolute path, or a `file:` URI (`file:///path`,
/// `file://localhost/path`, `file:/path`), percent-decoded; `None` for other
/// schemes, other hosts, and relative references without a base.
fn resolve_file_uri(uri: &str, base: Option<&Path>) -> Option<PathBuf> {
    let decode = |p: &str| {
        percent_encoding::percent_decode_str(p)
            .decode_utf8()
            .ok()
            .map(|d| PathBuf::from(d.as_ref()))
    };
    let scheme = uri.split_once(':').map(|(s, rest)| (s.to_ascii_lowercase(), rest));
    match scheme {
        Some((s, rest)) if s == "file" => {
            let rest = match rest.strip_prefix("//") {
                Some(after) => {
                    let (host, path) = after.split_at(after.find('/')?);
                    if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                        return None;
                    }
                    path
                }
                None => rest,
            };
            let file = decode(rest)?;
            if file.is_absolute() {
                Some(file)
            } else {
                Some(base?.join(file))
            }
        }
        _ if uri.starts_with('/') => decode(uri),
        _ => resolve_relative_uri(uri, base),
    }
}

/// Resolves a relative URI reference against `base`: `None` for absolute
/// URIs (with a scheme) and when there is no base directory.
pub(crate) fn resolve_relative_uri(uri: &str, base: Option<&Path>) -> Option<PathBuf> {
    if uri.contains(':')
        && uri
            .split(':')
            .next()
            .is_some_and(|s| s.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)))
    {
        return None;
    }
    if uri.starts_with('/') {
        return None;
    }
    let decoded = percent_encoding::percent_decode_str(uri).decode_utf8().ok()?;
    Some(base?.join(decoded.as_ref()))
}

/// The array at `root[key]`; an absent member is an empty array.
pub(crate) fn array<'a>(root: &'a Map<String, Value>, key: &'static str) -> Result<&'a [Value]> {
    match root.member(key) {
        None => Ok(&[]),
        Some(Value::Array(a)) => Ok(a),
        Some(_) => Err(Error::invalid(key, "must be an array")),
    }
}

pub(crate) fn opt_u64(obj: &Value, key: &'static str, path: &JsonPath) -> Result<Option<u64>> {
    match obj.member(key) {
        None => Ok(None),
        Some(v) => v
            .as_u64()
            .map(Some)
            .ok_or_else(|| Error::invalid(path.field(key), "must be a non-negative integer")),
    }
}

pub(crate) fn req_u64(obj: &Value, key: &'static str, path: &JsonPath) -> Result<u64> {
    opt_u64(obj, key, path)?.ok_or_else(|| Error::invalid(path.field(key), "missing"))
}

pub(crate) fn opt_index(obj: &Value, key: &'static str, path: &JsonPath) -> Result<Option<usize>> {
    Ok(opt_u64(obj, key, path)?.map(|v| usize::try_from(v).unwrap_or(usize::MAX)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_buffer_files_are_read_up_to_their_byte_length() {
        let dir = tempfile::tempdir().unwrap();
        let len = LARGE_READ as usize + 4093;
        let bytes: Vec<u8> = (0..len).map(|i| (i % 251) as u8 ^ (i >> 16) as u8).collect();
        std::fs::write(dir.path().join("a.bin"), &bytes).unwrap();
        let asset = |byte_length: usize| {
            let json =
                format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"a.bin","byteLength":{byte_length}}}]}}"#);
            let path = dir.path().join("a.gltf");
            std::fs::write(&path, json).unwrap();
            Asset::open(&path)
        };
        // The whole file, and less of it than there is.
        for byte_length in [len, len - 5, LARGE_READ as usize - 1] {
            let asset = asset(byte_length).unwrap();
            assert!(asset.buffer(0).unwrap() == &bytes[..byte_length], "{byte_length}");
            // On Linux, a large one in memory of its own.
            let large = cfg!(target_os = "linux") && byte_length >= LARGE_READ as usize;
            assert_eq!(matches!(&asset.buffers[0], Buffer::Owned(FileBytes::Heap(_))), !large);
        }
        // More than there is.
        let e = asset(len + 1).unwrap_err().to_string();
        assert!(e.contains(&format!("buffer holds only {len} bytes")), "{e}");
    }

    #[test]
    fn a_large_glb_opened_is_the_glb_parsed_from_memory() {
        // A GLB over each threshold: its binary chunk read into memory of
        // its own (on Linux) is the same buffer as from a vector.
        let dir = tempfile::tempdir().unwrap();
        for bin_len in [LARGE_READ as usize, PARALLEL_READ as usize] {
            let json = format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{bin_len}}}]}}"#);
            let json = format!("{json:<width$}", width = json.len().next_multiple_of(4));
            let mut glb = Vec::new();
            glb.extend_from_slice(b"glTF");
            glb.extend_from_slice(&2u32.to_le_bytes());
            glb.extend_from_slice(&((12 + 8 + json.len() + 8 + bin_len) as u32).to_le_bytes());
            glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
            glb.extend_from_slice(b"JSON");
            glb.extend_from_slice(json.as_bytes());
            glb.extend_from_slice(&(bin_len as u32).to_le_bytes());
            glb.extend_from_slice(b"BIN\0");
            glb.extend((0..bin_len).map(|i| (i % 253) as u8 ^ (i >> 12) as u8));
            let path = dir.path().join("a.glb");
            std::fs::write(&path, &glb).unwrap();
            let opened = Asset::open(&path).unwrap();
            let whole = Asset::from_vec(glb, Some(dir.path())).unwrap();
            assert_eq!(opened.root, whole.root);
            assert!(opened.buffer(0).unwrap() == whole.buffer(0).unwrap(), "{bin_len}");
            assert_eq!(matches!(opened.glb, FileBytes::Heap(_)), cfg!(not(target_os = "linux")));
            // A copy holds the same bytes.
            assert!(opened.clone().buffer(0).unwrap() == whole.buffer(0).unwrap());
        }
    }

    /// Fresh aligned memory is zeros from a huge page's start, as long as
    /// asked, and shortened it keeps its start.
    #[cfg(target_os = "linux")]
    #[test]
    fn aligned_memory_starts_at_a_huge_page() {
        for len in [1, 4096, HUGE_PAGE - 1, HUGE_PAGE, 3 * HUGE_PAGE + 12345] {
            let mut aligned = Aligned::zeroed(len).unwrap();
            assert_eq!(aligned.len(), len);
            assert_eq!(aligned.as_ptr() as usize % HUGE_PAGE, 0, "{len}");
            assert!(aligned.iter().all(|&b| b == 0));
            aligned[len - 1] = 7;
            let mut bytes = FileBytes::Mapped(aligned);
            let start = bytes.as_ptr();
            bytes.truncate(len - 1);
            assert_eq!((bytes.len(), bytes.as_ptr()), (len - 1, start));
            assert!(bytes.iter().all(|&b| b == 0));
        }
    }

    #[test]
    fn large_files_read_in_pieces_are_the_file() {
        let dir = tempfile::tempdir().unwrap();
        // Just over each threshold, lengths no piece divides, every byte
        // telling where it lies; a small file, and a missing one.
        for len in [LARGE_READ as usize + 4093, PARALLEL_READ as usize + 4093] {
            let bytes: Vec<u8> = (0..len).map(|i| (i % 251) as u8 ^ (i >> 16) as u8).collect();
            let big = dir.path().join("big.glb");
            std::fs::write(&big, &bytes).unwrap();
            let read = read_file(&big).unwrap();
            assert!(*read == bytes[..], "{len} bytes");
            // On Linux, in memory of its own, from a huge page's start.
            assert_eq!(matches!(read, FileBytes::Heap(_)), cfg!(not(target_os = "linux")));
            #[cfg(target_os = "linux")]
            assert_eq!(read.as_ptr() as usize % HUGE_PAGE, 0, "{len} bytes");
        }
        let bytes = vec![7u8; 1000];
        let small = dir.path().join("small.glb");
        std::fs::write(&small, &bytes).unwrap();
        assert_eq!(*read_file(&small).unwrap(), bytes[..]);
        let missing = read_file(&dir.path().join("missing.glb")).unwrap_err();
        assert_eq!(missing.kind(), std::io::ErrorKind::NotFound);
    }
}
