//! Assembling the resampled document and writing `.glb` or `.gltf` + `.bin`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value, json};

use super::AnimationSummary;
use super::member::Member;
use super::read::{Asset, array, resolve_relative_uri};
use super::refs::{self, Target};
use crate::error::{Error, ErrorKind, Result};
use crate::track::Property;

/// The output container, chosen by the output file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// Binary glTF: JSON and one binary chunk in one file.
    Glb,
    /// JSON `.gltf` plus one `.bin` file beside it, named after it.
    Gltf,
}

impl OutputFormat {
    /// `.glb` or `.gltf` (any letter case); `None` for anything else.
    pub fn from_path(path: &Path) -> Option<OutputFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "glb" => Some(OutputFormat::Glb),
            "gltf" => Some(OutputFormat::Gltf),
            _ => None,
        }
    }
}

/// The bytes of a new accessor: known, or made while the output is
/// written ([`Resampled::write_with`] asks for them by `key`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) enum Data {
    Bytes(Vec<u8>),
    Later { len: usize, key: usize },
}

impl Data {
    fn len(&self) -> usize {
        match self {
            Data::Bytes(b) => b.len(),
            Data::Later { len, .. } => *len,
        }
    }
}

/// A new accessor: its JSON (without `bufferView`) and its bytes.
struct NewAccessor {
    json: Value,
    data: Data,
}

/// A new accessor, encoded: its JSON (without `bufferView`) and its bytes.
pub(crate) struct Encoded {
    json: Value,
    data: Data,
}

impl Encoded {
    /// A float32 output accessor for `property` of `bytes`, little-endian
    /// float32 scalars.
    pub(crate) fn float32(property: Property, bytes: Vec<u8>) -> Encoded {
        Encoded::float32_of(property, Data::Bytes(bytes))
    }

    /// [`Encoded::float32`] of `len` bytes made while the output is
    /// written, asked for by `key`.
    pub(crate) fn float32_later(property: Property, len: usize, key: usize) -> Encoded {
        Encoded::float32_of(property, Data::Later { len, key })
    }

    fn float32_of(property: Property, data: Data) -> Encoded {
        let scalars = data.len() / 4;
        let (ty, count) = match property {
            Property::Translation | Property::Scale => ("VEC3", scalars / 3),
            Property::Rotation => ("VEC4", scalars / 4),
            Property::Weights | Property::Vector(1) => ("SCALAR", scalars),
            Property::Vector(2) => ("VEC2", scalars / 2),
            Property::Vector(3) => ("VEC3", scalars / 3),
            Property::Vector(_) => ("VEC4", scalars / 4),
        };
        Encoded {
            json: json!({ "componentType": 5126, "count": count, "type": ty }),
            data,
        }
    }
}

fn float32_bytes(values: impl ExactSizeIterator<Item = f32>) -> Vec<u8> {
    let mut data = Vec::with_capacity(4 * values.len());
    for v in values {
        data.extend_from_slice(&v.to_le_bytes());
    }
    data
}

/// A sampler pointed at new accessors: (animation, sampler, new time
/// accessor, new output accessor), the accessors as handles into
/// [`Builder`]'s list.
type Replacement = (usize, usize, usize, usize);

/// Collects dense data while animations are resampled, then builds the
/// output document in [`Builder::finish`].
pub(crate) struct Builder<'a> {
    asset: &'a Asset,
    accessors: Vec<NewAccessor>,
    replaced: Vec<Replacement>,
    /// Write meshopt-compressed views decoded.
    decode_meshopt: bool,
    /// Put every new accessor into one buffer view, and give accessors
    /// with the same type and bytes one accessor: for many small
    /// accessors (reduced keys), whose JSON would outweigh their data.
    packed: bool,
    /// With `packed`: the handles of the new accessors by a hash of their
    /// JSON and bytes.
    seen: std::collections::HashMap<u64, Vec<usize>>,
}

