//! Every formula of docs/method.md §1 and docs/chain-walk.md §2 checked against the random-number-free vectors of
//! `tests/data/chainwalk-vectors.json` (tests/data/README.md says where they come from), to ~1e-9.

use std::sync::Arc;

use activepi::environments::chain_walk::{
    parse_base_policy, ChainBasis, ChainModel, ChainState, TrueErrorPsi, NUM_STATES,
};
use activepi::learning::basis::Basis;
use activepi::learning::criterion::{generalization_error_estimate, second_moment, JForm, SecondMoment};
use activepi::learning::dataset::{Dataset, Episode};
use activepi::learning::least_squares::{iw_least_squares, Regularisation, WeightedBlock};
use activepi::learning::policy::{CandidateSpec, Greedy, Policy};
use activepi::learning::psi::{Pooling, PsiHat};
use activepi::learning::weights::importance_weights;
use nalgebra::DMatrix;
use serde_json::Value;

const GAMMA: f64 = 0.9;
const TOL: f64 = 1e-9;

fn vectors() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/chainwalk-vectors.json"))
        .expect("fixture file is readable");
    serde_json::from_str(&text).expect("fixture file is JSON")
}

/// Values computed independently (numpy) from the same vectors, for documented choices (docs/choices.md) the shared
/// vectors do not cover; `tests/data/README.md` says how.
fn extra() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/chainwalk-extra.json"))
        .expect("extra fixture file is readable");
    serde_json::from_str(&text).expect("extra fixture file is JSON")
}

fn f64s(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(f64s).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        Value::Bool(b) => vec![if *b { 1.0 } else { 0.0 }],
        other => panic!("not numeric: {other}"),
    }
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let scale = 1.0f64.max(w.abs());
        assert!((g - w).abs() <= tol * scale, "{what}[{i}]: got {g}, want {w}");
    }
}

fn table_policy(rows: &Value) -> Policy<ChainState> {
    let p = f64s(rows);
    Policy::Fixed {
        probs: Arc::new(move |s: &ChainState, out: &mut [f64]| out.copy_from_slice(&p[2 * s.0..2 * s.0 + 2])),
        num_actions: 2,
    }
}

fn policy_rows(pi: &Policy<ChainState>) -> Vec<f64> {
    ChainModel::policy_table(pi).into_iter().flatten().collect()
}

fn action(v: &Value) -> usize {
    match v.as_str().unwrap() {
        "L" => 0,
        "R" => 1,
        other => panic!("action {other}"),
    }
}

fn dataset(v: &Value, behaviour: Policy<ChainState>) -> Dataset<ChainState> {
    let s = v["S_1based"].as_array().unwrap();
    let episodes = s
        .iter()
        .enumerate()
        .map(|(m, states)| {
            let mut st: Vec<ChainState> =
                states.as_array().unwrap().iter().map(|x| ChainState(x.as_u64().unwrap() as usize - 1)).collect();
            let next = v["S2_1based"][m].as_array().unwrap();
            st.push(ChainState(next.last().unwrap().as_u64().unwrap() as usize - 1));
            for (n, s2) in next.iter().enumerate() {
                assert_eq!(st[n + 1].0 + 1, s2.as_u64().unwrap() as usize, "next state of step n is state n + 1");
            }
            Episode {
                states: st,
                actions: v["A"][m].as_array().unwrap().iter().map(action).collect(),
                rewards: Some(f64s(&v["r"][m])),
                terminated: false,
            }
        })
        .collect();
    Dataset { episodes, behaviour }
}

fn eval_policy(base: &str, epsilon: f64) -> Policy<ChainState> {
    let table = parse_base_policy(base).unwrap();
    Policy::EpsilonGreedy { greedy: Greedy::Fixed(Arc::new(move |s: &ChainState| table[s.0])), epsilon, num_actions: 2 }
}

fn table1(k: usize) -> CandidateSpec {
    let mu = [0.5, 0.4, 0.3, 0.2, 0.1, 0.1, 0.2, 0.3, 0.4, 0.5];
    CandidateSpec { epsilon: 0.1 * k as f64, alpha: Some(if k <= 5 { 1 } else { 0 }), mu: mu[k - 1] }
}

fn rows(m: &DMatrix<f64>) -> Vec<f64> {
    m.row_iter().flat_map(|r| r.iter().copied().collect::<Vec<_>>()).collect()
}

