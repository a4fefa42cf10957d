//! Share links: the design (or the Python reward in use), the action space and the track in a
//! URL fragment.
//!
//! A fragment is `rs<version>.<payload>`: the payload is the state as JSON, zlib-compressed
//! (its Adler-32 checksum catches a damaged link) and base64url-encoded without padding.
//! Version 1 is the first; version 2 adds the Python file, version 3 the race (boxes or bots on
//! the track), version 4 the training handed to a real trainer (the "Train for real" window's
//! settings and PPO's hyperparameters). A link is written in the oldest version that holds it (a time trial without a
//! Python file is still version 1), so older apps open what they can show. Every later version keeps reading the older ones, and
//! a link from a newer Reward Studio fails with a message saying so, never silently.
//!
//! ```
//! use reward_studio::export::share::{self, SharedState};
//! let state = SharedState::builtin("reinvent_base", "paper");
//! let fragment = share::encode(&state);
//! assert!(fragment.starts_with("rs1."));
//! assert_eq!(share::decode(&fragment).unwrap(), state);
//! assert!(share::decode("rs1.AAAA").is_err());
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::objects::{Race, RaceType};
use crate::export::bundle::BundleSettings;
use crate::reward::{Design, PythonSource};
use crate::track::catalog;
use crate::track::file as track_file;
use crate::track::source::TrackSource;
use crate::train::ppo::Hyperparameters;

pub const LINK_VERSION: u32 = 4;
const PREFIX: &str = "rs";
/// A link never inflates to more than this (a drawn track of 500 points is ~30 kB).
const MAX_JSON_BYTES: usize = 8 << 20;

/// Everything a link restores.
#[derive(Clone, Debug, PartialEq)]
pub struct SharedState {
    pub design: Design,
    pub action_space: ActionSpace,
    pub track: TrackSource,
    /// Driven the other way (`REVERSE_DIR`).
    pub reverse: bool,
    pub drop_duplicate_waypoints: bool,
    /// The Python file that is the reward, when it is (version 2).
    pub python: Option<PythonSource>,
    /// The race: its type and the settings of its boxes and bots (version 3; a time trial
    /// in older links).
    pub race: Race,
    /// The training handed to a real trainer, when the link is the "Train for real" window's
    /// (version 4).
    pub training: Option<SharedTraining>,
}

/// What a "Train for real" link adds: the window's settings and PPO's hyperparameters, so that
/// it opens on the same bundle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedTraining {
    pub bundle: BundleSettings,
    pub hyperparameters: Hyperparameters,
}

impl SharedState {
    /// A built-in track and a preset, with the default action space (panics on an unknown
    /// preset: for tests and examples).
    pub fn builtin(stem: &str, preset: &str) -> Self {
        Self {
            design: crate::reward::presets::preset(preset).expect("a known preset"),
            action_space: ActionSpace::default(),
            track: TrackSource::Builtin {
                stem: stem.to_owned(),
            },
            reverse: false,
            drop_duplicate_waypoints: false,
            python: None,
            race: Race::default(),
            training: None,
        }
    }
}

/// The wire form of versions 1 to 3 (2 adds `python`, 3 `race`). The design travels as its own
/// versioned document, so the design loader's checks (and its migrations, later) apply.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkV1 {
    design: serde_json::Value,
    action_space: ActionSpace,
    track: TrackSource,
    #[serde(default)]
    reverse: bool,
    #[serde(default)]
    drop_duplicate_waypoints: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    python: Option<LinkPython>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    race: Option<Race>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    training: Option<SharedTraining>,
}

/// A link's Python file: its name and text only. Whatever origin the sender's file had, a
/// link's file is from elsewhere to whoever opens it ([`PythonSource::foreign`]).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkPython {
    file_name: String,
    code: String,
}

/// Where a link's Python file comes from, as the app says it.
pub const FROM_A_LINK: &str = "a link";

/// Why a link does not restore.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkError {
    /// Not `rs<n>.…` at all.
    NotALink,
    /// Made by a newer Reward Studio.
    NewerVersion(u32),
    /// Cut short or changed: base64, zlib or its checksum fails.
    Damaged(String),
    /// The JSON inside is not a version-1 link (serde names the field).
    Json(String),
    /// The design inside does not load (its error names the field).
    Design(crate::reward::design::DesignError),
    /// A field holds a value the app cannot use; `field` names it.
    Invalid { field: String, why: String },
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "link: ")?;
        match self {
            Self::NotALink => write!(f, "not a Reward Studio link (expected #rs1.…)"),
            Self::NewerVersion(v) => write!(
                f,
                "made by a newer Reward Studio (link format {v}; this one reads up to \
                 {LINK_VERSION}); update the app"
            ),
            Self::Damaged(why) => write!(f, "the link is cut short or damaged ({why})"),
            Self::Json(why) => write!(f, "not a valid link: {why}"),
            Self::Design(e) => e.fmt(f),
            Self::Invalid { field, why } => write!(f, "{field}: {why}"),
        }
    }
}

