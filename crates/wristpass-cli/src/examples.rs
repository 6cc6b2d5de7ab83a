//! The example trajectory files of `examples/`, embedded so that `wristpass run --example NAME` works from
//! anywhere (a fresh clone, an installed binary).

/// `(name, file text)` of every embedded example, in documentation order.
pub const EXAMPLES: &[(&str, &str)] = &[
    ("fig10", include_str!("../../../examples/fig10.toml")),
    ("line_trapezoid", include_str!("../../../examples/line_trapezoid.toml")),
    ("arc", include_str!("../../../examples/arc.toml")),
    ("orientation_change", include_str!("../../../examples/orientation_change.toml")),
    ("double_s", include_str!("../../../examples/double_s.toml")),
    ("custom_robot", include_str!("../../../examples/custom_robot.toml")),
    ("tuned_coefficients", include_str!("../../../examples/tuned_coefficients.toml")),
];

/// The text of example `name` (with or without the `.toml` suffix).
pub fn get(name: &str) -> Option<&'static str> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    EXAMPLES.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The example names, comma-separated.
pub fn names() -> String {
    EXAMPLES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}