impl<'a> Builder<'a> {
    pub(crate) fn new(asset: &'a Asset, decode_meshopt: bool, packed: bool) -> Builder<'a> {
        Builder {
            asset,
            accessors: Vec::new(),
            replaced: Vec::new(),
            decode_meshopt,
            packed,
            seen: std::collections::HashMap::new(),
        }
    }

    /// Adds a new accessor; returns its handle (when packed, the handle of
    /// an equal one added before, if any).
    pub(crate) fn push(&mut self, encoded: Encoded) -> usize {
        let handle = self.accessors.len();
        if self.packed {
            use std::hash::{Hash, Hasher};
            let mut hasher = std::collections::hash_map::DefaultHasher::new();
            (encoded.json.to_string(), &encoded.data).hash(&mut hasher);
            let same = self.seen.entry(hasher.finish()).or_default();
            let accessors = &self.accessors;
            if let Some(&earlier) = same
                .iter()
                .find(|&&h| accessors[h].json == encoded.json && accessors[h].data == encoded.data)
            {
                return earlier;
            }
            same.push(handle);
        }
        self.accessors.push(NewAccessor {
            json: encoded.json,
            data: encoded.data,
        });
        handle
    }

    /// A FLOAT SCALAR time accessor with `min` and `max`; returns its handle.
    pub(crate) fn push_times(&mut self, times: &[f32]) -> usize {
        let json = json!({
            "componentType": 5126,
            "count": times.len(),
            "type": "SCALAR",
            "min": [times[0]],
            "max": [times[times.len() - 1]],
        });
        self.push(Encoded {
            json,
            data: Data::Bytes(float32_bytes(times.iter().copied())),
        })
    }

    /// Points sampler `s` of animation `a` at the new accessors.
    pub(crate) fn replace_sampler(&mut self, a: usize, s: usize, input: usize, output: usize) {
        self.replaced.push((a, s, input, output));
    }

    /// The output document: the input's, with the replaced samplers on
    /// the new accessors, what only they used removed, every reference
    /// renumbered, and every buffer view packed into one buffer.
    ///
    /// The asset's references and buffer views must have been checked
    /// ([`super::Model`]); an invalid one is an error here, never a panic.
    pub(crate) fn finish(self, summaries: Vec<AnimationSummary>) -> Result<Resampled<'a>> {
        let mut this = self;
        let asset = this.asset;
        // The input's accessors and buffer views are copied further on, only
        // those that are kept: the replaced samplers' accessors and views
        // can be most of a document. Until then their arrays stand empty in
        // their places, and nothing reads them.
        let old_accessors = array(&asset.root, "accessors").unwrap_or_default();
        let old_views = array(&asset.root, "bufferViews").unwrap_or_default();
        let mut root: Map<String, Value> = asset
            .root
            .iter()
            .filter(|(k, _)| *k != "buffers")
            .map(|(k, v)| {
                let v = match (k.as_str(), v) {
                    ("accessors" | "bufferViews", Value::Array(_)) => Value::Array(Vec::new()),
                    _ => v.clone(),
                };
                (k.clone(), v)
            })
            .collect();
        // An extension this module does not know may refer to accessors or
        // buffer views by index: then nothing is removed or renumbered.
        let keep_all = uses_index_unsafe_extension(&root);
        let n_new = this.accessors.len();

        // Accessors: the replaced samplers' old ones go when nothing else
        // uses them; the new ones take their slots.
        let n_old = old_accessors.len();
        let candidates = detach_samplers(&mut root, &this.replaced, n_old);
        let used = refs::used(&root, Target::Accessor, n_old);
        let removed: Vec<bool> = (0..n_old).map(|i| candidates[i] && !used[i] && !keep_all).collect();
        let slots = SlotPlan::new(&removed, n_new);
        refs::renumber(&mut root, Target::Accessor, &slots.old);
        attach_samplers(&mut root, &this.replaced, &slots);
        let new_json: Vec<Value> = this.accessors.iter_mut().map(|a| a.json.take()).collect();
        let removed_accessors = place(&mut root, "accessors", "asset", &slots, old_accessors, new_json);

        // Buffer views: those only the removed accessors used go too, and
        // the new accessors' views take their slots.
        let n_views = old_views.len();
        let mut view_candidates = vec![false; n_views];
        for &acc in &removed_accessors {
            for v in views_of(acc) {
                if let Some(flag) = view_candidates.get_mut(v) {
                    *flag = true;
                }
            }
        }
        let view_used = refs::used(&root, Target::BufferView, n_views);
        let view_removed: Vec<bool> = (0..n_views).map(|i| view_candidates[i] && !view_used[i]).collect();
        // One view per new accessor, or one for all of them when packed.
        let new_views = if this.packed { n_new.min(1) } else { n_new };
        let view_slots = SlotPlan::new(&view_removed, new_views);
        refs::renumber(&mut root, Target::BufferView, &view_slots.old);
        let mut offsets = Vec::with_capacity(n_new);
        let mut at = 0;
        for a in &this.accessors {
            offsets.push(at);
            at += a.data.len().next_multiple_of(4);
        }
        if let Some(Value::Array(accessors)) = root.get_mut("accessors") {
            for (k, &slot) in slots.new.iter().enumerate() {
                if let Some(Value::Object(acc)) = accessors.get_mut(slot) {
                    if this.packed {
                        acc.shift_insert(0, "bufferView".into(), json!(view_slots.new[0]));
                        if offsets[k] > 0 {
                            acc.shift_insert(1, "byteOffset".into(), json!(offsets[k]));
                        }
                    } else {
                        acc.shift_insert(0, "bufferView".into(), json!(view_slots.new[k]));
                    }
                }
            }
        }
        let data = this.accessors.into_iter().map(|a| a.data);
        // One view per accessor, or one view of all of them, each padded to
        // 4 bytes, when packed.
        let new_data: Vec<NewView> = if this.packed {
            let parts: Vec<Data> = data.collect();
            if parts.is_empty() {
                Vec::new()
            } else {
                vec![NewView { parts, padded: true }]
            }
        } else {
            data.map(|d| NewView {
                parts: vec![d],
                padded: false,
            })
            .collect()
        };
        let (bin, fallback) = pack(&mut root, asset, old_views, &view_slots, new_data, this.decode_meshopt)?;

        if bin.len > 0 || fallback.is_some() {
            let mut buffer = match array_first(&asset.root, "buffers") {
                Some(Value::Object(b)) => b.clone(),
                _ => Map::new(),
            };
            buffer.shift_remove("uri");
            buffer.shift_remove("extensions");
            buffer.insert("byteLength".into(), json!(bin.len));
            let mut buffers = vec![Value::Object(buffer)];
            // Compressed views keep their own ranges in a fallback buffer
            // with no data, as the extension requires.
            if let Some((extension, length)) = fallback {
                buffers.push(json!({ "byteLength": length, "extensions": { extension: { "fallback": true } } }));
            }
            insert_at_original(&mut root, &asset.root, "buffers", "bufferViews", Value::Array(buffers));
        }
        if this.decode_meshopt {
            for key in ["extensionsUsed", "extensionsRequired"] {
                if let Some(Value::Array(names)) = root.get_mut(key) {
                    names.retain(|n| !n.as_str().is_some_and(|n| super::compression::EXTENSIONS.contains(&n)));
                    if names.is_empty() {
                        root.shift_remove(key);
                    }
                }
            }
        }

        let mut inputs: Vec<PathBuf> = asset.buffer_files.clone();
        inputs.extend(asset.source.clone());
        Ok(Resampled {
            root,
            bin,
            base_dir: asset.base_dir.clone(),
            inputs,
            summaries,
        })
    }
}

/// Sampler `s` of animation `a`, when it is an object.
fn sampler_mut(root: &mut Map<String, Value>, a: usize, s: usize) -> Option<&mut Map<String, Value>> {
    root.get_mut("animations")?
        .get_mut(a)?
        .get_mut("samplers")?
        .get_mut(s)?
        .as_object_mut()
}

/// Points the replaced samplers at nothing and sets them LINEAR; returns
/// which of the `n_old` accessors they used.
fn detach_samplers(root: &mut Map<String, Value>, replaced: &[Replacement], n_old: usize) -> Vec<bool> {
    let mut candidates = vec![false; n_old];
    for &(a, s, _, _) in replaced {
        let Some(sampler) = sampler_mut(root, a, s) else {
            continue;
        };
        for key in ["input", "output"] {
            if let Some(flag) = sampler
                .member(key)
                .and_then(Value::as_u64)
                .and_then(|i| candidates.get_mut(i as usize))
            {
                *flag = true;
            }
            sampler.insert(key.into(), Value::Null);
        }
        sampler.insert("interpolation".into(), json!("LINEAR"));
    }
    candidates
}

