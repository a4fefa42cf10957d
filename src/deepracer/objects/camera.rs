//! The camera's frustum behind `object_in_camera` (OBJECTS.md §8.1): near 0.2 m, far 300 m, a
//! horizontal field of view of 1.13 rad at 640 × 480, pitched 15° nose-down, on the car's
//! yaw only; a point is seen when it is strictly inside all six planes of a frustum.

use glam::{DVec2, DVec3};

use crate::util::math;

/// Where the cameras sit and how many there are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cameras {
    /// `model_metadata.json` version 3 or later (DeepRacer-on-AWS writes 6) moved the camera.
    pub metadata_version_3_or_later: bool,
    /// STEREO_CAMERAS: two frustums 3 cm either side.
    pub stereo: bool,
}

impl Default for Cameras {
    fn default() -> Self {
        Self {
            metadata_version_3_or_later: true,
            stereo: false,
        }
    }
}

const NEAR_M: f64 = 0.2;
const FAR_M: f64 = 300.0;
const HORIZONTAL_FOV_RAD: f64 = 1.13;
const HEIGHT_OVER_WIDTH: f64 = 480.0 / 640.0;
const PITCH_DOWN_RAD: f64 = 0.2618;

impl Cameras {
    /// The camera's offset from base_link (x forward, y left, z up), metres.
    fn offset_m(&self) -> DVec3 {
        if self.metadata_version_3_or_later {
            DVec3::new(0.14529379, 0.0, 0.13032555)
        } else {
            DVec3::new(0.2, 0.0, 0.164)
        }
    }

    /// Whether any camera of a car with base_link at `base_m`, heading `yaw_rad`, sees
    /// `point` (x, y in world metres, z above the ground).
    pub fn sees(&self, base_m: DVec2, yaw_rad: f64, point: DVec3) -> bool {
        let lateral: &[f64] = if self.stereo { &[0.03, -0.03] } else { &[0.0] };
        let (sin_yaw, cos_yaw) = math::sin_cos(yaw_rad);
        let (sin_pitch, cos_pitch) = math::sin_cos(PITCH_DOWN_RAD);
        let tan_h = math::tan(HORIZONTAL_FOV_RAD / 2.0);
        let tan_v = HEIGHT_OVER_WIDTH * tan_h;
        lateral.iter().any(|&y| {
            let offset = self.offset_m() + DVec3::new(0.0, y, 0.0);
            // The camera in the world: base_link + R(yaw)·offset (the car's roll and pitch
            // are ignored).
            let camera = DVec3::new(
                base_m.x + cos_yaw * offset.x - sin_yaw * offset.y,
                base_m.y + sin_yaw * offset.x + cos_yaw * offset.y,
                offset.z,
            );
            let d = point - camera;
            // Into the car's yaw frame, then the pitch about its y axis (nose down).
            let (fx, fy, fz) = (
                cos_yaw * d.x + sin_yaw * d.y,
                -sin_yaw * d.x + cos_yaw * d.y,
                d.z,
            );
            let forward = cos_pitch * fx - sin_pitch * fz;
            let up = sin_pitch * fx + cos_pitch * fz;
            forward > NEAR_M
                && forward < FAR_M
                && fy.abs() < forward * tan_h
                && up.abs() < forward * tan_v
        })
    }
}
