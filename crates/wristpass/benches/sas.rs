//! SAS cost: ns per `step` while idle (nominal IK) and during an active transient, and per
//! `begin_segment` (detector + plan + look-ahead), for the paper SAS and the predictive SAS. The plain
//! continuity IK is the in-process baseline the README quotes ratios against.
//!
//! The controller (what front ends call): one whole program through `Controller::update` against the same
//! program sampled and stepped through `Sas::step` on a planned SAS (per-sample throughput, so the ratio is the controller's
//! overhead per cycle), and `Controller::new` (validation and planning of the first segment).

use std::hint::black_box;

#[path = "common/fig10.rs"]
mod fig10;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use wristpass::sas::{LookaheadConfig, SasOutput};
use wristpass::trajectory::Sample;
use wristpass::{Controller, ControllerConfig, ControllerOutput, InitialState, Mode, Status};

fn bench(c: &mut Criterion) {
    let (sas0, segment, q0, program) = fig10::setup();
    let mut samples = Vec::new();
    let mut s = Sample::default();
    let mut k = 0;
    while program.sample(k, &mut s) {
        samples.push(s);
        k += 1;
    }
    // Record which samples are idle and which active in the paper SAS run.
    let mut sas = sas0.clone();
    sas.reset(&q0).unwrap();
    let plan = sas.begin_segment(&segment).unwrap().plan.unwrap();
    let first_active = samples.iter().position(|x| plan.contains(x.s)).unwrap();

    let robot = *sas0.robot();
    let mut group = c.benchmark_group("sas");
    group.bench_function("continuity_ik_baseline", |b| {
        let mut q = q0;
        let mut i = 0;
        b.iter(|| {
            let x = &samples[i % first_active];
            i += 1;
            if let Ok(n) = robot.inverse_near_matrix(&x.position, x.rotation.matrix(), &q) {
                q = n;
            }
            black_box(q)
        })
    });
    group.bench_function("step_idle", |b| {
        let mut out = SasOutput::default();
        let mut sas = sas0.clone();
        sas.reset(&q0).unwrap();
        sas.begin_segment(&segment).unwrap();
        let mut i = 0;
        b.iter(|| {
            let st = sas.step(black_box(&samples[i % first_active]), &mut out);
            i += 1;
            black_box(st)
        })
    });
    group.bench_function("step_active", |b| {
        // Snapshot at the window start, then step through the transient (restart from the snapshot).
        let mut sas = sas0.clone();
        sas.reset(&q0).unwrap();
        sas.begin_segment(&segment).unwrap();
        let mut out = SasOutput::default();
        for x in &samples[..first_active] {
            sas.step(x, &mut out);
        }
        let snapshot = sas.clone();
        let span = 150;
        let mut cur = snapshot.clone();
        let mut i = 0;
        b.iter(|| {
            if i == span {
                cur = snapshot.clone();
                i = 0;
            }
            let st = cur.step(black_box(&samples[first_active + i]), &mut out);
            i += 1;
            black_box(st)
        })
    });
    group.bench_function("begin_segment_paper", |b| {
        b.iter(|| {
            let mut sas = sas0.clone();
            sas.reset(&q0).unwrap();
            black_box(sas.begin_segment(black_box(&segment)).unwrap())
        })
    });
    let predictive = sas0.clone().with_lookahead(LookaheadConfig::predictive()).unwrap();
    group.bench_function("begin_segment_predictive", |b| {
        b.iter(|| {
            let mut sas = predictive.clone();
            sas.reset(&q0).unwrap();
            black_box(sas.begin_segment(black_box(&segment)).unwrap())
        })
    });
    group.finish();

    let mut group = c.benchmark_group("controller");
    group.throughput(Throughput::Elements(samples.len() as u64));
    let bounds = *sas0.bounds();
    let controller = |mode: Mode| {
        let config = ControllerConfig::new(mode);
        Controller::new(robot, bounds, config, program.clone(), InitialState::Joints(q0)).unwrap()
    };
    group.bench_function("program_through_sas_step", |b| {
        let mut planned = sas0.clone();
        planned.reset(&q0).unwrap();
        planned.begin_segment(&segment).unwrap();
        let (mut out, mut x) = (SasOutput::default(), Sample::default());
        b.iter_batched(
            || planned.clone(),
            |mut sas| {
                // Sampled on the fly, as the controller does.
                let mut k = 0;
                while program.sample(k, &mut x) {
                    black_box(sas.step(black_box(&x), &mut out));
                    k += 1;
                }
                sas
            },
            BatchSize::SmallInput,
        )
    });
    let fresh = controller(Mode::Paper);
    group.bench_function("program_through_controller_update", |b| {
        let mut out = ControllerOutput::default();
        b.iter_batched(
            || fresh.clone(),
            |mut c| {
                while !matches!(c.update(&mut out), Ok(Status::Finished) | Err(_)) {
                    black_box(&out);
                }
                c
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();

    let mut group = c.benchmark_group("controller_new");
    for mode in [Mode::Paper, Mode::Predictive] {
        group.bench_function(format!("{mode:?}"), |b| b.iter(|| black_box(controller(black_box(mode)))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
