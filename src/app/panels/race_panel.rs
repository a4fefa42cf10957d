//! The race: a time trial, boxes on the track (object avoidance) or bot cars (head-to-bot),
//! with the simulator's keys, defaults and units in every tooltip (OBJECTS.md §2.1).

use crate::app::command::Command;
use crate::app::panels::PanelContext;
use crate::app::state::DriverSettings;
use crate::deepracer::objects::scenario::MAX_OBJECTS;
use crate::deepracer::objects::{
    Bots, FixedObstacle, Lane, ObstacleLayout, Obstacles, RaceType, Scenario,
};
use crate::export::race_keys::{drfc_run_env, droa_race, run_env_text};

/// The race section: its type, then the settings of its boxes or bots.
pub fn show(ui: &mut egui::Ui, cx: &PanelContext<'_>, commands: &mut Vec<Command>) {
    let state = cx.state;
    let mut race = state.race.clone();
    egui::ComboBox::from_label("Race")
        .selected_text(race.race_type.label())
        .show_ui(ui, |ui| {
            for kind in [
                RaceType::TimeTrial,
                RaceType::ObjectAvoidance,
                RaceType::HeadToBot,
            ] {
                ui.selectable_value(&mut race.race_type, kind, kind.label());
            }
        })
        .response
        .on_hover_text(
            "RACE_TYPE. The simulator only labels its video with it: what is on the track comes \
             from the boxes' and bots' settings below",
        );
    match race.race_type {
        RaceType::TimeTrial => {
            ui.label(egui::RichText::new("Nothing on the track but the car.").small());
        }
        RaceType::ObjectAvoidance => {
            obstacles(ui, &mut race.obstacles, state.view.placing_boxes, commands)
        }
        RaceType::HeadToBot => bots(ui, &mut race.bots),
    }
    if race.race_type != RaceType::TimeTrial {
        let mut driver: DriverSettings = state.driver.clone();
        ui.checkbox(
            &mut driver.plan_round_objects,
            "Pure pursuit plans round them",
        )
        .on_hover_text(
            "Pure pursuit on the centre line steers into the free lane before each box or \
                 bot and back after it. Off, it drives through them, and crashes into the first \
                 one in a lane, as the simulator's rectangles say it must",
        );
        if driver != state.driver {
            commands.push(Command::SetDriver(driver));
        }
    }
    if race != state.race {
        match race.validate() {
            Ok(()) => commands.push(Command::SetRace(Box::new(race))),
            Err((field, why)) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("{field}: {why}"));
            }
        }
    }
    target_keys(ui, &state.race.scenario(), commands);
}

/// The race in the keys the training targets read: DeepRacer for Cloud's `run.env` lines and
/// DeepRacer-on-AWS's race JSON (or why it cannot train it), each with a copy button.
fn target_keys(ui: &mut egui::Ui, scenario: &Scenario, commands: &mut Vec<Command>) {
    egui::CollapsingHeader::new("The race for DeepRacer for Cloud and DeepRacer-on-AWS")
        .id_salt("race_target_keys")
        .show(ui, |ui| {
            ui.label(
                egui::RichText::new(
                    "The keys in the units the simulator reads them in: the obstacles' gap is \
                     a per cent of the centre line (DRfC's reference says metres), lane -1 is \
                     the outside one.",
                )
                .small()
                .weak(),
            );
            let run_env = run_env_text(&drfc_run_env(scenario));
            ui.strong("DeepRacer for Cloud: run.env");
            ui.label(egui::RichText::new(run_env.trim_end()).monospace().small());
            if ui
                .button("Copy the run.env lines")
                .on_hover_text("Paste them into your experiment's run.env, over the same keys")
                .clicked()
            {
                ui.ctx().copy_text(run_env);
                commands.push(Command::Notify(
                    "Copied the race's run.env lines.".to_owned(),
                ));
            }
            ui.strong("DeepRacer-on-AWS: CreateModel's trainingConfig");
            match droa_race(scenario) {
                Ok(race) => {
                    let json = serde_json::to_string_pretty(&race.json).unwrap_or_default();
                    ui.label(egui::RichText::new(&json).monospace().small());
                    for warning in &race.warnings {
                        ui.colored_label(ui.visuals().warn_fg_color, warning);
                    }
                    if ui
                        .button("Copy the JSON")
                        .on_hover_text(
                            "raceType and objectAvoidanceConfig, within DeepRacer-on-AWS's limits",
                        )
                        .clicked()
                    {
                        ui.ctx().copy_text(json);
                        commands.push(Command::Notify("Copied the race's JSON.".to_owned()));
                    }
                }
                Err(problems) => {
                    for problem in problems {
                        ui.colored_label(ui.visuals().error_fg_color, problem);
                    }
                }
            }
        });
}