/// Points the replaced samplers at their new accessors' final indices.
fn attach_samplers(root: &mut Map<String, Value>, replaced: &[Replacement], slots: &SlotPlan) {
    for &(a, s, input, output) in replaced {
        let Some(sampler) = sampler_mut(root, a, s) else {
            continue;
        };
        sampler.insert("input".into(), json!(slots.new[input]));
        sampler.insert("output".into(), json!(slots.new[output]));
    }
}

/// Builds the array `key` by `slots` from the input's entries `old`: kept
/// entries (copied) at their new index, `new` entries in theirs. Returns
/// the removed entries. An array that was absent is inserted after
/// `after`; one left empty is dropped.
fn place<'b>(
    root: &mut Map<String, Value>,
    key: &str,
    after: &str,
    slots: &SlotPlan,
    old: &'b [Value],
    new: Vec<Value>,
) -> Vec<&'b Value> {
    let mut out: Vec<Option<Value>> = vec![None; slots.len];
    let mut removed = Vec::new();
    for (i, item) in old.iter().enumerate() {
        match slots.old[i] {
            Some(to) => out[to] = Some(item.clone()),
            None => removed.push(item),
        }
    }
    for (k, item) in new.into_iter().enumerate() {
        out[slots.new[k]] = Some(item);
    }
    put_array(root, after, key, out.into_iter().flatten().collect());
    removed
}

/// The buffer views one accessor uses (its own and its sparse parts').
fn views_of(acc: &Value) -> Vec<usize> {
    let mut out: Vec<usize> = acc
        .member("bufferView")
        .and_then(Value::as_u64)
        .map(|v| v as usize)
        .into_iter()
        .collect();
    for part in ["indices", "values"] {
        if let Some(v) = acc
            .member("sparse")
            .and_then(|s| s.member(part))
            .and_then(|p| p.member("bufferView"))
            .and_then(Value::as_u64)
        {
            out.push(v as usize);
        }
    }
    out
}

/// Packs the kept views (from the input's buffers) and the new data into
/// one buffer, in view index order, each 4-byte aligned; rewrites every
/// view to point into it and returns the buffer as pieces to write.
///
/// A meshopt-compressed view keeps its encoded bytes, which go into the
/// buffer with its extension object pointing at them, while the view's own
/// range moves into a fallback buffer (buffer 1, with no data): then the
/// extension's name and the fallback buffer's length are returned too.
/// With `decode_meshopt` such a view is written decoded instead, without
/// its extension object.
fn pack<'a>(
    root: &mut Map<String, Value>,
    asset: &'a Asset,
    old_views: &[Value],
    view_slots: &SlotPlan,
    new_data: Vec<NewView>,
    decode_meshopt: bool,
) -> Result<(Bin<'a>, Option<(&'static str, usize)>)> {
    let mut fallback: Option<(&'static str, usize)> = None;
    enum Source {
        Old(usize, Value),
        New(NewView),
    }
    let mut sources: Vec<Option<Source>> = (0..view_slots.len).map(|_| None).collect();
    for (i, view) in old_views.iter().enumerate() {
        if let Some(to) = view_slots.old[i] {
            sources[to] = Some(Source::Old(i, view.clone()));
        }
    }
    for (k, data) in new_data.into_iter().enumerate() {
        sources[view_slots.new[k]] = Some(Source::New(data));
    }
    let mut bin = Bin::default();
    let mut views = Vec::with_capacity(view_slots.len);
    for source in sources.into_iter().flatten() {
        bin.pad4();
        let offset = bin.len;
        match source {
            Source::Old(i, mut view) => {
                let compressed = asset.compressed_view(i)?;
                let Some(obj) = view.as_object_mut() else {
                    views.push(view);
                    continue;
                };
                match compressed {
                    Some((encoded, c)) if !decode_meshopt => {
                        bin.push(Piece::Input(encoded));
                        let (name, at) = fallback.get_or_insert((c.extension, 0));
                        let length = obj.member("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
                        obj.insert("buffer".into(), json!(1));
                        obj.insert("byteOffset".into(), json!(*at));
                        *at = (*at + length).next_multiple_of(4);
                        if let Some(Value::Object(ext)) = obj.get_mut("extensions").and_then(|e| e.get_mut(*name)) {
                            ext.insert("buffer".into(), json!(0));
                            ext.insert("byteOffset".into(), json!(offset));
                        }
                    }
                    compressed => {
                        bin.push(Piece::Input(asset.view_bytes(i)?.0));
                        obj.insert("buffer".into(), json!(0));
                        obj.insert("byteOffset".into(), json!(offset));
                        if compressed.is_some()
                            && let Some(Value::Object(extensions)) = obj.get_mut("extensions")
                        {
                            for name in super::compression::EXTENSIONS {
                                extensions.shift_remove(name);
                            }
                            if extensions.is_empty() {
                                obj.shift_remove("extensions");
                            }
                        }
                    }
                }
                views.push(view);
            }
            Source::New(view) => {
                for part in view.parts {
                    match part {
                        Data::Bytes(bytes) => bin.push(Piece::New(bytes)),
                        Data::Later { len, key } => bin.push(Piece::Later { len, key }),
                    }
                    if view.padded {
                        bin.pad4();
                    }
                }
                views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": bin.len - offset }));
            }
        }
    }
    bin.pad4();
    put_array(root, "accessors", "bufferViews", views);
    Ok((bin, fallback))
}

/// The new data of one new buffer view: one accessor's, or (`padded`) all
/// of them, each padded to 4 bytes.
struct NewView {
    parts: Vec<Data>,
    padded: bool,
}

/// The output's one binary buffer, as the pieces it is written from: no
/// copy of the input's bytes or of the new data is made to assemble it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Bin<'a> {
    pieces: Vec<Piece<'a>>,
    /// Total length in bytes.
    len: usize,
}

#[derive(Debug, Clone)]
enum Piece<'a> {
    /// Bytes of the input's buffers.
    Input(&'a [u8]),
    /// New data.
    New(Vec<u8>),
    /// `len` bytes of new data made while the buffer is written, asked for
    /// by `key`.
    Later { len: usize, key: usize },
    /// Zero padding.
    Zeros(usize),
}

impl<'a> Bin<'a> {
    fn push(&mut self, piece: Piece<'a>) {
        self.len += match &piece {
            Piece::Input(b) => b.len(),
            Piece::New(b) => b.len(),
            Piece::Later { len, .. } => *len,
            Piece::Zeros(n) => *n,
        };
        self.pieces.push(piece);
    }

    /// The keys of the pieces made later, in the order they are written.
    pub(crate) fn later_keys(&self) -> Vec<usize> {
        self.pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Later { key, .. } => Some(*key),
                _ => None,
            })
            .collect()
    }

    /// Gives every piece made later its bytes, `made(key)`, now.
    fn fill(&mut self, mut made: impl FnMut(usize) -> Result<Vec<u8>>) -> Result<()> {
        for piece in &mut self.pieces {
            if let Piece::Later { len, key } = *piece {
                *piece = Piece::New(checked_length(made(key)?, len)?);
            }
        }
        Ok(())
    }

    /// Zeros up to the next multiple of 4 bytes.
    fn pad4(&mut self) {
        let n = self.len.next_multiple_of(4) - self.len;
        if n > 0 {
            self.push(Piece::Zeros(n));
        }
    }

    /// Writes the buffer, asking `later` for the bytes of each piece made
    /// later, in order.
    ///
    /// Pieces are written together, about [`WRITE_SIZE`] bytes at a time,
    /// without copying them: the page cache then takes them in large
    /// folios, which halves the kernel's time for a file of small pieces.
    fn write_to(&self, w: &mut dyn std::io::Write, later: &mut Later) -> Result<()> {
        const ZEROS: [u8; 4] = [0; 4];
        let mut pending = Pending::default();
        for piece in &self.pieces {
            match piece {
                Piece::Input(b) => pending.push(std::borrow::Cow::Borrowed(b), w)?,
                Piece::New(b) => pending.push(std::borrow::Cow::Borrowed(b), w)?,
                Piece::Later { len, key } => {
                    let bytes = checked_length(later(*key)?, *len)?;
                    pending.push(std::borrow::Cow::Owned(bytes), w)?;
                }
                Piece::Zeros(n) => pending.push(std::borrow::Cow::Borrowed(&ZEROS[..*n]), w)?,
            }
        }
        Ok(pending.write(w)?)
    }
}

