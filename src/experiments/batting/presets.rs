//! Built-in Figure 6 configurations (docs/choices.md §4.2): `--preset NAME` on `activepi batting
//! fig6` and `sweep` starts from one of these instead of the defaults; `--config`, the flags and
//! `--set` then apply on top, in that order. Each run writes its whole configuration to
//! `config.toml`, so a preset's run is reproducible without the binary that defined it.

use crate::experiments::batting::basis::{BasisConfig, Width};
use crate::experiments::batting::config::Fig6Config;
use crate::physics::scene_config::EARLIER_ARM_HEIGHT;

/// A named Figure 6 configuration; [`Preset::name`] is its one spelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The literal paper (the default): λ = 0, J in candidate mode, the paper's 110-function
    /// basis, the canonical scene.
    Paper,
    /// The project's earlier estimator for comparison: the paper with ridge λ = 1e-3. The earlier
    /// default run exactly is `--preset arm-0.40 --ridge 1e-3 --j-mode cumulative`.
    Ridge,
    /// The paper with the batting study's 81-centre basis over the visited state ranges
    /// (164 functions, docs/batting-study-archive.md §2.1 and §6.2).
    VisitedBasis,
    /// The paper on the earlier canonical scene, whose arm plane passes through the ball's centre
    /// (0.40 m instead of 0.35 m; docs/batting-study-archive.md §3).
    Arm040,
}

impl Preset {
    /// Every preset, in the order `--preset list` prints them.
    pub const ALL: [Preset; 4] = [Preset::Paper, Preset::Ridge, Preset::VisitedBasis, Preset::Arm040];

    /// The name `--preset` takes.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Ridge => "ridge",
            Preset::VisitedBasis => "visited-basis",
            Preset::Arm040 => "arm-0.40",
        }
    }

    /// One line on what the preset is.
    pub fn about(self) -> &'static str {
        match self {
            Preset::Paper => "the literal paper (default): λ = 0, J in candidate mode, the paper's basis and scene",
            Preset::Ridge => "the paper with ridge λ = 1e-3, the earlier project default estimator",
            Preset::VisitedBasis => {
                "the paper with the study's 81-centre basis over the visited state ranges (164 functions)"
            }
            Preset::Arm040 => {
                "the paper on the earlier canonical scene: arm plane at 0.40 m, through the ball's centre"
            }
        }
    }

    /// The preset's Figure 6 configuration.
    pub fn fig6(self) -> Fig6Config {
        let paper = Fig6Config::default();
        match self {
            Preset::Paper => paper,
            Preset::Ridge => {
                let mut cfg = paper;
                cfg.learning.ridge = 1e-3;
                cfg
            }
            Preset::VisitedBasis => Fig6Config { basis: visited_basis(), ..paper },
            Preset::Arm040 => {
                let mut cfg = paper;
                cfg.scene.arm.height = EARLIER_ARM_HEIGHT;
                cfg
            }
        }
    }
}

impl std::str::FromStr for Preset {
    type Err = crate::learning::params::InvalidParameter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL.into_iter().find(|p| p.name() == s.trim()).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            crate::learning::params::invalid("preset", s, &format!("{}, or `list`", names.join(", ")))
        })
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Three centres per coordinate spread over its visited range (5 % to 95 % of random-action states
/// on the canonical scene), widths equal to the spacing: 81 Gaussians, 164 functions
/// (docs/batting-study-archive.md §6.2).
fn visited_basis() -> BasisConfig {
    BasisConfig {
        sigma: Width::PerDimension(vec![0.4, 3.5, 0.8, 15.0]),
        grid: vec![vec![0.0, 0.4, 0.8], vec![-4.0, 0.0, 3.0], vec![-0.8, 0.0, 0.8], vec![-18.0, 0.0, 13.0]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::config::file::Layered;
    use crate::learning::criterion::JMode;

    #[test]
    fn names_parse_back_and_each_preset_validates() {
        for p in Preset::ALL {
            assert_eq!(p.name().parse::<Preset>(), Ok(p));
            crate::experiments::config::checked::Check::check(&p.fig6()).unwrap();
        }
        assert!("papr"
            .parse::<Preset>()
            .unwrap_err()
            .to_string()
            .contains("allowed: paper, ridge, visited-basis, arm-0.40"));
    }

    #[test]
    fn the_paper_preset_is_the_default_and_literal() {
        let cfg = Preset::Paper.fig6();
        assert_eq!(cfg, Fig6Config::default());
        assert_eq!((cfg.learning.ridge, cfg.iteration.j_mode), (0.0, JMode::Candidate));
        assert_eq!(cfg.basis.functions(), 110);
    }

    #[test]
    fn presets_differ_from_the_paper_only_where_they_say() {
        let paper = toml::to_string(&Preset::Paper.fig6()).unwrap();
        let ridge = Preset::Ridge.fig6();
        assert_eq!(ridge.learning.ridge, 1e-3);
        assert_eq!(toml::to_string(&Fig6Config { learning: Preset::Paper.fig6().learning, ..ridge }).unwrap(), paper);
        let visited = Preset::VisitedBasis.fig6();
        assert_eq!(visited.basis.functions(), 164);
        assert_eq!(toml::to_string(&Fig6Config { basis: BasisConfig::default(), ..visited }).unwrap(), paper);
        let mut earlier = Preset::Arm040.fig6();
        assert_eq!(earlier.scene.arm.height, 0.40);
        earlier.scene.arm.height = crate::physics::scene_config::ARM_HEIGHT;
        assert_eq!(toml::to_string(&earlier).unwrap(), paper);
    }

    #[test]
    fn the_visited_basis_equals_the_study_file() {
        let file = Fig6Config::from_toml(include_str!("../../../studies/batting/basis-visited-grid.toml")).unwrap();
        assert_eq!(file.basis, Preset::VisitedBasis.fig6().basis);
    }

    #[test]
    fn a_file_reads_over_a_preset() {
        let cfg = Fig6Config::from_toml_over("gamma = 0.8\n", Preset::Ridge.fig6()).unwrap();
        assert_eq!((cfg.learning.gamma, cfg.learning.ridge), (0.8, 1e-3));
    }
}
