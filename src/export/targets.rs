//! The keys DeepRacer for Cloud's env templates hold, with their defaults, as one table: what
//! a bundle for DRfC may write into `run.env` and `system.env` (issue 42), and what the race's
//! keys ([`crate::export::race_keys`]) are checked against.
//!
//! Taken from [`DRFC_SOURCE`]'s `defaults/template-run.env` and `defaults/template-system.env`
//! (through ../shared/TARGETS.md §1, which a test compares with this table row by row). When
//! DRfC changes its templates, this table and [`DRFC_SOURCE`] change together.
//!
//! ```
//! use reward_studio::export::targets::{drfc_run_env_key, drfc_system_env_key};
//! assert_eq!(drfc_run_env_key("DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST").unwrap().default, "0.05");
//! assert!(drfc_system_env_key("DR_WORKERS").is_some());
//! assert!(drfc_run_env_key("DR_WORKERS").is_none()); // a system.env key
//! ```

/// The snapshot, written once for both constants below.
macro_rules! drfc_snapshot {
    () => {
        "aws-deepracer-community/deepracer-for-cloud @2eb1a1f (2026-05-04)"
    };
}

/// The DRfC snapshot the tables were read from, without its files.
pub const DRFC_SNAPSHOT: &str = drfc_snapshot!();

/// The DRfC snapshot the tables were read from, and its files.
pub const DRFC_SOURCE: &str = concat!(
    drfc_snapshot!(),
    ", defaults/template-run.env and defaults/template-system.env"
);

/// One key of a DRfC env template.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrfcKey {
    pub name: &'static str,
    /// The template's value (`" "` for an empty one, as the template writes it).
    pub default: &'static str,
    /// The template has the line commented out (the key is read when set).
    pub commented_out: bool,
}

const fn key(name: &'static str, default: &'static str, commented_out: bool) -> DrfcKey {
    DrfcKey {
        name,
        default,
        commented_out,
    }
}