fn obstacles(
    ui: &mut egui::Ui,
    obstacles: &mut Obstacles,
    placing: bool,
    commands: &mut Vec<Command>,
) {
    let kind = match obstacles.layout {
        ObstacleLayout::Fixed { .. } => 0,
        ObstacleLayout::Even => 1,
        ObstacleLayout::Random => 2,
    };
    let mut chosen = kind;
    ui.horizontal(|ui| {
        ui.selectable_value(&mut chosen, 0, "Fixed")
            .on_hover_text("OBJECT_POSITIONS: each box at a fraction of the lap, in a lane");
        ui.selectable_value(&mut chosen, 1, "Evenly spaced")
            .on_hover_text(
                "No positions and RANDOMIZE_OBSTACLE_LOCATIONS false (DRfC's template): \
             numpy.linspace(gap, L − 1 m, n), lanes alternating from the inner one",
            );
        ui.selectable_value(&mut chosen, 2, "Random").on_hover_text(
            "RANDOMIZE_OBSTACLE_LOCATIONS (DeepRacer-on-AWS's \"Randomized location\"): a new \
             layout every episode, in track order, at least the gap apart",
        );
    });
    if chosen != kind {
        obstacles.layout = match chosen {
            0 => ObstacleLayout::Fixed {
                positions: match Obstacles::default().layout {
                    ObstacleLayout::Fixed { positions } => positions,
                    _ => Vec::new(),
                },
            },
            1 => ObstacleLayout::Even,
            _ => ObstacleLayout::Random,
        };
    }
    match &mut obstacles.layout {
        ObstacleLayout::Fixed { positions } => {
            fixed_positions(ui, positions);
            obstacles.count = positions.len();
        }
        layout => {
            ui.add(egui::Slider::new(&mut obstacles.count, 1..=12).text("Boxes"))
                .on_hover_text(
                    "NUMBER_OF_OBSTACLES (DeepRacer-on-AWS allows 1–6; DRfC's template has 6)",
                );
            ui.add(
                egui::Slider::new(&mut obstacles.min_gap_pct, 0.0..=20.0)
                    .text("Least gap")
                    .suffix(" %"),
            )
            .on_hover_text(
                "MIN_DISTANCE_BETWEEN_OBSTACLES: per cent of the centre line's length, not metres \
                 (DRfC's documentation says metres; the simulator reads per cent). It is also \
                 where the first box of the even layout stands (%)",
            );
            ui.checkbox(
                &mut obstacles.shrinking_gap,
                "Shrink it at every reset, as the simulator does",
            )
            .on_hover_text(
                "A simulator bug (OBJECTS.md §4.5): it overwrites the percentage with metres \
                     at every reset and reads those as a percentage next time, so on a track \
                     shorter than 100 m the gap is p·(L/100)^k after k resets and the boxes \
                     drift towards the start line episode by episode. Episode i here is laid \
                     out after i + 1 resets, the fewest the simulator makes",
            );
            if matches!(layout, ObstacleLayout::Random) {
                ui.horizontal(|ui| {
                    ui.label("Seed");
                    ui.add(egui::DragValue::new(&mut obstacles.seed));
                })
                .response
                .on_hover_text(
                    "Each episode's layout is drawn from this seed and the episode's number, so a \
                     run repeats. The simulator's own generator is unseeded: its layouts never \
                     repeat",
                );
            }
        }
    }
    let mut placing_now = placing;
    ui.checkbox(&mut placing_now, "Place boxes by clicking the track")
        .on_hover_text(
            "Click on the road to put a box there (snapped to the nearer lane at that fraction \
             of the lap); drag a box to move it; right-click a box to remove it. An even or \
             random layout becomes the fixed one it showed",
        );
    if placing_now != placing {
        commands.push(Command::SetPlacingBoxes(placing_now));
    }
}

