//! A small multilayer perceptron with hand-written backpropagation, and Adam: the numerics of
//! the PPO trainer ([`crate::train::ppo`]).
//!
//! The parameters sit in one flat vector in the order of [`crate::policy::Policy::parameters`]
//! (per layer the weights row by row, `out × in`, then the bias), so a trained network becomes
//! a policy file with `set_parameters`. Hidden layers use tanh; the last layer is linear.
//!
//! ```
//! use reward_studio::train::nn::{Mlp, Tape};
//! use reward_studio::util::rng::SplitMix64;
//! let net = Mlp::new(&[3, 4, 2], &mut SplitMix64::new(1), 1.0);
//! let mut tape = Tape::default();
//! let y = net.forward(&[0.1, -0.2, 0.3], &mut tape).to_vec();
//! let mut grad = vec![0.0; net.params.len()];
//! net.backward(&tape, &[1.0, 0.0], &mut grad); // d y[0] / d params
//! // Check one weight against a finite difference.
//! let mut moved = net.clone();
//! moved.params[5] += 1e-6;
//! let y2 = moved.forward(&[0.1, -0.2, 0.3], &mut tape)[0];
//! assert!(((y2 - y[0]) / 1e-6 - grad[5]).abs() < 1e-5);
//! ```

use crate::util::math;
use crate::util::rng::SplitMix64;

#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Input size, hidden sizes, output size.
    pub sizes: Vec<usize>,
    pub params: Vec<f64>,
}

/// What a forward pass keeps for the backward pass: every layer's output (after tanh for the
/// hidden ones), the input first.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    activations: Vec<Vec<f64>>,
}

impl Mlp {
    /// Weights drawn from N(0, 1/fan_in) (the last layer's scaled by `last_scale`: small for a
    /// policy head, so the first policy is nearly uniform), biases zero.
    pub fn new(sizes: &[usize], rng: &mut SplitMix64, last_scale: f64) -> Self {
        let mut params = Vec::new();
        let layers = sizes.len() - 1;
        for (l, w) in sizes.windows(2).enumerate() {
            let (inputs, outputs) = (w[0], w[1]);
            let scale = (1.0 / inputs.max(1) as f64).sqrt()
                * if l + 1 == layers { last_scale } else { 1.0 };
            params.extend((0..inputs * outputs).map(|_| scale * rng.normal()));
            params.extend(std::iter::repeat_n(0.0, outputs));
        }
        Self {
            sizes: sizes.to_vec(),
            params,
        }
    }

    pub fn outputs(&self) -> usize {
        *self.sizes.last().expect("an MLP has sizes")
    }

    /// The output for `x`; the tape keeps what [`Self::backward`] needs.
    pub fn forward<'t>(&self, x: &[f64], tape: &'t mut Tape) -> &'t [f64] {
        let layers = self.sizes.len() - 1;
        tape.activations.resize_with(layers + 1, Vec::new);
        tape.activations[0].clear();
        tape.activations[0].extend_from_slice(x);
        let mut offset = 0;
        for l in 0..layers {
            let (inputs, outputs) = (self.sizes[l], self.sizes[l + 1]);
            let (done, rest) = tape.activations.split_at_mut(l + 1);
            let input = &done[l];
            let out = &mut rest[0];
            out.clear();
            let weights = &self.params[offset..offset + inputs * outputs];
            let bias = &self.params[offset + inputs * outputs..offset + inputs * outputs + outputs];
            for k in 0..outputs {
                let row = &weights[k * inputs..(k + 1) * inputs];
                let z = row.iter().zip(input).map(|(w, v)| w * v).sum::<f64>() + bias[k];
                out.push(if l + 1 < layers { math::tanh(z) } else { z });
            }
            offset += inputs * outputs + outputs;
        }
        &tape.activations[layers]
    }

    /// Add d(Σ grad_out · output)/d params to `grad`, for the pass recorded on `tape`.
    pub fn backward(&self, tape: &Tape, grad_out: &[f64], grad: &mut [f64]) {
        let layers = self.sizes.len() - 1;
        let mut offsets = Vec::with_capacity(layers);
        let mut offset = 0;
        for l in 0..layers {
            offsets.push(offset);
            offset += self.sizes[l] * self.sizes[l + 1] + self.sizes[l + 1];
        }
        // d loss / d z of the current layer (the last layer is linear).
        let mut delta = grad_out.to_vec();
        for l in (0..layers).rev() {
            let (inputs, outputs) = (self.sizes[l], self.sizes[l + 1]);
            let offset = offsets[l];
            let input = &tape.activations[l];
            for k in 0..outputs {
                let d = delta[k];
                if d == 0.0 {
                    continue;
                }
                let row = &mut grad[offset + k * inputs..offset + (k + 1) * inputs];
                row.iter_mut().zip(input).for_each(|(g, v)| *g += d * v);
                grad[offset + inputs * outputs + k] += d;
            }
            if l == 0 {
                break;
            }
            // Through the weights, then through tanh (its output is the stored activation).
            let weights = &self.params[offset..offset + inputs * outputs];
            let mut previous = vec![0.0; inputs];
            for k in 0..outputs {
                let d = delta[k];
                if d == 0.0 {
                    continue;
                }
                let row = &weights[k * inputs..(k + 1) * inputs];
                previous.iter_mut().zip(row).for_each(|(p, w)| *p += d * w);
            }
            previous
                .iter_mut()
                .zip(input)
                .for_each(|(p, a)| *p *= 1.0 - a * a);
            delta = previous;
        }
    }
}

