//! Active policy iteration on an MDP of your own: a 4 × 4 slippery grid world.
//!
//! The agent starts in a random cell and is paid 1 for every step it ends in the bottom-right
//! corner. Each move (up, right, down, left) goes the intended way with probability 0.8 and to a
//! random neighbour otherwise; walls keep it in place. The example implements `Environment`,
//! uses the tabular basis, and compares active learning (AL) with one fixed sampling policy over
//! 20 trials, measuring each learned policy on test episodes.
//!
//! Run it with `cargo run --release --example custom_mdp`.

use std::sync::Arc;

use activepi::prelude::*;

const SIDE: usize = 4;
const CELLS: usize = SIDE * SIDE;
const ACTIONS: usize = 4;

/// A cell of the grid, 0..16, row-major; its index is its equality key.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell(usize);

impl State for Cell {
    type Key = usize;
    fn key(&self) -> usize {
        self.0
    }
}

/// The grid world; its random stream is the episode's own (drawn from `reset`'s seed).
struct Grid {
    cell: Cell,
    rng: Stream,
}

impl Grid {
    fn new() -> Self {
        Grid { cell: Cell(0), rng: episode_stream(0) }
    }

    fn moved(cell: usize, action: usize) -> usize {
        let (row, col) = (cell / SIDE, cell % SIDE);
        let (row, col) = match action {
            0 => (row.saturating_sub(1), col),
            1 => (row, (col + 1).min(SIDE - 1)),
            2 => ((row + 1).min(SIDE - 1), col),
            _ => (row, col.saturating_sub(1)),
        };
        row * SIDE + col
    }
}

impl Environment for Grid {
    type State = Cell;

    fn num_actions(&self) -> usize {
        ACTIONS
    }

    fn reset(&mut self, seed: u64, _observe_rewards: bool) -> Cell {
        self.rng = episode_stream(seed);
        self.cell = Cell(self.rng.random_range(0..CELLS));
        self.cell
    }

    fn step(&mut self, action: usize) -> Step<Cell> {
        let actual = if self.rng.random::<f64>() < 0.8 { action } else { self.rng.random_range(0..ACTIONS) };
        self.cell = Cell(Grid::moved(self.cell.0, actual));
        Step { state: self.cell, reward: if self.cell.0 == CELLS - 1 { 1.0 } else { 0.0 }, terminated: false }
    }
}

fn main() {
    let candidates = vec![
        CandidateSpec { epsilon: 0.3, alpha: Some(1), mu: 0.5 }, // k=1: lean right
        CandidateSpec { epsilon: 0.3, alpha: Some(2), mu: 0.5 }, // k=2: lean down
        CandidateSpec { epsilon: 0.6, alpha: None, mu: 0.0 },    // k=3: explore
    ];
    let params = ApiParams { episodes: 8, steps: 8, iterations: 4, ..ApiParams::paper(candidates) };
    let basis: Arc<dyn Basis<Cell>> = Arc::new(TabularBasis::new(CELLS, ACTIONS));
    let trials = 20;
    for strategy in [Strategy::Fixed(2), Strategy::Active] {
        let mut finals = Vec::new();
        for trial in 0..trials {
            let mut env = Grid::new();
            let test = TestEpisodes { episodes: 50, steps: 8, gamma: params.fit.gamma };
            let mut last = 0.0;
            let records = run_trial(
                &mut env,
                Arc::clone(&basis),
                Policy::Uniform { num_actions: ACTIONS },
                &params,
                strategy,
                7,
                trial,
                // Each iteration's policy, tested on the training environment itself; every strategy
                // of a trial is tested on the same stream (common random numbers).
                |rec, env| last = test.measure(env, &rec.policy, 7, trial, rec.iteration).mean_discounted,
            )
            .expect("the parameters are valid");
            assert_eq!(records.len(), params.iterations + 1);
            finals.push(last);
        }
        let mean = finals.iter().sum::<f64>() / trials as f64;
        println!("{strategy:>4}: mean discounted return of the final policy over {trials} trials = {mean:.3}");
    }
}
