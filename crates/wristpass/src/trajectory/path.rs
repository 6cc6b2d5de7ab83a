//! Geometric paths `p(s)` parameterised by arc length `s ∈ [0, L]` (m), with exact `p′(s)` and `p″(s)`.

use nalgebra::Vector3;

use super::{
    check_finite, check_finite_vector, TrajectoryError, ARC_MAX_RADIUS_M, ARC_PLANE_RELATIVE, COLLINEAR_SINE,
    MIN_PATH_LENGTH_M,
};
use crate::math;

/// A point of a path at arc length `s`, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// `p(s)` (m).
    pub position: Vector3<f64>,
    /// `p′(s) = dp/ds`, the unit tangent (dimensionless).
    pub tangent: Vector3<f64>,
    /// `p″(s) = d²p/ds²`, the curvature vector (1/m): zero on a line, `−(p − c)/r²` on an arc.
    pub curvature_vector: Vector3<f64>,
}

/// A straight line from `start` to `end`: `p(s) = start + s·(end − start)/L`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    start: Vector3<f64>,
    end: Vector3<f64>,
    direction: Vector3<f64>,
    length: f64,
}

impl Line {
    /// The line from `start` to `end` (m, base frame).
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] naming `"line.start"` / `"line.end"`;
    /// [`TrajectoryError::DegeneratePath`] naming `"line.end"` when the line is shorter than
    /// [`MIN_PATH_LENGTH_M`](super::MIN_PATH_LENGTH_M).
    pub fn new(start: Vector3<f64>, end: Vector3<f64>) -> Result<Self, TrajectoryError> {
        check_finite_vector("line.start", &start)?;
        check_finite_vector("line.end", &end)?;
        let chord = end - start;
        let length = chord.norm();
        if !length.is_finite() {
            return Err(TrajectoryError::NonFinite { field: "line.end", value: length });
        }
        if length < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath { field: "line.end", reason: "coincides with the start" });
        }
        Ok(Self { start, end, direction: chord / length, length })
    }

    /// Start point (m).
    pub fn start(&self) -> Vector3<f64> {
        self.start
    }

    /// End point (m).
    pub fn end(&self) -> Vector3<f64> {
        self.end
    }

    /// Unit direction `(end − start)/L`.
    pub fn direction(&self) -> Vector3<f64> {
        self.direction
    }

    /// Length `L` (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The point at arc length `s` (m), clamped to `[0, L]`.
    pub fn point(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.length);
        PathPoint {
            position: self.start + self.direction * s,
            tangent: self.direction,
            curvature_vector: Vector3::zeros(),
        }
    }
}

/// A circular arc: `p(s) = c + r (cos φ u + sin φ v)`, `φ = s/r ∈ [0, θ]`, with `u` the unit vector from the
/// centre `c` to the start point, `w` the unit rotation axis (right-hand: the arc turns positively about
/// `w`) and `v = w × u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    center: Vector3<f64>,
    axis: Vector3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    radius: f64,
    angle: f64,
}

