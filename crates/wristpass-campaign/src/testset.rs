//! The paper's Section IV test set (`docs/campaign.md`, test set): singular poses, the 370-line star, the
//! offset centres, the workspace filter and the trajectories. Every choice is a field of [`TestSetConfig`]
//! with the protocol's value as default.

use nalgebra::{Rotation3, Vector3};
use serde::Serialize;
use wristpass::kinematics::{Branch, IkSolutions, Joints, Robot};
use wristpass::math::unwrap_near;
use wristpass::trajectory::{Arc, Line, Orientation, Path, Program, Segment, TimeLaw, TrajectoryError};

/// Parameters of the test set. `Default` is the protocol of `docs/campaign.md` (test set).
#[derive(Clone, Debug, PartialEq)]
pub struct TestSetConfig {
    /// q2 values of the singular poses (deg), the fast index of the numbering. Protocol: −90, −45, 0, 30.
    pub q2_deg: Vec<f64>,
    /// q3 values of the singular poses (deg), the slow index. Protocol: −30, 0, 30.
    pub q3_deg: Vec<f64>,
    /// q1, q4, q6 of every pose (deg) (`docs/sas.md`, A2). Protocol: 0, 0, 0.
    pub q1_q4_q6_deg: [f64; 3],
    /// Star elevations (deg). Protocol: −90:20:90 (10 values).
    pub elevations_deg: Vec<f64>,
    /// Star azimuths (deg). Protocol: 0:10:360 (37 values, 0 and 360 both kept).
    pub azimuths_deg: Vec<f64>,
    /// Half-length h of each line (m), the line is `p_c + (s − h)·d̂`, `s ∈ [0, 2h]`. Protocol: 0.29.
    pub half_length: f64,
    /// Samples of the workspace filter along each line (equally spaced, ends included). Protocol: 61.
    pub workspace_samples: usize,
    /// Sample time of the trajectories (s). Paper: 2 ms.
    pub sample_time: f64,
    /// How the workspace filter follows the arm's IK branch. Default: [`BranchRule::FixedFromPose`].
    pub branch_rule: BranchRule,
    /// `None` (the protocol): straight lines. `Some(R)`: the **arc test set** (issue #7), a circular arc of
    /// radius R (m) and length 2h for every star direction, through the same star centre with the same
    /// tangent d̂ there; it bends towards n̂ = unit(d̂ × ẑ) (unit(d̂ × x̂) for near-vertical d̂), so its
    /// plane contains d̂ and n̂ and the singular point is at its middle.
    pub arc_radius: Option<f64>,
}

/// How the workspace filter picks the nominal IK solution along a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub enum BranchRule {
    /// Shoulder and elbow branches fixed to the singular pose's for the whole line (`docs/kinematics.md`, continuity),
    /// principal joint values. Gives the 3108 lines and per-pose counts of `docs/campaign.md` (workspace filter).
    #[default]
    FixedFromPose,
    /// Branch-continuous IK (nearest solution to the previous sample, unwrapped), starting from the
    /// solution nearest to the pose's joints: the SAS's own IK rule. Rejects 52 more lines at d = 0 (poses
    /// 1–3 and 12), where the nearest start solution is on another arm branch or q1 unwraps past its limit.
    Continuous,
}

impl Default for TestSetConfig {
    fn default() -> Self {
        Self {
            q2_deg: vec![-90.0, -45.0, 0.0, 30.0],
            q3_deg: vec![-30.0, 0.0, 30.0],
            q1_q4_q6_deg: [0.0; 3],
            elevations_deg: (0..10).map(|j| -90.0 + 20.0 * f64::from(j)).collect(),
            azimuths_deg: (0..37).map(|i| 10.0 * f64::from(i)).collect(),
            half_length: 0.29,
            workspace_samples: 61,
            sample_time: 0.002,
            branch_rule: BranchRule::FixedFromPose,
            arc_radius: None,
        }
    }
}