/// `defaults/template-run.env`, in the template's order.
pub const DRFC_RUN_ENV: &[DrfcKey] = &[
    key("DR_RUN_ID", "0", false),
    key("DR_WORLD_NAME", "reinvent_base", false),
    key("DR_RACE_TYPE", "TIME_TRIAL", false),
    key("DR_CAR_NAME", "FastCar", false),
    key("DR_CAR_BODY_SHELL_TYPE", "deepracer", false),
    key("DR_CAR_COLOR", "Red", false),
    key("DR_DISPLAY_NAME", "$DR_CAR_NAME", false),
    key("DR_RACER_NAME", "$DR_CAR_NAME", false),
    key("DR_ENABLE_DOMAIN_RANDOMIZATION", "False", false),
    key("DR_EVAL_NUMBER_OF_TRIALS", "3", false),
    key("DR_EVAL_IS_CONTINUOUS", "True", false),
    key("DR_EVAL_MAX_RESETS", "100", false),
    key("DR_EVAL_OFF_TRACK_PENALTY", "5.0", false),
    key("DR_EVAL_COLLISION_PENALTY", "5.0", false),
    key("DR_EVAL_SAVE_MP4", "False", false),
    key("DR_EVAL_CHECKPOINT", "last", false),
    key(
        "DR_EVAL_OPP_S3_MODEL_PREFIX",
        "rl-deepracer-sagemaker",
        false,
    ),
    key("DR_EVAL_OPP_CAR_BODY_SHELL_TYPE", "deepracer", false),
    key("DR_EVAL_OPP_CAR_NAME", "FasterCar", false),
    key("DR_EVAL_OPP_DISPLAY_NAME", "$DR_EVAL_OPP_CAR_NAME", false),
    key("DR_EVAL_OPP_RACER_NAME", "$DR_EVAL_OPP_CAR_NAME", false),
    key("DR_EVAL_DEBUG_REWARD", "False", false),
    key("DR_EVAL_RESET_BEHIND_DIST", "1.0", false),
    key("DR_EVAL_REVERSE_DIRECTION", "False", false),
    key("DR_EVAL_RTF", "1.0", true),
    key("DR_TRAIN_CHANGE_START_POSITION", "True", false),
    key("DR_TRAIN_REVERSE_DIRECTION", "False", false),
    key("DR_TRAIN_ALTERNATE_DRIVING_DIRECTION", "False", false),
    key("DR_TRAIN_START_POSITION_OFFSET", "0.0", false),
    key("DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST", "0.05", false),
    key("DR_TRAIN_MULTI_CONFIG", "False", false),
    key("DR_TRAIN_MIN_EVAL_TRIALS", "5", false),
    key("DR_TRAIN_BEST_MODEL_METRIC", "progress", false),
    key("DR_TRAIN_RTF", "1.0", true),
    key("DR_TRAIN_MAX_STEPS_PER_ITERATION", "10000", true),
    key("DR_LOCAL_S3_MODEL_PREFIX", "rl-deepracer-sagemaker", false),
    key("DR_LOCAL_S3_PRETRAINED", "False", false),
    key(
        "DR_LOCAL_S3_PRETRAINED_PREFIX",
        "rl-sagemaker-pretrained",
        false,
    ),
    key("DR_LOCAL_S3_PRETRAINED_CHECKPOINT", "last", false),
    key("DR_LOCAL_S3_CUSTOM_FILES_PREFIX", "custom_files", false),
    key(
        "DR_LOCAL_S3_TRAINING_PARAMS_FILE",
        "training_params.yaml",
        false,
    ),
    key(
        "DR_LOCAL_S3_EVAL_PARAMS_FILE",
        "evaluation_params.yaml",
        false,
    ),
    key(
        "DR_LOCAL_S3_MODEL_METADATA_KEY",
        "$DR_LOCAL_S3_CUSTOM_FILES_PREFIX/model_metadata.json",
        false,
    ),
    key(
        "DR_LOCAL_S3_HYPERPARAMETERS_KEY",
        "$DR_LOCAL_S3_CUSTOM_FILES_PREFIX/hyperparameters.json",
        false,
    ),
    key(
        "DR_LOCAL_S3_REWARD_KEY",
        "$DR_LOCAL_S3_CUSTOM_FILES_PREFIX/reward_function.py",
        false,
    ),
    key(
        "DR_LOCAL_S3_METRICS_PREFIX",
        "$DR_LOCAL_S3_MODEL_PREFIX/metrics",
        false,
    ),
    key("DR_UPLOAD_S3_PREFIX", "$DR_LOCAL_S3_MODEL_PREFIX-1", false),
    key("DR_OA_NUMBER_OF_OBSTACLES", "6", false),
    key("DR_OA_MIN_DISTANCE_BETWEEN_OBSTACLES", "2.0", false),
    key("DR_OA_RANDOMIZE_OBSTACLE_LOCATIONS", "False", false),
    key("DR_OA_IS_OBSTACLE_BOT_CAR", "False", false),
    key("DR_OA_OBSTACLE_TYPE", "box_obstacle", false),
    key("DR_OA_OBJECT_POSITIONS", " ", false),
    key("DR_H2B_IS_LANE_CHANGE", "False", false),
    key("DR_H2B_LOWER_LANE_CHANGE_TIME", "3.0", false),
    key("DR_H2B_UPPER_LANE_CHANGE_TIME", "5.0", false),
    key("DR_H2B_LANE_CHANGE_DISTANCE", "1.0", false),
    key("DR_H2B_NUMBER_OF_BOT_CARS", "3", false),
    key("DR_H2B_MIN_DISTANCE_BETWEEN_BOT_CARS", "2.0", false),
    key("DR_H2B_RANDOMIZE_BOT_CAR_LOCATIONS", "False", false),
    key("DR_H2B_BOT_CAR_SPEED", "0.2", false),
    key("DR_H2B_BOT_CAR_PENALTY", "5.0", false),
];

