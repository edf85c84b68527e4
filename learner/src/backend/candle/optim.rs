//! Optimisers over candle variables: plain SGD for Pnet and DQN's centred
//! RMSprop for each Qnet stream.

use crate::config::{AdamConfig, RmsPropConfig};
use crate::error::Result;
use candle_core::backprop::GradStore;
use candle_core::{Tensor, Var};
use hri_common::model::{HostTensor, TensorMap};

/// `θ -= lr ∇θ` for every variable that has a gradient.
pub fn sgd_step(vars: &[(String, Var)], grads: &GradStore, lr: f64) -> Result<()> {
    for (_, v) in vars {
        if let Some(g) = grads.get(v.as_tensor()) {
            v.set(&(v.as_tensor() - (g * lr)?)?)?;
        }
    }
    Ok(())
}

/// Adam over candle variables ([`AdamConfig`] has the formula).
pub struct Adam {
    vars: Vec<(String, Var)>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    t: i32,
}

impl Adam {
    pub fn new(vars: Vec<(String, Var)>) -> Result<Adam> {
        let m = vars.iter().map(|(_, v)| v.as_tensor().zeros_like()).collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Adam { v: m.clone(), m, vars, t: 0 })
    }

    pub fn step(&mut self, grads: &GradStore, cfg: &AdamConfig) -> Result<()> {
        self.t += 1;
        let (c1, c2) = (1.0 - cfg.beta1.powi(self.t), 1.0 - cfg.beta2.powi(self.t));
        for (i, (_, var)) in self.vars.iter().enumerate() {
            let Some(d) = grads.get(var.as_tensor()) else { continue };
            self.m[i] = ((&self.m[i] * cfg.beta1)? + (d * (1.0 - cfg.beta1))?)?;
            self.v[i] = ((&self.v[i] * cfg.beta2)? + (d.sqr()? * (1.0 - cfg.beta2))?)?;
            let denom = ((&self.v[i] / c2)?.sqrt()? + cfg.epsilon)?;
            let step = (((&self.m[i] / c1)? / denom)? * cfg.lr)?;
            var.set(&(var.as_tensor() - step)?)?;
        }
        Ok(())
    }
}

/// DQN's centred RMSprop (MDQN `NeuralQLearner.lua`), per variable:
///
/// ```text
/// g  = ρ g  + (1 - ρ) Δ
/// g2 = ρ g2 + (1 - ρ) Δ²
/// θ  = θ - lr Δ / sqrt(g2 - g² + ε)
/// ```
///
/// where Δ is the gradient of the loss. (The Lua code accumulates the negative
/// gradient and adds the step; the update is the same.)
pub struct CentredRmsProp {
    vars: Vec<(String, Var)>,
    g: Vec<Tensor>,
    g2: Vec<Tensor>,
}

impl CentredRmsProp {
    /// Zeroed accumulators for `vars` (kept in the given order).
    pub fn new(vars: Vec<(String, Var)>) -> Result<CentredRmsProp> {
        let g = vars.iter().map(|(_, v)| v.as_tensor().zeros_like()).collect::<candle_core::Result<Vec<_>>>()?;
        let g2 = g.clone();
        Ok(CentredRmsProp { vars, g, g2 })
    }

    pub fn step(&mut self, grads: &GradStore, cfg: &RmsPropConfig) -> Result<()> {
        let rho = cfg.decay;
        for (i, (_, v)) in self.vars.iter().enumerate() {
            let Some(d) = grads.get(v.as_tensor()) else { continue };
            self.g[i] = ((&self.g[i] * rho)? + (d * (1.0 - rho))?)?;
            self.g2[i] = ((&self.g2[i] * rho)? + (d.sqr()? * (1.0 - rho))?)?;
            let denom = ((&self.g2[i] - self.g[i].sqr()?)? + cfg.epsilon)?.sqrt()?;
            let step = ((d / denom)? * cfg.lr)?;
            v.set(&(v.as_tensor() - step)?)?;
        }
        Ok(())
    }

    /// Accumulators as `{prefix}g/{name}` and `{prefix}g2/{name}`.
    pub fn export(&self, prefix: &str) -> Result<TensorMap> {
        let mut out = TensorMap::new();
        for (i, (name, _)) in self.vars.iter().enumerate() {
            for (kind, t) in [("g", &self.g[i]), ("g2", &self.g2[i])] {
                let data = t.flatten_all()?.to_vec1::<f32>()?;
                out.insert(format!("{prefix}{kind}/{name}"), HostTensor { shape: t.dims().to_vec(), data });
            }
        }
        Ok(out)
    }

