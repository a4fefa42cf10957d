//! `reward-studio`: the desktop app with no arguments, the CLI with a subcommand.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    use clap::Parser as _;
    use reward_studio::cli::{Cli, run};

    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let Some(command) = cli.command else {
        return run_desktop_app();
    };
    match run(&command, &mut std::io::stdout().lock()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reward-studio: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn run_desktop_app() -> std::process::ExitCode {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(reward_studio::app::APP_NAME)
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 420.0]),
        ..Default::default()
    };
    match eframe::run_native(
        reward_studio::app::APP_NAME,
        options,
        Box::new(|cc| Ok(Box::new(reward_studio::RewardStudioApp::new(cc)))),
    ) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reward-studio: could not open the window: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

// The web build starts from `reward_studio::web::start`; this binary is native only.
#[cfg(target_arch = "wasm32")]
fn main() {}
