#!/usr/bin/env python3
"""MuJoCo's friction against Coulomb's, on a point mass: the experiment behind
`friction_samples: NotDecelerating` (docs/guide/two-engines.md).

An 80 mm cube of 0.35 kg on a box table, its three slide joints carrying an
armature for the arm's inertia, held under the same Cartesian impedance as
the rig (K = 400 N/m, damping ratio 0.7), pressed down with 4 N and rubbed
+-20 mm (a triangle wave) at each stroke speed. The contact is an explicit
pair with the geom's mu = 0.23 and `solreffriction` = tau. mu is fitted by
least squares on F_t = -mu F_n sign(v), once on every sliding sample, once
on those where the object is not slowing down (v.a >= 0), and the normal
force's standard deviation says whether it hops.

Needs the `mujoco` Python package of the pinned version (not installed by
CI: this is a probe, not a test):

    python3 -m venv /tmp/mjvenv && /tmp/mjvenv/bin/pip install mujoco==3.17.0 numpy
    /tmp/mjvenv/bin/python tools/mujoco_friction_probe.py
"""
import mujoco
import numpy as np

MU = 0.23
K = 400.0
ARMATURE = 3.0


def scene(tau):
    joints = "".join(
        f'<joint type="slide" axis="{a}" armature="{ARMATURE}"/>'
        for a in ("1 0 0", "0 1 0", "0 0 1")
    )
    return f"""<mujoco><option timestep="0.001" cone="elliptic" impratio="100"/>
<worldbody><geom name="table" type="box" pos="0.5 0 -0.02" size="0.4 0.3 0.02"/>
<body name="obj" pos="0.3 0 0.045">{joints}
<geom name="obj" type="box" size="0.04 0.04 0.04" mass="0.35" contype="0" conaffinity="0"/>
</body></worldbody>
<contact><pair geom1="obj" geom2="table" friction="{MU} {MU} 0.005 0.0001 0.0001"
 solreffriction="{tau} 1"/></contact></mujoco>"""


def rub(tau, speed, amplitude=0.02, press=4.0):
    m = mujoco.MjModel.from_xml_string(scene(tau))
    d = mujoco.MjData(m)
    damping = 2 * 0.7 * np.sqrt(K * (ARMATURE + 0.35))
    period = 4 * amplitude / speed
    normal, tangential, velocity = [], [], []
    f6 = np.zeros(6)
    for k in range(int((1 + 3 * period) * 1000)):
        t = k * 1e-3
        phase = ((t - 1) / period) % 1.0 if t >= 1 else 0.0
        x = amplitude * (
            4 * phase if phase < 0.25 else 2 - 4 * phase if phase < 0.75 else 4 * phase - 4
        )
        target = (x if t >= 1 else 0.0, 0.0, -press / K)
        d.qfrc_applied[:] = [K * (target[i] - d.qpos[i]) - damping * d.qvel[i] for i in range(3)]
        mujoco.mj_step(m, d)
        n = ft = 0.0
        for c in range(d.ncon):
            mujoco.mj_contactForce(m, d, c, f6)
            frame = d.contact[c].frame
            n += f6[0]
            ft += f6[1] * frame[3] + f6[2] * frame[6]
        normal.append(n)
        tangential.append(ft)
        velocity.append(d.qvel[0])
    n, f, v = np.array(normal), np.array(tangential), np.array(velocity)
    t = np.arange(len(n)) * 1e-3
    a = np.gradient(v, 1e-3)
    sliding = (t > 1.2) & (np.abs(v) > 0.001)

    def fit(keep):
        phi = -n[keep] * np.sign(v[keep])
        return np.dot(phi, f[keep]) / np.dot(phi, phi)

    return fit(sliding), fit(sliding & (v * a >= 0)), n[t > 1.2].std()


if __name__ == "__main__":
    print("| tau (s) | speed (mm/s) | mu, every sample | mu, not slowing | normal std (N) |")
    print("|---|---|---|---|---|")
    for tau in (0.02, 0.05, 0.2, 1.0):
        for speed in (0.01, 0.04, 0.15):
            every, kept, hop = rub(tau, speed)
            print(f"| {tau} | {speed * 1000:.0f} | {every:.3f} | {kept:.3f} | {hop:.2f} |")
