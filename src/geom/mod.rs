//! Plane geometry on `f64` points (`glam::DVec2`), in metres: segments and their crossings
//! ([`segment`]), polylines with arc length and projection ([`polyline`]), polygons and
//! point-in-polygon ([`polygon`]), and the closed Catmull-Rom spline of drawn tracks
//! ([`spline`]). Knows nothing of tracks or DeepRacer.

pub mod polygon;
pub mod polyline;
pub mod segment;
pub mod spline;
