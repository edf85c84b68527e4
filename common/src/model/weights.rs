//! Weights as safetensors: one file per net, stable tensor names, version and
//! frame size in the metadata. The same bytes are the checkpoint, the broadcast
//! payload and the export.
//!
//! Tensor names (PyTorch `state_dict` style, so `torch.nn` modules with the same
//! attribute names load them with `safetensors.torch.load_file`):
//!
//! | file | tensors |
//! | --- | --- |
//! | Qnet | `gray.c1.weight` `[16,8,9,9]`, `gray.c1.bias`, `gray.c2.*` `[32,16,5,5]`, `gray.c3.*` `[32,32,5,5]`, `gray.fc1.*` `[256, 32*s3*s3]`, `gray.out.*` `[4,256]`, and the same under `depth.` |
//! | Pnet | `c1.*`, `c2.*`, `c3.*`, `fc1_image.*` `[256, 32*s3*s3]`, `ac1.*` `[256,4]`, `fc2.*` `[128,512]`, `fc3.*` `[3,128]` |
//!
//! Metadata keys: `format` = `hri-weights`, `net` = `qnet` | `pnet`, `version`
//! (monotonic policy version), `frame_size`. All tensors are little-endian f32.

use super::arch::TrunkDims;
use super::error::{ModelError, Result};
use super::pnet::Pnet;
use super::qnet::DualQnet;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

pub const WEIGHTS_FORMAT: &str = "hri-weights";

/// A tensor in host memory, independent of any backend.
#[derive(Debug, Clone, PartialEq)]
pub struct HostTensor {
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

/// Named tensors, sorted by name so that every iteration order is the same.
pub type TensorMap = BTreeMap<String, HostTensor>;

/// Which network a weights file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NetKind {
    Pnet,
    Qnet,
}

impl NetKind {
    pub fn name(self) -> &'static str {
        match self {
            NetKind::Pnet => "pnet",
            NetKind::Qnet => "qnet",
        }
    }

    fn parse(s: &str) -> Option<NetKind> {
        match s {
            "pnet" => Some(NetKind::Pnet),
            "qnet" => Some(NetKind::Qnet),
            _ => None,
        }
    }

    /// The names and shapes a file of this net must hold at `dims`.
    pub fn shapes(self, dims: &TrunkDims) -> Vec<(String, Vec<usize>)> {
        match self {
            NetKind::Pnet => Pnet::shapes(dims),
            NetKind::Qnet => DualQnet::shapes(dims),
        }
    }
}

/// What a weights file says about itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WeightsMeta {
    pub net: NetKind,
    pub version: u64,
    pub frame_size: usize,
}

/// Checks that `tensors` are exactly the tensors of `net` at `frame_size`, with finite values.
pub fn validate(net: NetKind, frame_size: usize, tensors: &TensorMap, source_name: &str) -> Result<()> {
    let dims = TrunkDims::new(frame_size)?;
    let expected = net.shapes(&dims);
    for (name, shape) in &expected {
        let t = tensors.get(name).ok_or_else(|| ModelError::MissingTensor {
            source_name: source_name.to_string(),
            name: name.clone(),
            expected: shape.clone(),
        })?;
        if &t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
            return Err(ModelError::WrongShape {
                source_name: source_name.to_string(),
                name: name.clone(),
                expected: shape.clone(),
                found: t.shape.clone(),
            });
        }
        if t.data.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite { source_name: source_name.to_string(), name: name.clone() });
        }
    }
    if let Some(extra) = tensors.keys().find(|k| !expected.iter().any(|(n, _)| n == *k)) {
        return Err(ModelError::UnexpectedTensor {
            source_name: source_name.to_string(),
            name: extra.clone(),
            net: net.name(),
        });
    }
    Ok(())
}

/// Serialises any named f32 tensors with free-form metadata (also used for optimiser state).
pub fn encode_tensors(metadata: BTreeMap<String, String>, tensors: &TensorMap) -> Result<Vec<u8>> {
    let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(k, t)| (k.clone(), t.shape.clone(), t.data.iter().flat_map(|v| v.to_le_bytes()).collect()))
        .collect();
    let views = bytes
        .iter()
        .map(|(k, shape, b)| TensorView::new(Dtype::F32, shape.clone(), b).map(|v| (k.clone(), v)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad("(encoding)", format!("cannot build tensor view: {e}")))?;
    safetensors::tensor::serialize(views, Some(metadata.into_iter().collect::<HashMap<_, _>>()))
        .map_err(|e| bad("(encoding)", format!("cannot serialise: {e}")))
}

