#!/usr/bin/env python3
"""Independent check of etcoop's URDF export with Pinocchio (`pip install pin`).

Not run by `cargo test` (it needs Python and Pinocchio). Two modes:

  Print M, nle(q, v) and G of one URDF at given q, v:
      python3 tools/urdf-check/check_urdf.py print ARM.urdf --q 0.1 0.2 0.3 --v 0 0 0 [--g 9.8]

  Compare with etcoop's own numbers written by the example `urdf_dump`:
      cargo run -p etcoop-model --example urdf_dump -- target/urdf-check
      python3 tools/urdf-check/check_urdf.py compare target/urdf-check/manifest.json [--tol 1e-9]

Loading conventions (see crates/etcoop-model/src/urdf.rs): gravity along -z with etcoop's g;
the reflected rotor inertia Ge^2 I_m of each joint is read from the XML comment
`armature (...) of jointN: VALUE kg m^2` and set as `model.armature`; `<dynamics damping>` is
viscous friction (Pinocchio's nle excludes it, so it is compared separately against the
manifest's friction values). Continuous joints have nq = 2 in Pinocchio (cos, sin); the joint
angle q maps to (cos q, sin q). The tool pose is read from the `tool` frame: (x, z) of its
translation and the angle about -y, phi = atan2(R[2,0], R[0,0]).

Compared: M (CRBA incl. armature), nle - G = C(q, v) v, G, C (Pinocchio's Coriolis matrix), the
tool pose and the tool Jacobian (rows v_x, v_z, omega about -y, in LOCAL_WORLD_ALIGNED).
With --mujoco (needs `pip install mujoco`), the same URDF is also loaded by MuJoCo's own URDF
parser (armature set from the manifest, gravity -z) and its M (mj_fullM) and qfrc_bias
(= C v + G) are compared too, plus the damping MuJoCo parsed.
Exit status 1 if any difference exceeds --tol.
"""
import argparse
import json
import math
import os
import re
import sys

import numpy as np
import pinocchio as pin

ARMATURE_RE = re.compile(r"armature[^:]*? of (\S+?): ([-+0-9.eE]+) kg m\^2")


def load(urdf_path, g):
    """Pinocchio model and data of a URDF, armature from the comments, gravity (0, 0, -g)."""
    text = open(urdf_path, encoding="utf-8").read()
    model = pin.buildModelFromXML(text)
    model.gravity.linear = np.array([0.0, 0.0, -g])
    found = {}
    for joint, value in ARMATURE_RE.findall(text):
        found[joint] = float(value)
    for jid in range(1, model.njoints):
        name = model.names[jid]
        if name not in found:
            raise SystemExit(f"{urdf_path}: no armature comment for joint {name}")
        model.armature[model.joints[jid].idx_v] = found[name]
    return model, model.createData()


def to_pin_q(model, q):
    """Joint angles -> Pinocchio configuration (continuous joints use (cos, sin))."""
    qp = pin.neutral(model)
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        a = q[j.idx_v]
        if j.nq == 2:
            qp[j.idx_q] = math.cos(a)
            qp[j.idx_q + 1] = math.sin(a)
        else:
            qp[j.idx_q] = a
    return qp


def evaluate(model, data, q, v):
    """M, nle, G, C, tool pose (x, z, phi) and tool Jacobian (3 x n) at (q, v)."""
    qp = to_pin_q(model, np.asarray(q, dtype=float))
    v = np.asarray(v, dtype=float)
    M = pin.crba(model, data, qp).copy()
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    nle = pin.nonLinearEffects(model, data, qp, v).copy()
    G = pin.computeGeneralizedGravity(model, data, qp).copy()
    C = pin.computeCoriolisMatrix(model, data, qp, v).copy()
    fid = model.getFrameId("tool")
    pin.computeJointJacobians(model, data, qp)
    pin.updateFramePlacements(model, data)
    T = data.oMf[fid]
    R = T.rotation
    pose = np.array([T.translation[0], T.translation[2], math.atan2(R[2, 0], R[0, 0])])
    J6 = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    J = np.vstack([J6[0], J6[2], -J6[4]])  # v_x, v_z, rotation rate about -y
    return M, nle, G, C, pose, J


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def cmd_print(args):
    model, data = load(args.urdf, args.g)
    M, nle, G, C, pose, J = evaluate(model, data, args.q, args.v)
    np.set_printoptions(precision=12, suppress=False, linewidth=160)
    print("armature =", model.armature)
    print("damping  =", model.damping)
    print("M =\n", M)
    print("nle(q, v) =", nle)
    print("G =", G)
    print("C =\n", C)
    print("tool pose (x, z, phi) =", pose)
    print("tool J =\n", J)


