//! Kinematics of the anthropomorphic arm of the paper's Table I (Craig's modified Denavit–Hartenberg
//! convention), with an optional base transform (world → Table-I frame 0), a fixed flange transform
//! (Table-I frame 6 → the manufacturer's flange) and a tool (TCP) transform.
//!
//! Conventions: joint values are in the **Table-I convention** (radians) unless a function says
//! otherwise ([`JointConvention`] converts from a manufacturer's convention); poses are world-frame
//! isometries in metres; twists are ordered `[v; ω]`.
//!
//! ```
//! use wristpass::kinematics::{presets, IkSolutions, Joints};
//! let robot = presets::comau_smart_six();
//! let q = Joints::new(0.3, -1.2, 0.4, 0.5, 0.6, -0.2);
//! let pose = robot.forward(&q);
//! let mut solutions = IkSolutions::new();
//! robot.inverse(&pose, &mut solutions).unwrap();
//! assert!(solutions.iter().any(|s| (s - q).norm() < 1e-9));
//! let nearest = robot.inverse_near(&pose, &q).unwrap();
//! assert!((nearest - q).norm() < 1e-9);
//! ```

mod differential;
mod error;
mod forward;
mod inverse;
pub mod presets;
mod robot;
mod trig;

pub use differential::{AngularEllipsoid, DifferentialError, WristAxes};
pub(crate) use differential::{Axes, Decoupled};
pub use error::{IkError, RobotError};
pub use forward::LinkFrames;
pub use inverse::{Branch, IkSolutions};
pub use robot::{JointConvention, JointLimits, Robot, RobotParameters};

/// Six joint values (rad, rad/s or rad/s², by context), Table-I convention.
pub type Joints = nalgebra::Vector6<f64>;
