//! Files in and out: the browser's file picker and drops, downloads, the address bar
//! ([`files`]), what a file is ([`file_kind`]), logs read a piece per frame ([`log_job`]) and
//! the built-in tracks the web build fetches when first used ([`track_downloads`]).

pub mod file_kind;
pub mod files;
pub mod log_job;
pub mod track_downloads;