impl TestSetConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// A message naming the bad field and value.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |name: &str, v: &[f64]| -> Result<(), String> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(x) => Err(format!("{name}: {x} is not a finite number")),
                None => Ok(()),
            }
        };
        finite("q2_deg", &self.q2_deg)?;
        finite("q3_deg", &self.q3_deg)?;
        finite("q1_q4_q6_deg", &self.q1_q4_q6_deg)?;
        finite("elevations_deg", &self.elevations_deg)?;
        finite("azimuths_deg", &self.azimuths_deg)?;
        if self.q2_deg.is_empty() || self.q3_deg.is_empty() {
            return Err("q2_deg / q3_deg: at least one value each is needed".into());
        }
        if self.elevations_deg.is_empty() || self.azimuths_deg.is_empty() {
            return Err("elevations_deg / azimuths_deg: at least one value each is needed".into());
        }
        if let Some(r) = self.arc_radius {
            // The arc spans 2h/R rad: keep it below a half circle so that its three points define it well.
            if !(r.is_finite() && r * std::f64::consts::PI > 2.0 * self.half_length) {
                return Err(format!("arc_radius: must be finite and > 2·half_length/π m, got {r}"));
            }
        }
        if !(self.half_length.is_finite() && self.half_length > 0.0) {
            return Err(format!("half_length: must be > 0 m, got {}", self.half_length));
        }
        if self.workspace_samples < 2 {
            return Err(format!("workspace_samples: must be >= 2, got {}", self.workspace_samples));
        }
        if !(self.sample_time.is_finite() && self.sample_time > 0.0) {
            return Err(format!("sample_time: must be > 0 s, got {}", self.sample_time));
        }
        Ok(())
    }

    /// Number of singular poses.
    pub fn pose_count(&self) -> usize {
        self.q2_deg.len() * self.q3_deg.len()
    }

    /// Number of star directions.
    pub fn direction_count(&self) -> usize {
        self.elevations_deg.len() * self.azimuths_deg.len()
    }
}

/// One singular test pose (`docs/campaign.md`, singular poses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularPose {
    /// 1-based index: `idx = n_q2·j + i + 1` (q2 fastest; protocol: `4·j + i + 1`).
    pub index: usize,
    /// The joints (q5 = 0).
    pub q: Joints,
    /// The star centre p_s = p_T(q) (m, world frame).
    pub centre: Vector3<f64>,
    /// R0 = R_T(q), the constant orientation of every line.
    pub rotation: Rotation3<f64>,
    /// t̂: tangent of the singular locus (TCP velocity for q̇2 = 1, q̇3 = −1, normalised).
    pub tangent: Vector3<f64>,
    /// n̂1 = ẑ2, the arm-plane normal.
    pub n1: Vector3<f64>,
    /// n̂2 = t̂ × n̂1.
    pub n2: Vector3<f64>,
}

/// The singular poses of `config` for `robot`, in index order.
pub fn singular_poses(robot: &Robot, config: &TestSetConfig) -> Vec<SingularPose> {
    let [q1, q4, q6] = config.q1_q4_q6_deg.map(f64::to_radians);
    let mut poses = Vec::with_capacity(config.pose_count());
    for (j, q3) in config.q3_deg.iter().enumerate() {
        for (i, q2) in config.q2_deg.iter().enumerate() {
            let q = Joints::new(q1, q2.to_radians(), q3.to_radians(), q4, 0.0, q6);
            let (centre, rotation) = robot.forward_matrix(&q);
            let jac = robot.jacobian(&q);
            // Moving q2 at fixed q2 + q3 keeps frame 3 (and the tool) orientation: the TCP slides along the
            // singular circle (Prop. 1). Its velocity is column 2 − column 3 of J_v.
            let t = Vector3::new(jac[(0, 1)] - jac[(0, 2)], jac[(1, 1)] - jac[(1, 2)], jac[(2, 1)] - jac[(2, 2)]);
            let tangent = t.normalize();
            let n1 = Vector3::new(jac[(3, 1)], jac[(4, 1)], jac[(5, 1)]).normalize();
            let n2 = tangent.cross(&n1).normalize();
            poses.push(SingularPose { index: config.q2_deg.len() * j + i + 1, q, centre, rotation, tangent, n1, n2 });
        }
    }
    poses
}

/// One star direction (`docs/campaign.md`, star of 370 lines).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Direction {
    /// 0-based index `j·n_az + i` (elevation-major, azimuth fastest).
    pub index: usize,
    /// Azimuth (deg).
    pub azimuth_deg: f64,
    /// Elevation (deg).
    pub elevation_deg: f64,
}

impl Direction {
    /// d̂ = [cos e cos a, cos e sin a, sin e] in the world frame.
    pub fn unit(&self) -> Vector3<f64> {
        let (se, ce) = self.elevation_deg.to_radians().sin_cos();
        let (sa, ca) = self.azimuth_deg.to_radians().sin_cos();
        Vector3::new(ce * ca, ce * sa, se)
    }
}