impl std::error::Error for LinkError {}

/// The fragment (without `#`) for `state`.
pub fn encode(state: &SharedState) -> String {
    let wire = LinkV1 {
        design: serde_json::to_value(&state.design).expect("a design serialises"),
        action_space: state.action_space.clone(),
        track: state.track.clone(),
        reverse: state.reverse,
        drop_duplicate_waypoints: state.drop_duplicate_waypoints,
        python: state.python.as_ref().map(|p| LinkPython {
            file_name: p.file_name.clone(),
            code: p.code.clone(),
        }),
        race: (state.race.race_type != RaceType::TimeTrial).then(|| state.race.clone()),
        training: state.training.clone(),
    };
    let version = if wire.training.is_some() {
        4
    } else if wire.race.is_some() {
        3
    } else if state.python.is_some() {
        2
    } else {
        1
    };
    let json = serde_json::to_vec(&wire).expect("a link serialises");
    fragment_of_json(version, &json)
}

/// The wire layer of a link: `rs<version>.` and the JSON, zlib-compressed and base64url-encoded.
/// [`encode`] writes a state's JSON with it; tests write any JSON.
///
/// ```
/// use reward_studio::export::share;
/// let fragment = share::fragment_of_json(1, b"{}");
/// assert_eq!(share::json_of_fragment(&fragment).unwrap(), (1, b"{}".to_vec()));
/// ```
pub fn fragment_of_json(version: u32, json: &[u8]) -> String {
    let compressed = miniz_oxide::deflate::compress_to_vec_zlib(json, 9);
    format!("{PREFIX}{version}.{}", base64url_encode(&compressed))
}

/// The version and the JSON of a link — a whole URL, or its fragment with or without the `#` —
/// unchecked: what [`decode`] reads before it checks every field.
pub fn json_of_fragment(link: &str) -> Result<(u32, Vec<u8>), LinkError> {
    let fragment = link.rsplit_once('#').map_or(link, |(_, f)| f).trim();
    let (tag, payload) = fragment.split_once('.').ok_or(LinkError::NotALink)?;
    let version: u32 = tag
        .strip_prefix(PREFIX)
        .and_then(|v| v.parse().ok())
        .ok_or(LinkError::NotALink)?;
    if version == 0 {
        return Err(LinkError::NotALink);
    }
    if version > LINK_VERSION {
        return Err(LinkError::NewerVersion(version));
    }
    let compressed = base64url_decode(payload).map_err(LinkError::Damaged)?;
    let json = miniz_oxide::inflate::decompress_to_vec_zlib_with_limit(&compressed, MAX_JSON_BYTES)
        .map_err(|e| LinkError::Damaged(format!("zlib: {:?}", e.status)))?;
    Ok((version, json))
}

/// The state of a link — a whole URL, or its fragment with or without the `#` — every field
/// checked.
pub fn decode(link: &str) -> Result<SharedState, LinkError> {
    let (_, json) = json_of_fragment(link)?;
    let wire: LinkV1 = serde_json::from_slice(&json).map_err(|e| LinkError::Json(e.to_string()))?;
    let invalid = |field: &str, why: String| LinkError::Invalid {
        field: field.to_owned(),
        why,
    };
    let design =
        Design::from_json("design", &wire.design.to_string()).map_err(LinkError::Design)?;
    wire.action_space
        .validate()
        .map_err(|why| invalid("action_space", why.to_string()))?;
    match &wire.track {
        TrackSource::Builtin { stem } => {
            if catalog::find(stem).is_none() {
                return Err(invalid(
                    "track.stem",
                    format!("there is no built-in track {stem:?}"),
                ));
            }
        }
        TrackSource::Drawn { drawn } => {
            drawn
                .polylines()
                .and_then(|lines| lines.into_track())
                .map_err(|e| invalid("track.drawn", e.to_string()))?;
        }
        TrackSource::File { name, json } => {
            track_file::load(name, json.as_bytes())
                .map_err(|e| invalid("track.json", e.to_string()))?;
        }
    }
    let race = wire.race.unwrap_or_default();
    race.validate()
        .map_err(|(field, why)| invalid(&format!("race.{field}"), why))?;
    if let Some(training) = &wire.training {
        training
            .hyperparameters
            .validate()
            .map_err(|why| invalid("training.hyperparameters", why.to_string()))?;
        let bundle = &training.bundle;
        if bundle.name.chars().count() > crate::export::targets::droa::NAME_MAX_CHARS {
            return Err(invalid(
                "training.bundle.name",
                "longer than 64 characters".to_owned(),
            ));
        }
        if !(1..=100).contains(&bundle.workers) {
            return Err(invalid(
                "training.bundle.workers",
                format!("{} is not 1 to 100", bundle.workers),
            ));
        }
        if bundle.minutes == 0 {
            return Err(invalid("training.bundle.minutes", "0 minutes".to_owned()));
        }
    }
    Ok(SharedState {
        training: wire.training,
        race,
        design,
        action_space: wire.action_space,
        track: wire.track,
        reverse: wire.reverse,
        drop_duplicate_waypoints: wire.drop_duplicate_waypoints,
        python: wire
            .python
            .map(|p| PythonSource::foreign(p.file_name, p.code, FROM_A_LINK)),
    })
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// RFC 4648 §5 base64url, no padding (safe in a URL fragment as it is).
fn base64url_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..=chunk.len() {
            out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
        }
    }
    out
}

