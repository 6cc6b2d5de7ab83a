//! The RSI codec per cycle: decoding a controller datagram and encoding the reply (criterion medians).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wristpass::kinematics::Joints;
use wristpass_stream::protocol::{Command, Protocol, Reply};
use wristpass_stream::rsi::{decode, Rsi};

/// A datagram as a KR C4 sends it (ROS-I `kuka_rsi_simulator` layout).
const DATAGRAM: &[u8] = br#"<Rob Type="KUKA"><RIst X="445.000000" Y="0.000000" Z="890.000000" A="180.000000" B="0.000000" C="180.000000"/><RSol X="445.000000" Y="0.000000" Z="890.000000" A="180.000000" B="0.000000" C="180.000000"/><AIPos A1="0.000000" A2="-90.000000" A3="90.000000" A4="0.000000" A5="90.000000" A6="0.000000"/><ASPos A1="0.000000" A2="-90.000000" A3="90.000000" A4="0.000000" A5="90.000000" A6="0.000000"/><Delay D="0"/><IPOC>4208163812</IPOC></Rob>"#;

fn codec(c: &mut Criterion) {
    c.bench_function("rsi decode <Rob>", |b| b.iter(|| decode(black_box(DATAGRAM))));
    let mut rsi = Rsi::new();
    let state = rsi.decode(DATAGRAM).unwrap();
    let q = state.actual + Joints::repeat(1e-3);
    let mut buf = [0u8; 1024];
    c.bench_function("rsi encode <Sen>", |b| {
        b.iter(|| rsi.encode(black_box(&Reply { command: Command::Joints(q), stamp: state.stamp }), &mut buf))
    });
}

criterion_group!(benches, codec);
criterion_main!(benches);