/// The star directions of `config`, in index order.
pub fn directions(config: &TestSetConfig) -> Vec<Direction> {
    let mut out = Vec::with_capacity(config.direction_count());
    for &elevation_deg in &config.elevations_deg {
        for &azimuth_deg in &config.azimuths_deg {
            out.push(Direction { index: out.len(), azimuth_deg, elevation_deg });
        }
    }
    out
}

/// Star centres at distance `offset` (m) from the singular point of `pose` (`docs/campaign.md`, offset stars): the
/// singular point itself for `offset == 0`, otherwise `p_s + d·n̂1`, `p_s − d·n̂1`, `p_s + d·n̂2`, `p_s − d·n̂2`
/// (centre indices 0..3).
pub fn centres(pose: &SingularPose, offset: f64) -> Vec<Vector3<f64>> {
    if offset == 0.0 {
        return vec![pose.centre];
    }
    vec![
        pose.centre + pose.n1 * offset,
        pose.centre - pose.n1 * offset,
        pose.centre + pose.n2 * offset,
        pose.centre - pose.n2 * offset,
    ]
}

/// Why a line is outside the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Outside {
    /// The nominal IK does not exist at some sample.
    Unreachable,
    /// A joint among q1–q3 leaves its limits, or |q5| its bound.
    Limits,
}

/// The workspace filter (`docs/campaign.md`, workspace filter; `docs/sas.md`, A14): the nominal IK exists at every one
/// of `config.workspace_samples` equally spaced samples and q1–q3 and |q5| stay within the robot's limits. The IK
/// follows `config.branch_rule`; `branch` is the singular pose's arm branch, `q_near` its joints.
///
/// Returns the initial joints: among the start pose's IK solutions on the followed branch, the one nearest
/// to `q_near` (each joint unwrapped next to `q_near`).
///
/// # Errors
/// [`Outside`] when the line leaves the workspace.
pub fn workspace_filter(
    robot: &Robot,
    config: &TestSetConfig,
    start: &Vector3<f64>,
    end: &Vector3<f64>,
    rotation: &Rotation3<f64>,
    branch: Branch,
    q_near: &Joints,
) -> Result<Joints, Outside> {
    workspace_filter_along(robot, config, |u| start + (end - start) * u, rotation, branch, q_near)
}

/// [`workspace_filter`] along any path `point(u)`, u ∈ [0, 1] (u = 0: the start).
///
/// # Errors
/// [`Outside`] when the path leaves the workspace.
pub fn workspace_filter_along(
    robot: &Robot,
    config: &TestSetConfig,
    path: impl Fn(f64) -> Vector3<f64>,
    rotation: &Rotation3<f64>,
    branch: Branch,
    q_near: &Joints,
) -> Result<Joints, Outside> {
    let start = &path(0.0);
    let limits = robot.limits();
    let q5_bound = (-limits.lower[4]).min(limits.upper[4]);
    let within =
        |q: &Joints| (0..3).all(|i| q[i] >= limits.lower[i] && q[i] <= limits.upper[i]) && q[4].abs() <= q5_bound;
    let n = config.workspace_samples - 1;
    let point = |i: usize| path(i as f64 / n as f64);
    match config.branch_rule {
        BranchRule::FixedFromPose => {
            let mut q_start = None;
            let mut solutions = IkSolutions::new();
            for i in 0..=n {
                robot.inverse_matrix(&point(i), rotation.matrix(), &mut solutions).map_err(|_| Outside::Unreachable)?;
                let mut best: Option<(f64, Joints)> = None;
                for k in 0..solutions.len() {
                    let Some((q, b)) = solutions.get(k) else { continue };
                    if b.shoulder != branch.shoulder || b.elbow != branch.elbow {
                        continue;
                    }
                    // q1–q3 and |q5| are the same for both wrist branches.
                    if !within(&q) {
                        return Err(Outside::Limits);
                    }
                    let u = Joints::from_fn(|j, _| unwrap_near(q[j], q_near[j]));
                    let d = (u - q_near).norm_squared();
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, u));
                    }
                }
                let Some((_, q)) = best else {
                    return Err(Outside::Unreachable);
                };
                if i == 0 {
                    q_start = Some(q);
                }
            }
            q_start.ok_or(Outside::Unreachable)
        }
        BranchRule::Continuous => {
            let q_start =
                robot.inverse_near_matrix(start, rotation.matrix(), q_near).map_err(|_| Outside::Unreachable)?;
            if !within(&q_start) {
                return Err(Outside::Limits);
            }
            let mut q = q_start;
            for i in 1..=n {
                q = robot.inverse_near_matrix(&point(i), rotation.matrix(), &q).map_err(|_| Outside::Unreachable)?;
                if !within(&q) {
                    return Err(Outside::Limits);
                }
            }
            Ok(q_start)
        }
    }
}

