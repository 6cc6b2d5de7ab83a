use wristpass::kinematics::presets;
use wristpass::sas::*;
use wristpass::trajectory::*;
use wristpass_campaign::testset::*;
use wristpass_campaign::judge::Judge;
use wristpass_campaign::run::simulate;
fn main() {
    let robot = presets::comau_smart_six();
    let cfg = TestSetConfig::default();
    let (lines, _) = lines_for_offset(&robot, &cfg, &[9], 0.0);
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let sas0 = Sas::new(robot, bounds, SasConfig::default()).unwrap().with_lookahead(LookaheadConfig { enabled: false, ..Default::default() }).unwrap();
    for l in lines.iter().step_by(40) {
        let (seg, prog) = l.program(0.4, 0.002).unwrap();
        let mut base = sas0;
        base.reset(&l.q_start).unwrap();
        let pred = base.begin_segment(&seg).unwrap();
        let Some(plan0) = pred.plan else { continue };
        let mut out = String::new();
        for d in [plan0.activation_distance, 0.05, 0.1, 0.15, 0.2, 0.25, 0.27, 0.28, 0.29] {
            let mut p = plan0;
            p.activation_distance = d; p.s_activate = (p.s_star - d).max(0.0); p.s_deactivate = p.s_star + d; p.clipped = p.s_star - d < 0.0;
            let mut sim = base; sim.override_plan(0, p);
            let mut j = Judge::new(robot, bounds, 0.002, 0.18);
            let mut k = 0;
            simulate(&mut sim, &prog, &mut k, &mut j, None, true);
            out += &format!(" d={d:.3}:{}", if j.success() { "ok".to_string() } else { format!("{:?}", j.first_failure) });
        }
        println!("l{} s*={:.3} {out}", l.direction.index, plan0.s_star);
    }
}