impl Arc {
    /// The arc of the circle through three points that starts at `start`, passes through `via` and ends at
    /// `end` (m, base frame). Its angle lies in `(0, 2π)`.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] naming `"arc.start"`, `"arc.via"` or `"arc.end"`;
    /// [`TrajectoryError::DegeneratePath`] naming `"arc.via"` or `"arc.end"` when two points coincide
    /// (closer than [`MIN_PATH_LENGTH_M`](super::MIN_PATH_LENGTH_M)), or naming `"arc.via"` when the three
    /// points are collinear (see [`COLLINEAR_SINE`](super::COLLINEAR_SINE));
    /// [`TrajectoryError::ArcTooLarge`] naming `"arc.via"` when they are so nearly collinear that the radius
    /// exceeds [`ARC_MAX_RADIUS_M`](super::ARC_MAX_RADIUS_M).
    pub fn through_points(start: Vector3<f64>, via: Vector3<f64>, end: Vector3<f64>) -> Result<Self, TrajectoryError> {
        check_finite_vector("arc.start", &start)?;
        check_finite_vector("arc.via", &via)?;
        check_finite_vector("arc.end", &end)?;
        let ab = via - start;
        let ac = end - start;
        let (nab, nac) = (ab.norm(), ac.norm());
        if nab < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath { field: "arc.via", reason: "coincides with the start" });
        }
        if nac < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath { field: "arc.end", reason: "coincides with the start" });
        }
        if (end - via).norm() < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath { field: "arc.end", reason: "coincides with the via point" });
        }
        let n = ab.cross(&ac);
        let nn = n.norm();
        if nn.is_nan() || nn <= COLLINEAR_SINE * nab * nac {
            return Err(TrajectoryError::DegeneratePath {
                field: "arc.via",
                reason: "is collinear with the start and end",
            });
        }
        // Circumcentre: c = a + (|ac|² (n × ab) + |ab|² (ac × n)) / (2 |n|²).
        let center = start + (n.cross(&ab) * (nac * nac) + ac.cross(&n) * (nab * nab)) / (2.0 * nn * nn);
        let axis = n / nn;
        let radial = start - center;
        let radius = radial.norm();
        check_radius("arc.via", radius)?;
        let u = radial / radius;
        let v = axis.cross(&u);
        // The points are in counter-clockwise order about n, so `end` is at an angle in (0, 2π).
        let to_end = end - center;
        let mut angle = math::atan2(to_end.dot(&v), to_end.dot(&u));
        if angle <= 0.0 {
            angle += math::TAU;
        }
        Ok(Self { center, axis, u, v, radius, angle })
    }

    /// The arc of centre `center` (m) that starts at `start` (m) and turns by `angle_rad` (rad) about `axis`
    /// (any non-zero length; right-hand rule; a negative angle turns the other way). `start` must lie in
    /// the plane through `center` perpendicular to `axis`, within [`ARC_PLANE_RELATIVE`](super::ARC_PLANE_RELATIVE)
    /// of the radius; the centre is moved along the axis onto that plane so that the arc starts exactly at
    /// `start`.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] naming `"arc.center"`, `"arc.axis"`, `"arc.start"` or
    /// `"arc.angle_rad"`; [`TrajectoryError::DegeneratePath`] naming `"arc.axis"` (zero),
    /// `"arc.start"` (on the axis, or off the plane) or `"arc.angle_rad"` (zero, or an arc shorter than
    /// [`MIN_PATH_LENGTH_M`](super::MIN_PATH_LENGTH_M)); [`TrajectoryError::OutOfRange`] naming
    /// `"arc.angle_rad"` when `|angle_rad| > 2π`; [`TrajectoryError::ArcTooLarge`] naming `"arc.center"` when
    /// the radius exceeds [`ARC_MAX_RADIUS_M`](super::ARC_MAX_RADIUS_M).
    pub fn from_center(
        center: Vector3<f64>,
        axis: Vector3<f64>,
        start: Vector3<f64>,
        angle_rad: f64,
    ) -> Result<Self, TrajectoryError> {
        check_finite_vector("arc.center", &center)?;
        check_finite_vector("arc.axis", &axis)?;
        check_finite_vector("arc.start", &start)?;
        check_finite("arc.angle_rad", angle_rad)?;
        if math::abs(angle_rad) > math::TAU {
            return Err(TrajectoryError::OutOfRange {
                field: "arc.angle_rad",
                value: angle_rad,
                min: -math::TAU,
                max: math::TAU,
            });
        }
        let axis_norm = axis.norm();
        if !axis_norm.is_finite() || axis_norm <= crate::tolerances::ARC_AXIS_MIN_NORM {
            return Err(TrajectoryError::DegeneratePath { field: "arc.axis", reason: "has zero length" });
        }
        let mut axis = axis / axis_norm;
        let offset = start - center;
        let along = offset.dot(&axis);
        let radial = offset - axis * along;
        let radius = radial.norm();
        if radius < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath {
                field: "arc.start",
                reason: "lies on the axis through the centre",
            });
        }
        check_radius("arc.center", radius)?;
        if math::abs(along) > ARC_PLANE_RELATIVE * radius {
            return Err(TrajectoryError::DegeneratePath {
                field: "arc.start",
                reason: "is not in the plane through the centre perpendicular to the axis",
            });
        }
        if angle_rad == 0.0 {
            return Err(TrajectoryError::DegeneratePath { field: "arc.angle_rad", reason: "is zero" });
        }
        if radius * math::abs(angle_rad) < MIN_PATH_LENGTH_M {
            return Err(TrajectoryError::DegeneratePath {
                field: "arc.angle_rad",
                reason: "gives an arc of (near-)zero length",
            });
        }
        // Move the centre onto the plane of `start` (by at most ARC_PLANE_RELATIVE·r).
        let center = center + axis * along;
        if angle_rad < 0.0 {
            axis = -axis;
        }
        let u = radial / radius;
        Ok(Self { center, axis, u, v: axis.cross(&u), radius, angle: math::abs(angle_rad) })
    }

    /// Centre `c` (m).
    pub fn center(&self) -> Vector3<f64> {
        self.center
    }

    /// Unit rotation axis `w`: the arc turns by [`angle`](Self::angle) about it.
    pub fn axis(&self) -> Vector3<f64> {
        self.axis
    }

    /// Radius `r` (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Swept angle `θ ∈ (0, 2π]` (rad).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Length `L = r θ` (m).
    pub fn length(&self) -> f64 {
        self.radius * self.angle
    }

    /// Start point (m).
    pub fn start(&self) -> Vector3<f64> {
        self.center + self.u * self.radius
    }

    /// End point (m).
    pub fn end(&self) -> Vector3<f64> {
        self.point(self.length()).position
    }

    /// The point at arc length `s` (m), clamped to `[0, L]`.
    pub fn point(&self, s: f64) -> PathPoint {
        let phi = s.clamp(0.0, self.length()) / self.radius;
        let (sin, cos) = math::sin_cos(phi);
        let radial = self.u * cos + self.v * sin;
        PathPoint {
            position: self.center + radial * self.radius,
            tangent: self.v * cos - self.u * sin,
            curvature_vector: -radial / self.radius,
        }
    }
}