/// The arm branch (shoulder, elbow; wrist +1) of joints `q`, from the IK solution nearest to them.
pub fn branch_of(robot: &Robot, q: &Joints) -> Branch {
    let (p, r) = robot.forward_matrix(q);
    let mut solutions = IkSolutions::new();
    if robot.inverse_matrix(&p, r.matrix(), &mut solutions).is_ok() {
        if let Some((_, b)) = solutions.nearest_index(q).and_then(|i| solutions.get(i)) {
            return b;
        }
    }
    Branch { shoulder: 1, elbow: 1, wrist: 1 }
}

/// One line of the test set (a trajectory without its speed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestLine {
    /// Pose index (1-based).
    pub pose: usize,
    /// Direction.
    pub direction: Direction,
    /// Offset d (mm).
    pub offset_mm: f64,
    /// Centre index (0 for d = 0; 0..3 = +n̂1, −n̂1, +n̂2, −n̂2 for d > 0).
    pub centre: usize,
    /// Start point p_c − h·d̂ (m).
    pub start: Vector3<f64>,
    /// End point p_c + h·d̂ (m), or the arc's end.
    pub end: Vector3<f64>,
    /// `None`: a straight line. `Some(p_c)`: a circular arc from `start` through this point to `end`.
    pub via: Option<Vector3<f64>>,
    /// Constant orientation R0.
    pub rotation: Rotation3<f64>,
    /// Initial joints: IK of the start pose near the singular pose's joints.
    pub q_start: Joints,
    /// The singular pose's joints.
    pub q_pose: Joints,
}

impl TestLine {
    /// Stable identifier `d{offset_mm}-p{pose}-c{centre}-l{direction}` (the speed is appended by the runner).
    pub fn id(&self) -> String {
        format!("d{}-p{}-c{}-l{}", self.offset_mm, self.pose, self.centre, self.direction.index)
    }

    /// The constant-speed segment at `speed` (m/s) sampled every `sample_time` (s), truncated to the last
    /// sample instant: when `2h/speed` is not a whole number of samples (0.58 m at 0.3 m/s is 966.67
    /// samples) the line ends at `p(v·m·T)`, at most `v·T` (0.8 mm at 0.4 m/s) short of `end`, so that every
    /// sample is exactly `T` after the previous one as the strict checker's backward differences assume.
    ///
    /// # Errors
    /// [`TrajectoryError`] for a non-positive speed or sample time, or a degenerate line.
    pub fn segment(&self, speed: f64, sample_time: f64) -> Result<Segment, TrajectoryError> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(TrajectoryError::NonPositive { field: "speed", value: speed });
        }
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(TrajectoryError::NonPositive { field: "sample_time", value: sample_time });
        }
        let path = match self.via {
            None => Path::Line(Line::new(self.start, self.end)?),
            Some(via) => Path::Arc(Arc::through_points(self.start, via, self.end)?),
        };
        let samples = path.length() / (speed * sample_time);
        let whole = (samples + SAMPLE_GRID_SLACK).floor();
        let path = if samples - whole > SAMPLE_GRID_SLACK && whole >= 1.0 {
            let keep = whole / samples;
            match path {
                Path::Line(_) => Path::Line(Line::new(self.start, self.start + (self.end - self.start) * keep)?),
                Path::Arc(arc) => {
                    Path::Arc(Arc::from_center(arc.center(), arc.axis(), arc.start(), arc.angle() * keep)?)
                }
            }
        } else {
            path
        };
        let length = path.length();
        Segment::new(path, Orientation::constant(self.rotation), TimeLaw::constant_speed(length, speed)?)
    }

    /// The one-segment program of [`TestLine::segment`].
    ///
    /// # Errors
    /// As [`TestLine::segment`].
    pub fn program(&self, speed: f64, sample_time: f64) -> Result<(Segment, Program<1>), TrajectoryError> {
        let segment = self.segment(speed, sample_time)?;
        let mut program = Program::<1>::new(sample_time)?;
        program.push(segment)?;
        Ok((segment, program))
    }
}