/// About how many bytes [`Bin::write_to`] writes at a time.
const WRITE_SIZE: usize = 1 << 18;

/// Pieces not written yet, and their length.
#[derive(Default)]
struct Pending<'a> {
    pieces: Vec<std::borrow::Cow<'a, [u8]>>,
    len: usize,
}

impl<'a> Pending<'a> {
    /// Most pieces written at a time (below every system's `IOV_MAX`).
    const MAX_PIECES: usize = 256;

    /// Adds `piece`, and writes what is pending to `w` once it is
    /// [`WRITE_SIZE`] bytes or more.
    fn push(&mut self, piece: std::borrow::Cow<'a, [u8]>, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        self.len += piece.len();
        self.pieces.push(piece);
        if self.len >= WRITE_SIZE || self.pieces.len() == Pending::MAX_PIECES {
            self.write(w)?;
        }
        Ok(())
    }

    /// Writes what is pending to `w`, whole.
    fn write(&mut self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut slices: Vec<std::io::IoSlice> = self.pieces.iter().map(|p| std::io::IoSlice::new(p)).collect();
        let mut slices = &mut slices[..];
        std::io::IoSlice::advance_slices(&mut slices, 0);
        while !slices.is_empty() {
            match w.write_vectored(slices) {
                Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
                Ok(n) => std::io::IoSlice::advance_slices(&mut slices, n),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        self.pieces.clear();
        self.len = 0;
        Ok(())
    }
}

/// Where the bytes of the pieces made later come from, by key.
pub(crate) type Later<'l> = dyn FnMut(usize) -> Result<Vec<u8>> + 'l;

/// For a [`Resampled`] whose every piece is made already.
fn nothing_later(key: usize) -> Result<Vec<u8>> {
    Err(Error::internal(format!(
        "the bytes of new accessor data {key} were never made"
    )))
}

/// `bytes`, when they are the `len` the layout gave them.
fn checked_length(bytes: Vec<u8>, len: usize) -> Result<Vec<u8>> {
    if bytes.len() == len {
        Ok(bytes)
    } else {
        Err(Error::internal(format!(
            "new accessor data of {} bytes where the layout has {len}",
            bytes.len()
        )))
    }
}

/// Where old and new entries of an array go when some old entries are
/// removed and new ones added: new entries fill the removed slots first (so
/// the other entries keep their indices), extra new entries are appended,
/// and removed slots left over are closed up.
struct SlotPlan {
    /// New index of each old entry; `None` when removed.
    old: Vec<Option<usize>>,
    /// Index of each new entry.
    new: Vec<usize>,
    /// Length of the resulting array.
    len: usize,
}

impl SlotPlan {
    fn new(removed: &[bool], n_new: usize) -> SlotPlan {
        let holes: Vec<usize> = (0..removed.len()).filter(|&i| removed[i]).collect();
        let n_old = removed.len();
        let mut new: Vec<usize> = holes.iter().copied().take(n_new).collect();
        new.extend((0..n_new.saturating_sub(holes.len())).map(|k| n_old + k));
        // Slots still empty after filling: close them up.
        let leftover = &holes[holes.len().min(n_new)..];
        let shift = |i: usize| i - leftover.partition_point(|&h| h < i);
        let old = (0..n_old).map(|i| (!removed[i]).then(|| shift(i))).collect();
        let new = new.into_iter().map(shift).collect();
        SlotPlan {
            old,
            new,
            len: n_old + n_new - holes.len(),
        }
    }
}

/// Inserts `key` where it stood in `original`'s member order (after the
/// member that preceded it there), or after `fallback`, or at the end.
fn insert_at_original(
    root: &mut Map<String, Value>,
    original: &Map<String, Value>,
    key: &str,
    fallback: &str,
    value: Value,
) {
    let before = original
        .keys()
        .take_while(|k| *k != key)
        .last()
        .filter(|_| original.contains_key(key));
    let anchor = before
        .map(String::as_str)
        .filter(|b| root.contains_key(*b))
        .unwrap_or(fallback);
    insert_after(root, anchor, key, value);
}

fn array_first<'b>(root: &'b Map<String, Value>, key: &str) -> Option<&'b Value> {
    root.member(key)?.as_array()?.first()
}

