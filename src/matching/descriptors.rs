//! Brute-force descriptor matching with `cv2.BFMatcher`'s semantics: for each query
//! descriptor the k nearest train descriptors under L1, L2 (float descriptors such as SIFT's)
//! or Hamming (binary ones such as ORB's), nearest first and equal distances in train order as
//! OpenCV orders them, with an optional mask of allowed pairs and the cross-check of
//! `BFMatcher(crossCheck=True)`. Distances are OpenCV's: L2 is the root of the squared sum.
//!
//! The search is one pass over the trains per query (`matching/knn_match`): a workgroup holds 64
//! queries in registers and stages the trains through workgroup memory. On GPUs the trains
//! are also cut into slices, each slice's k best kept apart and merged after
//! (`matching/knn_merge`), so that a few thousand queries still launch enough invocations;
//! on CPU adapters one slice walks all the trains.

use crate::error::{Error, Result};
use crate::gpu::{Gpu, KernelShape};
use crate::image::{Complex, GpuImage, Gray};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::Recorder;

/// The largest k of [`Recorder::knn_match`].
pub const MAX_K: u32 = 16;
/// Largest descriptor: 256 floats or 1,024 bytes (64 words of 16 bytes).
pub const MAX_WORDS: u32 = 64;
/// Most train descriptors (their indices travel as exact f32 integers).
pub const MAX_TRAINS: usize = 1 << 24;
/// Workgroup memory for one tile of trains, in bytes (wgpu's default limit).
const TILE_BYTES: u32 = 16384;
/// A GPU shape's slices are sized so that a search launches at least this many invocations.
const GPU_INVOCATIONS: u64 = 65536;

/// The distance of [`Recorder::knn_match`], as OpenCV's `NORM_*`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Norm {
    /// `NORM_L1`: the sum of absolute differences (float descriptors).
    L1,
    /// `NORM_L2`: the Euclidean distance (float descriptors; SIFT's).
    L2,
    /// `NORM_HAMMING`: the number of differing bits (binary descriptors; ORB's, BRIEF's).
    Hamming,
}

impl Norm {
    fn code(self) -> u32 {
        match self {
            Norm::L1 => 0,
            Norm::L2 => 1,
            Norm::Hamming => 2,
        }
    }

    fn binary(self) -> bool {
        self == Norm::Hamming
    }

    fn name(self) -> &'static str {
        match self {
            Norm::L1 => "L1",
            Norm::L2 => "L2",
            Norm::Hamming => "Hamming",
        }
    }
}

/// One match, as `cv2.DMatch` (one train set: no image index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DMatch {
    /// Row of the query descriptor.
    pub query: u32,
    /// Row of the train descriptor.
    pub train: u32,
    /// Distance under the norm.
    pub distance: f32,
}

/// Descriptors in GPU memory: `len` rows of float values or of bytes.
pub struct Descriptors {
    /// Rows of `words` x 16 bytes (floats by their bits, zero-padded), as a grey image of
    /// `4 words` x `len`; `None` when there are no rows.
    data: Option<GpuImage<Gray>>,
    len: usize,
    /// Floats or bytes per row, as given.
    dims: usize,
    binary: bool,
    words: u32,
}

impl Descriptors {
    /// `rows` float descriptors of `dims` values each (row-major), such as SIFT's 128.
    pub fn from_f32(gpu: &Gpu, rows: usize, dims: usize, data: &[f32]) -> Result<Descriptors> {
        Descriptors::upload(gpu, rows, dims, false, data.len(), |r, i| {
            data[r * dims + i].to_bits()
        })
    }

    /// `rows` binary descriptors of `bytes` bytes each (row-major), such as ORB's 32.
    pub fn from_bytes(gpu: &Gpu, rows: usize, bytes: usize, data: &[u8]) -> Result<Descriptors> {
        Descriptors::upload(gpu, rows, bytes, true, data.len(), |r, i| {
            let at = |b: usize| {
                if b < bytes {
                    u32::from(data[r * bytes + b])
                } else {
                    0
                }
            };
            let b = 4 * i;
            at(b) | at(b + 1) << 8 | at(b + 2) << 16 | at(b + 3) << 24
        })
    }

