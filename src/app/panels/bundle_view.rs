//! The "Train for real" window: the training the app describes, handed to DeepRacer for
//! Cloud (an experiment folder as a `.zip`) or DeepRacer-on-AWS (its `CreateModel` JSON and
//! files), every value it writes shown, each warning under the input that raised it.

use crate::app::command::Command;
use crate::export::bundle::{
    Bundle, BundleError, BundleRequest, BundleSettings, Camera, Finding, Input,
    MAX_STEPS_PER_ITERATION, Target, steps_per_iteration,
};

/// What the window shows: the request the state makes (or why none), and its bundle.
pub struct BundleView<'a> {
    pub settings: &'a BundleSettings,
    pub request: &'a Result<BundleRequest, String>,
    pub built: Option<&'a Result<Bundle, BundleError>>,
}

pub fn window(ctx: &egui::Context, view: &BundleView<'_>, commands: &mut Vec<Command>) {
    let mut open = true;
    egui::Window::new("Train for real")
        .open(&mut open)
        .default_size([640.0, 720.0])
        .vscroll(true)
        .show(ctx, |ui| body(ui, view, commands));
    if !open {
        commands.push(Command::SetShowBundle(false));
    }
}

fn body(ui: &mut egui::Ui, view: &BundleView<'_>, commands: &mut Vec<Command>) {
    let settings = view.settings;
    let set = |commands: &mut Vec<Command>, change: &dyn Fn(&mut BundleSettings)| {
        let mut next = settings.clone();
        change(&mut next);
        commands.push(Command::SetBundle(next));
    };
    ui.label(
        egui::RichText::new(
            "Everything this preview trains with — track, reward, action space, PPO's \
             hyperparameters, the race — written as the real trainer reads it. Nothing is \
             typed twice.",
        )
        .small()
        .weak(),
    );
    ui.horizontal(|ui| {
        ui.label("Trainer");
        for (target, label, hint) in [
            (
                Target::Drfc,
                "DeepRacer for Cloud",
                "An experiment folder: run.env, the system.env lines, custom_files/ and a \
                 README with the commands",
            ),
            (
                Target::Droa,
                "DeepRacer-on-AWS",
                "The body of its CreateModel request (create_model.json) and the same files",
            ),
        ] {
            if ui
                .radio(settings.target == target, label)
                .on_hover_text(hint)
                .clicked()
            {
                set(commands, &|s| s.target = target);
            }
        }
    });
    let request = match view.request {
        Ok(request) => request,
        Err(why) => {
            ui.colored_label(ui.visuals().error_fg_color, why);
            return;
        }
    };
    let (warnings, problems): (&[Finding], &[Finding]) = match view.built {
        Some(Ok(bundle)) => (&bundle.warnings, &[]),
        Some(Err(e)) => (&[], &e.problems),
        None => (&[], &[]),
    };
    let findings = |ui: &mut egui::Ui, input: Input| {
        for p in problems.iter().filter(|p| p.input == input) {
            ui.colored_label(ui.visuals().error_fg_color, format!("Refused: {p}"));
        }
        for w in warnings.iter().filter(|w| w.input == input) {
            ui.colored_label(ui.visuals().warn_fg_color, format!("Warning: {w}"));
        }
    };
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("Name");
        let mut name = settings.name.clone();
        let edit = ui
            .add(
                egui::TextEdit::singleline(&mut name)
                    .hint_text(&request.name)
                    .desired_width(260.0),
            )
            .on_hover_text(
                "The experiment's folder and model prefix (DRfC), the model's name \
                 (DeepRacer-on-AWS): letters, digits and hyphens, 1–64. Empty: made from the \
                 reward and the track",
            );
        if edit.changed() {
            set(commands, &|s| s.name = name.clone());
        }
    });
    findings(ui, Input::Name);
    ui.label(format!(
        "Track: {} ({}), driven {}",
        request.track.display_name(),
        request.track.file_stem,
        if request.reversed {
            "against its route file"
        } else {
            "as its route file runs"
        }
    ));
    findings(ui, Input::Track);
    ui.label(format!(
        "Reward: {} ({} characters)",
        request.reward_origin,
        request.reward.chars().count()
    ));
    findings(ui, Input::Reward);
    ui.label(format!("Action space: {}", request.action_space.summary()));
    findings(ui, Input::ActionSpace);
    ui.horizontal(|ui| {
        ui.label("Sensors");
        for (camera, label) in [
            (Camera::FrontFacing, "front camera"),
            (Camera::Stereo, "stereo cameras"),
        ] {
            if ui
                .radio(settings.sensors.camera == camera, label)
                .on_hover_text(
                    "model_metadata.json's sensor: FRONT_FACING_CAMERA or STEREO_CAMERAS",
                )
                .clicked()
            {
                set(commands, &|s| s.sensors.camera = camera);
            }
        }
        let mut lidar = settings.sensors.lidar;
        if ui
            .checkbox(&mut lidar, "LiDAR")
            .on_hover_text("Adds LIDAR to the sensors: it sees what comes from behind")
            .changed()
        {
            set(commands, &|s| s.sensors.lidar = lidar);
        }
    });
    findings(ui, Input::Sensors);
    let h = &request.hyperparameters;
    ui.label(format!(
        "PPO (the Trained driver's settings): {} episodes between training, batch {}, {} \
         epochs, lr {}, entropy {}, discount {}",
        h.num_episodes_between_training,
        h.batch_size,
        h.num_epochs,
        h.lr,
        h.beta_entropy,
        h.discount_factor
    ))
    .on_hover_text("Change them in the Trained driver's panel");
    ui.label(
        egui::RichText::new(format!(
            "About {} steps an iteration when every episode is a lap at the action space's \
             mean speed (SageMaker stops an iteration at {MAX_STEPS_PER_ITERATION})",
            steps_per_iteration(request)
        ))
        .small()
        .weak(),
    );
    findings(ui, Input::Hyperparameters);
    ui.label(format!("Race: {}", request.scenario.race_type().code()));
    findings(ui, Input::Race);
    if settings.target == Target::Drfc {
        ui.horizontal(|ui| {
            ui.label("Workers");
            let mut workers = settings.workers;
            if ui
                .add(egui::DragValue::new(&mut workers).range(1..=100))
                .on_hover_text(
                    "DR_WORKERS: RoboMaker workers sharing an iteration's episodes; \
                     DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST = workers / episodes keeps \
                     (episodes / workers) × advance = 1",
                )
                .changed()
            {
                set(commands, &|s| s.workers = workers);
            }
        });
        findings(ui, Input::Workers);
    }
    ui.horizontal(|ui| {
        ui.label("Training time");
        let mut minutes = settings.minutes;
        if ui
            .add(
                egui::DragValue::new(&mut minutes)
                    .range(1..=1440)
                    .suffix(" min"),
            )
            .on_hover_text(
                "DeepRacer-on-AWS's maxTimeInMinutes; for DRfC, when the README says to stop \
                 (dr-stop-training)",
            )
            .changed()
        {
            set(commands, &|s| s.minutes = minutes);
        }
    });
    findings(ui, Input::Minutes);
    ui.separator();
    match view.built {
        None => {
            ui.spinner();
        }
        Some(Err(e)) => {
            ui.colored_label(
                ui.visuals().error_fg_color,
                format!(
                    "{} cannot take this training: {} refusal(s) above.",
                    e.target.label(),
                    e.problems.len()
                ),
            );
        }
        Some(Ok(bundle)) => downloads(ui, bundle, commands),
    }
}

