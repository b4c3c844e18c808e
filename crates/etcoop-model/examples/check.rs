use etcoop_model::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::algorithms::grasp_map::grasp_pseudo_inverse;
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::presets::paper_system;
fn main() {
    let sys = paper_system();
    let mut ws = sys.data();
    let xo = [0.15, 0.10, 0.0];
    let q = sys.grasp_configuration(xo).unwrap();
    println!("q = {:?}", q.as_slice());
    let qd = vec![0.0; 6];
    let zero = vec![0.0; 6];
    closed_chain_dynamics(&sys, &mut ws, q.as_slice(), &qd, xo, [0.0; 3], &zero, &zero).unwrap();
    for i in 0..2 {
        println!("det J{} = {}", i, ws.arms[i].jac.determinant());
    }
    println!("passive xodd {:?} F {:?}", ws.xodd, ws.wrench);
    let (wp, _) = grasp_pseudo_inverse(&ws.w_from());
    let go = nalgebra::DVector::from_vec(vec![0.0, 5.0 * 9.8, 0.0]);
    let fo = &wp * &go;
    let mut tau = vec![0.0; 6];
    for i in 0..2 {
        gravity_torque(&sys.arms[i], &mut ws.arms[i], 9.8);
        let j = &ws.arms[i].jac;
        let f = fo.rows(3 * i, 3);
        let t = &ws.arms[i].gravity + j.transpose() * f;
        for r in 0..3 {
            tau[3 * i + r] = t[r];
        }
    }
    closed_chain_dynamics(&sys, &mut ws, q.as_slice(), &qd, xo, [0.0; 3], &tau, &zero).unwrap();
    println!("gc xodd {:?} F {:?} qdd {:?}", ws.xodd, ws.wrench, ws.qdd);
}