/// Parses safetensors bytes into metadata and f32 tensors; `source_name` names them in errors.
pub fn decode_tensors(bytes: &[u8], source_name: &str) -> Result<(BTreeMap<String, String>, TensorMap)> {
    let (_, header) =
        SafeTensors::read_metadata(bytes).map_err(|e| bad(source_name, format!("not a safetensors file: {e}")))?;
    let metadata: BTreeMap<String, String> = header.metadata().clone().unwrap_or_default().into_iter().collect();
    let st = SafeTensors::deserialize(bytes).map_err(|e| bad(source_name, format!("not a safetensors file: {e}")))?;
    let mut tensors = TensorMap::new();
    for (name, view) in st.tensors() {
        if view.dtype() != Dtype::F32 {
            return Err(bad(source_name, format!("tensor {name:?} is {:?}, expected F32", view.dtype())));
        }
        let data = view.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        tensors.insert(name, HostTensor { shape: view.shape().to_vec(), data });
    }
    Ok((metadata, tensors))
}

/// Serialises the weights of one net, after checking them.
pub fn encode_weights(meta: WeightsMeta, tensors: &TensorMap) -> Result<Vec<u8>> {
    validate(meta.net, meta.frame_size, tensors, "(encoding)")?;
    let metadata = BTreeMap::from([
        ("format".to_string(), WEIGHTS_FORMAT.to_string()),
        ("net".to_string(), meta.net.name().to_string()),
        ("version".to_string(), meta.version.to_string()),
        ("frame_size".to_string(), meta.frame_size.to_string()),
    ]);
    encode_tensors(metadata, tensors)
}

/// Parses and checks the weights of one net: metadata, every tensor's name and shape, finiteness.
pub fn decode_weights(bytes: &[u8], source_name: &str) -> Result<(WeightsMeta, TensorMap)> {
    let (md, tensors) = decode_tensors(bytes, source_name)?;
    let get = |k: &str| md.get(k).ok_or_else(|| bad(source_name, format!("metadata key {k:?} is missing")));
    if get("format")? != WEIGHTS_FORMAT {
        return Err(bad(source_name, format!("metadata format is {:?}, expected {WEIGHTS_FORMAT:?}", md["format"])));
    }
    let net = NetKind::parse(get("net")?).ok_or_else(|| bad(source_name, format!("unknown net {:?}", md["net"])))?;
    let version = get("version")?.parse().map_err(|_| bad(source_name, format!("bad version {:?}", md["version"])))?;
    let frame_size =
        get("frame_size")?.parse().map_err(|_| bad(source_name, format!("bad frame_size {:?}", md["frame_size"])))?;
    validate(net, frame_size, &tensors, source_name)?;
    Ok((WeightsMeta { net, version, frame_size }, tensors))
}

pub fn save_weights(path: &Path, meta: WeightsMeta, tensors: &TensorMap) -> Result<()> {
    let bytes = encode_weights(meta, tensors)?;
    write_atomically(path, &bytes)
}

pub fn load_weights(path: &Path) -> Result<(WeightsMeta, TensorMap)> {
    let bytes = std::fs::read(path).map_err(|source| ModelError::Io { path: path.to_path_buf(), source })?;
    decode_weights(&bytes, &path.display().to_string())
}

/// Writes `bytes` to `path` with the project's one durable write
/// ([`crate::durable::write_file`]): neither a crash nor a power cut leaves
/// half a file under `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::durable::write_file(path, bytes).map_err(durable)
}

/// Makes a rename or a new entry in `dir` durable ([`crate::durable::sync_dir`]).
pub fn sync_dir(dir: &Path) -> Result<()> {
    crate::durable::sync_dir(dir).map_err(durable)
}

fn durable(e: crate::durable::DurableError) -> ModelError {
    ModelError::Io { path: e.path.clone(), source: e.into() }
}

fn bad(source_name: &str, reason: String) -> ModelError {
    ModelError::BadWeightsFile { source_name: source_name.to_string(), reason }
}
