//! Built-in tracks the web build fetches when first used ([`Entry::path`]), and the work that
//! waits for them: a track chosen, a link opened, a run to match, the saved session's track.
//! Work waits in the order it came (a command after a waiting one waits too, so that commands
//! apply in the order they were given). Natively every track is embedded and nothing waits.

use std::collections::VecDeque;

use crate::app::command::Command;
use crate::deepracer::run::Run;
use crate::track::catalog::Entry;
use crate::track::source::TrackSource;

/// Work that needs built-in tracks first.
#[derive(Debug)]
pub enum Waiting {
    /// Carried out once its tracks are here; dropped when one could not be fetched (the
    /// download's error says why).
    Command(Command),
    /// A run read from files, used once the tracks it may have been recorded on were fetched
    /// or failed (the matcher passes over a track it could not get).
    Run { file: String, run: Box<Run> },
    /// The saved session's track, restored (with the saved view) once it is here; dropped,
    /// leaving the default track, when it could not be fetched.
    Restore(TrackSource),
}

impl Waiting {
    /// Whether the work goes ahead without a track that failed to arrive.
    fn survives_a_failed_track(&self) -> bool {
        matches!(self, Self::Run { .. })
    }
}

/// Where a needed track stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    Here,
    Failed,
    Awaited,
}

/// A first-in, first-out line of work, each piece with the tracks it needs.
#[derive(Debug)]
pub struct Line<T> {
    waiting: VecDeque<(T, Vec<&'static Entry>)>,
}

impl<T> Default for Line<T> {
    fn default() -> Self {
        Self {
            waiting: VecDeque::new(),
        }
    }
}

impl<T> Line<T> {
    pub fn is_empty(&self) -> bool {
        self.waiting.is_empty()
    }

    pub fn push(&mut self, work: T, needs: Vec<&'static Entry>) {
        self.waiting.push_back((work, needs));
    }

    /// Every track some waiting work needs, once each.
    pub fn needed(&self) -> Vec<&'static Entry> {
        let mut needed: Vec<&'static Entry> = Vec::new();
        for entry in self.waiting.iter().flat_map(|(_, needs)| needs) {
            if !holds(&needed, entry) {
                needed.push(entry);
            }
        }
        needed
    }

    /// Take the work at the front whose tracks have all arrived or failed, in order, up to
    /// the first still awaiting one: `(work, whether all of its tracks arrived)`.
    pub fn take_ready(&mut self, arrival: impl Fn(&'static Entry) -> Arrival) -> Vec<(T, bool)> {
        let mut ready = Vec::new();
        while let Some((_, needs)) = self.waiting.front() {
            let states: Vec<Arrival> = needs.iter().map(|e| arrival(e)).collect();
            if states.contains(&Arrival::Awaited) {
                break;
            }
            let (work, _) = self.waiting.pop_front().expect("a front");
            ready.push((work, !states.contains(&Arrival::Failed)));
        }
        ready
    }
}

/// What [`TrackDownloads::advance`] found this frame.
#[derive(Debug, Default)]
pub struct Advance {
    /// Work to carry out now, in order.
    pub ready: Vec<Waiting>,
    /// A message per track that could not be fetched, naming its file.
    pub errors: Vec<String>,
}

/// A fetch's answer: the track's file, or why it did not come.
type Answer = (&'static Entry, Result<Vec<u8>, String>);

#[derive(Default)]
pub struct TrackDownloads {
    line: Line<Waiting>,
    /// Fetches started and not yet back.
    in_flight: Vec<&'static Entry>,
    /// Tracks that failed while work waited for them (cleared when nothing waits: a later
    /// use fetches again).
    failed: Vec<&'static Entry>,
    /// The fetches' answers, handed over by the browser between frames.
    #[cfg(target_arch = "wasm32")]
    answers: std::rc::Rc<std::cell::RefCell<Vec<Answer>>>,
}

impl TrackDownloads {
    /// Whether any work waits (then every new piece waits behind it).
    pub fn is_waiting(&self) -> bool {
        !self.line.is_empty()
    }

    /// The tracks being fetched (what the top bar shows).
    pub fn in_flight(&self) -> impl Iterator<Item = &'static Entry> + '_ {
        self.in_flight.iter().copied()
    }

    /// Queue `work` until `needs` (the tracks of them not yet here) have come; fetches start
    /// in the next [`Self::advance`].
    pub fn wait(&mut self, work: Waiting, needs: Vec<&'static Entry>) {
        let needs = needs.into_iter().filter(|e| !e.is_available()).collect();
        self.line.push(work, needs);
    }

    /// Start the fetches waiting work needs, take the answers that came, and hand back the
    /// work whose tracks are here (or failed, see [`Waiting`]). `ctx` is asked for a frame
    /// when an answer comes.
    pub fn advance(&mut self, ctx: &egui::Context) -> Advance {
        let mut advance = Advance::default();
        if self.line.is_empty() && self.in_flight.is_empty() {
            return advance;
        }
        for (entry, answer) in self.take_answers() {
            self.in_flight.retain(|e| !std::ptr::eq(*e, entry));
            let kept = answer
                .map_err(|why| format!("could not download it ({why})"))
                .and_then(|bytes| {
                    entry
                        .provide(bytes)
                        .map_err(|why| format!("the server sent something else: {why}"))
                });
            if let Err(why) = kept {
                advance.errors.push(format!(
                    "{}: {why}; {} is not available.",
                    entry.path(),
                    entry.display_name()
                ));
                self.failed.push(entry);
            }
        }
        for entry in self.line.needed() {
            if !entry.is_available()
                && !holds(&self.in_flight, entry)
                && !holds(&self.failed, entry)
            {
                self.in_flight.push(entry);
                self.fetch(entry, ctx);
            }
        }
        let failed = &self.failed;
        let ready = self.line.take_ready(|entry| {
            if entry.is_available() {
                Arrival::Here
            } else if holds(failed, entry) {
                Arrival::Failed
            } else {
                Arrival::Awaited
            }
        });
        advance.ready = ready
            .into_iter()
            .filter(|(work, all_here)| *all_here || work.survives_a_failed_track())
            .map(|(work, _)| work)
            .collect();
        if self.line.is_empty() {
            self.failed.clear();
        }
        advance
    }

    #[cfg(target_arch = "wasm32")]
    fn take_answers(&mut self) -> Vec<Answer> {
        std::mem::take(&mut *self.answers.borrow_mut())
    }

    /// Natively every track is embedded: nothing is ever fetched.
    #[cfg(not(target_arch = "wasm32"))]
    fn take_answers(&mut self) -> Vec<Answer> {
        Vec::new()
    }

    #[cfg(target_arch = "wasm32")]
    fn fetch(&self, entry: &'static Entry, ctx: &egui::Context) {
        let answers = self.answers.clone();
        let ctx = ctx.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let answer = fetch_bytes(&entry.path()).await;
            answers.borrow_mut().push((entry, answer));
            ctx.request_repaint();
        });
    }