/// `defaults/template-system.env`, in the template's order.
pub const DRFC_SYSTEM_ENV: &[DrfcKey] = &[
    key("DR_CLOUD", "<CLOUD_REPLACE>", false),
    key("DR_AWS_APP_REGION", "<REGION_REPLACE>", false),
    key("DR_UPLOAD_S3_PROFILE", "default", false),
    key("DR_UPLOAD_S3_BUCKET", "<AWS_DR_BUCKET>", false),
    key("DR_LOCAL_S3_BUCKET", "bucket", false),
    key("DR_LOCAL_S3_PROFILE", "<LOCAL_PROFILE>", false),
    key("DR_GUI_ENABLE", "False", false),
    key("DR_KINESIS_STREAM_NAME", " ", false),
    key("DR_CAMERA_MAIN_ENABLE", "True", false),
    key("DR_CAMERA_SUB_ENABLE", "False", false),
    key("DR_CAMERA_KVS_ENABLE", "True", false),
    key("DR_ENABLE_EXTRA_KVS_OVERLAY", "False", false),
    key(
        "DR_SIMAPP_SOURCE",
        "awsdeepracercommunity/deepracer-simapp",
        false,
    ),
    key("DR_SIMAPP_VERSION", "<SIMAPP_VERSION_TAG>", false),
    key("DR_MINIO_IMAGE", "latest", false),
    key("DR_ANALYSIS_IMAGE", "cpu", false),
    key("DR_WORKERS", "1", false),
    key("DR_ROBOMAKER_MOUNT_LOGS", "False", false),
    key("DR_ROBOMAKER_MOUNT_SIMAPP_DIR", " ", true),
    key(
        "DR_ROBOMAKER_MOUNT_SCRIPTS_DIR",
        "${DR_DIR}/data/scripts",
        true,
    ),
    key("DR_CLOUD_WATCH_ENABLE", "False", false),
    key("DR_CLOUD_WATCH_LOG_STREAM_PREFIX", " ", false),
    key("DR_DOCKER_STYLE", "<DOCKER_STYLE>", false),
    key("DR_HOST_X", "False", false),
    key("DR_WEBVIEWER_PORT", "8100", false),
    key("DR_QUIET_ACTIVATE", "False", false),
    key("DR_DISPLAY", ":99", true),
    key("DR_REMOTE_MINIO_URL", "http://mynas:9000", true),
    key("DR_ROBOMAKER_CUDA_DEVICES", "0", true),
    key("DR_SAGEMAKER_CUDA_DEVICES", "0", true),
    key("DR_EXPERIMENT_NAME", " ", true),
    key("DR_TELEGRAF_HOST", "telegraf", true),
    key("DR_TELEGRAF_PORT", "8092", true),
    key("DR_DROA_URL", "https://xxxx.cloudfront.net", true),
    key("DR_DROA_USERNAME", "user@example.com", true),
];

/// The `run.env` template's key `name`, if it has one.
pub fn drfc_run_env_key(name: &str) -> Option<&'static DrfcKey> {
    DRFC_RUN_ENV.iter().find(|k| k.name == name)
}

/// The `system.env` template's key `name`, if it has one.
pub fn drfc_system_env_key(name: &str) -> Option<&'static DrfcKey> {
    DRFC_SYSTEM_ENV.iter().find(|k| k.name == name)
}

/// The DeepRacer-on-AWS snapshot the `CreateModel` limits below were read from.
pub const DROA_SOURCE: &str = "aws-solutions/deepracer-on-aws @61af778 (v1.2.5), the Smithy API \
     model under source/libs/model/src/main/smithy/ (operations/create-model.smithy, \
     types/model.smithy, types/race.smithy, types/tracks.smithy, types/common.smithy)";