fn base64url_decode(text: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (i, c) in text.bytes().enumerate() {
        let v = ALPHABET
            .iter()
            .position(|a| *a == c)
            .ok_or_else(|| format!("character {i} ({:?}) is not base64url", c as char))?;
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("the length is not that of base64url".to_owned());
    }
    // Canonical only: the unused low bits of the last character are zero.
    if acc != 0 {
        return Err("the last character is not canonical base64url".to_owned());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deepracer::action_space::ActionSpace;
    use crate::reward::presets::PRESETS;
    use crate::track::drawn::DrawnTrack;

    fn drawn_state() -> SharedState {
        let mut drawn = DrawnTrack {
            name: "Kidney".to_owned(),
            ..DrawnTrack::default()
        };
        for (x, y) in [(0.0, 0.0), (8.0, 0.0), (10.0, 4.0), (7.0, 6.0), (4.0, 4.5)] {
            drawn.push(x, y);
        }
        drawn.controls[2].width_m = Some(1.1);
        SharedState {
            track: TrackSource::Drawn { drawn },
            reverse: true,
            ..SharedState::builtin("reinvent_base", "paper")
        }
    }

    #[test]
    fn every_preset_and_a_drawn_track_round_trip() {
        for preset in PRESETS {
            let mut state = SharedState::builtin("2022_april_open_cw", preset.name);
            state.action_space = ActionSpace::discrete_grid(30.0, 3, 2.0, 2);
            assert_eq!(decode(&encode(&state)).unwrap(), state, "{}", preset.name);
        }
        let state = drawn_state();
        let fragment = encode(&state);
        assert_eq!(decode(&format!("#{fragment}")).unwrap(), state);
        let url = format!("https://example.org/studio/#{fragment}");
        assert_eq!(decode(&url).unwrap(), state);
        // A drawn track travels as its control points: the link stays short.
        assert!(fragment.len() < 2000, "{}", fragment.len());
    }

    #[test]
    fn a_race_travels_as_version_3_and_a_bad_one_names_its_field() {
        use crate::deepracer::objects::{ObstacleLayout, RaceType};
        let mut state = SharedState::builtin("reinvent_base", "paper");
        state.race.race_type = RaceType::HeadToBot;
        state.race.bots.lane_change = true;
        let fragment = encode(&state);
        assert!(fragment.starts_with("rs3."));
        assert_eq!(decode(&fragment).unwrap(), state);
        // A time trial keeps its settings out of the link, which stays version 1.
        state.race.race_type = RaceType::TimeTrial;
        assert!(encode(&state).starts_with("rs1."));
        // A box past the end of the lap is refused, by name.
        state.race.race_type = RaceType::ObjectAvoidance;
        state.race.obstacles.layout = ObstacleLayout::Fixed {
            positions: vec![crate::deepracer::objects::FixedObstacle {
                fraction: 1.5,
                lane: crate::deepracer::objects::Lane::Inner,
            }],
        };
        let error = decode(&encode(&state)).unwrap_err().to_string();
        assert!(error.contains("race.obstacles.layout.positions"), "{error}");
    }

    #[test]
    fn a_loaded_track_file_round_trips() {
        let track = catalog::find("Oval_track").unwrap().load().unwrap();
        let state = SharedState {
            track: TrackSource::File {
                name: "oval.json".to_owned(),
                json: track_file::to_json("My oval", &track),
            },
            ..SharedState::builtin("reinvent_base", "centerline")
        };
        assert_eq!(decode(&encode(&state)).unwrap(), state);
    }

    #[test]
    fn a_truncated_or_corrupted_link_is_an_error_not_a_panic() {
        let fragment = encode(&drawn_state());
        for cut in 0..fragment.len() {
            assert!(decode(&fragment[..cut]).is_err(), "cut at {cut}");
        }
        // Every single-character change in the payload is caught (zlib's checksum) or is
        // harmless: the padding bits after deflate's last block are not read, so a change
        // there decodes to the very state that was encoded.
        let payload_start = fragment.find('.').unwrap() + 1;
        let state = drawn_state();
        for i in payload_start..fragment.len() {
            let mut bytes = fragment.clone().into_bytes();
            bytes[i] = if bytes[i] == b'A' { b'B' } else { b'A' };
            let changed = String::from_utf8(bytes).unwrap();
            match decode(&changed) {
                Err(_) => {}
                Ok(decoded) => assert_eq!(decoded, state, "change at {i}"),
            }
        }
        assert_eq!(decode("hello"), Err(LinkError::NotALink));
        assert_eq!(decode("rs0.AAAA"), Err(LinkError::NotALink));
        assert!(
            decode("rs1.a*b")
                .unwrap_err()
                .to_string()
                .contains("not base64url")
        );
    }

    /// A link made by the first version (`rs1`, Reward Studio 0.1.0). It must keep opening to the same state in
    /// every later version: change the format by adding a version, never by editing this.
    const LINK_MADE_BY_VERSION_1: &str = "rs1.eNp9VEtu2zAQvYrAVYw6qdTESWCgqwLdtIsi26YVGHEkEZZIgaLsOLb3XRe5SBeFu_YBfIiepDOkLMsfdGNTw_m8efOGCyaglpli4wV70kaAqekIij8VINg45UUNQ1Zyk0kVl2wcXoWjIZuBzHLLxtFVuBqyBJQFU0gF52KPfBsz5bYxznUmldAzNn6HF6k2JUc3ZmDGjbisbSOkvmzhDVkOXEiVnaugG1tLAfGUFw0QRERY57zCM7O5gTrXhcAU3TkWgIki7OUYnuIlRVUYbDBCaQtICHsI3gezuNqst69fjM4wTf32Yvv6OXgTbH8P8HcW15v1xd8fPyeb9XL7uv2zxM8oQANeUc8w8G7TzRq-k-P213IaW-QVrHObLgfBhas7DB7ZB11WupYWggdHR_CxUYmVWj2yAeLSaWoNTybERqKVkHSFODv7cE-SNQ1y5Fl18wsjbLRq2zjg07tCVctCO0nwosp5y-gTWO7jw6hzCveaSOUziPYTHTLuBRMRyaUWRKtzQWy7uUdEeaOkJY5LsAiIHU-khqxEfTmgjkg67NG79LUFME4cESGdQqETaee7FG11JIeRr-E-_3_ThIdpRqu-fHBIvlEy76NagLFvwJkYbQU3p_PIeFnyHsXvqGLOizTekTM6oa3Vt29q4lA4IXvCDaRgQCUQ1xXQJKquL_ddJ7xwNOCanpBsoYoTXVsvKPr3SQ9XbdUnpYN-TTWO2tutHzxXWE9ZyQtaQCf3HrJDFFN8fZyOsfCLzF742W1PeWK1IYD3pys9wkSYibtdQSJ44vRi5w4NrgqOpdENyazH0oIVxLiTeY6IerS40cZcZQX4Eq3v5bV7Pbw3nalst5MTnCHWE4bP6O3y_2hvn5dPUiiY4wUBMrpACF8X7LldniGbt6fVsLXen7VGe-cbx6YUNvc7F3VOd53PbS_0phc5Wn3rxYZXd7dEDk-ocWeIRtScAZoPdHMQRlexaKpCJtyi6Pm80tItqtfKP2YbHIY";

    #[test]
    fn a_version_1_link_keeps_opening() {
        let mut state = SharedState::builtin("reinvent_base", "paper");
        state.track = drawn_state().track;
        assert_eq!(decode(LINK_MADE_BY_VERSION_1).unwrap(), state);
    }

    #[test]
    fn a_newer_link_says_so() {
        let e = decode("rs5.eJyrrgUAAXUA-Q").unwrap_err();
        assert_eq!(e, LinkError::NewerVersion(5));
        assert_eq!(
            e.to_string(),
            "link: made by a newer Reward Studio (link format 5; this one reads up to 4); update the app"
        );
    }

    #[test]
    fn a_train_for_real_link_carries_its_settings_in_version_4() {
        let mut state = SharedState::builtin("reinvent_base", "paper");
        let training = SharedTraining {
            bundle: BundleSettings {
                target: crate::export::bundle::Target::Droa,
                name: "my-model".to_owned(),
                workers: 3,
                minutes: 120,
                ..BundleSettings::default()
            },
            hyperparameters: Hyperparameters {
                num_epochs: 3,
                ..Hyperparameters::default()
            },
        };
        state.training = Some(training.clone());
        let fragment = encode(&state);
        assert!(fragment.starts_with("rs4."), "{fragment}");
        assert_eq!(decode(&fragment).unwrap(), state);
        // Without it, the same state is a version 1 link still.
        state.training = None;
        assert!(encode(&state).starts_with("rs1."));
        // Its fields are checked as the rest are.
        let mut bad = training;
        bad.bundle.workers = 0;
        state.training = Some(bad);
        let e = decode(&encode(&state)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "link: training.bundle.workers: 0 is not 1 to 100"
        );
    }

    #[test]
    fn a_python_reward_travels_compressed_in_a_version_2_link() {
        let code = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/rewards/akielbowicz-RatesModel-L1.py"
        ))
        .unwrap();
        let code = code.as_str();
        let mut state = SharedState::builtin("reinvent_base", "paper");
        state.python = Some(PythonSource::new("akielbowicz-RatesModel-L1.py", code));
        let fragment = encode(&state);
        assert!(fragment.starts_with("rs2."), "{fragment}");
        // The file comes back, from elsewhere: whoever opens the link did not write it.
        let decoded = decode(&fragment).unwrap();
        let python = decoded.python.clone().unwrap();
        assert!(python.same_file(state.python.as_ref().unwrap()));
        assert_eq!(
            python.origin,
            crate::reward::CodeOrigin::Foreign {
                from: FROM_A_LINK.to_owned()
            }
        );
        assert_eq!(
            SharedState {
                python: None,
                ..decoded
            },
            SharedState {
                python: None,
                ..state.clone()
            }
        );
        // A link cannot say its file is the user's own: the field is refused.
        let json = serde_json::json!({
            "design": serde_json::to_value(&state.design).unwrap(),
            "action_space": state.action_space,
            "track": state.track,
            "python": {"file_name": "a.py", "code": "x = 1", "origin": "own"},
        });
        let forged = fragment_of_json(2, json.to_string().as_bytes());
        let error = decode(&forged).unwrap_err().to_string();
        assert!(error.contains("unknown field `origin`"), "{error}");
        // The code is compressed: the link is shorter than the file and the design together.
        let without = encode(&SharedState::builtin("reinvent_base", "paper"));
        assert!(fragment.starts_with("rs2.") && without.starts_with("rs1."));
        assert!(
            fragment.len() - without.len() < code.len(),
            "{} vs {}",
            fragment.len(),
            code.len()
        );
    }

    #[test]
    fn a_bad_field_is_named() {
        let relink = |edit: &dyn Fn(&mut serde_json::Value)| {
            let fragment = encode(&drawn_state());
            let payload = fragment.split_once('.').unwrap().1;
            let json =
                miniz_oxide::inflate::decompress_to_vec_zlib(&base64url_decode(payload).unwrap())
                    .unwrap();
            let mut value: serde_json::Value = serde_json::from_slice(&json).unwrap();
            edit(&mut value);
            let packed =
                miniz_oxide::deflate::compress_to_vec_zlib(value.to_string().as_bytes(), 6);
            decode(&format!("rs1.{}", base64url_encode(&packed)))
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            relink(&|v| v["track"]["drawn"]["controls"][1]["width_m"] = 7.0.into()),
            "link: track.drawn: controls[1].width_m: 7 is outside 0.3–3 m"
        );
        assert!(
            relink(&|v| v["design"]["velocity"]["alpha"] = (-1.0).into())
                .starts_with("link: design: "),
        );
        assert!(
            relink(&|v| v["track"] = serde_json::json!({"kind": "builtin", "stem": "nope"}))
                .contains("there is no built-in track \"nope\"")
        );
        assert!(relink(&|v| v["extra"] = 1.into()).contains("unknown field `extra`"));
    }

    #[test]
    fn base64url_matches_rfc_4648_test_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg"),
            ("fo", "Zm8"),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg"),
            ("fooba", "Zm9vYmE"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64url_encode(plain.as_bytes()), coded);
            assert_eq!(base64url_decode(coded).unwrap(), plain.as_bytes());
        }
        assert_eq!(base64url_encode(&[0xfb, 0xff]), "-_8");
    }
}
