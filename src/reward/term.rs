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
    LineDistance,
    LineSpeed,
    LineHeading,
    Pace,
}

impl Term {
    /// How many there are.
    pub const COUNT: usize = 11;

    pub const ALL: [Term; Term::COUNT] = [
        Term::Progress,
        Term::Velocity,
        Term::Steering,
        Term::Centerline,
        Term::Borders,
        Term::Heading,
        Term::StepCost,
        Term::LineDistance,
        Term::LineSpeed,
        Term::LineHeading,
        Term::Pace,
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
            Term::LineDistance => "line_distance",
            Term::LineSpeed => "line_speed",
            Term::LineHeading => "line_heading",
            Term::Pace => "pace",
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
            Term::LineDistance => "Racing-line distance",
            Term::LineSpeed => "Racing-line speed",
            Term::LineHeading => "Heading to the line ahead",
            Term::Pace => "Lap pace",
        }
    }

    /// Whether the term measures against the racing line.
    pub fn uses_line(self) -> bool {
        matches!(
            self,
            Term::LineDistance | Term::LineSpeed | Term::LineHeading | Term::Pace
        )
    }

    pub fn index(self) -> usize {
        self as usize
    }
}
