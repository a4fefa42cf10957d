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
    ObjectClearance,
    SampleAvoid,
}

impl Term {
    /// How many there are.
    pub const COUNT: usize = 13;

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
        Term::ObjectClearance,
        Term::SampleAvoid,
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
            Term::ObjectClearance => "object_clearance",
            Term::SampleAvoid => "sample_avoid",
        }
    }

    /// The term's one name, in the designer, the plots' legends and the traces' tables.
    pub const fn label(self) -> &'static str {
        match self {
            Term::Progress => "Progress",
            Term::Velocity => "Velocity",
            Term::Steering => "Steering smoothness",
            Term::Centerline => "Centre line",
            Term::Borders => "Borders",
            Term::Heading => "Heading",
            Term::StepCost => "Step cost",
            Term::LineDistance => "Line distance",
            Term::LineSpeed => "Line speed",
            Term::LineHeading => "Line heading",
            Term::Pace => "Lap pace",
            Term::ObjectClearance => "Object clearance",
            Term::SampleAvoid => "Avoid (AWS sample)",
        }
    }

    /// What the term pays, as the designer's switch and the knobs that enter it say it.
    pub const fn formula(self) -> &'static str {
        match self {
            Term::Progress => "R_progress = ΔProgress / (ΔL + ε)",
            Term::Velocity => "R_velocity = e^(−α·|v_target − v|)",
            Term::Steering => "R_steer = −k·|Δθ_steer|·(1 − w_curve)·v_scale",
            Term::Centerline => "1 / 0.5 / 0.1 / 0.001 by distance from the centre",
            Term::Borders => "1 inside the borders with a margin, else 0.001",
            Term::Heading => "alignment with the centre line's direction",
            Term::StepCost => "R ← R − cost on every call: time matters",
            Term::LineDistance => {
                "d = distance from (x, y) to the racing line: e^(−d²/(2w²)), max(0, 1 − d/w) or \
                 a band"
            }
            Term::LineSpeed => {
                "e^(−α·|v_line − v|): the speed against the line's where the car is on it"
            }
            Term::LineHeading => "alignment with the direction to the line L metres ahead",
            Term::Pace => {
                "the lap's projected steps N = steps·100/progress against the line's lap: \
                 clamp((N_slow − N)/(N_slow − N_fast), 0, 1), × (1 + b·N_line) at the finish"
            }
            Term::ObjectClearance => {
                "−max over the objects bracketing the car of near(g)·max(0, 1 − l/c): g the gap \
                 along the centre line, l the lateral distance between car and object"
            }
            Term::SampleAvoid => {
                "the AWS object-avoidance sample's avoid term as written: 1, or 0.5 / 0.2 / \
                 0.001 while the next object is in the car's lane and objects_distance[next] < \
                 0.8 / 0.5 / 0.3 — objects_distance is the object's place along the track, not a \
                 gap, so it never fires on a box more than 0.8 m past the start line"
            }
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
