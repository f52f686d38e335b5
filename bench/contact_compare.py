#!/usr/bin/python3
"""Single-contact scenarios in basalt, LIGGGHTS 3.8 and LAMMPS, against theory.

    bench/contact_compare.py --driver BUILD/bench/basalt_contact_driver [--work DIR]
        [--dt 1e-5] [--only a,b,c,d] [--codes basalt,liggghts,lammps] [--json OUT.json]

Every scenario is run with the same particles, velocities and spins in the three codes; the
peers get the contact law that `basalt export` writes (coupling/src/io/export_deck.cpp):

* LIGGGHTS: `pair_style gran model hertz tangential history limitForce on`,
  coefficientRestitution = the e whose closed-form damping equals basalt's (calibrated) c_n.
* LAMMPS: `pair_style granular hertz/material E e_tsuji nu tangential mindlin NULL x_gt mu
  damping tsuji limit_damping`, alpha_tsuji = c_n sqrt(3/2), x_gt = (c_t/c_n) sqrt(4G*/E*).

Scenarios (docs/dem-peers.md, "Contact law against LIGGGHTS and LAMMPS"):

(a) oblique impacts, sphere-sphere (ff), sphere on a fixed base sphere (fb) and on the flat wall,
    |v| = 0.5 m/s, no initial spin, impact angles from near-normal to grazing. Outcome:
    normal restitution e_n, tangential restitution of the contact point e_t = -v_t'/v_t, the
    spin after impact, and max |F_t|/(mu F_n) during the contact. Theory (rigid-body, Walton):
    gross sliding when psi = tan(theta) / (mu (1+e_n) (1+1/K)) >= 1 (K = 2/5), then
    e_t = 1 - 1/psi exactly, independent of stiffness and damping.
(b) a sphere launched sliding on the flat wall (v0, no spin; gravity normal to the wall):
    theory: slides with -mu g until v = 5/7 v0 at t = 2 v0 / (7 mu g), then rolls; and a sphere
    rolling off the top of a fixed base sphere (separation angle and the spin there).
(c) persistent contact, tangential spring alone: a sphere resting on the wall gets a small
    tangential kick (sticks); the contact point oscillates with omega_t = sqrt(k_t/m_t),
    m_t = (2/7) m, and decays with the tangential damping: log decrement -> c_t.
(d) head-on normal impacts (ff, fb, wall) at 0.05, 0.5, 2 m/s: e_n.

Measured numbers and what they mean: docs/dem-peers.md, "Contact law against LIGGGHTS and LAMMPS".
One run of everything takes about 1.5 min (dt = 1e-5 s) on one core.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

R1 = 0.0025        # flow sphere radius (d = 5 mm)
RB = 0.00125       # base sphere radius (d_b = d/2)
RHO = 2650.0
E_MOD, NU = 5e7, 0.4
C0 = 0.025         # centre of the periodic basalt box (0.05 m)
BOX = 0.05


def mass(r):
    return RHO * 4.0 / 3.0 * math.pi * r ** 3


# ---------------------------------------------------------------------------------------------
# parameters of the exported law

def liggghts_equivalent_restitution(c_n):
    beta = -c_n / (2.0 * math.sqrt(5.0 / 6.0))
    return math.exp(math.pi * beta / math.sqrt(1.0 - beta * beta))


def tsuji_alpha(e):
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3 + 27.467 * e ** 4
            - 18.022 * e ** 5 + 4.8218 * e ** 6)


def tsuji_restitution_for_alpha(alpha):
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if tsuji_alpha(mid) > alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def basalt_params(driver, e, mu):
    out = subprocess.run([driver, "kind=wall", "steps=0", f"e={e}", f"mu={mu}",
                          f"z1={2 * R1}"], capture_output=True, text=True, check=True).stdout
    head = out.splitlines()[0].lstrip("# ").split()
    return {k: float(v) for k, v in (w.split("=") for w in head)}


# ---------------------------------------------------------------------------------------------
# one scenario = kind, particles, gravity, dt, steps

def scenario(name, kind, parts, steps, dt, every=1, gravity=(0.0, 0.0, 0.0), base=None,
             e=0.8, mu=0.5, meta=None):
    return {"name": name, "kind": kind, "parts": parts, "steps": steps, "dt": dt,
            "every": every, "gravity": gravity, "base": base, "e": e, "mu": mu,
            "meta": meta or {}}


def part(r, x, v=(0, 0, 0), w=(0, 0, 0)):
    return {"r": r, "x": list(x), "v": list(v), "w": list(w)}


def run_basalt(driver, sc):
    args = [driver, f"kind={sc['kind']}", f"dt={sc['dt']}", f"steps={sc['steps']}",
            f"every={sc['every']}", f"e={sc['e']}", f"mu={sc['mu']}", f"E={E_MOD}", f"nu={NU}",
            f"rho={RHO}", f"box={BOX}"]
    g = sc["gravity"]
    args += [f"gx={g[0]}", f"gy={g[1]}", f"gz={g[2]}"]
    for k, p in enumerate(sc["parts"], 1):
        args += [f"r{k}={p['r']}", f"x{k}={p['x'][0]}", f"y{k}={p['x'][1]}", f"z{k}={p['x'][2]}",
                 f"vx{k}={p['v'][0]}", f"vy{k}={p['v'][1]}", f"vz{k}={p['v'][2]}",
                 f"wx{k}={p['w'][0]}", f"wy{k}={p['w'][1]}", f"wz{k}={p['w'][2]}"]
    if sc["base"]:
        b = sc["base"]
        args += [f"rb={b['r']}", f"xb={b['x'][0]}", f"yb={b['x'][1]}", f"zb={b['x'][2]}"]
    out = subprocess.run(args, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError("basalt driver failed: " + out.stderr)
    lines = [l for l in out.stdout.splitlines() if not l.startswith("#")]
    cols = lines[0].split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    n = len(sc["parts"])
    traj = {"step": data[:, 0].astype(int)}
    for k in range(1, n + 1):
        for q in ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz"):
            traj[f"{q}{k}"] = data[:, cols.index(f"{q}{k}")]
    return traj


def data_file(sc, path):
    atoms, vel = [], []
    for k, p in enumerate(sc["parts"], 1):
        atoms.append(f"{k} 1 {2 * p['r']:.17g} {RHO:.17g} {p['x'][0]:.17g} {p['x'][1]:.17g} "
                     f"{p['x'][2]:.17g}")
        vel.append(f"{k} {p['v'][0]:.17g} {p['v'][1]:.17g} {p['v'][2]:.17g} {p['w'][0]:.17g} "
                   f"{p['w'][1]:.17g} {p['w'][2]:.17g}")
    if sc["base"]:
        k = len(sc["parts"]) + 1
        b = sc["base"]
        atoms.append(f"{k} 2 {2 * b['r']:.17g} {RHO * 1e9:.10g} {b['x'][0]:.17g} {b['x'][1]:.17g} "
                     f"{b['x'][2]:.17g}")
        vel.append(f"{k} 0 0 0 0 0 0")
    zlo = -0.005 if sc["kind"] == "wall" else 0.0
    with open(path, "w") as f:
        f.write(f"contact_compare scenario {sc['name']}\n\n{len(atoms)} atoms\n2 atom types\n\n")
        f.write(f"0 {BOX} xlo xhi\n0 {BOX} ylo yhi\n{zlo} {BOX} zlo zhi\n\nAtoms\n\n")
        f.write("\n".join(atoms) + "\n\nVelocities\n\n" + "\n".join(vel) + "\n")


def peer_deck(sc, engine, par):
    g = sc["gravity"]
    gm = math.sqrt(sum(x * x for x in g))
    lines = []
    if engine == "liggghts":
        lines += ["atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
                  "communicate single vel yes", "units si", "read_data contact.data",
                  "neighbor 0.0005 bin", "neigh_modify delay 0 exclude type 2 2",
                  f"fix m1 all property/global youngsModulus peratomtype {E_MOD} {E_MOD}",
                  f"fix m2 all property/global poissonsRatio peratomtype {NU} {NU}"]
        el = par["liggghts_e"]
        lines += [f"fix m3 all property/global coefficientRestitution peratomtypepair 2 "
                  f"{el:.17g} {el:.17g} {el:.17g} {el:.17g}",
                  f"fix m4 all property/global coefficientFriction peratomtypepair 2 "
                  f"{sc['mu']} {sc['mu']} {sc['mu']} {sc['mu']}",
                  "pair_style gran model hertz tangential history limitForce on",
                  "pair_coeff * *", f"timestep {sc['dt']:.17g}", "group flow type 1"]
        if sc["kind"] == "wall":
            # LIGGGHTS 3.8 takes the model settings of a wall after the primitive
            lines.append("fix wall flow wall/gran model hertz tangential history primitive type 2 "
                         "zplane 0.0 limitForce on")
        fmt = "%d" + " %.17g" * 12
        dump_mod = f'dump_modify d sort id format "{fmt}"'
    else:
        coeff = (f"hertz/material {E_MOD} {par['tsuji_e']:.17g} {NU} tangential mindlin NULL "
                 f"{par['x_gt']:.17g} {sc['mu']} damping tsuji limit_damping")
        lines += ["atom_style sphere", "atom_modify map array", "boundary f f f", "newton off",
                  "comm_modify vel yes", "units si", "read_data contact.data",
                  "neighbor 0.0005 bin", "neigh_modify delay 0 exclude type 2 2",
                  "pair_style granular", f"pair_coeff * * {coeff}",
                  f"timestep {sc['dt']:.17g}", "group flow type 1"]
        if sc["kind"] == "wall":
            lines.append(f"fix wall flow wall/gran granular {coeff} zplane 0.0 NULL")
        dump_mod = "dump_modify d sort id format float %.17g"
    lines.append("fix integr flow nve/sphere")
    if gm > 0:
        lines.append(f"fix grav flow gravity {gm:.17g} vector {g[0] / gm:.17g} {g[1] / gm:.17g} "
                     f"{g[2] / gm:.17g}")
    lines += [f"dump d flow custom {sc['every']} out.dump id x y z vx vy vz omegax omegay omegaz "
              "fx fy fz", dump_mod, "thermo 100000", f"run {sc['steps']}"]
    return "\n".join(lines) + "\n"


def read_dump(path, n):
    with open(path) as f:
        lines = f.read().splitlines()
    steps, rows = [], []
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            cnt = int(lines[i + 3])
            block = [[float(x) for x in l.split()] for l in lines[i + 9:i + 9 + cnt]]
            if cnt == n:
                block.sort(key=lambda r: r[0])
                steps.append(step)
                rows.append([v for r in block for v in r[1:]])
            i += 9 + cnt
        else:
            i += 1
    data = np.array(rows)
    traj = {"step": np.array(steps)}
    names = ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz")
    for k in range(n):
        for j, q in enumerate(names):
            traj[f"{q}{k + 1}"] = data[:, 12 * k + j]
    return traj


def run_peer(sc, engine, par, work):
    d = os.path.join(work, engine, sc["name"])
    os.makedirs(d, exist_ok=True)
    data_file(sc, os.path.join(d, "contact.data"))
    with open(os.path.join(d, "in.contact"), "w") as f:
        f.write(peer_deck(sc, engine, par))
    exe = "liggghts" if engine == "liggghts" else "lmp"
    out = subprocess.run([exe, "-in", "in.contact", "-log", "log.contact", "-screen", "none"],
                         cwd=d, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    if out.returncode != 0 or not os.path.exists(os.path.join(d, "out.dump")):
        raise RuntimeError(f"{engine} failed in {d}: {out.stdout[-2000:]} {out.stderr[-2000:]}")
    return read_dump(os.path.join(d, "out.dump"), len(sc["parts"]))


# ---------------------------------------------------------------------------------------------
# analysis

def pos(t, k):
    return np.stack([t[f"x{k}"], t[f"y{k}"], t[f"z{k}"]], axis=-1)


def vel(t, k):
    return np.stack([t[f"vx{k}"], t[f"vy{k}"], t[f"vz{k}"]], axis=-1)


def spin(t, k):
    return np.stack([t[f"wx{k}"], t[f"wy{k}"], t[f"wz{k}"]], axis=-1)


def force(t, k):
    return np.stack([t[f"fx{k}"], t[f"fy{k}"], t[f"fz{k}"]], axis=-1)


def geometry(sc, t):
    """Centre-to-centre vector (partner -> sphere 1) and overlap per output row."""
    p1 = pos(t, 1)
    if sc["kind"] == "ff":
        d = p1 - pos(t, 2)
        rs = sc["parts"][0]["r"] + sc["parts"][1]["r"]
    elif sc["kind"] == "fb":
        d = p1 - np.array(sc["base"]["x"])
        rs = sc["parts"][0]["r"] + sc["base"]["r"]
    else:
        d = np.zeros_like(p1)
        d[:, 2] = p1[:, 2]
        rs = sc["parts"][0]["r"]
    r = np.linalg.norm(d, axis=1)
    return d / r[:, None], rs - r


def coulomb_ratio(sc, t):
    """max over the contact of |F_t| / (mu F_n), force on sphere 1 without gravity."""
    n, delta = geometry(sc, t)
    m1 = mass(sc["parts"][0]["r"])
    f = force(t, 1) - m1 * np.array(sc["gravity"])
    fn = np.sum(f * n, axis=1)
    ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
    on = (delta > 0) & (fn > 1e-12 * max(1e-30, np.max(np.abs(fn))))
    if not np.any(on):
        return float("nan")
    return float(np.max(ft[on] / (sc["mu"] * fn[on])))


def impact_outcome(sc, t):
    """Normal and contact-point tangential restitution in the frame of the impact normal (x for
    ff, z for fb and the wall), rigid lever arms (R)."""
    meta = sc["meta"]
    nrm = np.array(meta["normal"])
    tan = np.array(meta["tangent"])
    k0, k1 = 0, -1
    r1 = sc["parts"][0]["r"]

    def contact_velocity(k):
        v1, w1 = vel(t, 1)[k], spin(t, 1)[k]
        if sc["kind"] == "ff":
            v2, w2 = vel(t, 2)[k], spin(t, 2)[k]
            r2 = sc["parts"][1]["r"]
            vr = v1 - v2
            vc = vr - np.cross(r1 * w1 + r2 * w2, nrm)
        else:
            vr = v1
            vc = vr - np.cross(r1 * w1, nrm)
        return np.dot(vr, nrm), np.dot(vc, tan), np.dot(w1, np.cross(nrm, tan))

    vn0, vt0, _ = contact_velocity(k0)
    vn1, vt1, w1 = contact_velocity(k1)
    return {"e_n": -vn1 / vn0, "e_t": -vt1 / vt0 if vt0 != 0 else float("nan"), "omega_R_over_vn": w1 * r1 / abs(vn0),
            "coulomb_max": coulomb_ratio(sc, t)}


def oblique_scenarios(dt, speed=0.5, e=0.8, mu=0.5):
    out = []
    K = 0.4
    for kind in ("ff", "fb", "wall"):
        for psi in (0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.1, 1.5, 2.0, 4.0):
            tan_theta = psi * mu * (1 + e) * (1 + 1 / K)
            th = math.atan(tan_theta)
            vn, vt = speed * math.cos(th), speed * math.sin(th)
            t0 = 5 * dt  # contact starts after 5 steps, centres aligned with the normal then
            m1 = mass(R1)
            if kind == "ff":
                # normal x, tangent z; sphere 2 at rest at the centre
                p1 = part(R1, (C0 - 2 * R1 - vn * t0, C0, C0 - vt * t0), (vn, 0, vt))
                p2 = part(R1, (C0, C0, C0))
                parts, base, nrm, tg = [p1, p2], None, (-1, 0, 0), (0, 0, 1)
                mstar = 0.5 * m1
                rstar = 0.5 * R1
            elif kind == "fb":
                zb = 0.01
                p1 = part(R1, (C0 - vt * t0, C0, zb + R1 + RB + vn * t0), (vt, 0, -vn))
                parts, base = [p1], {"r": RB, "x": [C0, C0, zb]}
                nrm, tg = (0, 0, 1), (1, 0, 0)
                mstar, rstar = m1, R1 * RB / (R1 + RB)
            else:
                p1 = part(R1, (C0 - vt * t0, C0, R1 + vn * t0), (vt, 0, -vn))
                parts, base, nrm, tg = [p1], None, (0, 0, 1), (1, 0, 0)
                mstar, rstar = m1, R1
            ps = (mstar ** 2 / (rstar * 2.976e7 ** 2 * vn)) ** 0.2 * 2.868  # contact time
            steps = int((t0 + 1.6 * ps) / dt) + 20
            out.append(scenario(f"a_{kind}_psi{psi}", kind, parts, steps, dt, every=1, base=base,
                                e=e, mu=mu, meta={"psi": psi, "theta_deg": math.degrees(th),
                                                  "normal": nrm, "tangent": tg, "vn": vn,
                                                  "vt": vt}))
    return out


def sliding_scenarios(dt):
    g = 9.81
    m1 = mass(R1)
    # static overlap on the wall
    estar = E_MOD / (2 * (1 - NU * NU))
    d0 = (m1 * g / (4.0 / 3.0 * estar * math.sqrt(R1))) ** (2.0 / 3.0)
    v0 = 0.5
    t_roll = 2 * v0 / (7 * 0.5 * g)
    steps = int(2.0 * t_roll / dt)
    s1 = scenario("b_wall_slide", "wall", [part(R1, (0.005, C0, R1 - d0), (v0, 0, 0))], steps, dt,
                  every=max(1, int(1e-4 / dt)), gravity=(0, 0, -g),
                  meta={"v0": v0, "t_roll": t_roll})
    # rolling off the top of a fixed base sphere, tiny initial offset (high in the box: the
    # sphere falls past the base sphere after it leaves)
    zb = 0.04
    rs = R1 + RB
    phi0 = 0.05
    d0s = (m1 * g / (4.0 / 3.0 * estar * math.sqrt(R1 * RB / rs))) ** (2.0 / 3.0)
    x = C0 + (rs - d0s) * math.sin(phi0)
    z = zb + (rs - d0s) * math.cos(phi0)
    steps2 = int(0.1 / dt)
    s2 = scenario("b_roll_off_base", "fb", [part(R1, (x, C0, z))], steps2, dt,
                  every=max(1, int(1e-5 / dt)), gravity=(0, 0, -g),
                  base={"r": RB, "x": [C0, C0, zb]}, meta={"rs": rs})
    return [s1, s2]


def spring_scenarios(dt):
    g = 9.81
    m1 = mass(R1)
    estar = E_MOD / (2 * (1 - NU * NU))
    d0 = (m1 * g / (4.0 / 3.0 * estar * math.sqrt(R1))) ** (2.0 / 3.0)
    out = []
    for v0 in (1e-3, 3e-3):
        # settle the normal contact first: start at the static overlap, kick tangentially
        steps = int(0.02 / dt)
        out.append(scenario(f"c_wall_kick_{v0:g}", "wall", [part(R1, (C0, C0, R1 - d0), (v0, 0, 0))],
                            steps, dt, every=1, gravity=(0, 0, -g), meta={"v0": v0, "d0": d0}))
    return out


def headon_scenarios(dt):
    out = []
    for kind in ("ff", "fb", "wall"):
        for v in (0.05, 0.5, 2.0):
            t0 = 5 * dt
            if kind == "ff":
                parts = [part(R1, (C0 - 2 * R1 - v * t0, C0, C0), (v, 0, 0)), part(R1, (C0, C0, C0))]
                base, nrm = None, (-1, 0, 0)
                mstar, rstar = 0.5 * mass(R1), 0.5 * R1
            elif kind == "fb":
                zb = 0.01
                parts = [part(R1, (C0, C0, zb + R1 + RB + v * t0), (0, 0, -v))]
                base, nrm = {"r": RB, "x": [C0, C0, zb]}, (0, 0, 1)
                mstar, rstar = mass(R1), R1 * RB / (R1 + RB)
            else:
                parts = [part(R1, (C0, C0, R1 + v * t0), (0, 0, -v))]
                base, nrm = None, (0, 0, 1)
                mstar, rstar = mass(R1), R1
            tc = 2.868 * (mstar ** 2 / (rstar * 2.976e7 ** 2 * v)) ** 0.2
            steps = int((t0 + 1.5 * tc) / dt) + 10
            out.append(scenario(f"d_{kind}_v{v}", kind, parts, steps, dt, base=base,
                                meta={"normal": nrm, "tangent": (0, 1, 0) if kind == "ff" else (0, 1, 0),
                                      "v": v}))
    return out


# ---------------------------------------------------------------------------------------------
# reports

def report_oblique(results, codes, lines, e=0.8):
    lines.append("(a) oblique impacts, |v| = 0.5 m/s, no initial spin; psi = tan(theta) / "
                 "(mu (1+e)(1+1/K)); e_t = -v_t'/v_t at the contact point; theory e_t = 1/psi - 1 "
                 "for psi >= 1 (gross sliding; exact for the wall, for ff and fb only while the "
                 "normal turns little during the contact)")
    for kind in ("ff", "fb", "wall"):
        lines.append(f"  {kind}: psi  theta  | e_t: " + " ".join(f"{c:>9}" for c in codes) +
                     " theory | e_n: " + " ".join(f"{c:>8}" for c in codes) +
                     " | max|Ft|/(mu Fn): " + " ".join(f"{c:>8}" for c in codes))
        for name in sorted((n for n in results if n.startswith(f"a_{kind}_")),
                           key=lambda n: results[n]["meta"]["psi"]):
            r = results[name]
            psi = r["meta"]["psi"]
            th = "  -    " if psi < 1 else f"{1 / psi - 1:+.4f}"
            lines.append(f"      {psi:4.2f} {r['meta']['theta_deg']:5.1f} | " +
                         " ".join(f"{r[c]['e_t']:+9.4f}" for c in codes) + f" {th} | " +
                         " ".join(f"{r[c]['e_n']:8.4f}" for c in codes) + " | " +
                         " ".join(f"{r[c]['coulomb_max']:8.3f}" for c in codes))


def analyse_slide(sc, t, g=9.81, mu=0.5):
    v0 = sc["meta"]["v0"]
    vx = t["vx1"]
    wy = t["wy1"]
    time = t["step"] * sc["dt"]
    vc = vx - wy * R1  # contact point on the wall z = 0 (lever R): v_x - R w_y
    # rolling starts where the contact-point speed first falls below 1 % of v0
    idx = np.argmax(np.abs(vc) < 0.01 * v0)
    a = np.polyfit(time[: max(3, idx // 2)], vx[: max(3, idx // 2)], 1)[0]
    return {"decel_over_mu_g": -a / (mu * g), "t_roll_over_theory": time[idx] / sc["meta"]["t_roll"],
            "v_final_over_5_7": vx[-1] / (5.0 / 7.0 * v0)}


def analyse_roll_off(sc, t, mu=0.5):
    n, delta = geometry(sc, t)
    phi = np.degrees(np.arccos(np.clip(n[:, 2], -1, 1)))
    on = delta > 0
    k = np.argmax(~on) if np.any(~on) else len(on) - 1
    m1 = mass(R1)
    f = force(t, 1) - m1 * np.array(sc["gravity"])
    fn = np.sum(f * n, axis=1)
    ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
    slip = np.argmax((ft > 0.98 * mu * fn) & on & (phi > 5))
    return {"phi_slip_deg": float(phi[slip]), "phi_sep_deg": float(phi[k]),
            "omega_sep": float(t["wy1"][k]), "v_sep": float(np.linalg.norm(vel(t, 1)[k]))}


def analyse_kick(sc, t):
    """Contact-point velocity oscillation: frequency and log decrement -> omega_t, c_t."""
    vc = t["vx1"] - t["wy1"] * R1
    time = t["step"] * sc["dt"]
    # oscillation about the rolling speed: subtract the late mean
    x = vc - np.mean(vc[len(vc) // 2:])
    # peaks
    pk = [i for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 0]
    pk = [i for i in pk if x[i] > 1e-3 * np.max(np.abs(x))]
    if len(pk) < 3:
        return {"period": float("nan"), "log_decrement": float("nan")}
    per = (time[pk[-1]] - time[pk[0]]) / (len(pk) - 1)
    amps = x[pk]
    ld = np.polyfit(np.arange(len(amps[:6])), np.log(amps[:6]), 1)[0]
    return {"period": per, "log_decrement": -ld, "peaks": len(pk)}


def kick_theory(sc, c_t):
    g = 9.81
    m1 = mass(R1)
    gstar = E_MOD / (4 * (2 - NU) * (1 + NU))
    d0 = sc["meta"]["d0"]
    kt = 8 * gstar * math.sqrt(R1 * d0)
    mt = 2.0 / 7.0 * m1
    w0 = math.sqrt(kt / mt)
    gam = c_t * math.sqrt(kt * m1)
    zeta = gam / (2 * mt * w0)
    wd = w0 * math.sqrt(1 - zeta ** 2)
    return {"period": 2 * math.pi / wd, "log_decrement": 2 * math.pi * zeta / math.sqrt(1 - zeta ** 2)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--driver", required=True)
    ap.add_argument("--work", default="/tmp/contact_compare")
    ap.add_argument("--dt", type=float, default=1e-5)
    ap.add_argument("--only", default="a,b,c,d")
    ap.add_argument("--codes", default="basalt,liggghts,lammps")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    codes = args.codes.split(",")
    only = set(args.only.split(","))
    e, mu = 0.8, 0.5
    bp = basalt_params(args.driver, e, mu)
    par = {"liggghts_e": liggghts_equivalent_restitution(bp["c_n"]),
           "tsuji_e": tsuji_restitution_for_alpha(bp["c_n"] * math.sqrt(1.5)),
           "x_gt": bp["c_t"] / bp["c_n"] * math.sqrt(4 * bp["G_star"] / bp["E_star"])}
    lines = [f"contact_compare: dt = {args.dt:g} s, e_n = {e}, mu = {mu}, E = {E_MOD:g}, nu = {NU}; "
             f"basalt c_n = {bp['c_n']:.5f}, c_t = {bp['c_t']:.5f}; LIGGGHTS e = "
             f"{par['liggghts_e']:.6f} (its c_t = c_n = {bp['c_n']:.5f}); LAMMPS tsuji e = "
             f"{par['tsuji_e']:.6f}, x_gt = {par['x_gt']:.5f}"]
    os.makedirs(args.work, exist_ok=True)

    def run_all(sc):
        res = {}
        for c in codes:
            if c == "basalt":
                res[c] = run_basalt(args.driver, sc)
            else:
                res[c] = run_peer(sc, c, par, args.work)
        return res

    record = {"params": {**bp, **par}, "dt": args.dt}
    if "a" in only:
        results = {}
        for sc in oblique_scenarios(args.dt, e=e, mu=mu):
            tr = run_all(sc)
            results[sc["name"]] = {"meta": sc["meta"], **{c: impact_outcome(sc, tr[c]) for c in codes}}
        report_oblique(results, codes, lines, e)
        record["a"] = results
    if "b" in only:
        sl, ro = sliding_scenarios(args.dt)
        tr = run_all(sl)
        r = {c: analyse_slide(sl, tr[c]) for c in codes}
        lines.append("(b1) sliding on the wall, v0 = 0.5 m/s: decel/(mu g), t_roll/(2 v0/(7 mu g)), "
                     "v_final/(5/7 v0); theory 1, 1, 1")
        for c in codes:
            lines.append(f"      {c:9s} " + " ".join(f"{k} {v:.5f}" for k, v in r[c].items()))
        tr = run_all(ro)
        r2 = {c: analyse_roll_off(ro, tr[c]) for c in codes}
        lines.append("(b2) rolling off a fixed base sphere (R_b = 1.25 mm): slip angle, separation "
                     "angle, spin and speed at separation (rigid, no slip: separation at 54.0 deg; "
                     "slip starts near 42 deg for mu = 0.5)")
        for c in codes:
            lines.append(f"      {c:9s} " + " ".join(f"{k} {v:.4f}" for k, v in r2[c].items()))
        record["b"] = {"slide": r, "roll_off": r2}
    if "c" in only:
        rc = {}
        lines.append("(c) tangential spring of a resting sphere on the wall (kick v0, sticking): "
                     "period and log decrement of the contact-point velocity; theory from "
                     "k_t = 8 G* sqrt(R d0), m_t = 2m/7, gamma_t = c_t sqrt(k_t m)")
        for sc in spring_scenarios(args.dt):
            tr = run_all(sc)
            rr = {c: analyse_kick(sc, tr[c]) for c in codes}
            th_b = kick_theory(sc, bp["c_t"])
            th_l = kick_theory(sc, bp["c_n"])
            lines.append(f"  v0 = {sc['meta']['v0']:g} m/s: theory c_t = {bp['c_t']:.4f}: period "
                         f"{th_b['period']:.4e} s, log decrement {th_b['log_decrement']:.4f}; "
                         f"c_t = {bp['c_n']:.4f}: {th_l['log_decrement']:.4f}")
            for c in codes:
                lines.append(f"      {c:9s} period {rr[c]['period']:.4e} log decrement "
                             f"{rr[c]['log_decrement']:.4f}")
            rc[sc["name"]] = rr
        record["c"] = rc
    if "d" in only:
        rd = {}
        lines.append("(d) head-on impacts: e_n (target 0.8)")
        for sc in headon_scenarios(args.dt):
            tr = run_all(sc)
            rd[sc["name"]] = {c: impact_outcome(sc, tr[c])["e_n"] for c in codes}
            lines.append(f"      {sc['name']:12s} " + " ".join(f"{c} {rd[sc['name']][c]:.5f}" for c in codes))
        record["d"] = rd
    print("\n".join(lines))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(record, f, indent=1, default=float)


if __name__ == "__main__":
    sys.exit(main())
