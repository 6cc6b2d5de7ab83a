//! Kinematics benchmarks (work in progress).

fn main() {}
