//! Per-decision importance weights and their flattening (docs/method.md §1.4, §1.7):
//! `w_{m,n} = Π_{n'≤n} π(a_{m,n'}|s_{m,n'}) / π̃(a_{m,n'}|s_{m,n'})`, optionally raised to ν ∈ [0, 1].

use super::dataset::Dataset;
use super::policy::Policy;

/// The per-decision importance weights of every transition of `set` (episode-major), with the
/// evaluation policy `pi` in the numerator and the set's own behaviour policy in the denominator.
pub fn importance_weights<S>(set: &Dataset<S>, pi: &Policy<S>) -> Vec<f64> {
    let na = pi.num_actions();
    let mut p_eval = [0.0; super::environment::MAX_ACTIONS];
    let mut p_behaviour = [0.0; super::environment::MAX_ACTIONS];
    let (p_eval, p_behaviour) = (&mut p_eval[..na], &mut p_behaviour[..na]);
    let mut weights = Vec::with_capacity(set.transitions());
    for episode in &set.episodes {
        let mut w = 1.0;
        for (s, &a) in episode.states.iter().zip(&episode.actions) {
            pi.probs(s, p_eval);
            set.behaviour.probs(s, p_behaviour);
            w *= p_eval[a] / p_behaviour[a];
            weights.push(w);
        }
    }
    weights
}

/// Flattened weights `w^ν` (ν = 1 leaves them unchanged, ν = 0 makes them all one).
pub fn flatten(weights: &[f64], nu: f64) -> Vec<f64> {
    if nu == 1.0 {
        weights.to_vec()
    } else {
        weights.iter().map(|w| w.powf(nu)).collect()
    }
}
