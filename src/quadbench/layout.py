"""Slot layouts of the flat arrays that cross into the compiled kernels.

One place names every index so kernels, Python wrappers and tests agree.

Paper state (docs/model.md §1, eq. 15 order), shape ``(12,)``:
``[phi, dphi, theta, dtheta, psi, dpsi, z, dz, x, dx, y, dy]`` [rad, rad/s, m, m/s].

Full rigid-body state, shape ``(17,)``: ``p_W`` (3) [m], ``v_W`` (3) [m/s],
unit quaternion body→world ``q = (w, x, y, z)`` (4), ``omega_B`` (3) [rad/s],
rotor speeds ``Omega`` (4) [rad/s], rotor 1 first (``S_ROT + ROT1``).

Inputs, shape ``(NU,)``: ``U1..U4`` (``U_THRUST``, ``U_ROLL``, ``U_PITCH``, ``U_YAW``)
[N, N, N, N·m].

Reference row, shape ``(NREF,)``: position, velocity, acceleration, jerk and snap in
the world frame, yaw and its two derivatives, and an attitude-mode block (used for
attitude-only regulation: a flag, commanded roll and pitch).

Disturbance row, shape ``(NDIST,)``: force on the body in the world frame [N],
torque in the body frame [N·m], wind velocity in the world frame [m/s].
"""

from __future__ import annotations

# paper state
X_PHI, X_DPHI, X_THETA, X_DTHETA, X_PSI, X_DPSI = 0, 1, 2, 3, 4, 5
X_Z, X_DZ, X_X, X_DX, X_Y, X_DY = 6, 7, 8, 9, 10, 11
NX = 12

# full state
S_P, S_V, S_Q, S_W, S_ROT = 0, 3, 6, 10, 13
NS = 17

# reference row
R_P, R_V, R_A, R_J, R_S = 0, 3, 6, 9, 12
R_PSI, R_DPSI, R_DDPSI = 15, 16, 17
R_ATT_MODE, R_PHI, R_THETA = 18, 19, 20
NREF = 21

# disturbance row
D_F, D_TAU, D_WIND = 0, 3, 6
NDIST = 9

# inputs U (the controller's ``u``, docs/model.md §1): U1 total thrust [N], U2 roll and
# U3 pitch thrust differences kf(Ω4² − Ω2²), kf(Ω1² − Ω3²) [N], U4 yaw drag torque [N·m]
U_THRUST, U_ROLL, U_PITCH, U_YAW = 0, 1, 2, 3
NU = 4
# the paper plant's input block (quadbench.dynamics.paper.paper_rhs_lane) holds U, then
# the residual rotor speed Ω1 − Ω2 + Ω3 − Ω4 [rad/s] in this row
U_RES = NU

# rotors: rotor i's slot in any per-rotor 4-vector (speeds [rad/s], squared speeds
# [rad²/s²], effectiveness [-]); in the full state rotor i's speed is slot S_ROT + ROTi
ROT1, ROT2, ROT3, ROT4 = 0, 1, 2, 3
NROT = 4

# controller auxiliary outputs (logged): attitude references and a free slot
A_PHID, A_THETAD, A_PSID, A_S = 0, 1, 2, 3
NAUX = 8