#[test]
fn basis_transitions_and_expected_reward_match_the_vectors() {
    let v = vectors();
    let basis = ChainBasis::paper();
    let mut got = Vec::new();
    let mut phi = vec![0.0; 12];
    for s in 0..NUM_STATES {
        for a in 0..2 {
            basis.features(&ChainState(s), a, &mut phi);
            got.extend_from_slice(&phi);
        }
    }
    assert_close("phi", &got, &f64s(&v["phi"]), TOL);
    let model = ChainModel::paper();
    let p: Vec<f64> = model.transition.iter().flatten().flatten().copied().collect();
    assert_close("P_T", &p, &f64s(&v["P_T"]), TOL);
    let r: Vec<f64> = model.expected_reward.iter().flatten().copied().collect();
    assert_close("Rbar", &r, &f64s(&v["Rbar"]), TOL);
}

#[test]
fn evaluation_policy_and_table1_candidates_match_the_vectors() {
    let v = &vectors()["A_section3"];
    let pi = eval_policy(v["base"].as_str().unwrap(), 0.1);
    assert_close("pi_eval", &policy_rows(&pi), &f64s(&v["pi_eval"]), TOL);
    for k in 1..=10 {
        let cand = pi.candidate(&table1(k));
        assert_close(&format!("candidate {k}"), &policy_rows(&cand), &f64s(&v["candidates"][k - 1]), TOL);
    }
}

#[test]
fn pooled_psi_second_moment_and_criterion_match_the_vectors() {
    let v = &vectors()["A_section3"];
    let basis = ChainBasis::paper();
    let pi = eval_policy(v["base"].as_str().unwrap(), 0.1);
    let sets: Vec<Dataset<ChainState>> = (1..=10)
        .map(|k| {
            let d = &v["J_datasets"][k - 1];
            let cand = pi.candidate(&table1(k));
            assert_close("pi_b", &policy_rows(&cand), &f64s(&d["pi_b_LR"]), TOL);
            dataset(d, cand)
        })
        .collect();
    let refs: Vec<&Dataset<ChainState>> = sets.iter().collect();
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &refs, Pooling::Exact);
    let present = f64s(&v["pooled_psi_table_present"]);
    let want = f64s(&v["pooled_psi_table"]);
    let mut row = vec![0.0; 12];
    for s in 0..NUM_STATES {
        for a in 0..2 {
            let i = 2 * s + a;
            assert_eq!(psi.contains(&ChainState(s), a), present[i] == 1.0, "presence of ({s}, {a})");
            if psi.psi(&ChainState(s), a, &mut row).is_some() {
                assert_close(&format!("psi({s},{a})"), &row, &want[12 * i..12 * i + 12], TOL);
            }
        }
    }
    let blocks: Vec<WeightedBlock> =
        sets.iter().map(|d| WeightedBlock::new(psi.design_matrix(d), importance_weights(d, &pi))).collect();
    let all: Vec<&WeightedBlock> = blocks.iter().collect();
    let u = second_moment(&all);
    assert_close("U", &rows(&u), &f64s(&v["U"]), TOL);
    let want_j = f64s(&v["J"]);
    for form in JForm::ALL {
        let u = SecondMoment::new(&all, form);
        for k in 0..10 {
            let (j, _) = generalization_error_estimate(&u, &[&blocks[k]], Regularisation::ridge(0.0)).unwrap();
            assert_close(&format!("J_{} ({form:?})", k + 1), &[j], &[want_j[k]], TOL);
        }
    }
}

