//! Task paths for the simulation: the desired platform pose `x_d(t)` and twist `V_d(t)`.
//!
//! A path gives task coordinates `c(t)` and their rates `c_dot(t)` (planar `[px, py, phi]`,
//! spatial `[px, py, pz, roll, pitch, yaw]`, m and rad, see
//! [`pose_from_coords`]); the desired twist at P in the base frame follows from them
//! (planar: `V = c_dot`; spatial: `v = p_dot`, `w = yaw_dot e_z + pitch_dot Rz e_y +
//! roll_dot Rz Ry e_x` for `R = Rz(yaw) Ry(pitch) Rx(roll)`).
//!
//! Time law of the line and the circle: the quintic `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`,
//! `tau = t / T`, which starts and ends at rest with zero acceleration (`s`, `s'`, `s''`
//! continuous). Waypoint files are interpolated per coordinate by a clamped cubic spline
//! (zero rate at the first and last waypoint, continuous rate and acceleration between).

use nalgebra::{SVector, Vector3};
use thiserror::Error;

use crate::screw::{pose_from_coords, Pose, Twist};

/// Errors in describing a path.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PathError {
    /// A duration must be positive and finite.
    #[error("path duration must be positive and finite, got {0}")]
    Duration(f64),
    /// A circle needs a positive radius.
    #[error("circle radius must be positive and finite, got {0}")]
    Radius(f64),
    /// A waypoint path needs two waypoints or more.
    #[error("a waypoint path needs at least 2 waypoints, got {0}")]
    TooFewWaypoints(usize),
    /// Waypoint times must increase strictly.
    #[error("waypoint {} (from 1) at t = {time} does not come after the one before it", .index + 1)]
    TimeOrder {
        /// Waypoint index, from 0 (the message prints it from 1).
        index: usize,
        /// Its time (s).
        time: f64,
    },
    /// A value was NaN or infinite.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
}

/// A desired platform motion over time.
#[derive(Clone, Debug, PartialEq)]
pub enum Path<const M: usize> {
    /// Straight line in task coordinates from `start` to `end` over `duration` (s), with
    /// the quintic time law (every coordinate, orientation included, moves proportionally).
    Line {
        /// Coordinates at t = 0 (m and rad).
        start: SVector<f64, M>,
        /// Coordinates at t = duration.
        end: SVector<f64, M>,
        /// Duration (s).
        duration: f64,
    },
    /// One turn, counter-clockwise in the base X-Y plane, around `center` (coordinates of
    /// the centre, whose orientation the platform keeps) with radius `radius` (m), starting
    /// at `center + (radius, 0)`, over `duration` (s) with the quintic time law on the angle.
    Circle {
        /// Coordinates of the centre and the constant orientation (m and rad).
        center: SVector<f64, M>,
        /// Radius (m).
        radius: f64,
        /// Duration (s).
        duration: f64,
    },
    /// Waypoints `(t, c)` interpolated by a clamped cubic spline per coordinate; before the
    /// first and after the last waypoint the platform rests there.
    Waypoints(Spline<M>),
}

/// Clamped cubic spline through waypoints, one per coordinate (zero end rates).
#[derive(Clone, Debug, PartialEq)]
pub struct Spline<const M: usize> {
    times: Vec<f64>,
    values: Vec<SVector<f64, M>>,
    /// Second derivatives at the knots.
    second: Vec<SVector<f64, M>>,
}

/// The quintic time law and its derivative with respect to `t`: `(s, s_dot)`.
pub fn time_law(t: f64, duration: f64) -> (f64, f64) {
    let tau = (t / duration).clamp(0.0, 1.0);
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
    if t <= 0.0 || t >= duration {
        (s, 0.0)
    } else {
        (s, ds)
    }
}