    /// Natively a track that is not embedded cannot be had (every one is).
    #[cfg(not(target_arch = "wasm32"))]
    fn fetch(&mut self, entry: &'static Entry, _ctx: &egui::Context) {
        self.in_flight.retain(|e| !std::ptr::eq(*e, entry));
        self.failed.push(entry);
    }
}

/// Whether `entries` holds this very entry (entries are the catalog's statics).
fn holds(entries: &[&'static Entry], entry: &Entry) -> bool {
    entries.iter().any(|e| std::ptr::eq(*e, entry))
}

/// GET `path` (relative to the page) and its body.
#[cfg(target_arch = "wasm32")]
async fn fetch_bytes(path: &str) -> Result<Vec<u8>, String> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen_futures::JsFuture;
    let js = |e: wasm_bindgen::JsValue| e.as_string().unwrap_or_else(|| format!("{e:?}"));
    let window = web_sys::window().ok_or("no window")?;
    let response: web_sys::Response = JsFuture::from(window.fetch_with_str(path))
        .await
        .map_err(js)?
        .dyn_into()
        .map_err(|_| "not an HTTP response".to_owned())?;
    if !response.ok() {
        return Err(format!(
            "HTTP {} {}",
            response.status(),
            response.status_text()
        ));
    }
    let buffer = JsFuture::from(response.array_buffer().map_err(js)?)
        .await
        .map_err(js)?;
    Ok(js_sys::Uint8Array::new(&buffer).to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::catalog;

    fn entry(stem: &str) -> &'static Entry {
        catalog::find(stem).unwrap()
    }

    #[test]
    fn work_leaves_in_order_once_its_tracks_have_come_or_failed() {
        let (ace, oval, spain) = (
            entry("2022_april_open_cw"),
            entry("Oval_track"),
            entry("Spain_track"),
        );
        let mut line = Line::default();
        line.push("select ace", vec![ace]);
        line.push("reverse", vec![]);
        line.push("open a link on the oval", vec![oval]);
        line.push("match a run", vec![spain, ace]);
        assert_eq!(
            line.needed()
                .iter()
                .map(|e| e.file_stem)
                .collect::<Vec<_>>(),
            ["2022_april_open_cw", "Oval_track", "Spain_track"]
        );
        // Nothing has come: nothing leaves, not even the work that needs no track.
        let came = std::cell::RefCell::new(Vec::<&str>::new());
        let failed = std::cell::RefCell::new(Vec::<&str>::new());
        let arrival = |e: &'static Entry| {
            if came.borrow().contains(&e.file_stem) {
                Arrival::Here
            } else if failed.borrow().contains(&e.file_stem) {
                Arrival::Failed
            } else {
                Arrival::Awaited
            }
        };
        assert!(line.take_ready(arrival).is_empty());
        // The oval first: it waits behind Ace.
        came.borrow_mut().push("Oval_track");
        assert!(line.take_ready(arrival).is_empty());
        // Ace comes: the first three leave, the run still waits for Spain.
        came.borrow_mut().push("2022_april_open_cw");
        assert_eq!(
            line.take_ready(arrival),
            [
                ("select ace", true),
                ("reverse", true),
                ("open a link on the oval", true)
            ]
        );
        assert!(!line.is_empty());
        failed.borrow_mut().push("Spain_track");
        assert_eq!(line.take_ready(arrival), [("match a run", false)]);
        assert!(line.is_empty());
    }

    #[test]
    fn natively_nothing_waits_for_an_embedded_track() {
        let ctx = egui::Context::default();
        let mut downloads = TrackDownloads::default();
        downloads.wait(
            Waiting::Command(Command::SelectTrack("Oval_track".to_owned())),
            vec![entry("Oval_track")],
        );
        let advance = downloads.advance(&ctx);
        assert!(advance.errors.is_empty());
        assert!(matches!(
            &advance.ready[..],
            [Waiting::Command(Command::SelectTrack(stem))] if stem == "Oval_track"
        ));
        assert!(!downloads.is_waiting());
    }
}
