//! Stable smoke run of the fuzz targets (`wristpass_cli::fuzzing`, the bodies of the cargo-fuzz targets
//! in `fuzz/`): the committed corpus, then deterministic random mutations of it, so that CI exercises
//! every target without nightly. `WRISTPASS_FUZZ_ITERATIONS=N` scales the mutation count (default per
//! target below); see `docs/reliability.md` for the libFuzzer runs.

mod common;

use std::fs;
use std::time::Instant;

use common::repo_root;
use wristpass_cli::fuzzing;

/// xorshift64*: deterministic, so that a failure is reproducible from the iteration number.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that break naive numeric code.
const NASTY: [f64; 10] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308, 1e15, 5e-324, 0.0, -0.0, 1.0];
/// The same as TOML text.
const NASTY_TEXT: [&str; 10] = ["nan", "inf", "-inf", "1e308", "-1e308", "1e15", "5e-324", "0", "-0.0", "\"x\""];

fn corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = repo_root().join("fuzz/corpus").join(target);
    let mut files: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let inputs: Vec<Vec<u8>> = files.iter().map(|p| fs::read(p).unwrap()).collect();
    assert!(!inputs.is_empty(), "empty corpus {}", dir.display());
    inputs
}

/// One random mutation of `input`: byte flips, insertions, deletions, a nasty f64 spliced in (binary
/// targets), a nasty number written over a number (text target), truncation, or a splice of two inputs.
fn mutate(rng: &mut Rng, input: &[u8], other: &[u8], text: bool) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        match rng.below(7) {
            0 if len > 0 => {
                let i = rng.below(len);
                v[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(len + 1);
                v.insert(i, rng.next() as u8);
            }
            2 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below(16.min(len - i));
                v.drain(i..i + n);
            }
            3 if !text => {
                let i = rng.below(len / 8 + 1) * 8;
                let bytes = NASTY[rng.below(NASTY.len())].to_le_bytes();
                v.splice(i.min(len)..(i + 8).min(len), bytes);
            }
            3 => {
                // Over the next number after a random point.
                let s = String::from_utf8_lossy(&v).into_owned();
                let from = rng.below(s.len() + 1);
                if let Some(start) =
                    s.char_indices().map(|(i, _)| i).filter(|&i| i >= from).find(|&i| s.as_bytes()[i].is_ascii_digit())
                {
                    let end = s[start..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                        .map_or(s.len(), |e| start + e);
                    let mut t = s[..start].to_string();
                    t.push_str(NASTY_TEXT[rng.below(NASTY_TEXT.len())]);
                    t.push_str(&s[end..]);
                    v = t.into_bytes();
                }
            }
            4 => v.truncate(rng.below(len + 1)),
            5 if !other.is_empty() => {
                let i = rng.below(len + 1);
                let j = rng.below(other.len());
                v.truncate(i);
                v.extend_from_slice(&other[j..]);
            }
            _ => {
                let i = rng.below(len + 1);
                let bytes = (rng.next() as f64 / 1e3 - 9e15).to_le_bytes();
                v.splice(i..i, bytes.iter().copied().take(if text { 0 } else { 8 }));
            }
        }
    }
    v
}

fn iterations(default: usize) -> usize {
    std::env::var("WRISTPASS_FUZZ_ITERATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn smoke(target: &str, run: fn(&[u8]), default_iterations: usize, text: bool) {
    let seeds = corpus(target);
    for s in &seeds {
        run(s);
    }
    let n = iterations(default_iterations);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ target.len() as u64);
    let start = Instant::now();
    for i in 0..n {
        let a = &seeds[rng.below(seeds.len())];
        let b = &seeds[rng.below(seeds.len())];
        let input = mutate(&mut rng, a, b, text);
        let caught = std::panic::catch_unwind(|| run(&input));
        assert!(caught.is_ok(), "{target}: iteration {i} broke an invariant; input (hex): {}", hex(&input));
    }
    eprintln!("{target}: {} corpus inputs and {n} mutations in {:.1} s", seeds.len(), start.elapsed().as_secs_f64());
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[test]
fn trajectory_file_target() {
    smoke("trajectory_file", fuzzing::trajectory_file, 10_000, true);
}

#[test]
fn ik_target() {
    smoke("ik", fuzzing::ik, 50_000, false);
}

#[test]
fn sas_step_target() {
    smoke("sas_step", fuzzing::sas_step, 300, false);
}
