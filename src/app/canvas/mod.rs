//! The central canvas: the track drawn to scale ([`track_view`]) and the track editor
//! ([`editor`]).

pub mod editor;
pub mod track_view;