/// The limits of DeepRacer-on-AWS's `CreateModel` that a bundle can break, each with the
/// shape that holds it (TARGETS.md §2). The race's own (boxes, positions) are
/// [`crate::export::race_keys`]'s.
pub mod droa {
    /// `ModelName`: length 1–64, `^[a-zA-Z0-9-]+$`.
    pub const NAME_MAX_CHARS: usize = 64;
    /// `ModelDescription`: length 1–255, `^[a-zA-Z0-9- ]+$`.
    pub const DESCRIPTION_MAX_CHARS: usize = 255;
    /// `RewardFunctionCode`: length 1–140,000 characters.
    pub const REWARD_MAX_CHARS: usize = 140_000;
    /// `ContinuousSpeedValue`: 0.5–4 m/s, both ends of a continuous speed range.
    pub const CONTINUOUS_SPEED_MPS: (f64, f64) = (0.5, 4.0);
    /// `ContinuousSteeringAngleLow` −30–0°, `ContinuousSteeringAngleHigh` 0–30°.
    pub const CONTINUOUS_STEERING_LOW_DEG: (f64, f64) = (-30.0, 0.0);
    pub const CONTINUOUS_STEERING_HIGH_DEG: (f64, f64) = (0.0, 30.0);
    /// `DiscreteActionSpace`: 2–30 actions.
    pub const DISCRETE_ACTIONS: (usize, usize) = (2, 30);
    /// `DiscreteSpeed` 0.1–4 m/s, `DiscreteSteeringAngle` −30–30°.
    pub const DISCRETE_SPEED_MPS: (f64, f64) = (0.1, 4.0);
    pub const DISCRETE_STEERING_DEG: (f64, f64) = (-30.0, 30.0);
    /// `Hyperparameters.num_epochs`: 3–10.
    pub const NUM_EPOCHS: (usize, usize) = (3, 10);
    /// `Hyperparameters.lr`: 1e-8–0.001.
    pub const LR: (f64, f64) = (1e-8, 0.001);
    /// `Hyperparameters.num_episodes_between_training`: 1–100.
    pub const EPISODES_BETWEEN_TRAINING: (usize, usize) = (1, 100);
    /// `Hyperparameters`' members a PPO model sends (all but `sac_alpha`, SAC's).
    pub const PPO_HYPERPARAMETERS: &[&str] = &[
        "batch_size",
        "num_epochs",
        "stack_size",
        "lr",
        "beta_entropy",
        "e_greedy_value",
        "epsilon_steps",
        "discount_factor",
        "loss_type",
        "num_episodes_between_training",
        "exploration_type",
    ];
    /// `TrackId`: the tracks DeepRacer-on-AWS trains on (62), in the API model's order.
    pub const TRACK_IDS: &[&str] = &[
        "reInvent2019_wide",
        "2022_april_open",
        "2022_april_pro",
        "Austin",
        "Singapore",
        "Singapore_building",
        "Vegas_track",
        "AmericasGeneratedInclStart",
        "dubai_pro",
        "dubai_open",
        "Bowtie_track",
        "2022_june_open",
        "2022_june_pro",
        "Spain_track",
        "jyllandsringen_pro",
        "jyllandsringen_open",
        "Mexico_track",
        "Belille",
        "2022_july_open",
        "2022_july_pro",
        "New_York_Track",
        "Monaco",
        "Monaco_building",
        "red_star_open",
        "red_star_pro",
        "2024_reinvent_champ",
        "FS_June2020",
        "arctic_open",
        "arctic_pro",
        "2022_october_open",
        "2022_october_pro",
        "2022_august_pro",
        "2022_august_open",
        "hamption_open",
        "hamption_pro",
        "Tokyo_Training_track",
        "thunder_hill_pro",
        "thunder_hill_open",
        "Virtual_May19_Train_track",
        "Oval_track",
        "morgan_open",
        "morgan_pro",
        "penbay_open",
        "penbay_pro",
        "reinvent_base",
        "2022_reinvent_champ",
        "2022_summit_speedway",
        "July_2020",
        "2022_september_open",
        "2022_september_pro",
        "2022_march_open",
        "2022_march_pro",
        "2022_may_open",
        "2022_may_pro",
        "China_track",
        "reInvent2019_track",
        "LGSWide",
        "Aragon",
        "Canada_Training",
        "caecer_loop",
        "caecer_gp",
        "Albert",
    ];
}

/// DRfC's `defaults/hyperparameters.json` (TARGETS.md §1), as JSON values: what a bundle's
/// `hyperparameters.json` holds, ours replacing the seven the preview trains with.
pub const DRFC_HYPERPARAMETERS: &[(&str, &str)] = &[
    ("batch_size", "64"),
    ("beta_entropy", "0.01"),
    ("discount_factor", "0.99"),
    ("e_greedy_value", "0.05"),
    ("epsilon_steps", "10000"),
    ("exploration_type", "\"categorical\""),
    ("loss_type", "\"huber\""),
    ("lr", "0.0003"),
    ("num_episodes_between_training", "20"),
    ("num_epochs", "5"),
    ("stack_size", "1"),
    ("term_cond_avg_score", "350.0"),
    ("term_cond_max_episodes", "1000"),
    ("sac_alpha", "0.2"),
];