/// Puts `key: items` back where it was, or after `after`, or at the end;
/// an empty array that was not in the input is left out.
fn put_array(root: &mut Map<String, Value>, after: &str, key: &str, items: Vec<Value>) {
    if root.contains_key(key) {
        if items.is_empty() {
            root.shift_remove(key);
        } else {
            root.insert(key.into(), Value::Array(items));
        }
    } else if !items.is_empty() {
        insert_after(root, after, key, Value::Array(items));
    }
}

fn insert_after(root: &mut Map<String, Value>, after: &str, key: &str, value: Value) {
    let at = root
        .keys()
        .position(|k| k == after)
        .map(|i| i + 1)
        .unwrap_or(root.len());
    root.shift_insert(at, key.into(), value);
}

/// Extensions that refer to no accessor or buffer view by index, or whose
/// references this module rewrites. With any other extension in
/// `extensionsUsed`, accessors and buffer views are never renumbered.
const INDEX_SAFE_EXTENSIONS: &[&str] = &[
    "KHR_animation_pointer",
    "KHR_draco_mesh_compression",
    "EXT_mesh_gpu_instancing",
    "KHR_mesh_quantization",
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
    "KHR_xmp_json_ld",
    "KHR_node_visibility",
    "KHR_materials_variants",
    // Buffer references only, which the packing pass rewrites.
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
];

/// Whether the document uses an extension that might refer to accessors or
/// buffer views by index (see [`INDEX_SAFE_EXTENSIONS`]; every
/// `KHR_materials_*` extension is safe too).
fn uses_index_unsafe_extension(root: &Map<String, Value>) -> bool {
    root.member("extensionsUsed")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .any(|e| {
            e.as_str()
                .is_some_and(|name| !name.starts_with("KHR_materials_") && !INDEX_SAFE_EXTENSIONS.contains(&name))
        })
}

/// A resampled asset, ready to be written. It borrows the input asset's
/// buffers, whose kept views it writes as they are.
#[derive(Debug, Clone)]
pub struct Resampled<'a> {
    root: Map<String, Value>,
    bin: Bin<'a>,
    base_dir: Option<PathBuf>,
    /// Files the input consists of; the output must not overwrite them.
    inputs: Vec<PathBuf>,
    summaries: Vec<AnimationSummary>,
}