def mujoco_diffs(urdf_path, arm):
    """Max differences of MuJoCo's M, bias force and damping against the manifest's values."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(open(urdf_path, encoding="utf-8").read())
    if m.nv != arm["dof"]:
        raise SystemExit(f"{arm['name']}: MuJoCo nv = {m.nv}, etcoop n = {arm['dof']}")
    m.opt.gravity[:] = [0.0, 0.0, -arm["gravity"]]
    m.dof_armature[:] = arm["armature"]
    d = mujoco.MjData(m)
    out = {"mj_M": 0.0, "mj_bias": 0.0, "mj_damping": float(np.abs(m.dof_damping - np.asarray(arm["damping"])).max())}
    for c in arm["configs"]:
        d.qpos[:] = c["q"]
        d.qvel[:] = c["v"]
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        try:
            mujoco.mj_fullM(m, d, M)  # MuJoCo >= 3.3 signature
        except TypeError:
            mujoco.mj_fullM(m, M, d.qM)
        out["mj_M"] = max(out["mj_M"], np.abs(M - np.asarray(c["M"])).max())
        bias = np.asarray(c["Cv"]) + np.asarray(c["G"])
        out["mj_bias"] = max(out["mj_bias"], np.abs(d.qfrc_bias - bias).max())
    return out


def cmd_compare(args):
    manifest = json.load(open(args.manifest, encoding="utf-8"))
    root = os.path.dirname(os.path.abspath(args.manifest))
    worst = {"M": 0.0, "G": 0.0, "nle": 0.0, "Cv": 0.0, "C": 0.0, "pose": 0.0, "J": 0.0, "damping": 0.0}
    for arm in manifest["arms"]:
        model, data = load(os.path.join(root, arm["urdf"]), arm["gravity"])
        n = arm["dof"]
        if model.nv != n:
            raise SystemExit(f"{arm['name']}: Pinocchio nv = {model.nv}, etcoop n = {n}")
        dmp = np.abs(np.asarray(model.damping) - np.asarray(arm["damping"])).max()
        worst["damping"] = max(worst["damping"], dmp)
        per_arm = {}
        for c in arm["configs"]:
            M, nle, G, C, pose, J = evaluate(model, data, c["q"], c["v"])
            Me, Ge, Cve, Ce = (np.asarray(c[k]) for k in ("M", "G", "Cv", "C"))
            d = {
                "M": np.abs(M - Me).max(),
                "G": np.abs(G - Ge).max(),
                "nle": np.abs(nle - (Cve + Ge)).max(),
                "Cv": np.abs((nle - G) - Cve).max(),
                "C": np.abs(C - Ce).max(),
                "pose": max(
                    abs(pose[0] - c["tool_pose"][0]),
                    abs(pose[1] - c["tool_pose"][1]),
                    abs(wrap(pose[2] - c["tool_pose"][2])),
                ),
                "J": np.abs(J - np.asarray(c["J"])).max(),
            }
            for k, val in d.items():
                worst[k] = max(worst[k], val)
                per_arm[k] = max(per_arm.get(k, 0.0), val)
        if args.mujoco:
            for k, val in mujoco_diffs(os.path.join(root, arm["urdf"]), arm).items():
                worst[k] = max(worst.get(k, 0.0), val)
                per_arm[k] = max(per_arm.get(k, 0.0), val)
        print(f"{arm['name']:>10} (n={n}): " + ", ".join(f"|d{k}|={v:.2e}" for k, v in per_arm.items()))
    print("max over all arms and configurations: " + ", ".join(f"|d{k}|={v:.2e}" for k, v in worst.items()))
    bad = {k: v for k, v in worst.items() if not v <= args.tol}
    if bad:
        print(f"FAIL: above tol {args.tol:g}: {bad}")
        return 1
    print(f"OK: all differences <= {args.tol:g}")
    return 0


def name_index(model, names):
    """Pinocchio velocity index of each etcoop joint (by name) and configuration mapper."""
    idx = []
    for nm in names:
        jid = model.getJointId(nm)
        if jid >= model.njoints:
            raise SystemExit(f"Pinocchio has no joint named {nm}")
        idx.append(model.joints[jid].idx_v)
    return np.asarray(idx)


def evaluate3d(model, data, names, q, v, tool):
    """M, nle, G, C, tool position, rotation, J (6 x n, LOCAL_WORLD_ALIGNED) and the classical
    tool acceleration at zero joint acceleration (= Jdot qd), all in etcoop's joint order."""
    idx = name_index(model, names)
    qe = np.zeros(model.nv)
    ve = np.zeros(model.nv)
    qe[idx] = q
    ve[idx] = v
    qp = to_pin_q(model, qe)
    M = pin.crba(model, data, qp).copy()
    M = np.triu(M) + np.triu(M, 1).T
    nle = pin.nonLinearEffects(model, data, qp, ve).copy()
    G = pin.computeGeneralizedGravity(model, data, qp).copy()
    C = pin.computeCoriolisMatrix(model, data, qp, ve).copy()
    fid = model.getFrameId(tool)
    pin.forwardKinematics(model, data, qp, ve, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, qp)
    pin.updateFramePlacements(model, data)
    T = data.oMf[fid]
    J6 = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    jdqd = np.concatenate([acc.linear, acc.angular])
    ix = np.ix_(idx, idx)
    return M[ix], nle[idx], G[idx], C[ix], T.translation.copy(), T.rotation.copy(), J6[:, idx], jdqd