impl<const M: usize> Spline<M> {
    /// Builds the spline through `(times[k], values[k])`; times strictly increasing.
    ///
    /// # Errors
    ///
    /// [`PathError`] for fewer than two waypoints, times that do not increase, or non-
    /// finite values.
    pub fn new(times: Vec<f64>, values: Vec<SVector<f64, M>>) -> Result<Self, PathError> {
        let n = times.len();
        if n < 2 || values.len() != n {
            return Err(PathError::TooFewWaypoints(n.min(values.len())));
        }
        if times.iter().any(|t| !t.is_finite())
            || values.iter().any(|v| v.iter().any(|x| !x.is_finite()))
        {
            return Err(PathError::NonFinite("waypoints"));
        }
        for k in 1..n {
            if times[k] <= times[k - 1] {
                return Err(PathError::TimeOrder {
                    index: k,
                    time: times[k],
                });
            }
        }
        // Clamped spline (first derivative 0 at both ends): tridiagonal system for the
        // second derivatives, solved by the Thomas algorithm (diagonally dominant).
        let h: Vec<f64> = (0..n - 1).map(|k| times[k + 1] - times[k]).collect();
        let mut diag = vec![0.0; n];
        let mut upper = vec![0.0; n];
        let mut lower = vec![0.0; n];
        let mut rhs = vec![SVector::<f64, M>::zeros(); n];
        diag[0] = 2.0 * h[0];
        upper[0] = h[0];
        rhs[0] = (values[1] - values[0]) * (6.0 / h[0]);
        for k in 1..n - 1 {
            lower[k] = h[k - 1];
            diag[k] = 2.0 * (h[k - 1] + h[k]);
            upper[k] = h[k];
            rhs[k] = (values[k + 1] - values[k]) * (6.0 / h[k])
                - (values[k] - values[k - 1]) * (6.0 / h[k - 1]);
        }
        lower[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = -(values[n - 1] - values[n - 2]) * (6.0 / h[n - 2]);
        for k in 1..n {
            let w = lower[k] / diag[k - 1];
            diag[k] -= w * upper[k - 1];
            let prev = rhs[k - 1];
            rhs[k] -= prev * w;
        }
        let mut second = vec![SVector::<f64, M>::zeros(); n];
        second[n - 1] = rhs[n - 1] / diag[n - 1];
        for k in (0..n - 1).rev() {
            second[k] = (rhs[k] - second[k + 1] * upper[k]) / diag[k];
        }
        Ok(Spline {
            times,
            values,
            second,
        })
    }

    /// Time of the last waypoint (s).
    pub fn end_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Coordinates and their rates at `t`.
    pub fn eval(&self, t: f64) -> (SVector<f64, M>, SVector<f64, M>) {
        let n = self.times.len();
        if t <= self.times[0] {
            return (self.values[0], SVector::zeros());
        }
        if t >= self.times[n - 1] {
            return (self.values[n - 1], SVector::zeros());
        }
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.times[k + 1] - self.times[k];
        let a = (self.times[k + 1] - t) / h;
        let b = (t - self.times[k]) / h;
        let (y0, y1, m0, m1) = (
            self.values[k],
            self.values[k + 1],
            self.second[k],
            self.second[k + 1],
        );
        let value = y0 * a + y1 * b + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / 6.0);
        let rate =
            (y1 - y0) / h + (m1 * (3.0 * b * b - 1.0) - m0 * (3.0 * a * a - 1.0)) * (h / 6.0);
        (value, rate)
    }
}

impl<const M: usize> Path<M> {
    /// A straight line; checks the duration and the coordinates.
    ///
    /// # Errors
    ///
    /// [`PathError`] for a duration that is not positive and finite, or non-finite
    /// poses.
    pub fn line(
        start: SVector<f64, M>,
        end: SVector<f64, M>,
        duration: f64,
    ) -> Result<Self, PathError> {
        check_duration(duration)?;
        if start.iter().chain(end.iter()).any(|x| !x.is_finite()) {
            return Err(PathError::NonFinite("line end points"));
        }
        Ok(Path::Line {
            start,
            end,
            duration,
        })
    }

    /// A circle; checks the duration, radius and centre.
    ///
    /// # Errors
    ///
    /// [`PathError`] for a radius or duration that is not positive and finite, or non-
    /// finite values.
    pub fn circle(center: SVector<f64, M>, radius: f64, duration: f64) -> Result<Self, PathError> {
        check_duration(duration)?;
        if !(radius.is_finite() && radius > 0.0) {
            return Err(PathError::Radius(radius));
        }
        if center.iter().any(|x| !x.is_finite()) {
            return Err(PathError::NonFinite("circle centre"));
        }
        Ok(Path::Circle {
            center,
            radius,
            duration,
        })
    }

    /// The natural duration of the path (s): the given one, or the last waypoint's time.
    pub fn duration(&self) -> f64 {
        match self {
            Path::Line { duration, .. } | Path::Circle { duration, .. } => *duration,
            Path::Waypoints(s) => s.end_time(),
        }
    }