impl Resampled<'_> {
    /// The output document (image URIs still relative to the input).
    pub fn json(&self) -> &Map<String, Value> {
        &self.root
    }

    /// The packed binary buffer (assembled on each call).
    pub fn bin(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.bin.len);
        self.bin
            .write_to(&mut out, &mut nothing_later)
            .expect("every piece is made and a Vec takes any write");
        out
    }

    /// What happened to each animation, in document order.
    pub fn summaries(&self) -> &[AnimationSummary] {
        &self.summaries
    }

    pub(crate) fn summaries_mut(&mut self) -> &mut [AnimationSummary] {
        &mut self.summaries
    }

    /// The keys of the new data made while the output is written, in the
    /// order [`Resampled::write_with`] asks for them.
    pub(crate) fn later_keys(&self) -> Vec<usize> {
        self.bin.later_keys()
    }

    /// Makes every piece of new data now, `made(key)`.
    pub(crate) fn fill(&mut self, made: impl FnMut(usize) -> Result<Vec<u8>>) -> Result<()> {
        self.bin.fill(made)
    }

    /// The document with relative image URIs rewritten so they resolve from
    /// `out_dir`, and buffer 0 pointing at `bin_uri` (or at the GLB chunk).
    fn document_for(&self, out_dir: &Path, bin_uri: Option<&str>) -> Result<std::borrow::Cow<'_, Map<String, Value>>> {
        // The new URI of each relative image URI that resolves elsewhere
        // from `out_dir`.
        let mut moved = Vec::new();
        if let Some(base) = &self.base_dir {
            let from = absolute(base)?;
            let to = absolute(out_dir)?;
            if from != to {
                let images = self
                    .root
                    .member("images")
                    .and_then(Value::as_array)
                    .into_iter()
                    .flatten();
                for (i, image) in images.enumerate() {
                    let Some(uri) = image.member("uri").and_then(Value::as_str) else {
                        continue;
                    };
                    let Some(file) = resolve_relative_uri(uri, Some(&from)) else {
                        continue;
                    };
                    let rel = pathdiff::diff_paths(&file, &to).unwrap_or(file);
                    moved.push((i, encode_uri_path(&rel)));
                }
            }
        }
        // Nothing to change: the document as it is (a .glb next to its
        // input, or one without relative images).
        if moved.is_empty() && bin_uri.is_none() {
            return Ok(std::borrow::Cow::Borrowed(&self.root));
        }
        let mut root = self.root.clone();
        if let Some(Value::Array(images)) = root.get_mut("images") {
            for (i, new) in moved {
                images[i]["uri"] = json!(new);
            }
        }
        if let (Some(uri), Some(Value::Array(buffers))) = (bin_uri, root.get_mut("buffers")) {
            let buffer = buffers[0].as_object_mut().expect("built as an object");
            let len = buffer.shift_remove("byteLength").unwrap_or(json!(0));
            buffer.insert("uri".into(), json!(uri));
            buffer.insert("byteLength".into(), len);
        }
        Ok(std::borrow::Cow::Owned(root))
    }

    /// The asset as a binary glTF. Relative image URIs resolve from `out_dir`.
    pub fn to_glb(&self, out_dir: &Path) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        self.write_glb(out_dir, &mut out, &mut nothing_later)?;
        Ok(out)
    }

    fn write_glb(&self, out_dir: &Path, writer: &mut dyn std::io::Write, later: &mut Later) -> Result<()> {
        let root = self.document_for(out_dir, None)?;
        let json = serde_json::to_vec(&root).map_err(|e| ErrorKind::Json(e.to_string()))?;
        // The container of glTF 2.0 §4.4: a 12-byte header, the JSON chunk
        // padded with spaces, the BIN chunk (already 4-byte aligned).
        let json_len = json.len().next_multiple_of(4);
        let bin_chunk = if self.bin.len > 0 { 8 + self.bin.len } else { 0 };
        let total = 12 + 8 + json_len as u64 + bin_chunk as u64;
        let Ok(total) = u32::try_from(total) else {
            return Err(ErrorKind::Usage(format!(
                "the output would be {total} bytes, more than a GLB can hold (4 GiB); write a .gltf instead"
            ))
            .into());
        };
        let mut head = Vec::with_capacity(28);
        head.extend_from_slice(b"glTF");
        head.extend_from_slice(&2u32.to_le_bytes());
        head.extend_from_slice(&total.to_le_bytes());
        head.extend_from_slice(&(json_len as u32).to_le_bytes());
        head.extend_from_slice(b"JSON");
        writer.write_all(&head)?;
        writer.write_all(&json)?;
        writer.write_all(&b"   "[..json_len - json.len()])?;
        if self.bin.len > 0 {
            writer.write_all(&(self.bin.len as u32).to_le_bytes())?;
            writer.write_all(b"BIN\0")?;
            self.bin.write_to(writer, later)?;
        }
        Ok(())
    }

    /// Writes the asset to `path`: a `.glb`, or a `.gltf` plus `<stem>.bin`
    /// beside it. Files are written to temporaries in the same folder and
    /// renamed into place, so an error leaves no partial output; the input's
    /// own files are never overwritten. Errors name the file.
    pub fn write(&self, path: &Path) -> Result<()> {
        self.write_with(path, &mut nothing_later)
    }

    /// [`Resampled::write`], with the bytes of the pieces made later from
    /// `later`, asked for in the order they are written
    /// ([`Bin::later_keys`]). Errors of `later` keep the file they name.
    pub(crate) fn write_with(&self, path: &Path, later: &mut Later) -> Result<()> {
        let in_file = |e: Error| e.in_file(path);
        let format = OutputFormat::from_path(path).ok_or_else(|| {
            in_file(Error::new(ErrorKind::Usage(
                "output file name must end in .glb or .gltf".into(),
            )))
        })?;
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            return Err(in_file(Error::new(ErrorKind::Usage(format!(
                "output folder {} does not exist",
                dir.display()
            )))));
        }
        match format {
            OutputFormat::Glb => {
                self.refuse_overwrite(path)?;
                let tmp = write_temp(dir, path, |w| self.write_glb(dir, w, later)).map_err(in_file)?;
                tmp.persist(path).map_err(in_file)?;
            }
            OutputFormat::Gltf => {
                let bin_path = path.with_extension("bin");
                let bin_name = bin_path.file_name().and_then(|n| n.to_str()).ok_or_else(|| {
                    in_file(Error::new(ErrorKind::Usage(
                        "output file name must be valid UTF-8".into(),
                    )))
                })?;
                self.refuse_overwrite(path)?;
                let bin_uri = (self.bin.len > 0).then(|| encode_uri_path(Path::new(bin_name)));
                if bin_uri.is_some() {
                    self.refuse_overwrite(&bin_path)?;
                }
                let root = self.document_for(dir, bin_uri.as_deref()).map_err(in_file)?;
                let mut json =
                    serde_json::to_vec_pretty(&root).map_err(|e| in_file(ErrorKind::Json(e.to_string()).into()))?;
                json.push(b'\n');
                let json_tmp = write_temp(dir, path, |w| Ok(w.write_all(&json)?)).map_err(in_file)?;
                if bin_uri.is_some() {
                    let bin_tmp = write_temp(dir, &bin_path, |w| self.bin.write_to(w, later))
                        .map_err(|e| e.in_file(&bin_path))?;
                    bin_tmp.persist(&bin_path).map_err(|e| e.in_file(&bin_path))?;
                }
                json_tmp.persist(path).map_err(in_file)?;
            }
        }
        Ok(())
    }

    fn refuse_overwrite(&self, out: &Path) -> Result<()> {
        let target = absolute(out).map_err(|e| e.in_file(out))?;
        for input in &self.inputs {
            if absolute(input).is_ok_and(|i| i == target) {
                return Err(Error::new(ErrorKind::Usage(format!(
                    "refusing to overwrite {}, which is part of the input",
                    input.display()
                )))
                .in_file(out));
            }
        }
        Ok(())
    }
}

/// The temporary files being written, so that an interrupted run can
/// remove them ([`remove_temporary_files`]); once that has run, no new one
/// may be made.
static IN_FLIGHT: std::sync::Mutex<(bool, Vec<PathBuf>)> = std::sync::Mutex::new((false, Vec::new()));

/// Removes every temporary file being written (each output appears only
/// when complete, by a rename), and makes any later attempt to write one
/// fail: for a handler of Ctrl-C or SIGTERM, before the process exits.
pub fn remove_temporary_files() {
    let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    in_flight.0 = true;
    for path in in_flight.1.drain(..) {
        let _ = std::fs::remove_file(path);
    }
}

/// A temporary file, listed in [`IN_FLIGHT`] until it is renamed into
/// place or dropped (which removes it).
struct Temporary {
    file: Option<tempfile::NamedTempFile>,
}

fn interrupted() -> Error {
    Error::new(ErrorKind::Io(std::io::Error::new(
        std::io::ErrorKind::Interrupted,
        "interrupted",
    )))
}

impl Temporary {
    fn new(dir: &Path) -> Result<Temporary> {
        let file = tempfile::Builder::new()
            .prefix(".keyslerp-")
            .suffix(".tmp")
            .tempfile_in(dir)?;
        let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
        if in_flight.0 {
            return Err(interrupted());
        }
        in_flight.1.push(file.path().to_path_buf());
        Ok(Temporary { file: Some(file) })
    }