/// Kingma and Ba's Adam (β₁ 0.9, β₂ 0.999, ε 1e-8).
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub learning_rate: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    pub fn new(parameters: usize, learning_rate: f64) -> Self {
        Self {
            learning_rate,
            m: vec![0.0; parameters],
            v: vec![0.0; parameters],
            t: 0,
        }
    }

    /// One descent step along `grad` (the gradient of the loss to minimise).
    pub fn step(&mut self, params: &mut [f64], grad: &[f64]) {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        self.t = self.t.saturating_add(1);
        let c1 = 1.0 - B1.powi(self.t);
        let c2 = 1.0 - B2.powi(self.t);
        for (((p, g), m), v) in params
            .iter_mut()
            .zip(grad)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = B1 * *m + (1.0 - B1) * g;
            *v = B2 * *v + (1.0 - B2) * g * g;
            *p -= self.learning_rate * (*m / c1) / ((*v / c2).sqrt() + 1e-8);
        }
    }
}

/// Scale `grad` down so its Euclidean norm is at most `max_norm`.
pub fn clip_norm(grad: &mut [f64], max_norm: f64) {
    let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
    if norm > max_norm && norm.is_finite() {
        let s = max_norm / norm;
        grad.iter_mut().for_each(|g| *g *= s);
    } else if !norm.is_finite() {
        grad.iter_mut().for_each(|g| *g = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradients_match_finite_differences_through_two_hidden_layers() {
        let mut rng = SplitMix64::new(3);
        let net = Mlp::new(&[4, 5, 3, 2], &mut rng, 1.0);
        let x = [0.3, -0.7, 0.2, 0.9];
        let weights_out = [0.6, -1.3];
        let loss = |n: &Mlp| {
            let mut tape = Tape::default();
            let y = n.forward(&x, &mut tape);
            y[0] * weights_out[0] + y[1] * weights_out[1]
        };
        let mut tape = Tape::default();
        net.forward(&x, &mut tape);
        let mut grad = vec![0.0; net.params.len()];
        net.backward(&tape, &weights_out, &mut grad);
        for (i, analytic) in grad.iter().enumerate() {
            let h = 1e-6;
            let mut plus = net.clone();
            plus.params[i] += h;
            let mut minus = net.clone();
            minus.params[i] -= h;
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
            assert!(
                (numeric - analytic).abs() < 1e-7,
                "param {i}: {numeric} vs {analytic}"
            );
        }
    }

    #[test]
    fn the_layout_is_the_policy_files() {
        use crate::deepracer::action_space::ActionSpace;
        use crate::policy::Policy;
        use crate::policy::observation::ObservationSpec;
        let spec = ObservationSpec::default();
        let mut rng = SplitMix64::new(9);
        let net = Mlp::new(&[spec.len(), 6, 2], &mut rng, 1.0);
        let mut policy = Policy::zeros(spec.clone(), &[6], ActionSpace::default());
        policy.set_parameters(&net.params);
        let x: Vec<f64> = (0..spec.len()).map(|i| 0.1 * i as f64 - 0.3).collect();
        let y = net.forward(&x, &mut Tape::default()).to_vec();
        let action = policy.act(&x);
        let expected = ActionSpace::default();
        let ActionSpace::Continuous {
            speed_mps,
            steering_angle_deg,
        } = expected
        else {
            unreachable!()
        };
        assert_eq!(
            action.steering_angle_deg,
            steering_angle_deg.from_unit(math::tanh(y[0]))
        );
        assert_eq!(action.speed_mps, speed_mps.from_unit(math::tanh(y[1])));
    }

    #[test]
    fn adam_minimises_a_quadratic() {
        // f(p) = (p0 − 3)² + 10 (p1 + 1)².
        let mut p = vec![0.0, 0.0];
        let mut adam = Adam::new(2, 0.05);
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 3.0), 20.0 * (p[1] + 1.0)];
            adam.step(&mut p, &g);
        }
        assert!(
            (p[0] - 3.0).abs() < 1e-3 && (p[1] + 1.0).abs() < 1e-3,
            "{p:?}"
        );
        let mut g = vec![3.0, 4.0];
        clip_norm(&mut g, 1.0);
        assert!((g[0] - 0.6).abs() < 1e-12 && (g[1] - 0.8).abs() < 1e-12);
    }
}
