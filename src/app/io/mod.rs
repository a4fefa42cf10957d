//! Files in and out: the browser's file picker and drops, downloads, the address bar
//! ([`files`]), what a file is ([`file_kind`]) and logs read a piece per frame ([`log_job`]).

pub mod file_kind;
pub mod files;
pub mod log_job;