    fn file_mut(&mut self) -> &mut tempfile::NamedTempFile {
        self.file
            .as_mut()
            .expect("a temporary is not used after it is persisted")
    }

    fn persist(mut self, target: &Path) -> Result<()> {
        let file = self.file.take().expect("a temporary is persisted once");
        let path = file.path().to_path_buf();
        let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
        in_flight.1.retain(|p| *p != path);
        if in_flight.0 {
            return Err(interrupted());
        }
        // Renamed under the lock: an interruption either removes the
        // temporary file first or finds the output complete.
        file.persist(target).map_err(|e| Error::new(ErrorKind::Io(e.error)))?;
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if let Some(file) = &self.file {
            let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
            in_flight.1.retain(|p| p != file.path());
        }
    }
}

/// Writes `bytes` to `path` through a temporary file renamed into place.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = write_temp(dir, path, |w| Ok(w.write_all(bytes)?)).map_err(|e| e.in_file(path))?;
    tmp.persist(path).map_err(|e| e.in_file(path))
}

/// Writes a new temporary file in `dir` with `fill`, to be renamed over
/// `target`. The file gets `target`'s permissions when it exists, otherwise
/// rw-r--r-- (temporary files start out private).
fn write_temp(
    dir: &Path,
    target: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> Result<()>,
) -> Result<Temporary> {
    let mut temporary = Temporary::new(dir)?;
    let tmp = temporary.file_mut();
    let permissions = match std::fs::metadata(target) {
        Ok(m) => m.permissions(),
        Err(_) => default_permissions(tmp.as_file().metadata()?.permissions()),
    };
    tmp.as_file().set_permissions(permissions)?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w)?;
        w.flush()?;
    }
    // No fsync: the rename makes the output appear whole or not at all,
    // which is what an interrupted run needs, and an output can always be
    // made again; flushing it to the disk would double the time of a run.
    Ok(temporary)
}

#[cfg(unix)]
fn default_permissions(_: std::fs::Permissions) -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::Permissions::from_mode(0o644)
}

#[cfg(not(unix))]
fn default_permissions(p: std::fs::Permissions) -> std::fs::Permissions {
    p
}

/// `path` made absolute and canonical as far as it exists (a file that does
/// not exist yet is joined to its canonical folder).
fn absolute(path: &Path) -> Result<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Ok(p);
    }
    let name = path.file_name().map(PathBuf::from).unwrap_or_default();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Ok(dir.canonicalize()?.join(name))
}

