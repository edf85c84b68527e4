//! The trainable tensors of one net, kept in a candle `VarMap` under the names of
//! [`super::weights`], with deterministic initialisation and import/export as
//! backend-neutral [`TensorMap`]s.

use super::arch::TrunkDims;
use super::error::Result;
use super::pnet::Pnet;
use super::qnet::DualQnet;
use super::weights::{validate, HostTensor, NetKind, TensorMap};
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{VarBuilder, VarMap};
use rand::{Rng, SeedableRng};

/// The parameters of one Pnet or one dual-stream Qnet.
pub struct NetParams {
    net: NetKind,
    dims: TrunkDims,
    varmap: VarMap,
}

impl NetParams {
    /// Registers every tensor of `net` (zero-filled), then initialises them from `seed`.
    pub fn new(net: NetKind, dims: TrunkDims, seed: u64) -> Result<NetParams> {
        let varmap = VarMap::new();
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
        for (name, shape) in net.shapes(&dims) {
            vb.get_with_hints(shape, &name, candle_nn::Init::Const(0.0))?;
        }
        let p = NetParams { net, dims, varmap };
        p.init_torch_default(seed)?;
        Ok(p)
    }

    pub fn net(&self) -> NetKind {
        self.net
    }

    pub fn dims(&self) -> &TrunkDims {
        &self.dims
    }

    /// A builder over these tensors: nets built from it share them, so an
    /// optimiser step on [`NetParams::vars`] is seen by every such net.
    pub fn var_builder(&self) -> VarBuilder<'static> {
        VarBuilder::from_varmap(&self.varmap, DType::F32, &Device::Cpu)
    }

    pub fn build_pnet(&self) -> Result<Pnet> {
        Ok(Pnet::new(self.dims, self.var_builder())?)
    }

    pub fn build_qnet(&self) -> Result<DualQnet> {
        Ok(DualQnet::new(self.dims, self.var_builder())?)
    }

    /// The variables, sorted by name (the order every optimiser state uses).
    pub fn vars(&self) -> Vec<(String, Var)> {
        let data = self.varmap.data().lock().expect("varmap lock poisoned");
        let mut v: Vec<(String, Var)> = data.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }

    /// torch7's default for `nn.Linear` and `nn.SpatialConvolution`, as MDQN used:
    /// weights and biases uniform in ±1/sqrt(fan_in). Drawn from a ChaCha stream
    /// seeded by `seed`, in name order, so a seed always gives the same net.
    pub fn init_torch_default(&self, seed: u64) -> Result<()> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let shapes = self.net.shapes(&self.dims);
        let fan_in = |name: &str| {
            let weight = format!("{}.weight", name.rsplit_once('.').map(|(p, _)| p).unwrap_or(name));
            let shape = &shapes.iter().find(|(n, _)| *n == weight).expect("every bias has a weight").1;
            shape[1..].iter().product::<usize>()
        };
        for (name, var) in self.vars() {
            let bound = 1.0 / (fan_in(&name) as f32).sqrt();
            let n = var.elem_count();
            let data: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
            var.set(&Tensor::from_vec(data, var.shape(), &Device::Cpu)?)?;
        }
        Ok(())
    }

    /// A copy of every tensor.
    pub fn export(&self) -> Result<TensorMap> {
        self.vars()
            .into_iter()
            .map(|(name, var)| {
                let data = var.as_tensor().flatten_all()?.to_vec1::<f32>()?;
                Ok((name, HostTensor { shape: var.dims().to_vec(), data }))
            })
            .collect()
    }

    /// Replaces every tensor, after checking names, shapes and finiteness; `source_name` names them in errors.
    pub fn import(&self, tensors: &TensorMap, source_name: &str) -> Result<()> {
        validate(self.net, self.dims.frame_size, tensors, source_name)?;
        for (name, var) in self.vars() {
            let t = &tensors[&name];
            var.set(&Tensor::from_vec(t.data.clone(), t.shape.as_slice(), &Device::Cpu)?)?;
        }
        Ok(())
    }

    /// Copies every tensor of `other` (same net and dims) into these: the target-net sync.
    pub fn copy_from(&self, other: &NetParams) -> Result<()> {
        for ((a, va), (b, vb)) in self.vars().into_iter().zip(other.vars()) {
            debug_assert_eq!(a, b);
            va.set(&vb.as_tensor().copy()?)?;
        }
        Ok(())
    }
}
