"""Probe: (a) rebound of a ball dropped 1 unit on the level cube; (b) 'flick': ball resting 2 units
off-centre, one decision of full action a0=+1 (10 deg about z in 5 physics steps), then zero
actions; records the ball's height above its resting height and its vertical velocity."""

import mujoco
import numpy as np

from mlagents_modelreg.envs.ball3d import Ball3DVectorEnv, _unity_to_mujoco_quat

env = Ball3DVectorEnv(num_areas=1, seed=0)


def place(x_unity, h):
    env.reset(seed=0)
    env._quat[0] = (0, 0, 0, 1)
    env._data.mocap_quat[0] = _unity_to_mujoco_quat(env._quat[[0]])[0]
    q = env._data.qpos.reshape(1, 7)
    v = env._data.qvel.reshape(1, 6)
    q[0, :3] = env._cube_pos[0] + (x_unity, 0.0, h)
    v[0] = 0
    q[0, 3:] = (1, 0, 0, 0)
    mujoco.mj_forward(env._model, env._data)
    return q, v


# (a) rebound
q, v = place(0.0, 4.0)
vz = []
for _ in range(60):
    mujoco.mj_step(env._model, env._data)
    vz.append(v[0, 2])
vz = np.array(vz)
i = int(np.argmax(vz > -9.81 * 0.02 * (np.arange(60) + 1) + 0.05))
print(
    f"(a) drop 1.0: impact {vz[i - 1]:+.2f} m/s, max upward vz after {vz[i:].max():+.3f} m/s, "
    f"rest z-offset {q[0, 2] - env._cube_pos[0, 2]:.4f} (ideal 3.0)"
)
# (b) flick: settle at x=+2 first (level platform, ball at rest)
q, v = place(2.0, 3.0)
for _ in range(50):
    mujoco.mj_step(env._model, env._data)
z0 = q[0, 2]
v[0] = 0
obs = []
acts = [np.array([[1.0, 0.0]])] + [np.zeros((1, 2))] * 4
for d, a in enumerate(acts):
    o, r, term, trunc, _ = env.step(a)
    obs.append((d, float(q[0, 2] - z0), float(v[0, 2]), float(env._quat[0, 2]), bool(term[0])))
for d, dz, vz, rz, t in obs:
    print(
        f"(b) after decision {d}: ball z - z_rest {dz:+.3f}, vz {vz:+.3f} m/s, "
        f"platform rot.z {rz:+.4f}, terminated {t}"
    )
