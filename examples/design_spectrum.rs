//! Why a ridge flattens Figure 6 (docs/batting-study-archive.md §2): the spectrum of one weighted batting
//! design with the paper's basis, and what each ridge λ removes from the λ = 0 fit.
//!
//! It collects the first rewarded set of a Figure 6 trial (M = 20 episodes of N = 12 steps with
//! candidate k = 2 around the initial policy), forms `W^½X` over the paper's 110 functions, and
//! prints its singular values σ_i, the condition numbers of the design and of `XᵀWX`, and for each
//! λ: how many directions the ridge damps by more than half (σ_i² < nλ), the share of the λ = 0
//! solution's norm in them, and at how many of the set's states the greedy action changes.
//!
//! Run it with `cargo run --release --example design_spectrum [-- TRIALS]` (default 5 trials).

use std::sync::Arc;

use activepi::environments::batting::{Batting, BattingState, NUM_ACTIONS};
use activepi::experiments::batting::fig6::{initial_policy, Fig6Config};
use activepi::learning::basis::Basis;
use activepi::learning::dataset::collect;
use activepi::learning::least_squares::{iw_least_squares, Regularisation, WeightedBlock};
use activepi::learning::psi::{Pooling, PsiHat};
use activepi::learning::rng::stream;
use activepi::learning::weights::importance_weights;

fn main() {
    let trials: u64 = std::env::args().nth(1).map_or(5, |s| s.parse().expect("TRIALS is a count"));
    let cfg = Fig6Config::default();
    let basis: Arc<dyn Basis<BattingState>> = Arc::new(cfg.basis.basis().expect("the paper's basis table is valid"));
    let pi = initial_policy(&basis, cfg.initial_epsilon, cfg.improvement.ties());
    let sampler = pi.candidate(&cfg.candidates[1]);
    let mut env = Batting::new(cfg.scene.clone()).expect("the canonical scene is valid");
    let ridges = [1e-10, 1e-8, 1e-6, 1e-3];
    println!("trial  n    B    cond(W^½X)  cond(XᵀWX)  | λ: damped directions, share of ‖θ₀‖, greedy flips");
    for trial in 0..trials {
        let data =
            collect(&mut env, &sampler, cfg.learning.episodes, cfg.learning.steps, true, &mut stream(1, &[trial, 99]))
                .expect("the batting scene's states and carries are finite");
        let psi = PsiHat::pool(basis.as_ref(), cfg.learning.gamma, &pi, &[&data], Pooling::Exact);
        let x = psi.design_matrix(&data);
        let w = importance_weights(&data, &pi);
        let n = x.nrows();
        let mut z = x.clone();
        for (mut row, wi) in z.row_iter_mut().zip(&w) {
            row *= wi.sqrt();
        }
        let svd = z.clone().svd(false, true);
        let s = &svd.singular_values;
        let (max, min) = (s.max(), s.min());
        let rewards: Vec<f64> = data.episodes.iter().flat_map(|e| e.rewards.clone().expect("rewarded")).collect();
        let block = WeightedBlock::new(x, w);
        let theta0 = nalgebra::DVector::from_vec(
            iw_least_squares(&[&block], &rewards, Regularisation::ridge(0.0)).unwrap().theta,
        );
        let coords = svd.v_t.as_ref().expect("Vᵀ computed") * &theta0;
        let states: Vec<&BattingState> =
            data.episodes.iter().flat_map(|e| e.states.iter().take(e.actions.len())).collect();
        let greedy = |theta: &[f64], s: &BattingState| {
            let q: Vec<f64> = (0..NUM_ACTIONS)
                .map(|a| {
                    let mut phi = vec![0.0; basis.len()];
                    basis.features(s, a, &mut phi);
                    phi.iter().zip(theta).map(|(p, t)| p * t).sum()
                })
                .collect();
            usize::from(q[1] > q[0])
        };
        let mut line =
            format!("{trial:>5}  {n:<4} {:<4} {:<11.2e} {:<11.2e} |", s.len(), max / min, (max / min).powi(2));
        for ridge in ridges {
            let damped: Vec<usize> = (0..s.len()).filter(|&i| s[i] * s[i] < n as f64 * ridge).collect();
            let share = damped.iter().map(|&i| coords[i] * coords[i]).sum::<f64>().sqrt() / coords.norm();
            let theta = iw_least_squares(&[&block], &rewards, Regularisation::ridge(ridge)).unwrap().theta;
            let flips = states.iter().filter(|st| greedy(&theta, st) != greedy(theta0.as_slice(), st)).count();
            line += &format!(" {ridge:.0e}: {:>3}, {share:.3}, {flips}/{} |", damped.len(), states.len());
        }
        println!("{line}");
        if std::env::var_os("SPECTRUM").is_some() {
            let logs: Vec<String> = s.iter().map(|v| format!("{:.1}", (v / max).log10())).collect();
            println!("       log10(σ_i/σ_max): {}", logs.join(" "));
        }
    }
}
