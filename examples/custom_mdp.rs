//! Active policy iteration on an MDP of your own: a 4 × 4 slippery grid world.
//!
//! The agent starts in a random cell and is paid 1 for every step it ends in the bottom-right
//! corner. Each move (up, right, down, left) goes the intended way with probability 0.8 and to a
//! random neighbour otherwise; walls keep it in place. The example implements `Environment`,
//! uses the tabular basis, and compares active learning (AL) with the three fixed sampling
//! policies and the two passive baselines over 40 trials on common random numbers, with standard
//! errors and paired differences ([`activepi::experiments::compare`]).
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

fn main() -> Result<(), ExperimentError> {
    let candidates = vec![
        CandidateSpec { epsilon: 0.3, alpha: Some(1), mu: 0.5 }, // k=1: lean right
        CandidateSpec { epsilon: 0.3, alpha: Some(2), mu: 0.5 }, // k=2: lean down
        CandidateSpec { epsilon: 0.6, alpha: None, mu: 0.0 },    // k=3: explore
    ];
    let params = ApiParams { episodes: 8, steps: 8, iterations: 4, ..ApiParams::paper(candidates) };
    let basis: Arc<dyn Basis<Cell>> = Arc::new(TabularBasis::new(CELLS, ACTIONS));
    let learner = Learner::new(basis, Policy::Uniform { num_actions: ACTIONS }, params)?;
    let strategies = ["k=1", "k=2", "k=3", "AL", "on-policy", "random"].map(|s| s.parse().unwrap()).to_vec();
    // Test episodes of the learner's N = 8 steps, discounted by its γ (Comparison's defaults).
    let cfg = Comparison { strategies, trials: 40, seed: 7, test_episodes: 50, ..Comparison::default() };
    let result = compare(Grid::new, &learner, &cfg)?;
    let last = result.last_iteration();
    println!("mean discounted return of the final policy over {} trials (± standard error):", cfg.trials);
    for &s in &result.strategies {
        let stats = result.stats(s, last)?;
        let versus = match s {
            Strategy::Active => String::new(),
            other => {
                let d = result.paired(Strategy::Active, other, last)?;
                format!("   AL − {other} = {:+.3} ± {:.3}", d.mean, d.se)
            }
        };
        println!("{:>9}: {:.3} ± {:.3}{versus}", s.to_string(), stats.mean, stats.se);
    }
    Ok(())
}
