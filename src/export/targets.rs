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

/// The DRfC snapshot the tables were read from.
pub const DRFC_SOURCE: &str = "aws-deepracer-community/deepracer-for-cloud @2eb1a1f (2026-05-04), \
     defaults/template-run.env and defaults/template-system.env";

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