/// The arc of the arc test set ([`TestSetConfig::arc_radius`]) as a function of u ∈ [0, 1]: radius
/// `radius`, length `2·half_length`, through `centre` at u = 1/2 with tangent `d` there, bending towards
/// n̂ = unit(d × ẑ) (unit(d × x̂) when d is within 25° of vertical).
pub fn arc_through(
    centre: &Vector3<f64>,
    d: &Vector3<f64>,
    radius: f64,
    half_length: f64,
) -> impl Fn(f64) -> Vector3<f64> {
    let other = if d.z.abs() > 0.9 { Vector3::x() } else { Vector3::z() };
    let n = d.cross(&other).normalize();
    let (c, d, phi0) = (centre + n * radius, *d, half_length / radius);
    move |u: f64| {
        let phi = phi0 * (2.0 * u - 1.0);
        c - n * (radius * phi.cos()) + d * (radius * phi.sin())
    }
}

/// A duration within this many samples of a whole number of samples is on the sample grid.
pub const SAMPLE_GRID_SLACK: f64 = 1e-6;

/// Counts of the workspace filter for one offset.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct WorkspaceCount {
    /// Offset d (mm).
    pub offset_mm: f64,
    /// Candidate lines (poses × centres × directions).
    pub candidates: usize,
    /// Lines inside the workspace.
    pub inside: usize,
    /// Lines inside, per pose (in pose order of the selected poses).
    pub per_pose: Vec<usize>,
    /// Lines rejected because the IK does not exist somewhere.
    pub unreachable: usize,
    /// Lines rejected by the joint limits.
    pub limits: usize,
}

/// All lines inside the workspace for the selected `poses` (1-based indices; all if empty) and offset
/// `offset_mm` (mm), in the order pose → centre → direction, with the filter's counts.
pub fn lines_for_offset(
    robot: &Robot,
    config: &TestSetConfig,
    poses: &[usize],
    offset_mm: f64,
) -> (Vec<TestLine>, WorkspaceCount) {
    let all_poses = singular_poses(robot, config);
    let dirs = directions(config);
    let h = config.half_length;
    let mut lines = Vec::new();
    let mut count = WorkspaceCount { offset_mm, ..WorkspaceCount::default() };
    for pose in all_poses.iter().filter(|p| poses.is_empty() || poses.contains(&p.index)) {
        let branch = branch_of(robot, &pose.q);
        let mut inside = 0;
        for (centre_index, centre) in centres(pose, offset_mm * 1e-3).iter().enumerate() {
            for dir in &dirs {
                count.candidates += 1;
                let d = dir.unit();
                let (start, end, via, filtered) = match config.arc_radius {
                    None => {
                        let (start, end) = (centre - d * h, centre + d * h);
                        (
                            start,
                            end,
                            None,
                            workspace_filter(robot, config, &start, &end, &pose.rotation, branch, &pose.q),
                        )
                    }
                    Some(radius) => {
                        let arc = arc_through(centre, &d, radius, h);
                        let filtered = workspace_filter_along(robot, config, &arc, &pose.rotation, branch, &pose.q);
                        (arc(0.0), arc(1.0), Some(*centre), filtered)
                    }
                };
                match filtered {
                    Ok(q_start) => {
                        inside += 1;
                        lines.push(TestLine {
                            pose: pose.index,
                            direction: *dir,
                            offset_mm,
                            centre: centre_index,
                            start,
                            end,
                            via,
                            rotation: pose.rotation,
                            q_start,
                            q_pose: pose.q,
                        });
                    }
                    Err(Outside::Unreachable) => count.unreachable += 1,
                    Err(Outside::Limits) => count.limits += 1,
                }
            }
        }
        count.per_pose.push(inside);
        count.inside += inside;
    }
    (lines, count)
}

/// A deterministic subsample of at most `limit` lines: every ⌈n/limit⌉-th line (so that every pose keeps
/// some lines), in order.
pub fn subsample<T: Clone>(items: &[T], limit: Option<usize>) -> Vec<T> {
    match limit {
        Some(limit) if limit < items.len() => {
            let stride = items.len().div_ceil(limit.max(1));
            items.iter().step_by(stride).take(limit).cloned().collect()
        }
        _ => items.to_vec(),
    }
}