    /// The rows as words: `word(row, i)` gives word i of a row (floats: value i; bytes: bytes
    /// 4i..4i+3), zero past the row's end.
    fn upload(
        gpu: &Gpu,
        rows: usize,
        dims: usize,
        binary: bool,
        given: usize,
        word: impl Fn(usize, usize) -> u32,
    ) -> Result<Descriptors> {
        let unit = if binary { 16 } else { 4 };
        let what = if binary { "bytes" } else { "values" };
        if dims == 0 || dims > (MAX_WORDS * unit) as usize {
            return Err(Error::param(
                "descriptors",
                format!(
                    "a descriptor has 1 to {} {what}, got {dims}",
                    MAX_WORDS * unit
                ),
            ));
        }
        if rows.checked_mul(dims) != Some(given) {
            return Err(Error::param(
                "descriptors",
                format!(
                    "{rows} descriptors of {dims} {what} need {} {what}, got {given}",
                    rows.saturating_mul(dims)
                ),
            ));
        }
        let words = (dims as u32).div_ceil(unit);
        let per_row = 4 * words as usize;
        let data = if rows == 0 {
            None
        } else {
            // Values (floats) or 4-byte groups (binary) of each row, zero-padded to the words.
            let count = if binary { dims.div_ceil(4) } else { dims };
            let mut host = vec![0f32; rows * per_row];
            for r in 0..rows {
                for i in 0..count {
                    host[r * per_row + i] = f32::from_bits(word(r, i));
                }
            }
            let height = u32::try_from(rows).map_err(|_| {
                Error::param("descriptors", format!("{rows} descriptors are too many"))
            })?;
            Some(GpuImage::<Gray>::from_slice(
                gpu,
                per_row as u32,
                height,
                &host,
            )?)
        };
        Ok(Descriptors {
            data,
            len: rows,
            dims,
            binary,
            words,
        })
    }

    /// Number of descriptors.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Floats (or bytes, for binary descriptors) per descriptor.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Whether these are binary descriptors (bytes).
    pub fn is_binary(&self) -> bool {
        self.binary
    }
}

/// Which query-train pairs may match, as OpenCV's mask (`queries x trains`, non-zero: allowed),
/// kept as bits on the GPU, a row of words per query (the cross-check's backward search reads
/// it transposed).
pub struct MatchMask {
    queries: usize,
    trains: usize,
    bits: GpuImage<Gray>,
}

impl MatchMask {
    /// `allowed[q * trains + t]` says whether query `q` may match train `t`.
    pub fn new(gpu: &Gpu, queries: usize, trains: usize, allowed: &[bool]) -> Result<MatchMask> {
        if queries.checked_mul(trains) != Some(allowed.len()) || queries == 0 || trains == 0 {
            return Err(Error::param(
                "mask",
                format!(
                    "a mask of {queries} x {trains} pairs needs as many values, got {}",
                    allowed.len()
                ),
            ));
        }
        let words = trains.div_ceil(32);
        let mut bits = vec![0u32; queries * words];
        for (i, _) in allowed.iter().enumerate().filter(|(_, &a)| a) {
            let (q, t) = (i / trains, i % trains);
            bits[q * words + t / 32] |= 1 << (t % 32);
        }
        let floats: Vec<f32> = bits.into_iter().map(f32::from_bits).collect();
        Ok(MatchMask {
            queries,
            trains,
            bits: GpuImage::<Gray>::from_slice(gpu, words as u32, queries as u32, &floats)?,
        })
    }
}

/// The specialisation of `matching/knn_match` (and, with any WORDS, `matching/knn_merge`).
pub(crate) fn knn_spec(norm: Norm, k: u32, words: u32) -> Spec {
    Spec::plain()
        .with("NORM", SpecValue::U32(norm.code()))
        .with("K", SpecValue::U32(k))
        .with("WORDS", SpecValue::U32(words))
        .with("TILE", SpecValue::U32(tile_for(words)))
}

/// Trains per tile of workgroup memory.
fn tile_for(words: u32) -> u32 {
    (TILE_BYTES / (16 * words)).clamp(1, 256)
}

