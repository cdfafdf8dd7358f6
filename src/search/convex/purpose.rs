//! Which stage of the search asked for a program ([`Purpose`]), so that a
//! run's programs and convex seconds can be told apart per stage
//! ([`ProgramsFor`]). The label only counts: no program is built or solved
//! differently for it.

/// What a program was solved for: the stage of the search that asked for
/// it, so that a run's programs and convex seconds can be told apart
/// (`examples/progress` prints them) before a stage is tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Purpose {
    /// Anything not named below (tests, direct callers).
    #[default]
    Other,
    /// The earliest-arrival cuts.
    ReachabilityCut,
    /// A lone robot's proposal (relaxed or not), all but its last step first.
    Proposal,
    /// A lone robot's proposal without its steps after ψ is decided.
    PsiDecided,
    /// A team's proposal: each robot alone, pairs, chains, the team, and
    /// the softened separations.
    Team,
    /// A certificate's shortest infeasible prefix.
    CertificatePrefix,
    /// A certificate's lasso end from a free start.
    CertificateFreeLoop,
    /// A certificate's windows from a free start.
    CertificateFreeWindow,
    /// A certificate window's first step.
    CertificateWindowStart,
    /// Cutting a window down: Farkas weights, ranked run, deletion filter.
    CertificateShrink,
    /// The free-start test that makes a certificate shift-invariant.
    CertificateShiftTest,
    /// Loop patterns at every later horizon.
    LoopPattern,
    /// A remembered certificate's variant, tested before a lone robot's
    /// proposal is solved ([`crate::search::analogy`]).
    Analogy,
}

impl Purpose {
    /// A short name, for tables.
    pub fn name(self) -> &'static str {
        match self {
            Purpose::Other => "other",
            Purpose::ReachabilityCut => "reachability cut",
            Purpose::Proposal => "proposal",
            Purpose::PsiDecided => "psi decided",
            Purpose::Team => "team",
            Purpose::CertificatePrefix => "cert: prefix",
            Purpose::CertificateFreeLoop => "cert: free loop",
            Purpose::CertificateFreeWindow => "cert: free window",
            Purpose::CertificateWindowStart => "cert: window start",
            Purpose::CertificateShrink => "cert: shrink",
            Purpose::CertificateShiftTest => "cert: shift test",
            Purpose::LoopPattern => "loop pattern",
            Purpose::Analogy => "analogy",
        }
    }
}

impl serde::Serialize for Purpose {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// Programs solved for one [`Purpose`], and their seconds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProgramsFor {
    /// The stage that asked for them.
    pub purpose: Purpose,
    /// How many.
    pub programs: usize,
    /// Their wall-clock seconds, building the rows included.
    pub seconds: f64,
}