/// The fixed layout's entries: a fraction of the lap and a lane each, removable, and one more.
fn fixed_positions(ui: &mut egui::Ui, positions: &mut Vec<FixedObstacle>) {
    let mut remove = None;
    egui::Grid::new("fixed_boxes")
        .num_columns(3)
        .show(ui, |ui| {
            for (i, p) in positions.iter_mut().enumerate() {
                ui.add(
                    egui::Slider::new(&mut p.fraction, 0.0..=1.0)
                        .text(format!("box {i}"))
                        .fixed_decimals(3),
                )
                .on_hover_text(
                    "The fraction of the centre line from waypoint 0 in the driving direction (not \
                 from the episode's start): d = f·L, snapped to the lane there",
                );
                egui::ComboBox::from_id_salt(("lane", i))
                    .selected_text(lane_label(p.lane))
                    .width(70.0)
                    .show_ui(ui, |ui| {
                        ui.selectable_value(&mut p.lane, Lane::Inner, lane_label(Lane::Inner));
                        ui.selectable_value(&mut p.lane, Lane::Outer, lane_label(Lane::Outer));
                    })
                    .response
                    .on_hover_text(
                        "Lane code 1 inside (towards the border enclosing the smaller area), -1 \
                     outside; the simulator reads any code but -1 as inside",
                    );
                if ui
                    .small_button("Remove")
                    .on_hover_text("Take this box away")
                    .clicked()
                {
                    remove = Some(i);
                }
                ui.end_row();
            }
        });
    if let Some(i) = remove {
        positions.remove(i);
    }
    if positions.len() < MAX_OBJECTS && ui.button("Add a box").clicked() {
        let last = positions.last().map_or(0.0, |p| p.fraction);
        positions.push(FixedObstacle {
            fraction: ((last + 0.15) % 1.0 * 1000.0).round() / 1000.0,
            lane: positions.last().map_or(Lane::Inner, |p| p.lane.other()),
        });
    }
}

fn lane_label(lane: Lane) -> &'static str {
    match lane {
        Lane::Inner => "inside",
        Lane::Outer => "outside",
    }
}

fn bots(ui: &mut egui::Ui, bots: &mut Bots) {
    ui.add(egui::Slider::new(&mut bots.count, 1..=6).text("Bots"))
        .on_hover_text("NUMBER_OF_BOT_CARS (DRfC's template has 3)");
    ui.add(
        egui::Slider::new(&mut bots.speed_mps, 0.05..=4.0)
            .text("Bot speed")
            .suffix(" m/s"),
    )
    .on_hover_text(
        "BOT_CAR_SPEED: the rate of each bot's distance along the centre line, not its ground \
         speed (slower on the inner lane, faster on the outer) (m/s)",
    );
    ui.add(
        egui::Slider::new(&mut bots.min_gap_m, 0.5..=10.0)
            .text("Gap at the start")
            .suffix(" m"),
    )
    .on_hover_text(
        "MIN_DISTANCE_BETWEEN_BOT_CARS: metres of centre line (no per cent here); the first bot \
         starts this far from waypoint 0 (m)",
    );
    ui.checkbox(&mut bots.randomize, "Random start every episode")
        .on_hover_text("RANDOMIZE_BOT_CAR_LOCATIONS");
    ui.checkbox(&mut bots.lane_change, "Bots change lanes")
        .on_hover_text("IS_LANE_CHANGE");
    if bots.lane_change {
        let [mut lower, mut upper] = bots.lane_change_secs;
        ui.add(
            egui::Slider::new(&mut lower, 0.0..=20.0)
                .text("Cruise at least")
                .suffix(" s"),
        )
        .on_hover_text("LOWER_LANE_CHANGE_TIME: the least cruise between lane changes (s)");
        ui.add(
            egui::Slider::new(&mut upper, 0.0..=20.0)
                .text("Cruise at most")
                .suffix(" s"),
        )
        .on_hover_text("UPPER_LANE_CHANGE_TIME: the cruise is uniform between the two (s)");
        bots.lane_change_secs = [lower.min(upper), upper.max(lower)];
        ui.add(
            egui::Slider::new(&mut bots.lane_change_distance_m, 0.2..=5.0)
                .text("Change over")
                .suffix(" m"),
        )
        .on_hover_text(
            "LANE_CHANGE_DISTANCE: the centre line a lane change covers; it takes that distance \
             over the speed (m)",
        );
    }
    ui.add(
        egui::Slider::new(&mut bots.penalty_secs, 0.0..=10.0)
            .text("Freeze after a rear-end")
            .suffix(" s"),
    )
    .on_hover_text(
        "PENALTY_SECONDS: when a bot runs into the back of the car, every bot stops this long \
         (no penalty on the car). A car that runs into a bot's back crashes (s)",
    );
    if bots.randomize || bots.lane_change {
        ui.horizontal(|ui| {
            ui.label("Seed");
            ui.add(egui::DragValue::new(&mut bots.seed));
        })
        .response
        .on_hover_text(
            "Random starts and lane-change times are drawn from this seed and the episode's \
             number, so a run repeats (the simulator's own generator is unseeded)",
        );
    }
}
