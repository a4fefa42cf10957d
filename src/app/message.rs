//! [`Message`]: what the app has to tell the user, shown in the top bar until dismissed.

/// A message for the user, shown until dismissed.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub text: String,
    pub is_error: bool,
    /// A file the message offers for download: (name, text).
    pub download: Option<(String, String)>,
}
