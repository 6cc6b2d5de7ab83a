use nalgebra::{Quaternion, UnitQuaternion};
use rs_opw_kinematics::kinematic_traits::Kinematics;
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use wristpass::kinematics::{presets, Joints};

#[test]
fn probe() {
    for (name, p) in [("irb2400", Parameters::irb2400_10()), ("kr6", Parameters::kuka_kr6_r700_sixx()), ("m20ia", Parameters::fanuc_m20ia()), ("tx2", Parameters::staubli_tx2_140())] {
        let opw = presets::OpwParameters { a1: p.a1, a2: p.a2, b: p.b, c1: p.c1, c2: p.c2, c3: p.c3, c4: p.c4, offsets: p.offsets.map(|o| -o), sign_corrections: p.sign_corrections.map(f64::from) };
        let robot = presets::from_opw(&opw, [-360.0; 6], [360.0; 6]).unwrap();
        let k = OPWKinematics::new(p);
        let q = [0.3, -0.4, 0.5, 0.6, 0.7, -0.8];
        let theirs = k.forward(&q);
        let ours = robot.forward(&robot.parameters().convention.to_table(&Joints::from_row_slice(&q)));
        let tq = UnitQuaternion::from_quaternion(Quaternion::new(theirs.rotation.w, theirs.rotation.x, theirs.rotation.y, theirs.rotation.z));
        println!("{name}: ours t {:?} theirs t {:?} rot diff {}", ours.translation.vector.as_slice(), theirs.translation, ours.rotation.angle_to(&tq));
    }
}
