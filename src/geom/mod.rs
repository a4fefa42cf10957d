//! Plane geometry on `f64` points (`glam::DVec2`), in metres: segments and their crossings
//! ([`segment`]), polylines with arc length and projection ([`polyline`]), polygons and
//! point-in-polygon ([`polygon`]), the closed Catmull-Rom spline of drawn tracks
//! ([`spline`]), and interpolating cubic splines over a parameter ([`cubic`]). Knows nothing of tracks or DeepRacer.

pub mod cubic;
pub mod polygon;
pub mod polyline;
pub mod segment;
pub mod spline;