def mujoco_diffs3d(urdf_path, arm):
    """Max differences of MuJoCo's M, bias force and damping (joints matched by name)."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(open(urdf_path, encoding="utf-8").read())
    if m.nv != arm["dof"]:
        raise SystemExit(f"{arm['name']}: MuJoCo nv = {m.nv}, etcoop n = {arm['dof']}")
    m.opt.gravity[:] = [0.0, 0.0, -arm["gravity"]]
    dof = np.asarray([m.joint(nm).dofadr[0] for nm in arm["joints"]])
    qadr = np.asarray([m.joint(nm).qposadr[0] for nm in arm["joints"]])
    m.dof_armature[dof] = arm["armature"]
    d = mujoco.MjData(m)
    out = {"mj_M": 0.0, "mj_bias": 0.0, "mj_damping": float(np.abs(m.dof_damping[dof] - np.asarray(arm["damping"])).max())}
    for c in arm["configs"]:
        d.qpos[qadr] = c["q"]
        d.qvel[dof] = c["v"]
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        try:
            mujoco.mj_fullM(m, d, M)
        except TypeError:
            mujoco.mj_fullM(m, M, d.qM)
        out["mj_M"] = max(out["mj_M"], np.abs(M[np.ix_(dof, dof)] - np.asarray(c["M"])).max())
        bias = np.asarray(c["Cv"]) + np.asarray(c["G"])
        out["mj_bias"] = max(out["mj_bias"], np.abs(d.qfrc_bias[dof] - bias).max())
    return out


def cmd_compare3d(args):
    manifest = json.load(open(args.manifest, encoding="utf-8"))
    root = os.path.dirname(os.path.abspath(args.manifest))
    worst = {}
    for arm in manifest["arms"]:
        path = os.path.join(root, arm["urdf"])
        model, data = load(path, arm["gravity"])
        if model.nv != arm["dof"]:
            raise SystemExit(f"{arm['name']}: Pinocchio nv = {model.nv}, etcoop n = {arm['dof']}")
        idx = name_index(model, arm["joints"])
        per_arm = {"damping": float(np.abs(np.asarray(model.damping)[idx] - np.asarray(arm["damping"])).max())}
        for c in arm["configs"]:
            M, nle, G, C, p, R, J, jd = evaluate3d(model, data, arm["joints"], c["q"], c["v"], arm["tool"])
            d = {
                "M": np.abs(M - np.asarray(c["M"])).max(),
                "G": np.abs(G - np.asarray(c["G"])).max(),
                "Cv": np.abs((nle - G) - np.asarray(c["Cv"])).max(),
                "C": np.abs(C - np.asarray(c["C"])).max(),
                "pos": np.abs(p - np.asarray(c["tool_position"])).max(),
                "rot": np.abs(R - np.asarray(c["tool_rotation"])).max(),
                "J": np.abs(J - np.asarray(c["J"])).max(),
                "Jdot_qd": np.abs(jd - np.asarray(c["Jdot_qd"])).max(),
            }
            for k, val in d.items():
                per_arm[k] = max(per_arm.get(k, 0.0), float(val))
        if args.mujoco:
            for k, val in mujoco_diffs3d(path, arm).items():
                per_arm[k] = max(per_arm.get(k, 0.0), val)
        for k, val in per_arm.items():
            worst[k] = max(worst.get(k, 0.0), val)
        print(f"{arm['name']:>10} (n={arm['dof']}): " + ", ".join(f"|d{k}|={v:.2e}" for k, v in per_arm.items()))
    print("max over all arms and configurations: " + ", ".join(f"|d{k}|={v:.2e}" for k, v in worst.items()))
    bad = {k: v for k, v in worst.items() if not v <= args.tol}
    if bad:
        print(f"FAIL: above tol {args.tol:g}: {bad}")
        return 1
    print(f"OK: all differences <= {args.tol:g}")
    return 0


def cmd_compare_cli(args):
    """An `etcoop export-urdf` file against `etcoop dynamics --json` of the same arm."""
    import xml.etree.ElementTree as ET

    dyn = json.load(open(args.dynamics, encoding="utf-8"))
    model, data = load(args.urdf, args.g)
    names = [j.get("name") for j in ET.parse(args.urdf).getroot().iter("joint") if j.get("type") in ("revolute", "continuous")]
    tool = args.tool
    M, nle, G, C, p, R, J, jd = evaluate3d(model, data, names, dyn["q"], dyn["qd"], tool)
    pose = np.asarray(dyn["tool_pose"])
    d = {
        "M": np.abs(M - np.asarray(dyn["M"])).max(),
        "C": np.abs(C - np.asarray(dyn["C"])).max(),
        "G": np.abs(G - np.asarray(dyn["G"])).max(),
        "Cv": np.abs((nle - G) - np.asarray(dyn["C"]) @ np.asarray(dyn["qd"])).max(),
        "J": np.abs(J - np.asarray(dyn["J"])).max(),
        "Jdot_qd": np.abs(jd - np.asarray(dyn["Jdot_qd"])).max(),
        "pos": np.abs(p - pose[:3]).max(),
        "rot": np.abs(R - np.asarray(dyn["tool_rotation"])).max(),
    }
    if args.mujoco:
        import mujoco

        m = mujoco.MjModel.from_xml_string(open(args.urdf, encoding="utf-8").read())
        m.opt.gravity[:] = [0.0, 0.0, -args.g]
        dof = np.asarray([m.joint(nm).dofadr[0] for nm in names])
        qadr = np.asarray([m.joint(nm).qposadr[0] for nm in names])
        arm = np.asarray([float(v) for _, v in sorted(((names.index(k), v) for k, v in ARMATURE_RE.findall(open(args.urdf).read())))])
        m.dof_armature[dof] = arm
        dd = mujoco.MjData(m)
        dd.qpos[qadr] = dyn["q"]
        dd.qvel[dof] = dyn["qd"]
        mujoco.mj_forward(m, dd)
        Mm = np.zeros((m.nv, m.nv))
        try:
            mujoco.mj_fullM(m, dd, Mm)
        except TypeError:
            mujoco.mj_fullM(m, Mm, dd.qM)
        bias = np.asarray(dyn["C"]) @ np.asarray(dyn["qd"]) + np.asarray(dyn["G"])
        d["mj_M"] = np.abs(Mm[np.ix_(dof, dof)] - np.asarray(dyn["M"])).max()
        d["mj_bias"] = np.abs(dd.qfrc_bias[dof] - bias).max()
    print(", ".join(f"|d{k}|={float(v):.2e}" for k, v in d.items()))
    bad = {k: float(v) for k, v in d.items() if not v <= args.tol}
    if bad:
        print(f"FAIL: above tol {args.tol:g}: {bad}")
        return 1
    print(f"OK: all differences <= {args.tol:g}")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    pp = sub.add_parser("print", help="print M, nle, G of one URDF")
    pp.add_argument("urdf")
    pp.add_argument("--q", type=float, nargs="+", required=True)
    pp.add_argument("--v", type=float, nargs="+", required=True)
    pp.add_argument("--g", type=float, default=9.8)
    pc = sub.add_parser("compare", help="compare with the manifest written by the urdf_dump example")
    pc.add_argument("manifest")
    pc.add_argument("--tol", type=float, default=1e-9)
    pc.add_argument("--mujoco", action="store_true", help="also load the URDFs in MuJoCo and compare")
    p3 = sub.add_parser("compare-3d", help="compare spatial arms with the manifest written by the urdf_dump_3d example")
    p3.add_argument("manifest")
    p3.add_argument("--tol", type=float, default=1e-8)
    p3.add_argument("--mujoco", action="store_true", help="also load the URDFs in MuJoCo and compare")
    pl = sub.add_parser("compare-cli", help="an `etcoop export-urdf` file against `etcoop dynamics --json` of the same arm")
    pl.add_argument("urdf")
    pl.add_argument("dynamics")
    pl.add_argument("--g", type=float, default=9.8)
    pl.add_argument("--tool", default="tool")
    pl.add_argument("--tol", type=float, default=1e-8)
    pl.add_argument("--mujoco", action="store_true")
    args = p.parse_args()
    if args.cmd == "compare-cli":
        return cmd_compare_cli(args)
    if args.cmd == "compare-3d":
        return cmd_compare3d(args)
    if args.cmd == "print":
        cmd_print(args)
        return 0
    return cmd_compare(args)


if __name__ == "__main__":
    sys.exit(main())