/// `Err(ArcTooLarge)` naming `field` unless `radius ≤` [`ARC_MAX_RADIUS_M`]: an arc recomputes its start and
/// end from its centre, with a rounding of about `r·ε`, which must stay far below the junction tolerance.
fn check_radius(field: &'static str, radius: f64) -> Result<(), TrajectoryError> {
    if radius.is_nan() || radius > ARC_MAX_RADIUS_M {
        Err(TrajectoryError::ArcTooLarge { field, radius, max: ARC_MAX_RADIUS_M })
    } else {
        Ok(())
    }
}

/// A path: what the SAS detector receives when a segment starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// A straight line.
    Line(Line),
    /// A circular arc.
    Arc(Arc),
}

impl From<Line> for Path {
    fn from(line: Line) -> Self {
        Self::Line(line)
    }
}

impl From<Arc> for Path {
    fn from(arc: Arc) -> Self {
        Self::Arc(arc)
    }
}

impl Path {
    /// Length `L` (m).
    pub fn length(&self) -> f64 {
        match self {
            Self::Line(line) => line.length(),
            Self::Arc(arc) => arc.length(),
        }
    }

    /// `p(s)`, `p′(s)`, `p″(s)` at arc length `s` (m), clamped to `[0, L]` (NaN propagates).
    pub fn point(&self, s: f64) -> PathPoint {
        match self {
            Self::Line(line) => line.point(s),
            Self::Arc(arc) => arc.point(s),
        }
    }

    /// `p(0)` (m).
    pub fn start(&self) -> Vector3<f64> {
        match self {
            Self::Line(line) => line.start(),
            Self::Arc(arc) => arc.start(),
        }
    }

    /// `p(L)` (m).
    pub fn end(&self) -> Vector3<f64> {
        match self {
            Self::Line(line) => line.end(),
            Self::Arc(arc) => arc.end(),
        }
    }
}