fn downloads(ui: &mut egui::Ui, bundle: &Bundle, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let zip_name = bundle.zip_name();
        if ui
            .button(format!("Download {zip_name}"))
            .on_hover_text(match bundle.target {
                Target::Drfc => {
                    "Unzip it into your DRfC's experiments/ folder; its README has the commands"
                }
                Target::Droa => "create_model.json, custom_files/ and a README",
            })
            .clicked()
        {
            match bundle.zip() {
                Ok(bytes) => commands.push(Command::DownloadBytes {
                    file: zip_name.clone(),
                    bytes,
                }),
                Err(e) => commands.push(Command::Notify(e)),
            }
        }
        if ui
            .button("Copy link to these settings")
            .on_hover_text(
                "A link to this design, track and race with the window's settings and PPO's \
                 hyperparameters: opening it opens this window on the same bundle",
            )
            .clicked()
        {
            commands.push(Command::CopyBundleLink);
        }
        if let (Target::Droa, Some(text)) = (bundle.target, bundle.file("create_model.json"))
            && ui
                .button("Download create_model.json")
                .on_hover_text("The body of POST /models")
                .clicked()
        {
            commands.push(Command::Download {
                file: "create_model.json".to_owned(),
                text: text.to_owned(),
            });
        }
    });
    ui.label(
        egui::RichText::new(format!(
            "{} value(s) written, in {} file(s):",
            bundle.values.len(),
            bundle.files.len()
        ))
        .strong(),
    );
    egui::Grid::new("bundle_values")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            for value in &bundle.values {
                ui.label(egui::RichText::new(value.file).small().weak());
                let key = ui.label(egui::RichText::new(&value.key).monospace());
                if !value.note.is_empty() {
                    key.on_hover_text(&value.note);
                }
                ui.label(egui::RichText::new(&value.value).monospace());
                ui.end_row();
            }
        });
}
