//! Built-in designs: the paper's composite (with and without curvature weighting) and the AWS
//! sample rewards.
//!
//! ```
//! use reward_studio::reward::presets;
//! let names: Vec<_> = presets::PRESETS.iter().map(|p| p.name).collect();
//! assert_eq!(names, [
//!     "paper", "paper-unweighted", "paper-objects", "centerline", "borders", "zigzag",
//!     "aws-object-avoidance", "raceline",
//! ]);
//! assert!(presets::preset("paper").unwrap().steering.enabled);
//! assert!(presets::preset("nope").is_none());
//! ```

use crate::reward::design::{CurveWeightingMode, Design};
use crate::reward::term::Term;

/// A named design with a one-line summary.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub summary: &'static str,
    build: fn() -> Design,
}

impl Preset {
    pub fn design(&self) -> Design {
        let mut design = (self.build)();
        self.name.clone_into(&mut design.name);
        design
    }
}

pub static PRESETS: &[Preset] = &[
    Preset {
        name: "paper",
        summary: "The paper's composite: progress per metre (ε = 0.01 m) + velocity \
                  e^(−3|1 − v|) − 0.01·|Δθ|·(1 − min(γκ, 1)), γ = 1 m; 0.001 off track",
        build: paper,
    },
    Preset {
        name: "paper-unweighted",
        summary: "The paper's composite without curvature weighting: −0.01·|Δθ| everywhere",
        build: paper_unweighted,
    },
    Preset {
        name: "paper-objects",
        summary: "The paper's composite for boxes and bot cars: − 2·near·overlap of the object \
                  in the car's path (measured along the track, as the simulator defines the \
                  keys), and the steering penalty relaxed near objects as in a curve",
        build: paper_objects,
    },
    Preset {
        name: "centerline",
        summary: "AWS sample 1: 1 / 0.5 / 0.1 within 0.1 / 0.25 / 0.5 of the width from the \
                  centre line, else 0.001",
        build: centerline,
    },
    Preset {
        name: "borders",
        summary: "AWS sample 2: 1 with all wheels on and 5 cm from the borders, else 0.001",
        build: borders,
    },
    Preset {
        name: "zigzag",
        summary: "AWS sample 3: the centre-line reward, ×0.8 when |steering| > 15°",
        build: zigzag,
    },
    Preset {
        name: "aws-object-avoidance",
        summary: "AWS's object-avoidance sample, DeepRacer-on-AWS's default with boxes: 0.001 + \
                  borders + 4·avoid, the avoid term as written. It reads objects_distance (the \
                  box's place along the track) as a gap, so it never fires on a box more than \
                  0.8 m past the start line: 5.001 wherever all wheels are on, 5 cm in",
        build: aws_object_avoidance,
    },
    Preset {
        name: "raceline",
        summary: "The racing line: e^(−d²/(2·0.15²)) near the line + e^(−2|v_line − v|) at its \
                  speed + cos(heading error to the line 0.6 m ahead) + the lap's pace against \
                  the line's lap, ×(1 + 20·its steps) at the finish; 0.001 off track",
        build: raceline,
    },
];

/// The preset named `name`, as a design.
pub fn preset(name: &str) -> Option<Design> {
    PRESETS.iter().find(|p| p.name == name).map(Preset::design)
}

fn paper() -> Design {
    let mut d = Design {
        notes: "R = w_p·ΔProgress/(ΔL + ε) + w_s·(−k·|Δθ|·(1 − w_curve)) + \
                w_v·e^(−α|v_target − v|) (paper, \"Composite Reward Function\")"
            .to_owned(),
        ..Design::default()
    };
    d.progress.enabled = true;
    d.velocity.enabled = true;
    d.steering.enabled = true;
    d.steering.curve_weighting = CurveWeightingMode::Linear;
    d.offtrack.enabled = true;
    d
}

fn paper_unweighted() -> Design {
    let mut d = paper();
    d.steering.curve_weighting = CurveWeightingMode::None;
    d
}

fn paper_objects() -> Design {
    let mut d = paper();
    d.notes = "The paper's composite, − w_o·max_i near(g_i)·max(0, 1 − l_i/c) for the objects \
               bracketing the car, and w_curve ← max(w_curve, near) (the paper's path-aware \
               adjustment)"
        .to_owned();
    d.object_clearance.enabled = true;
    d.object_clearance.weight = 2.0;
    d.steering.relax_near_objects = true;
    d
}

fn centerline() -> Design {
    let mut d = Design::default();
    d.centerline.enabled = true;
    d
}

fn borders() -> Design {
    let mut d = Design::default();
    d.borders.enabled = true;
    d
}

fn zigzag() -> Design {
    let mut d = centerline();
    d.zigzag.enabled = true;
    d
}

fn aws_object_avoidance() -> Design {
    let mut d = Design {
        notes: "R = 0.001 + 1·lane + 4·avoid (AWS sample, OBJECTS.md §10): lane = 1 with all \
                wheels on and 5 cm from the borders, else 0.001; avoid = 0.5 / 0.2 / 0.001 \
                while the next object is in the car's lane and objects_distance[next] < 0.8 / \
                0.5 / 0.3, else 1. objects_distance is the object's place along the track, not \
                its distance from the car, so the avoid term does not see the boxes: the object \
                clearance term measures the gap as the simulator defines it"
            .to_owned(),
        base_reward: 1e-3,
        ..Design::default()
    };
    d.borders.enabled = true;
    d.sample_avoid.enabled = true;
    d
}

fn raceline() -> Design {
    let mut d = Design {
        notes: "R = e^(−d²/(2w²)) + e^(−α|v_line − v|) + cos(heading error to the line ahead) + \
                pace, against the track's racing line (minimum time, 0.1155 m from the borders, \
                its speeds at half the grip)"
            .to_owned(),
        ..Design::default()
    };
    for term in [
        Term::LineDistance,
        Term::LineSpeed,
        Term::LineHeading,
        Term::Pace,
    ] {
        *d.enabled_mut(term) = true;
    }
    d.offtrack.enabled = true;
    d
}