impl Recorder<'_> {
    /// `cv2.BFMatcher(norm).knnMatch(query, train, k, mask)`: for each query row the `k`
    /// nearest train rows, as a `k x queries` image of (distance, train index) pairs, nearest
    /// first; slots with no match (fewer than `k` allowed trains) hold index -1. Both sets must
    /// be non-empty, of one kind and one size, and of the norm's kind.
    pub fn knn_match(
        &mut self,
        query: &Descriptors,
        train: &Descriptors,
        k: u32,
        norm: Norm,
        mask: Option<&MatchMask>,
    ) -> Result<GpuImage<Complex>> {
        self.knn_match_dir(query, train, k, norm, mask.map(|m| (m, false)))
    }

    fn knn_match_dir(
        &mut self,
        query: &Descriptors,
        train: &Descriptors,
        k: u32,
        norm: Norm,
        mask: Option<(&MatchMask, bool)>,
    ) -> Result<GpuImage<Complex>> {
        check_pair(query, train, k, norm)?;
        let (Some(q), Some(t)) = (&query.data, &train.data) else {
            return Err(Error::param(
                "descriptors",
                "knn_match needs at least one query and one train descriptor",
            ));
        };
        let (nq, nt) = (query.len as u32, train.len as u32);
        let mask_bits = match mask {
            Some((m, transposed)) => {
                let (rows, cols) = if transposed {
                    (m.trains, m.queries)
                } else {
                    (m.queries, m.trains)
                };
                if (rows, cols) != (query.len, train.len) {
                    return Err(Error::param(
                        "mask",
                        format!(
                            "the mask is {rows} x {cols} pairs, the descriptors {} x {}",
                            query.len, train.len
                        ),
                    ));
                }
                Some((&m.bits, transposed))
            }
            None => None,
        };
        let words = query.words;
        let tile = tile_for(words);
        let groups_x = nq.div_ceil(64);
        // Slices of whole tiles; one on CPU adapters, enough for the invocations on GPUs.
        let slices_wanted = if self.gpu().shape() == KernelShape::Cpu {
            1
        } else {
            GPU_INVOCATIONS
                .div_ceil(u64::from(groups_x) * 64)
                .min(u64::from(nt.div_ceil(tile))) as u32
        };
        let slice_len = nt.div_ceil(slices_wanted.max(1)).next_multiple_of(tile);
        let slices = nt.div_ceil(slice_len);
        let spec = knn_spec(norm, k, words);
        let pipe = self.gpu().pipeline(Kernel::KnnMatch, &spec)?;
        let uniform = self.uniform(bytemuck::cast_slice(&[
            nq,
            nt,
            slice_len,
            slices,
            u32::from(mask_bits.is_some()),
            mask_bits.map_or(0, |(m, _)| m.width()),
            u32::from(mask_bits.is_some_and(|(_, transposed)| transposed)),
            0,
        ]));
        let out = self.output::<Complex>(k, nq)?;
        let partial = if slices > 1 {
            Some(self.output::<Complex>(k * slices, nq)?)
        } else {
            None
        };
        let target = partial.as_ref().unwrap_or(&out);
        // Without a mask the binding still needs a buffer: the queries (never read).
        let mask_binding = mask_bits.map_or_else(|| q.binding(), |(m, _)| m.binding());
        let bind = self.bind_group(
            &pipe,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                q.binding(),
                t.binding(),
                mask_binding,
                target.binding(),
            ],
        );
        let mut dispatches = vec![(pipe, bind, [groups_x, slices, 1])];
        if slices > 1 {
            let merge = self.gpu().pipeline(Kernel::KnnMerge, &spec)?;
            let uniform = self.uniform(bytemuck::cast_slice(&[nq, slices, 0, 0]));
            let bind = self.bind_group(
                &merge,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    target.binding(),
                    out.binding(),
                ],
            );
            dispatches.push((merge, bind, [groups_x, 1, 1]));
        }
        self.run("knn_match", &dispatches);
        Ok(out)
    }
}

