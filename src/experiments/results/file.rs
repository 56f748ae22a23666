//! The files of a result directory, named once (docs/choices.md §4): every module that writes
//! or reads one names it through [`ResultFile`]. Figures are named by their stems
//! (`figure6.svg`, `sweep.png`, ...), and the run store's own `manifest.json` by
//! [`crate::experiments::runs::store::MANIFEST_FILE`].

/// A result file of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ResultFile {
    /// The tidy curves: series, x, metric, mean, median, std, se, n.
    Curves,
    /// One row per trial, strategy and iteration (gzip-compressed as `trials.csv.gz` in
    /// committed decisive runs).
    Trials,
    /// The greedy rollouts of the learned policies.
    Policies,
    /// The paper's claims as paired tests.
    Claims,
    /// The same claims on the discounted measure (Figure 6: the paper's text's reading of its
    /// performance, docs/batting-scene.md §3).
    DiscountedClaims,
    /// A sweep's curves per grid point.
    Sweep,
    /// A sweep's grid points with their reference levels and AL against the best fixed strategy.
    Grid,
    /// A sweep's final performance per grid point and strategy.
    Finals,
    /// The resolved configuration.
    Config,
    /// The summary: the run's header and the experiment's part.
    Summary,
}

impl ResultFile {
    /// Its file name.
    pub const fn name(self) -> &'static str {
        match self {
            ResultFile::Curves => "curves.csv",
            ResultFile::Trials => "trials.csv",
            ResultFile::Policies => "policies.csv",
            ResultFile::Claims => "claims.csv",
            ResultFile::DiscountedClaims => "claims-discounted.csv",
            ResultFile::Sweep => "sweep.csv",
            ResultFile::Grid => "grid.csv",
            ResultFile::Finals => "finals.csv",
            ResultFile::Config => "config.toml",
            ResultFile::Summary => "summary.json",
        }
    }
}

impl std::fmt::Display for ResultFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