    /// Task coordinates `c(t)` and rates `c_dot(t)` (m, rad; m/s, rad/s).
    pub fn coords(&self, t: f64) -> (SVector<f64, M>, SVector<f64, M>) {
        match self {
            Path::Line {
                start,
                end,
                duration,
            } => {
                let (s, ds) = time_law(t, *duration);
                (start + (end - start) * s, (end - start) * ds)
            }
            Path::Circle {
                center,
                radius,
                duration,
            } => {
                let (s, ds) = time_law(t, *duration);
                let a = 2.0 * std::f64::consts::PI * s;
                let da = 2.0 * std::f64::consts::PI * ds;
                let mut c = *center;
                let mut r = SVector::<f64, M>::zeros();
                c[0] += radius * a.cos();
                c[1] += radius * a.sin();
                r[0] = -radius * a.sin() * da;
                r[1] = radius * a.cos() * da;
                (c, r)
            }
            Path::Waypoints(s) => s.eval(t),
        }
    }

    /// Desired pose and twist at `t` (twist at P in the base frame, see the module docs).
    pub fn desired(&self, t: f64) -> (Pose, Twist<M>) {
        let (c, dc) = self.coords(t);
        (pose_from_coords(&c), coords_rate_to_twist(&c, &dc))
    }
}

fn check_duration(d: f64) -> Result<(), PathError> {
    if d.is_finite() && d > 0.0 {
        Ok(())
    } else {
        Err(PathError::Duration(d))
    }
}

/// Twist at P (base frame) from task coordinates `c` and their rates `dc`: planar
/// `V = dc`; spatial `v = dc[0..3]`, `w = E(c) dc[3..6]` for fixed-axis X-Y-Z angles.
pub fn coords_rate_to_twist<const M: usize>(c: &SVector<f64, M>, dc: &SVector<f64, M>) -> Twist<M> {
    if M != 6 {
        return *dc;
    }
    let (pitch, yaw) = (c[4], c[5]);
    let (dr, dp, dy) = (dc[3], dc[4], dc[5]);
    let ez = Vector3::z();
    let ey = Vector3::new(-yaw.sin(), yaw.cos(), 0.0); // Rz(yaw) e_y
    let ex = Vector3::new(
        yaw.cos() * pitch.cos(),
        yaw.sin() * pitch.cos(),
        -pitch.sin(),
    ); // Rz Ry e_x
    let w = ez * dy + ey * dp + ex * dr;
    let mut v = *dc;
    v[3] = w.x;
    v[4] = w.y;
    v[5] = w.z;
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::screw::pose_error;
    use nalgebra::Vector6;

    #[test]
    fn time_law_starts_and_ends_at_rest() {
        assert_eq!(time_law(0.0, 2.0), (0.0, 0.0));
        assert_eq!(time_law(2.0, 2.0), (1.0, 0.0));
        let (s, ds) = time_law(1.0, 2.0);
        assert!((s - 0.5).abs() < 1e-15);
        assert!((ds - 30.0 / 16.0 / 2.0).abs() < 1e-15);
    }

    #[test]
    fn spline_passes_through_waypoints_and_rate_matches_difference() {
        let v = |a: f64, b: f64, c: f64| SVector::<f64, 3>::new(a, b, c);
        let s = Spline::new(
            vec![0.0, 1.0, 2.5, 3.0],
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, -1.0, 0.5),
                v(0.0, 2.0, 0.0),
                v(1.0, 1.0, 1.0),
            ],
        )
        .unwrap();
        for (t, x) in [
            (0.0, v(0.0, 0.0, 0.0)),
            (2.5, v(0.0, 2.0, 0.0)),
            (3.0, v(1.0, 1.0, 1.0)),
        ] {
            assert!((s.eval(t).0 - x).amax() < 1e-12);
        }
        assert!(s.eval(0.0).1.amax() < 1e-12 && s.eval(3.0 - 1e-12).1.amax() < 1e-9);
        for t in [0.3, 1.0, 1.7, 2.9] {
            let h = 1e-6;
            let fd = (s.eval(t + h).0 - s.eval(t - h).0) / (2.0 * h);
            assert!((fd - s.eval(t).1).amax() < 1e-6, "t = {t}");
        }
    }

    #[test]
    fn spatial_twist_is_the_derivative_of_the_pose() {
        let c0 = SVector::<f64, 6>::new(0.1, 0.2, 0.3, 0.3, -0.4, 0.8);
        let c1 = SVector::<f64, 6>::new(-0.2, 0.5, 0.1, -0.2, 0.3, -0.5);
        let p = Path::line(c0, c1, 2.0).unwrap();
        let (t, h) = (0.7, 1e-6);
        let (pose, v) = p.desired(t);
        let (ahead, _) = p.desired(t + h);
        let (behind, _) = p.desired(t - h);
        let fd: Vector6<f64> = (pose_error(&ahead, &pose) - pose_error(&behind, &pose)) / (2.0 * h);
        assert!((fd - v).amax() < 1e-6, "{fd} vs {v}");
    }
}
