fn main() {
    let chains = [("ur10.urdf","world","ee_link"),("ur5.urdf","world","ee_link"),("ur3.urdf","world","ee_link"),("ur10_joint_limited.urdf","world","ee_link"),("panda.urdf","panda_link0","panda_link8"),("panda_collision.urdf","panda_link0","panda_link8"),("iiwa14.urdf","base_link","tool0"),("iiwa7.urdf","lbr_iiwa_link_0","lbr_iiwa_link_7"),("kinova_jaco2.urdf","base","j2s6s200_end_effector"),("abb_irb140.urdf","base_link","tool0"),("kuka_kr16_2.urdf","base_link","tool0"),("kuka_kr120r2500pro.urdf","base_link","tool0"),("kuka_kr210l150.urdf","base_link","tool0"),("puma560.urdf","link1","link7")];
    for (f,b,t) in chains {
        match edmik::Chain::from_urdf_file(format!("../shared/robots/{f}"), b, t) {
            Ok(c) => { let q = vec![0.0; c.dof()]; let p = c.fk(&q); println!("{f}: dof {} tip {:?} lims {:?}", c.dof(), p.translation.vector.as_slice(), c.joints.iter().map(|j| j.limits.map(|l|(l.lower,l.upper))).collect::<Vec<_>>()); }
            Err(e) => println!("{f}: ERR {e}"),
        }
    }
}
