//! Blender's camera: perspective and orthographic projection exactly as Cycles computes its
//! view plane (sensor fit, shift, pixel aspect), clipping by depth, and a thin lens with a
//! round or polygonal aperture for depth of field.
//!
//! Raster convention: pixel (x, y) with y = 0 the top row; camera space looks along −Z
//! with +Y up, as Blender's camera object does.
use crate::error::{DialError, Result};
use crate::math::sampling::{concentric_disk, regular_polygon};
use crate::ray::{DifferentialRay, Ray, RayDifferential};
use glam::{Mat4, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    Perspective,
    Orthographic,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorFit {
    Auto,
    Horizontal,
    Vertical,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApertureDesc {
    /// Depth (along the view axis) of the plane in focus, metres.
    pub focus_distance: f32,
    pub fstop: f32,
    /// 0 for a round aperture, otherwise the polygon's corner count (≥ 3).
    pub blades: u32,
    pub rotation: f32,
    /// Anamorphic ratio: the aperture's x extent is divided by it.
    pub ratio: f32,
}

/// Blender's render border: the render is the window of `width` × `height` pixels (the
/// session's size) whose top-left pixel is (`x`, `y`) in a frame of `full_width` ×
/// `full_height`. The view plane is the full frame's, cut to the window, so every pixel sees
/// what it sees in the full render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Border {
    pub full_width: u32,
    pub full_height: u32,
    pub x: u32,
    pub y: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CameraDesc {
    pub projection: Projection,
    /// Camera to world, columns as glam stores them.
    pub camera_to_world: Mat4,
    /// Focal length, mm.
    pub lens: f32,
    pub sensor_width: f32,
    pub sensor_height: f32,
    pub sensor_fit: SensorFit,
    pub shift: Vec2,
    pub ortho_scale: f32,
    pub clip_start: f32,
    pub clip_end: f32,
    pub pixel_aspect: Vec2,
    pub aperture: Option<ApertureDesc>,
    /// A render border; None renders the full frame.
    pub border: Option<Border>,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            projection: Projection::Perspective,
            camera_to_world: Mat4::IDENTITY,
            lens: 50.0,
            sensor_width: 36.0,
            sensor_height: 24.0,
            sensor_fit: SensorFit::Auto,
            shift: Vec2::ZERO,
            ortho_scale: 7.314,
            clip_start: 0.1,
            clip_end: 1000.0,
            pixel_aspect: Vec2::ONE,
            aperture: None,
            border: None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Camera {
    desc: CameraDesc,
    origin: Vec3,
    /// World-space camera axes (right, up, and the view direction).
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Lens radius in metres (0 = pinhole).
    lens_radius: f32,
}

/// The image's extent on the plane at unit depth (perspective) or in metres (orthographic):
/// left, right, bottom, top, as Cycles' `blender_camera_viewplane` builds it.
#[derive(Clone, Copy, Debug)]
pub struct ViewPlane {
    pub left: f32,
    pub right: f32,
    pub bottom: f32,
    pub top: f32,
}

impl Camera {
    pub fn new(desc: &CameraDesc) -> Result<Camera> {
        let bad = |m: &str| Err(DialError::InvalidScene(format!("camera: {m}")));
        let m = desc.camera_to_world;
        if !m.is_finite() || m.determinant().abs() < 1e-20 {
            return bad("the camera matrix is not finite or is singular");
        }
        // As for the geometry and the lights: beyond it, offsets of points along the camera's
        // rays (and ray origins pushed back for the BVH) overflow f32.
        if m.w_axis.truncate().abs().max_element() > crate::limits::MAX_COORDINATE {
            return Err(DialError::InvalidScene(format!(
                "camera: its position {} lies beyond ±{:e} m, which Dial does not support",
                m.w_axis.truncate(),
                crate::limits::MAX_COORDINATE
            )));
        }
        let sizes = [desc.lens, desc.sensor_width, desc.sensor_height, desc.ortho_scale];
        if !sizes.iter().all(|s| *s > 0.0 && s.is_finite()) {
            return bad("lens, sensor size and ortho scale must be positive");
        }
        #[allow(clippy::nonminimal_bool)] // written so that NaN clip values are refused too
        if !(desc.clip_start >= 0.0 && desc.clip_end > desc.clip_start) || !desc.shift.is_finite() {
            return bad("clip start must be ≥ 0 and below clip end");
        }
        if !(desc.pixel_aspect.min_element() > 0.0 && desc.pixel_aspect.is_finite()) {
            return bad("pixel aspect must be positive");
        }
        // Blender allows a scaled camera object; directions come from the normalised axes.
        // The 4×4 determinant can be far from 0 with a zero (or overflowing) axis when the
        // bottom row is not (0, 0, 0, 1): such axes do not normalise and are refused too.
        let (Some(right), Some(up), Some(back)) =
            (m.x_axis.truncate().try_normalize(), m.y_axis.truncate().try_normalize(), m.z_axis.truncate().try_normalize())
        else {
            return bad("the camera matrix is not finite or is singular");
        };
        if desc.border.is_some_and(|b| b.full_width == 0 || b.full_height == 0) {
            return bad("a render border needs a frame of at least one pixel");
        }
        let forward = -back;
        let lens_radius = match desc.aperture {
            Some(a) if desc.projection == Projection::Perspective && a.fstop > 0.0 && a.fstop.is_finite() => {
                if !(a.focus_distance > 0.0 && a.focus_distance.is_finite() && a.ratio > 0.0) {
                    return bad("depth of field needs a positive focus distance and aperture ratio");
                }
                desc.lens * 1e-3 / (2.0 * a.fstop)
            }
            _ => 0.0,
        };
        Ok(Camera { desc: desc.clone(), origin: m.w_axis.truncate(), right, up, forward, lens_radius })
    }

    /// Refuses a camera whose rays at `width` × `height` are not finite: a sensor far larger
    /// than the lens, a huge shift or an extreme pixel aspect overflows the view plane (or the
    /// focus point of depth of field) in f32. The extremes are at the image corners.
    pub fn check_resolution(&self, width: u32, height: u32) -> Result<()> {
        if let Some(b) = self.desc.border {
            if b.x as u64 + width as u64 > b.full_width as u64 || b.y as u64 + height as u64 > b.full_height as u64 {
                return Err(DialError::InvalidScene(format!(
                    "camera: the border's {width}x{height} pixels at ({}, {}) do not fit in its {}x{} frame",
                    b.x, b.y, b.full_width, b.full_height
                )));
            }
        }
        let vp = self.view_plane(width, height);
        let (w, h) = (width as f32, height as f32);
        for raster in [Vec2::ZERO, Vec2::new(w, 0.0), Vec2::new(0.0, h), Vec2::new(w, h), Vec2::new(0.5 * w, 0.5 * h)] {
            for lens_u in [Vec2::ZERO, Vec2::splat(0.5), Vec2::ONE, Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0)] {
                let r = self.generate_ray(&vp, width, height, raster, lens_u);
                let finite = [r.ray.origin, r.ray.dir, r.differential.dpdx, r.differential.dpdy, r.differential.dddx, r.differential.dddy]
                    .iter()
                    .all(|v| v.is_finite())
                    && !r.ray.tmin.is_nan();
                if !finite || r.ray.dir == Vec3::ZERO {
                    return Err(DialError::InvalidScene(format!(
                        "camera: its rays at {width}x{height} are not finite (sensor size, lens, shift, pixel aspect or depth of field out of range)"
                    )));
                }
            }
        }
        Ok(())
    }

    pub fn desc(&self) -> &CameraDesc {
        &self.desc
    }

    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The view plane of a `width` × `height` render: the whole frame's, or with a border the
    /// window of the full frame's view plane those pixels cover.
    pub fn view_plane(&self, width: u32, height: u32) -> ViewPlane {
        let Some(b) = self.desc.border else { return self.frame_view_plane(width, height) };
        let full = self.frame_view_plane(b.full_width, b.full_height);
        let px = (full.right - full.left) / b.full_width as f32;
        let py = (full.top - full.bottom) / b.full_height as f32;
        let left = full.left + px * b.x as f32;
        let top = full.top - py * b.y as f32;
        ViewPlane { left, right: left + px * width as f32, top, bottom: top - py * height as f32 }
    }

    fn frame_view_plane(&self, width: u32, height: u32) -> ViewPlane {
        let d = &self.desc;
        let x_ratio = width as f32 * d.pixel_aspect.x;
        let y_ratio = height as f32 * d.pixel_aspect.y;
        let (horizontal, sensor) = match d.sensor_fit {
            SensorFit::Auto => (x_ratio > y_ratio, d.sensor_width),
            SensorFit::Horizontal => (true, d.sensor_width),
            SensorFit::Vertical => (false, d.sensor_height),
        };
        let (mut aspect, mut xa, mut ya) =
            if horizontal { (x_ratio / y_ratio, x_ratio / y_ratio, 1.0) } else { (y_ratio / x_ratio, 1.0, y_ratio / x_ratio) };
        let scale = match d.projection {
            Projection::Orthographic => {
                xa *= d.ortho_scale / (aspect * 2.0);
                ya *= d.ortho_scale / (aspect * 2.0);
                aspect = d.ortho_scale / 2.0;
                1.0
            }
            // Cycles' fov: tan(fov/2) = sensor / (2 · lens · aspect).
            Projection::Perspective => 0.5 * sensor / d.lens / aspect,
        };
        let dx = 2.0 * aspect * d.shift.x;
        let dy = 2.0 * aspect * d.shift.y;
        ViewPlane { left: (-xa + dx) * scale, right: (xa + dx) * scale, bottom: (-ya + dy) * scale, top: (ya + dy) * scale }
    }

    /// A camera ray through raster position `raster` (pixels, y down) using `lens_u` for the
    /// aperture. Also returns the direction's derivatives per pixel in x and y (pinhole
    /// differentials, for the caustic bins' footprints). `ray.dir` is unit length.
    pub fn generate_ray(&self, vp: &ViewPlane, width: u32, height: u32, raster: Vec2, lens_u: Vec2) -> DifferentialRay {
        let sx = vp.left + (vp.right - vp.left) * raster.x / width as f32;
        let sy = vp.top - (vp.top - vp.bottom) * raster.y / height as f32;
        let px = (vp.right - vp.left) / width as f32;
        let py = (vp.top - vp.bottom) / height as f32;
        match self.desc.projection {
            Projection::Orthographic => {
                let origin = self.origin + self.right * sx + self.up * sy;
                let ray = Ray { origin, dir: self.forward, tmin: self.desc.clip_start, tmax: self.desc.clip_end };
                DifferentialRay {
                    ray,
                    differential: RayDifferential { dpdx: self.right * px, dpdy: -self.up * py, dddx: Vec3::ZERO, dddy: Vec3::ZERO },
                }
            }
            Projection::Perspective => {
                let local = Vec3::new(sx, sy, -1.0);
                let len = local.length();
                let d_cam = local / len;
                // Derivatives of normalize(local) for a step of one pixel.
                let dnorm = |dl: Vec3| (dl * len * len - local * local.dot(dl)) / (len * len * len);
                let dddx_cam = dnorm(Vec3::new(px, 0.0, 0.0));
                let dddy_cam = dnorm(Vec3::new(0.0, -py, 0.0));
                let to_world = |v: Vec3| self.right * v.x + self.up * v.y - self.forward * v.z;
                // Pinhole differentials also for the thin lens: a pixel's footprint on the plane in focus.
                let differential =
                    RayDifferential { dpdx: Vec3::ZERO, dpdy: Vec3::ZERO, dddx: to_world(dddx_cam), dddy: to_world(dddy_cam) };
                let (origin, d_local) = if self.lens_radius > 0.0 {
                    let a = self.desc.aperture.unwrap();
                    let mut lens = if a.blades >= 3 { regular_polygon(lens_u, a.blades, a.rotation) } else { concentric_disk(lens_u) };
                    lens.x /= a.ratio;
                    lens *= self.lens_radius;
                    // The point in focus lies on the plane at depth focus_distance.
                    let focus = d_cam * (a.focus_distance / -d_cam.z);
                    let lens_p = Vec3::new(lens.x, lens.y, 0.0);
                    (self.origin + to_world(lens_p), (focus - lens_p).normalize())
                } else {
                    (self.origin, d_cam)
                };
                // Clipping distances are along the camera's axis.
                let cos = -d_local.z;
                let ray = Ray { origin, dir: to_world(d_local), tmin: self.desc.clip_start / cos, tmax: self.desc.clip_end / cos };
                DifferentialRay { ray, differential }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(fit: SensorFit) -> Camera {
        Camera::new(&CameraDesc { sensor_fit: fit, ..CameraDesc::default() }).unwrap()
    }

    #[test]
    fn a_border_pixel_sees_what_the_same_pixel_of_the_full_frame_sees() {
        for projection in [Projection::Perspective, Projection::Orthographic] {
            let full = CameraDesc { projection, shift: Vec2::new(0.1, -0.05), ..CameraDesc::default() };
            let border = Border { full_width: 200, full_height: 100, x: 30, y: 55 };
            let (frame, window) = (Camera::new(&full).unwrap(), Camera::new(&CameraDesc { border: Some(border), ..full }).unwrap());
            let (vp_frame, vp_window) = (frame.view_plane(200, 100), window.view_plane(40, 20));
            window.check_resolution(40, 20).unwrap();
            for (x, y) in [(0.0, 0.0), (39.5, 19.5), (12.25, 7.75)] {
                let a = frame.generate_ray(&vp_frame, 200, 100, Vec2::new(30.0 + x, 55.0 + y), Vec2::ZERO);
                let b = window.generate_ray(&vp_window, 40, 20, Vec2::new(x, y), Vec2::ZERO);
                assert!(
                    (a.ray.dir - b.ray.dir).length() < 1e-5 && (a.ray.origin - b.ray.origin).length() < 1e-5,
                    "{projection:?} at ({x}, {y})"
                );
                assert!(
                    (a.differential.dddx - b.differential.dddx).length() < 1e-5
                        && (a.differential.dpdx - b.differential.dpdx).length() < 1e-5,
                    "the same pixel footprint"
                );
            }
            assert!(window.check_resolution(171, 20).is_err(), "a window past the frame's right edge is refused");
            assert!(window.check_resolution(40, 46).is_err(), "and past its bottom");
        }
    }

    #[test]
    fn horizontal_fit_spans_the_sensor_width() {
        // 50 mm lens on a 36 mm sensor: the half-width tangent is 18/50 on a landscape image.
        let vp = cam(SensorFit::Auto).view_plane(200, 100);
        assert!((vp.right - 0.36).abs() < 1e-6 && (vp.left + 0.36).abs() < 1e-6);
        assert!((vp.top - 0.18).abs() < 1e-6);
        // Portrait: AUTO fits the sensor width to the larger (vertical) side.
        let vp = cam(SensorFit::Auto).view_plane(100, 200);
        assert!((vp.top - 0.36).abs() < 1e-6 && (vp.right - 0.18).abs() < 1e-6);
        let vp = cam(SensorFit::Vertical).view_plane(200, 100);
        assert!((vp.top - 0.24).abs() < 1e-6 && (vp.right - 0.48).abs() < 1e-6);
    }

    #[test]
    fn shift_moves_by_the_fitted_sensor_size() {
        let c = Camera::new(&CameraDesc { shift: Vec2::new(0.5, 0.25), ..CameraDesc::default() }).unwrap();
        let vp = c.view_plane(200, 100);
        assert!((vp.left - (-0.36 + 0.36)).abs() < 1e-6, "{vp:?}");
        assert!((vp.bottom - (-0.18 + 0.18)).abs() < 1e-6, "{vp:?}");
    }

    #[test]
    fn orthographic_scale_is_the_fitted_width() {
        let c = Camera::new(&CameraDesc { projection: Projection::Orthographic, ortho_scale: 4.0, ..CameraDesc::default() }).unwrap();
        let vp = c.view_plane(200, 100);
        assert!((vp.right - 2.0).abs() < 1e-6 && (vp.top - 1.0).abs() < 1e-6);
        let r = c.generate_ray(&vp, 200, 100, Vec2::new(0.0, 0.0), Vec2::ZERO);
        assert!((r.ray.origin - Vec3::new(-2.0, 1.0, 0.0)).length() < 1e-5 && r.ray.dir == Vec3::NEG_Z);
    }

    #[test]
    fn centre_ray_looks_down_minus_z_and_clips_by_depth() {
        let c = cam(SensorFit::Auto);
        let vp = c.view_plane(100, 100);
        let r = c.generate_ray(&vp, 100, 100, Vec2::new(50.0, 50.0), Vec2::ZERO);
        assert!((r.ray.dir - Vec3::NEG_Z).length() < 1e-6);
        let corner = c.generate_ray(&vp, 100, 100, Vec2::ZERO, Vec2::ZERO);
        // The corner ray's tmin is clip_start divided by its cosine to the view axis.
        assert!((corner.ray.tmin * -corner.ray.dir.z - 0.1).abs() < 1e-6);
        assert!(corner.ray.dir.x < 0.0 && corner.ray.dir.y > 0.0, "pixel (0,0) is the top-left");
    }

    #[test]
    fn the_lens_is_as_wide_as_the_f_number_says() {
        // 50 mm at f/2: an aperture 25 mm across, radius 12.5 mm (not 25: radius against
        // diameter would double the blur). The samples reach the rim (a hexagon's corners), and
        // their mean squared distance from the centre is the shape's: r²/2 for the disc and
        // r²(1 + 2cos²(π/n))/6 for a regular n-gon of circumradius r, so the lens is uniformly
        // covered, neither a ring nor a point.
        let r = 0.0125f32;
        for (blades, mean_sq_want) in [(0u32, r * r / 2.0), (6, r * r * (1.0 + 2.0 * (std::f32::consts::PI / 6.0).cos().powi(2)) / 6.0)] {
            let a = ApertureDesc { focus_distance: 3.0, fstop: 2.0, blades, rotation: 0.0, ratio: 1.0 };
            let c = Camera::new(&CameraDesc { aperture: Some(a), ..CameraDesc::default() }).unwrap();
            let vp = c.view_plane(64, 64);
            let mut radii = Vec::new();
            for i in 0..64 {
                for j in 0..64 {
                    let u = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0);
                    radii.push(c.generate_ray(&vp, 64, 64, Vec2::splat(32.0), u).ray.origin.length());
                }
            }
            let widest = radii.iter().cloned().fold(0.0f32, f32::max);
            assert!((widest - r).abs() < r * 0.03, "blades {blades}: widest lens point {widest} m, want {r}");
            let mean_sq = radii.iter().map(|x| x * x).sum::<f32>() / radii.len() as f32;
            assert!((mean_sq / mean_sq_want - 1.0).abs() < 0.03, "blades {blades}: mean squared radius {mean_sq}, want {mean_sq_want}");
        }
    }

    #[test]
    fn thin_lens_rays_converge_on_the_focus_plane() {
        let a = ApertureDesc { focus_distance: 3.0, fstop: 1.0, blades: 6, rotation: 0.2, ratio: 1.0 };
        let c = Camera::new(&CameraDesc { aperture: Some(a), ..CameraDesc::default() }).unwrap();
        let vp = c.view_plane(64, 64);
        let raster = Vec2::new(10.0, 20.0);
        let focus_point = |u: Vec2| {
            let r = c.generate_ray(&vp, 64, 64, raster, u).ray;
            r.at(-3.0 / r.dir.z)
        };
        let p0 = focus_point(Vec2::new(0.1, 0.9));
        let p1 = focus_point(Vec2::new(0.8, 0.3));
        assert!((p0 - p1).length() < 1e-4, "{p0} vs {p1}");
        let o = c.generate_ray(&vp, 64, 64, raster, Vec2::new(0.8, 0.3)).ray.origin;
        assert!(o.length() > 1e-4 && o.length() <= 0.025 + 1e-6, "lens radius is f/(2N) = 25 mm");
    }
}
