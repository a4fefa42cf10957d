//! The additive terms of a reward, in the order they are summed: their keys in designs and
//! traces, and their labels in the app.

use serde::Serialize;

/// The additive terms, in the order they are summed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Term {
    Progress,
    Velocity,
    Steering,
    Centerline,
    Borders,
    Heading,
    StepCost,
}

impl Term {
    pub const ALL: [Term; 7] = [
        Term::Progress,
        Term::Velocity,
        Term::Steering,
        Term::Centerline,
        Term::Borders,
        Term::Heading,
        Term::StepCost,
    ];

    /// The key in the design and in traces.
    pub fn key(self) -> &'static str {
        match self {
            Term::Progress => "progress",
            Term::Velocity => "velocity",
            Term::Steering => "steering",
            Term::Centerline => "centerline",
            Term::Borders => "borders",
            Term::Heading => "heading",
            Term::StepCost => "step_cost",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Term::Progress => "Progress",
            Term::Velocity => "Velocity",
            Term::Steering => "Steering smoothness",
            Term::Centerline => "Centre line",
            Term::Borders => "Inside the borders",
            Term::Heading => "Heading alignment",
            Term::StepCost => "Step cost",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}