    /// Restores accumulators written by [`CentredRmsProp::export`] with the same prefix.
    pub fn import(&mut self, state: &TensorMap, prefix: &str, source_name: &str) -> Result<()> {
        for (i, (name, v)) in self.vars.iter().enumerate() {
            for kind in ["g", "g2"] {
                let key = format!("{prefix}{kind}/{name}");
                let t = state.get(&key).ok_or_else(|| crate::error::LearnerError::Checkpoint {
                    path: source_name.into(),
                    reason: format!("optimiser tensor {key:?} is missing"),
                })?;
                if t.shape != v.dims() {
                    return Err(crate::error::LearnerError::Checkpoint {
                        path: source_name.into(),
                        reason: format!("optimiser tensor {key:?} has shape {:?}, expected {:?}", t.shape, v.dims()),
                    });
                }
                let tensor = Tensor::from_vec(t.data.clone(), t.shape.as_slice(), v.device())?;
                if kind == "g" {
                    self.g[i] = tensor;
                } else {
                    self.g2[i] = tensor;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    /// Three Adam steps on a constant gradient, against the formula in f64.
    #[test]
    fn adam_follows_the_formula() {
        let (theta0, c) = ([0.5f64, -1.0, 2.0], [0.3f64, -2.0, 0.0]);
        let cfg = AdamConfig { lr: 0.1, beta1: 0.9, beta2: 0.999, epsilon: 1e-8 };
        let v = Var::from_vec(theta0.map(|x| x as f32).to_vec(), 3, &Device::Cpu).unwrap();
        let ct = Tensor::from_vec(c.map(|x| x as f32).to_vec(), 3, &Device::Cpu).unwrap();
        let mut opt = Adam::new(vec![("w".into(), v.clone())]).unwrap();
        let (mut th, mut m, mut s) = (theta0, [0.0f64; 3], [0.0f64; 3]);
        for t in 1..=3 {
            let grads = (v.as_tensor() * &ct).unwrap().sum_all().unwrap().backward().unwrap();
            opt.step(&grads, &cfg).unwrap();
            for i in 0..3 {
                m[i] = 0.9 * m[i] + 0.1 * c[i];
                s[i] = 0.999 * s[i] + 0.001 * c[i] * c[i];
                let (mh, sh) = (m[i] / (1.0 - 0.9f64.powi(t)), s[i] / (1.0 - 0.999f64.powi(t)));
                th[i] -= 0.1 * mh / (sh.sqrt() + 1e-8);
            }
        }
        let got = v.as_tensor().to_vec1::<f32>().unwrap();
        for i in 0..3 {
            assert!((got[i] as f64 - th[i]).abs() < 1e-5, "{i}: {} vs {}", got[i], th[i]);
        }
        // Adam's first steps are lr in size, whatever the gradient's scale.
        assert!((th[0] - (0.5 - 0.3)).abs() < 1e-6 && th[2] == 2.0);
    }

    /// Two steps on a hand-made gradient, against the formula evaluated in f64:
    /// loss = sum(c * θ) has the constant gradient c.
    #[test]
    fn centred_rmsprop_follows_the_formula() {
        let theta0 = [0.5f64, -1.0, 2.0];
        let c = [0.3f64, -2.0, 0.0];
        let cfg = RmsPropConfig { lr: 0.1, decay: 0.95, epsilon: 0.01 };
        let v = Var::from_vec(theta0.map(|x| x as f32).to_vec(), 3, &Device::Cpu).unwrap();
        let ct = Tensor::from_vec(c.map(|x| x as f32).to_vec(), 3, &Device::Cpu).unwrap();
        let mut opt = CentredRmsProp::new(vec![("w".into(), v.clone())]).unwrap();

        let (mut th, mut g, mut g2) = (theta0, [0.0f64; 3], [0.0f64; 3]);
        for _ in 0..2 {
            let grads = (v.as_tensor() * &ct).unwrap().sum_all().unwrap().backward().unwrap();
            opt.step(&grads, &cfg).unwrap();
            for i in 0..3 {
                g[i] = 0.95 * g[i] + 0.05 * c[i];
                g2[i] = 0.95 * g2[i] + 0.05 * c[i] * c[i];
                th[i] -= 0.1 * c[i] / (g2[i] - g[i] * g[i] + 0.01).sqrt();
            }
            let got = v.as_tensor().to_vec1::<f32>().unwrap();
            for i in 0..3 {
                assert!((got[i] as f64 - th[i]).abs() < 1e-5, "θ[{i}] = {} expected {}", got[i], th[i]);
            }
        }
        // First step by hand for θ[0]: g = 0.015, g2 = 0.0045, denom = sqrt(0.0045 - 0.000225 + 0.01)
        // = 0.119478..., step = 0.1 * 0.3 / 0.119478 = 0.251092...
        let first = 0.5 - 0.1 * 0.3 / (0.0045f64 - 0.000225 + 0.01).sqrt();
        assert!((first - 0.248908).abs() < 1e-5);
    }

    #[test]
    fn sgd_subtracts_lr_times_gradient() {
        let v = Var::from_vec(vec![1f32, 2.0], 2, &Device::Cpu).unwrap();
        let c = Tensor::from_vec(vec![0.5f32, -4.0], 2, &Device::Cpu).unwrap();
        let grads = (v.as_tensor() * &c).unwrap().sum_all().unwrap().backward().unwrap();
        sgd_step(&[("w".into(), v.clone())], &grads, 0.1).unwrap();
        let got = v.as_tensor().to_vec1::<f32>().unwrap();
        assert!((got[0] - 0.95).abs() < 1e-7 && (got[1] - 2.4).abs() < 1e-6, "{got:?}");
    }

    #[test]
    fn accumulators_round_trip() {
        let v = Var::from_vec(vec![1f32, 2.0], 2, &Device::Cpu).unwrap();
        let mut opt = CentredRmsProp::new(vec![("w".into(), v.clone())]).unwrap();
        let grads = (v.as_tensor() * 3.0).unwrap().sum_all().unwrap().backward().unwrap();
        opt.step(&grads, &RmsPropConfig::default()).unwrap();
        let saved = opt.export("gray/").unwrap();
        let mut other = CentredRmsProp::new(vec![("w".into(), v)]).unwrap();
        other.import(&saved, "gray/", "test").unwrap();
        assert_eq!(other.export("gray/").unwrap(), saved);
        assert!(other.import(&TensorMap::new(), "gray/", "test").is_err());
    }
}
