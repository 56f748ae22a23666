//! The phases of a batting episode's sub-steps and a tally of how many each took and how long
//!: which bodies a sub-step puts into `dWorldStep` decides its cost.

use std::ops::AddAssign;
use std::time::Duration;

/// What one sub-step simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Before the arm first touches ball or pin, with ball and pin on the pre-hit track: the arm
    /// alone in the dynamics.
    Track,
    /// Before the first hit with every body in the dynamics (no track, or past its end).
    PreHit,
    /// The collision pass joined the arm to the ball or the pin by contact: one island of all.
    Hit,
    /// After the first hit, every body in the dynamics, no arm contact in this pass.
    Attached,
    /// After the first hit, ball and pin out of the dynamics (they provably cannot reach the arm
    /// before the episode ends, or ever): the arm alone.
    Detached,
    /// The ball's flight with the arm out of the dynamics: after the last decision step (ball
    /// and pin), or deferred from where a rewarded episode's ball left for good (the ball alone).
    BallAlone,
}

impl Phase {
    /// Every phase, in table order.
    pub const ALL: [Phase; 6] =
        [Phase::Track, Phase::PreHit, Phase::Hit, Phase::Attached, Phase::Detached, Phase::BallAlone];

    /// The phase's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Track => "pre-hit on the track",
            Phase::PreHit => "pre-hit simulated",
            Phase::Hit => "the hit",
            Phase::Attached => "post-hit attached",
            Phase::Detached => "post-hit detached",
            Phase::BallAlone => "ball alone",
        }
    }

    fn index(self) -> usize {
        Phase::ALL.iter().position(|&p| p == self).expect("ALL lists every phase")
    }
}

/// Sub-steps and their wall time per [`Phase`] (time only when timing is on).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseLog {
    steps: [u64; 6],
    time: [Duration; 6],
}

impl PhaseLog {
    /// Records one sub-step of `phase` that took `time`.
    pub fn record(&mut self, phase: Phase, time: Duration) {
        self.steps[phase.index()] += 1;
        self.time[phase.index()] += time;
    }

    /// Sub-steps of `phase`.
    pub fn steps(&self, phase: Phase) -> u64 {
        self.steps[phase.index()]
    }

    /// Wall time of `phase`'s sub-steps.
    pub fn time(&self, phase: Phase) -> Duration {
        self.time[phase.index()]
    }

    /// Sub-steps over all phases.
    pub fn total_steps(&self) -> u64 {
        self.steps.iter().sum()
    }

    /// µs per sub-step of `phase` (`None` without sub-steps).
    pub fn us_per_step(&self, phase: Phase) -> Option<f64> {
        let n = self.steps(phase);
        (n > 0).then(|| self.time(phase).as_secs_f64() * 1e6 / n as f64)
    }
}

impl AddAssign for PhaseLog {
    fn add_assign(&mut self, other: PhaseLog) {
        for i in 0..self.steps.len() {
            self.steps[i] += other.steps[i];
            self.time[i] += other.time[i];
        }
    }
}