#[test]
fn training_fit_true_error_and_model_error_match_the_vectors() {
    let v = &vectors()["A_section3"];
    let basis = ChainBasis::paper();
    let model = ChainModel::paper();
    let pi = eval_policy(v["base"].as_str().unwrap(), 0.1);
    let train = dataset(&v["train_dataset_k3"], pi.candidate(&table1(3)));
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &[&train], Pooling::Exact);
    let x = psi.design_matrix(&train);
    assert_close("train_X", &rows(&x), &f64s(&v["train_X"]), TOL);
    let w = importance_weights(&train, &pi);
    assert_close("train_w", &w, &f64s(&v["train_w"]), TOL);
    let r: Vec<f64> = train.episodes.iter().flat_map(|e| e.rewards.clone().unwrap()).collect();
    let fit = iw_least_squares(&[&WeightedBlock::new(x, w)], &r, Regularisation::ridge(0.0)).unwrap();
    assert_close("train_theta", &fit.theta, &f64s(&v["train_theta"]), TOL);
    assert_eq!(fit.rank, v["train_rank"].as_u64().unwrap() as usize);
    let d: Vec<f64> = model.mean_visitation(&pi, 5).into_iter().flatten().collect();
    assert_close("visitation_d", &d, &f64s(&v["visitation_d"]), TOL);
    let mut psi_true = Vec::new();
    for s in 0..NUM_STATES {
        for a in 0..2 {
            psi_true.extend(model.exact_psi(&basis, &pi, GAMMA, s, a));
        }
    }
    assert_close("psi_true", &psi_true, &f64s(&v["psi_true"]), TOL);
    let g = model.true_generalization_error(&basis, &pi, GAMMA, &psi, TrueErrorPsi::Exact, &fit.theta, 5);
    assert_close("train_G_true", &[g], &[v["train_G_true"].as_f64().unwrap()], TOL);
    let g = model.true_generalization_error(&basis, &pi, GAMMA, &psi, TrueErrorPsi::Empirical, &fit.theta, 5);
    assert_close(
        "G with the training pool's psi-hat",
        &[g],
        &[extra()["A_section3_train_G_empirical_psi"].as_f64().unwrap()],
        TOL,
    );
    let c = model.model_error(&basis, &pi, GAMMA, 5).unwrap();
    assert_close("model_error_C", &[c], &[v["model_error_C"].as_f64().unwrap()], TOL);
}

#[test]
fn sample_reuse_fit_greedy_policy_and_exact_performance_match_the_vectors() {
    let v = &vectors()["B_reuse"];
    let basis = ChainBasis::paper();
    let model = ChainModel::paper();
    let pi = table_policy(&v["pi_eval"]);
    let sets: Vec<Dataset<ChainState>> =
        v["datasets"].as_array().unwrap().iter().map(|d| dataset(d, table_policy(&d["pi_b_LR"]))).collect();
    let refs: Vec<&Dataset<ChainState>> = sets.iter().collect();
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &refs, Pooling::Exact);
    let x = DMatrix::from_rows(
        &sets
            .iter()
            .flat_map(|d| psi.design_matrix(d).row_iter().map(|r| r.into_owned()).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    );
    assert_close("X", &rows(&x), &f64s(&v["X"]), TOL);
    let w: Vec<f64> = sets.iter().flat_map(|d| importance_weights(d, &pi)).collect();
    assert_close("w", &w, &f64s(&v["w"]), TOL);
    let r: Vec<f64> = sets.iter().flat_map(|d| d.episodes.iter().flat_map(|e| e.rewards.clone().unwrap())).collect();
    let fit = iw_least_squares(&[&WeightedBlock::new(x, w)], &r, Regularisation::ridge(0.0)).unwrap();
    assert_close("theta", &fit.theta, &f64s(&v["theta"]), TOL);
    assert_eq!(fit.rank, v["rank"].as_u64().unwrap() as usize);
    let q = activepi::learning::policy::LinearQ { theta: fit.theta.clone(), basis: Arc::new(basis.clone()) };
    let mut qs = Vec::new();
    let mut greedy = Vec::new();
    for s in 0..NUM_STATES {
        let mut qa = [0.0; 2];
        q.values(&ChainState(s), &mut qa);
        qs.extend(qa);
        greedy.push(Greedy::Linear(q.clone()).action(&ChainState(s), 2));
    }
    assert_close("Q", &qs, &f64s(&v["Q"]), TOL);
    let want_greedy: Vec<usize> = v["greedy"].as_array().unwrap().iter().map(action).collect();
    assert_eq!(greedy, want_greedy);
    let perf = model.expected_performance(&pi, 50, GAMMA);
    assert_close("exact_perf_pi_eval", &[perf], &[v["exact_perf_pi_eval"].as_f64().unwrap()], TOL);
    let optimal = eval_policy("RRRRRRLLLL", 0.0);
    let perf = model.expected_performance(&optimal, 50, GAMMA);
    assert_close("exact_perf_optimal", &[perf], &[v["exact_perf_optimal_greedy_RRRRRRLLLL"].as_f64().unwrap()], TOL);
}