/// A relative path as a URI reference: `/` separators, percent-encoding
/// for characters URIs reserve.
fn encode_uri_path(path: &Path) -> String {
    const SET: &percent_encoding::AsciiSet = &percent_encoding::CONTROLS
        .add(b' ')
        .add(b'"')
        .add(b'#')
        .add(b'%')
        .add(b'<')
        .add(b'>')
        .add(b'?')
        .add(b'[')
        .add(b']')
        .add(b'\\')
        .add(b'^')
        .add(b'`')
        .add(b'{')
        .add(b'|')
        .add(b'}');
    path.components()
        .map(|c| {
            let s = c.as_os_str().to_string_lossy();
            percent_encoding::utf8_percent_encode(&s, SET).to_string()
        })
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Takes at most `most` bytes a call, and is interrupted every third.
    struct Trickle {
        out: Vec<u8>,
        most: usize,
        calls: usize,
    }

    impl std::io::Write for Trickle {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.write_vectored(&[std::io::IoSlice::new(buf)])
        }

        fn write_vectored(&mut self, bufs: &[std::io::IoSlice<'_>]) -> std::io::Result<usize> {
            self.calls += 1;
            if self.calls.is_multiple_of(3) {
                return Err(std::io::ErrorKind::Interrupted.into());
            }
            let mut n = 0;
            for b in bufs {
                let take = b.len().min(self.most - n);
                self.out.extend_from_slice(&b[..take]);
                n += take;
                if n == self.most {
                    break;
                }
            }
            Ok(n)
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_buffer_of_many_pieces_is_written_whole_and_in_order() {
        // More pieces than are written at a time, more bytes than are
        // written at a time, of every kind, through short and interrupted
        // writes.
        let input: Vec<u8> = (0..3000u32).map(|i| (i % 253) as u8).collect();
        let mut bin = Bin::default();
        let mut want = Vec::new();
        let mut later = Vec::new();
        for i in 0..700usize {
            match i % 4 {
                0 => {
                    let b = &input[i..i + 1 + i % 17];
                    want.extend_from_slice(b);
                    bin.push(Piece::Input(b));
                }
                1 => {
                    let b = vec![(i % 251) as u8; 1 + i * 7];
                    want.extend_from_slice(&b);
                    bin.push(Piece::New(b));
                }
                2 => {
                    let b = vec![(i % 249) as u8; i * 5];
                    want.extend_from_slice(&b);
                    bin.push(Piece::Later {
                        len: b.len(),
                        key: later.len(),
                    });
                    later.push(b);
                }
                _ => {
                    want.extend_from_slice(&[0; 3]);
                    bin.push(Piece::Zeros(3));
                }
            }
        }
        assert!(want.len() > 2 * WRITE_SIZE, "{} bytes", want.len());
        for most in [1, 4093, usize::MAX] {
            let mut out = Trickle {
                out: Vec::new(),
                most,
                calls: 0,
            };
            let mut made = |key: usize| Ok(later[key].clone());
            bin.write_to(&mut out, &mut made).unwrap();
            assert!(out.out == want, "at most {most} bytes a write");
        }
    }

    fn map(v: Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn detaching_marks_the_old_accessors_and_clears_the_samplers() {
        let mut root = map(json!({ "animations": [{ "samplers": [
            { "input": 0, "output": 1, "interpolation": "CUBICSPLINE" },
            { "input": 0, "output": 2 },
        ] }] }));
        let candidates = detach_samplers(&mut root, &[(0, 0, 7, 8)], 4);
        assert_eq!(candidates, [true, true, false, false]);
        let v = Value::Object(root);
        assert_eq!(
            v["animations"][0]["samplers"][0],
            json!({ "input": null, "output": null, "interpolation": "LINEAR" })
        );
        assert_eq!(v["animations"][0]["samplers"][1], json!({ "input": 0, "output": 2 }));
    }

    #[test]
    fn attaching_points_samplers_at_the_new_accessors_final_slots() {
        let mut root = map(json!({ "animations": [{ "samplers": [{ "input": null, "output": null }] }] }));
        // Old accessors 0..3 with 1 removed; two new ones: the first fills slot 1.
        let slots = SlotPlan::new(&[false, true, false], 2);
        attach_samplers(&mut root, &[(0, 0, 0, 1)], &slots);
        assert_eq!(root["animations"][0]["samplers"][0], json!({ "input": 1, "output": 3 }));
        // A replacement that names no sampler of the document changes nothing.
        attach_samplers(&mut root, &[(5, 0, 0, 1)], &slots);
        assert_eq!(root["animations"][0]["samplers"][0], json!({ "input": 1, "output": 3 }));
    }

    #[test]
    fn placing_keeps_old_entries_in_their_slots_and_returns_the_removed() {
        // The array stands empty in its place until it is placed.
        let mut root = map(json!({ "asset": {}, "accessors": [], "nodes": [] }));
        let old = [json!("a"), json!("b"), json!("c"), json!("d")];
        let slots = SlotPlan::new(&[false, true, false, true], 1);
        let removed = place(&mut root, "accessors", "asset", &slots, &old, vec![json!("new")]);
        assert_eq!(removed, [&old[1], &old[3]]);
        assert_eq!(root["accessors"], json!(["a", "new", "c"]));
        assert_eq!(root.keys().collect::<Vec<_>>(), ["asset", "accessors", "nodes"]);
        // An absent array is inserted after its anchor; an emptied one dropped.
        let mut root = map(json!({ "asset": {}, "nodes": [] }));
        place(
            &mut root,
            "accessors",
            "asset",
            &SlotPlan::new(&[], 1),
            &[],
            vec![json!("x")],
        );
        assert_eq!(root.keys().collect::<Vec<_>>(), ["asset", "accessors", "nodes"]);
        let old = [json!("x")];
        place(
            &mut root,
            "accessors",
            "asset",
            &SlotPlan::new(&[true], 0),
            &old,
            vec![],
        );
        assert!(!root.contains_key("accessors"));
    }

    #[test]
    fn an_accessor_uses_its_own_view_and_its_sparse_views() {
        let acc =
            json!({ "bufferView": 3, "sparse": { "indices": { "bufferView": 1 }, "values": { "bufferView": 4 } } });
        assert_eq!(views_of(&acc), [3, 1, 4]);
        assert_eq!(views_of(&json!({ "count": 1 })), Vec::<usize>::new());
    }

    #[test]
    fn packing_copies_kept_views_and_new_data_in_index_order_aligned() {
        use base64::Engine as _;
        let bytes: Vec<u8> = (1..=10).collect();
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bytes)
        );
        let doc = json!({
            "asset": { "version": "2.0" },
            "buffers": [{ "byteLength": 10, "uri": uri }],
            "bufferViews": [
                { "buffer": 0, "byteOffset": 0, "byteLength": 3 },
                { "buffer": 0, "byteOffset": 4, "byteLength": 6, "name": "kept" },
            ],
        });
        let asset = Asset::from_slice(&serde_json::to_vec(&doc).unwrap(), None).unwrap();
        let mut root = asset.root.clone();
        // View 0 goes; the new data (2 bytes) takes its slot.
        let slots = SlotPlan::new(&[true, false], 1);
        let new = NewView {
            parts: vec![Data::Bytes(vec![0xaa, 0xbb])],
            padded: false,
        };
        let old_views = array(&asset.root, "bufferViews").unwrap_or_default();
        let (bin, fallback) = pack(&mut root, &asset, old_views, &slots, vec![new], false).unwrap();
        assert_eq!(fallback, None);
        assert_eq!(bin.len, 12);
        let mut written = Vec::new();
        bin.write_to(&mut written, &mut nothing_later).unwrap();
        assert_eq!(written, [0xaa, 0xbb, 0, 0, 5, 6, 7, 8, 9, 10, 0, 0]);
        assert_eq!(
            root["bufferViews"],
            json!([
                { "buffer": 0, "byteOffset": 0, "byteLength": 2 },
                { "buffer": 0, "byteOffset": 4, "byteLength": 6, "name": "kept" },
            ])
        );
        // A view outside its buffer is an error, not a panic.
        let mut bad = asset.clone();
        bad.root["bufferViews"][1]["byteLength"] = json!(600);
        let mut root = bad.root.clone();
        let old_views = array(&bad.root, "bufferViews").unwrap_or_default();
        let e = pack(
            &mut root,
            &bad,
            old_views,
            &SlotPlan::new(&[true, false], 0),
            Vec::new(),
            false,
        )
        .unwrap_err();
        assert_eq!(e.pointer.unwrap().to_string(), "bufferViews[1]");
    }

    #[test]
    fn unknown_extensions_keep_every_index() {
        let uses = |names: Value| uses_index_unsafe_extension(&map(json!({ "extensionsUsed": names })));
        assert!(!uses(json!(["KHR_materials_clearcoat", "KHR_animation_pointer"])));
        assert!(uses(json!(["KHR_animation_pointer", "EXT_keyslerp_sample"])));
        assert!(!uses(json!([])));
    }

    #[test]
    fn new_entries_fill_removed_slots_first() {
        // 5 old entries, 1 and 3 removed, 1 new: it takes slot 1, slot 3 closes up.
        let p = SlotPlan::new(&[false, true, false, true, false], 1);
        assert_eq!(p.old, vec![Some(0), None, Some(2), None, Some(3)]);
        assert_eq!(p.new, vec![1]);
        assert_eq!(p.len, 4);
        // More new entries than holes: the rest are appended.
        let p = SlotPlan::new(&[true, false], 3);
        assert_eq!(p.old, vec![None, Some(1)]);
        assert_eq!(p.new, vec![0, 2, 3]);
        assert_eq!(p.len, 4);
        // Nothing removed, nothing added.
        let p = SlotPlan::new(&[false, false], 0);
        assert_eq!(p.old, vec![Some(0), Some(1)]);
        assert_eq!(p.len, 2);
    }
}
