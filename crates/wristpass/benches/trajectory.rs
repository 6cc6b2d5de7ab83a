//! Cost of one trajectory sample: `Program::sample` (segment lookup + evaluation) and `Segment::sample_at`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Rotation3, Unit, Vector3};
use wristpass::math;
use wristpass::trajectory::{Arc, Line, Orientation, Path, Program, Sample, Segment, TimeLaw};

/// Accelerate along a line, turn a quarter circle at constant speed while re-orienting (SLERP),
/// decelerate along a line: the three time-law kinds that share a speed at the joints, plus a double-S.
fn program() -> Program<4> {
    let speed = 0.2;
    let r0 = Rotation3::from_axis_angle(&Vector3::y_axis(), math::PI);
    let r1 = math::axis_angle(&Unit::new_normalize(Vector3::new(0.2, 0.3, 1.0)), 1.0) * r0;
    let first = Line::new(Vector3::new(0.4, 0.0, 0.5), Vector3::new(0.6, 0.0, 0.5)).expect("line");
    let arc = Arc::from_center(Vector3::new(0.6, 0.1, 0.5), Vector3::z(), first.end(), math::PI / 2.0).expect("arc");
    let last = Line::new(arc.end(), arc.end() + Vector3::new(0.0, 0.3, 0.0)).expect("line");
    let back = Line::new(last.end(), first.start()).expect("line");
    let segments = [
        (
            Path::Line(first),
            Orientation::constant(r0),
            TimeLaw::trapezoid_with_speeds(first.length(), 0.0, speed, speed, 0.5),
        ),
        (
            Path::Arc(arc),
            Orientation::slerp(r0, r1, arc.length()).expect("slerp"),
            TimeLaw::constant_speed(arc.length(), speed),
        ),
        (
            Path::Line(last),
            Orientation::constant(r1),
            TimeLaw::trapezoid_with_speeds(last.length(), speed, speed, 0.0, 0.5),
        ),
        (
            Path::Line(back),
            Orientation::slerp(r1, r0, back.length()).expect("slerp"),
            TimeLaw::double_s(back.length(), 0.5, 2.0, 20.0),
        ),
    ];
    let mut program = Program::new(0.001).expect("sample time");
    for (path, orientation, law) in segments {
        program.push(Segment::new(path, orientation, law.expect("law")).expect("segment")).expect("push");
    }
    program
}

fn bench_sample(c: &mut Criterion) {
    let program = program();
    let count = program.sample_count();
    let mut out = Sample::default();
    let mut k = 0usize;
    c.bench_function("Program::sample", |b| {
        b.iter(|| {
            k = (k + 7919) % count;
            black_box(program.sample(black_box(k), &mut out));
            black_box(&out);
        })
    });
    let arc_segment = program.segments()[1];
    let duration = arc_segment.duration();
    let mut t = 0.0;
    c.bench_function("Segment::sample_at (arc, SLERP)", |b| {
        b.iter(|| {
            t = if t + 0.0137 > duration { 0.0 } else { t + 0.0137 };
            arc_segment.sample_at(black_box(t), &mut out);
            black_box(&out);
        })
    });
    let double_s_segment = program.segments()[3];
    let duration = double_s_segment.duration();
    c.bench_function("Segment::sample_at (line, double-S, SLERP)", |b| {
        b.iter(|| {
            t = if t + 0.0137 > duration { 0.0 } else { t + 0.0137 };
            double_s_segment.sample_at(black_box(t), &mut out);
            black_box(&out);
        })
    });
    let law = double_s_segment.time_law;
    let length = law.length();
    let mut s = 0.0;
    c.bench_function("TimeLaw::speed_at_s (double-S)", |b| {
        b.iter(|| {
            s = if s + 0.0137 > length { 0.0 } else { s + 0.0137 };
            black_box(law.speed_at_s(black_box(s)))
        })
    });
}

criterion_group!(benches, bench_sample);
criterion_main!(benches);