/// The pair's checks: kinds, sizes, k and the trains' count.
fn check_pair(query: &Descriptors, train: &Descriptors, k: u32, norm: Norm) -> Result<()> {
    for (set, what) in [(query, "query"), (train, "train")] {
        if set.binary != norm.binary() {
            return Err(Error::param(
                "descriptors",
                format!(
                    "the {what} descriptors are {}, and the {} norm takes {} ones",
                    if set.binary { "binary" } else { "float" },
                    norm.name(),
                    if norm.binary() { "binary" } else { "float" }
                ),
            ));
        }
    }
    if query.dims != train.dims {
        let unit = if query.binary { "bytes" } else { "values" };
        return Err(Error::param(
            "descriptors",
            format!(
                "query descriptors have {} {unit}, train descriptors {} {unit}",
                query.dims, train.dims
            ),
        ));
    }
    if k == 0 || k > MAX_K {
        return Err(Error::param(
            "k",
            format!("k must be 1 to {MAX_K}, got {k}"),
        ));
    }
    if train.len > MAX_TRAINS {
        return Err(Error::param(
            "descriptors",
            format!("at most {MAX_TRAINS} train descriptors, got {}", train.len),
        ));
    }
    Ok(())
}

/// The matches of a downloaded `k x queries` result.
fn matches_of(raw: &[[f32; 2]], k: usize) -> Vec<Vec<DMatch>> {
    raw.chunks(k)
        .enumerate()
        .map(|(q, slots)| {
            slots
                .iter()
                .filter(|s| s[1] >= 0.0)
                .map(|s| DMatch {
                    query: q as u32,
                    train: s[1] as u32,
                    distance: s[0],
                })
                .collect()
        })
        .collect()
}

impl Gpu {
    /// `cv2.BFMatcher(norm).knnMatch(query, train, k, mask)`: each query's matches, nearest
    /// first (fewer than k where fewer trains are allowed; none for an empty train set).
    /// Records, submits and reads back.
    pub fn knn_match(
        &self,
        query: &Descriptors,
        train: &Descriptors,
        k: u32,
        norm: Norm,
        mask: Option<&MatchMask>,
    ) -> Result<Vec<Vec<DMatch>>> {
        check_pair(query, train, k, norm)?;
        if query.is_empty() || train.is_empty() {
            return Ok(vec![Vec::new(); query.len]);
        }
        let mut rec = self.recorder();
        let out = rec.knn_match(query, train, k, norm, mask)?;
        rec.submit()?;
        Ok(matches_of(&out.download(self)?, k as usize))
    }

    /// `cv2.BFMatcher(norm, crossCheck).match(query, train, mask)`: each query's nearest
    /// train; with `cross_check`, only the pairs that are each other's nearest (the backward
    /// search reads the mask transposed).
    pub fn match_descriptors(
        &self,
        query: &Descriptors,
        train: &Descriptors,
        norm: Norm,
        cross_check: bool,
        mask: Option<&MatchMask>,
    ) -> Result<Vec<DMatch>> {
        check_pair(query, train, 1, norm)?;
        if query.is_empty() || train.is_empty() {
            return Ok(Vec::new());
        }
        let mut rec = self.recorder();
        let forward = rec.knn_match(query, train, 1, norm, mask)?;
        let backward = if cross_check {
            Some(rec.knn_match_dir(train, query, 1, norm, mask.map(|m| (m, true)))?)
        } else {
            None
        };
        rec.submit()?;
        let forward = matches_of(&forward.download(self)?, 1);
        let back = match backward {
            Some(b) => Some(matches_of(&b.download(self)?, 1)),
            None => None,
        };
        Ok(forward
            .into_iter()
            .flatten()
            .filter(|m| {
                back.as_ref().is_none_or(|b| {
                    b[m.train as usize]
                        .first()
                        .is_some_and(|r| r.train == m.query)
                })
            })
            .collect())
    }
}

/// Every specialisation gpucv may compile for naga validation: each norm, the usual k and
/// descriptor sizes (ORB's 2 words, SIFT's 32) and the extremes.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs = Vec::new();
    for norm in [Norm::L1, Norm::L2, Norm::Hamming] {
        for (k, words) in [(1, 2), (2, 32), (2, 1), (MAX_K, MAX_WORDS), (3, 17)] {
            for kernel in [Kernel::KnnMatch, Kernel::KnnMerge] {
                specs.push((kernel, knn_spec(norm, k, words)));
            }
        }
    }
    specs
}
