"""A fast solver for the MPC of SPEC section 4: box-constrained iLQR compiled with numba.

It solves exactly the problem of :mod:`hympc_env.mpc` (same RK4 model with one stage per
step, same objective from :mod:`hympc_env.mpc_cost`, same input bounds) by single shooting:

    min_u  sum_{k<H} (u_k - u_hover)^T Q_u (u_k - u_hover)
         + sum_{k=1..H} (x_k - r_k)^T diag(W_k) (x_k - r_k) + (x_H - x_T)^T diag(w_H) (x_H - x_T)
    s.t.   x_{k+1} = F(x_k, u_k),  u_low <= u_k <= u_high

Each iteration linearises the RK4 step exactly (analytic Jacobians, checked against CasADi in
the tests), runs a Riccati backward pass whose per-stage input step is a 4-dimensional box QP
solved by projected Newton (Tassa, Mansard and Todorov, "Control-limited differential dynamic
programming", ICRA 2014), and a forward roll-out with a backtracking line search on the true
nonlinear cost. The cost is quadratic in x and u, so the only approximation is the dynamics'
curvature (Gauss-Newton); the iterate converges to a stationary point of the same NLP that the
CasADi solver finds (the problem is non-convex: both can land in different local minima).

:func:`solve_batch` solves many problems (Algorithm 1's candidates) in parallel threads, each
thread a chain of candidates warm-started from its predecessor.

The numeric model here is a second implementation of :func:`hympc_env.quadrotor.state_derivative`
for speed; ``tests/test_fast_mpc.py`` checks it and its Jacobians against the CasADi model.
"""

from __future__ import annotations

import time

import numba as nb
import numpy as np

from hympc_env.kernel_cache import compile_like, ensure_compiled, max_threads, run_parallel
from hympc_env.mpc_problem import NON_FINITE, MPCConfig, MPCSolution, StepSolver, finite_rows
from hympc_env.thread_choice import ThreadChoice

NX, NU = 10, 4


@nb.njit(cache=True)
def _deriv(x, u, a_ext, out):
    """x' of the model; ``a_ext`` (3,) is the external acceleration (m/s^2, world frame):
    gravity ``[0, 0, -g]`` plus any known extra acceleration (a privileged MPC's wind)."""
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    c, wx, wy, wz = u[0], u[1], u[2], u[3]
    out[0] = x[3]
    out[1] = x[4]
    out[2] = x[5]
    out[3] = 2.0 * (qw * qy + qx * qz) * c + a_ext[0]
    out[4] = 2.0 * (qy * qz - qw * qx) * c + a_ext[1]
    out[5] = (qw * qw - qx * qx - qy * qy + qz * qz) * c + a_ext[2]
    out[6] = 0.5 * (-wx * qx - wy * qy - wz * qz)
    out[7] = 0.5 * (wx * qw + wz * qy - wy * qz)
    out[8] = 0.5 * (wy * qw - wz * qx + wx * qz)
    out[9] = 0.5 * (wz * qw + wy * qx - wx * qy)


@nb.njit(cache=True)
def _deriv_jac(x, u, fx, fu):
    """Jacobians of the derivative: fx (10, 10), fu (10, 4). Only the structurally non-zero
    entries are written: pass arrays that are zero elsewhere (allocated with np.zeros)."""
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    c, wx, wy, wz = u[0], u[1], u[2], u[3]
    fx[0, 3] = 1.0
    fx[1, 4] = 1.0
    fx[2, 5] = 1.0
    c2 = 2.0 * c
    fx[3, 6], fx[3, 7], fx[3, 8], fx[3, 9] = c2 * qy, c2 * qz, c2 * qw, c2 * qx
    fx[4, 6], fx[4, 7], fx[4, 8], fx[4, 9] = -c2 * qx, -c2 * qw, c2 * qz, c2 * qy
    fx[5, 6], fx[5, 7], fx[5, 8], fx[5, 9] = c2 * qw, -c2 * qx, -c2 * qy, c2 * qz
    fu[3, 0] = 2.0 * (qw * qy + qx * qz)
    fu[4, 0] = 2.0 * (qy * qz - qw * qx)
    fu[5, 0] = qw * qw - qx * qx - qy * qy + qz * qz
    h = 0.5
    fx[6, 7], fx[6, 8], fx[6, 9] = -h * wx, -h * wy, -h * wz
    fx[7, 6], fx[7, 8], fx[7, 9] = h * wx, h * wz, -h * wy
    fx[8, 6], fx[8, 7], fx[8, 9] = h * wy, -h * wz, h * wx
    fx[9, 6], fx[9, 7], fx[9, 8] = h * wz, h * wy, -h * wx
    fu[6, 1], fu[6, 2], fu[6, 3] = -h * qx, -h * qy, -h * qz
    fu[7, 1], fu[7, 2], fu[7, 3] = h * qw, -h * qz, h * qy
    fu[8, 1], fu[8, 2], fu[8, 3] = h * qz, h * qw, -h * qx
    fu[9, 1], fu[9, 2], fu[9, 3] = -h * qy, h * qx, h * qw


@nb.njit(cache=True)
def _rk4(x, u, a_ext, dt, out, k1, k2, k3, k4, tmp):
    _deriv(x, u, a_ext, k1)
    for i in range(NX):
        tmp[i] = x[i] + 0.5 * dt * k1[i]
    _deriv(tmp, u, a_ext, k2)
    for i in range(NX):
        tmp[i] = x[i] + 0.5 * dt * k2[i]
    _deriv(tmp, u, a_ext, k3)
    for i in range(NX):
        tmp[i] = x[i] + dt * k3[i]
    _deriv(tmp, u, a_ext, k4)
    for i in range(NX):
        out[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@nb.njit(cache=True)
def _jac_workspace():
    """Scratch arrays of :func:`_rk4_jac_ws`: fx, fu (zero off-structure), kk, z, dz, kd, acc."""
    nz = NX + NU
    return (
        np.zeros((NX, NX)),
        np.zeros((NX, NU)),
        np.empty(NX),
        np.empty(NX),
        np.empty((NX, nz)),
        np.empty((NX, nz)),
        np.empty((NX, nz)),
    )


@nb.njit(cache=True)
def _rk4_jac(x, u, a_ext, dt, A, B):
    """Exact Jacobians A (10, 10), B (10, 4) of one RK4 step at (x, u) (allocating)."""
    fx, fu, kk, z, dz, kd, acc_j = _jac_workspace()
    _rk4_jac_ws(x, u, a_ext, dt, A, B, fx, fu, kk, z, dz, kd, acc_j)


@nb.njit(cache=True)
def _rk4_jac_ws(x, u, a_ext, dt, A, B, fx, fu, kk, z, dz, kd, acc_j):
    """:func:`_rk4_jac` with caller-provided scratch (see :func:`_jac_workspace`).

    Forward mode through the four RK4 stages, on the 8 columns of ``[x, u]`` that need it
    (quaternion and inputs). The position and velocity columns are known: neither moves
    anything but the position, so ``A[:, 0:3] = I`` and ``A[:, 3:6]`` is ``I`` on the
    velocity rows and ``sum_s w_s`` (= dt) on the position rows; they are written with the
    same floating-point operations the full forward mode does (:func:`_rk4_jac_dense`, equal
    bit for bit). Only rows 3-9 of the derivative depend on the quaternion and the inputs,
    and rows 0-2 copy the velocity.
    """
    nz = NX + NU
    for i in range(NX):
        z[i] = x[i]
        for j in range(6, nz):
            dz[i, j] = 1.0 if i == j else 0.0  # d z_stage / d [x, u]
            acc_j[i, j] = 0.0
    weights = (1.0, 2.0, 2.0, 1.0)
    steps = (0.5, 0.5, 1.0, 0.0)
    velocity_weight = 0.0
    for s in range(4):
        _deriv(z, u, a_ext, kk)
        _deriv_jac(z, u, fx, fu)
        for j in range(6, nz):
            for i in range(3):
                kd[i, j] = dz[3 + i, j]
            for i in range(3, NX):
                kd[i, j] = (
                    fx[i, 6] * dz[6, j] + fx[i, 7] * dz[7, j] + fx[i, 8] * dz[8, j] + fx[i, 9] * dz[9, j]
                )
        for i in range(3, NX):
            for j in range(NU):
                kd[i, NX + j] += fu[i, j]
        w = weights[s] * dt / 6.0
        a = steps[s] * dt
        velocity_weight += w * 1.0
        for i in range(NX):
            for j in range(6, nz):
                acc_j[i, j] += w * kd[i, j]
                dz[i, j] = (1.0 if i == j else 0.0) + a * kd[i, j]
            z[i] = x[i] + a * kk[i]
    for i in range(NX):
        for j in range(6):
            A[i, j] = 1.0 if i == j else 0.0
        for j in range(6, NX):
            A[i, j] = (1.0 if i == j else 0.0) + acc_j[i, j]
        for j in range(NU):
            B[i, j] = acc_j[i, NX + j]
    for m in range(3):
        A[m, 3 + m] = 0.0 + velocity_weight


@nb.njit(cache=True)
def _rk4_jac_dense(x, u, a_ext, dt, A, B, fx, fu, kk, z, dz, kd, acc_j):
    """The forward-mode RK4 Jacobian over all 14 columns of ``[x, u]``: the reference that
    :func:`_rk4_jac_ws` (which skips the 6 columns it knows) equals bit for bit (tests)."""
    nz = NX + NU
    for i in range(NX):
        z[i] = x[i]
        for j in range(nz):
            dz[i, j] = 1.0 if i == j else 0.0  # d z_stage / d [x, u]
            acc_j[i, j] = 0.0
    weights = (1.0, 2.0, 2.0, 1.0)
    steps = (0.5, 0.5, 1.0, 0.0)
    for s in range(4):
        _deriv(z, u, a_ext, kk)
        _deriv_jac(z, u, fx, fu)
        for j in range(nz):
            for i in range(3):
                kd[i, j] = dz[3 + i, j]
            for i in range(3, NX):
                kd[i, j] = (
                    fx[i, 6] * dz[6, j] + fx[i, 7] * dz[7, j] + fx[i, 8] * dz[8, j] + fx[i, 9] * dz[9, j]
                )
        for i in range(3, NX):
            for j in range(NU):
                kd[i, NX + j] += fu[i, j]
        w = weights[s] * dt / 6.0
        a = steps[s] * dt
        for i in range(NX):
            for j in range(nz):
                acc_j[i, j] += w * kd[i, j]
                dz[i, j] = (1.0 if i == j else 0.0) + a * kd[i, j]
            z[i] = x[i] + a * kk[i]
    for i in range(NX):
        for j in range(NX):
            A[i, j] = (1.0 if i == j else 0.0) + acc_j[i, j]
        for j in range(NU):
            B[i, j] = acc_j[i, NX + j]


# The products of the backward pass sum over m in order for every output, as a plain loop
# does, but several outputs' sums run side by side in scalar accumulators: the same floats,
# and the processor overlaps the independent additions instead of waiting on one chain.


@nb.njit(cache=True)
def _mul_MA(M, A, dt, out):
    """out = M @ A for a transition Jacobian A = [[I, dt I, *], [0, I, *], [0, 0, *]]."""
    for i in range(NX):
        for j in range(3):
            out[i, j] = M[i, j]
            out[i, 3 + j] = dt * M[i, j] + M[i, 3 + j]
        a6 = 0.0
        a7 = 0.0
        a8 = 0.0
        a9 = 0.0
        for m in range(NX):
            mim = M[i, m]
            a6 += mim * A[m, 6]
            a7 += mim * A[m, 7]
            a8 += mim * A[m, 8]
            a9 += mim * A[m, 9]
        out[i, 6] = a6
        out[i, 7] = a7
        out[i, 8] = a8
        out[i, 9] = a9


@nb.njit(cache=True)
def _mul_AtM(A, M, dt, out):
    """out = A.T @ M for the same structure of A (M is 10 x n)."""
    n = M.shape[1]
    for j in range(n):
        for i in range(3):
            out[i, j] = M[i, j]
            out[3 + i, j] = dt * M[i, j] + M[3 + i, j]
        a6 = 0.0
        a7 = 0.0
        a8 = 0.0
        a9 = 0.0
        for m in range(NX):
            mmj = M[m, j]
            a6 += A[m, 6] * mmj
            a7 += A[m, 7] * mmj
            a8 += A[m, 8] * mmj
            a9 += A[m, 9] * mmj
        out[6, j] = a6
        out[7, j] = a7
        out[8, j] = a8
        out[9, j] = a9


@nb.njit(cache=True)
def _vec_times(M, v, out):
    """out[i] = sum_m M[m, i] v[m] for the 10 columns of M (10 x 10), sums in order of m."""
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    q3 = 0.0
    q4 = 0.0
    q5 = 0.0
    q6 = 0.0
    q7 = 0.0
    q8 = 0.0
    q9 = 0.0
    for m in range(NX):
        vm = v[m]
        q0 += M[m, 0] * vm
        q1 += M[m, 1] * vm
        q2 += M[m, 2] * vm
        q3 += M[m, 3] * vm
        q4 += M[m, 4] * vm
        q5 += M[m, 5] * vm
        q6 += M[m, 6] * vm
        q7 += M[m, 7] * vm
        q8 += M[m, 8] * vm
        q9 += M[m, 9] * vm
    out[0], out[1], out[2], out[3], out[4] = q0, q1, q2, q3, q4
    out[5], out[6], out[7], out[8], out[9] = q5, q6, q7, q8, q9


@nb.njit(cache=True)
def _row_times4(M, i, B, out, row):
    """out[row, j] = sum_m M[i, m] B[m, j] for the 4 columns of B (10 x 4), sums in order of m."""
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    b3 = 0.0
    for m in range(NX):
        v = M[i, m]
        b0 += v * B[m, 0]
        b1 += v * B[m, 1]
        b2 += v * B[m, 2]
        b3 += v * B[m, 3]
    out[row, 0] = b0
    out[row, 1] = b1
    out[row, 2] = b2
    out[row, 3] = b3


@nb.njit(cache=True)
def _col_times(B, i, M, out, row):
    """out[row, j] = sum_m B[m, i] M[m, j] for every column j of M (10 x n), in order of m."""
    n = M.shape[1]
    if n == NU:
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        c3 = 0.0
        for m in range(NX):
            b = B[m, i]
            c0 += b * M[m, 0]
            c1 += b * M[m, 1]
            c2 += b * M[m, 2]
            c3 += b * M[m, 3]
        out[row, 0] = c0
        out[row, 1] = c1
        out[row, 2] = c2
        out[row, 3] = c3
        return
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    c3 = 0.0
    c4 = 0.0
    c5 = 0.0
    c6 = 0.0
    c7 = 0.0
    c8 = 0.0
    c9 = 0.0
    for m in range(NX):
        b = B[m, i]
        c0 += b * M[m, 0]
        c1 += b * M[m, 1]
        c2 += b * M[m, 2]
        c3 += b * M[m, 3]
        c4 += b * M[m, 4]
        c5 += b * M[m, 5]
        c6 += b * M[m, 6]
        c7 += b * M[m, 7]
        c8 += b * M[m, 8]
        c9 += b * M[m, 9]
    out[row, 0], out[row, 1], out[row, 2], out[row, 3], out[row, 4] = c0, c1, c2, c3, c4
    out[row, 5], out[row, 6], out[row, 7], out[row, 8], out[row, 9] = c5, c6, c7, c8, c9


@nb.njit(cache=True)
def _rollout(x0, U, a_ext, dt, X):
    k1 = np.empty(NX)
    k2 = np.empty(NX)
    k3 = np.empty(NX)
    k4 = np.empty(NX)
    tmp = np.empty(NX)
    X[0, :] = x0
    for k in range(U.shape[0]):
        _rk4(X[k], U[k], a_ext, dt, X[k + 1], k1, k2, k3, k4, tmp)


@nb.njit(cache=True)
def _cost(X, U, ref, W, xt, wt, qu, uh):
    total = 0.0
    horizon = U.shape[0]
    for k in range(horizon):
        for i in range(NU):
            d = U[k, i] - uh[i]
            total += qu[i] * d * d
        for i in range(NX):
            d = X[k + 1, i] - ref[k, i]
            total += W[k, i] * d * d
    for i in range(NX):
        d = X[horizon, i] - xt[i]
        total += wt[i] * d * d
    return total


@nb.njit(cache=True)
def _chol_solve(H, free, rhs, out):
    """Solve H_ff y = rhs_f on the free set (clamped rows give y = 0); rhs (4, m).

    Returns False if H_ff is not positive definite.
    """
    return _chol_solve_ws(H, free, rhs, out, np.zeros((NU, NU)), np.empty(NU))


@nb.njit(cache=True)
def _chol_solve_ws(H, free, rhs, out, L, y):
    """:func:`_chol_solve` with scratch ``L`` (4, 4) and ``y`` (4,)."""
    for i in range(NU):
        for j in range(i + 1):
            if free[i] and free[j]:
                s = H[i, j]
            else:
                s = 1.0 if i == j else 0.0
            for m in range(j):
                s -= L[i, m] * L[j, m]
            if i == j:
                if s <= 1e-12:
                    return False
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    m_cols = rhs.shape[1]
    for col in range(m_cols):
        for i in range(NU):
            s = rhs[i, col] if free[i] else 0.0
            for m in range(i):
                s -= L[i, m] * y[m]
            y[i] = s / L[i, i]
        for i in range(NU - 1, -1, -1):
            s = y[i]
            for m in range(i + 1, NU):
                s -= L[m, i] * out[m, col]
            out[i, col] = s / L[i, i]
    return True


@nb.njit(cache=True)
def _box_qp(H, q, lower, upper, x0, x, free):
    """min 0.5 x'Hx + q'x s.t. lower <= x <= upper (4-dim), projected Newton.

    Writes the solution to ``x`` and the final free set to ``free``; returns success.
    """
    return _box_qp_ws(
        H, q, lower, upper, x0, x, free, np.empty(NU), np.empty((NU, 1)), np.empty((NU, 1)), np.empty(NU),
        np.zeros((NU, NU)), np.empty(NU),
    )  # fmt: skip


@nb.njit(cache=True)
def _box_qp_ws(H, q, lower, upper, x0, x, free, grad, step, rhs, trial, L, y):
    """:func:`_box_qp` with caller-provided scratch."""
    for i in range(NU):
        x[i] = min(max(x0[i], lower[i]), upper[i])
    ok = True
    for _ in range(30):
        for i in range(NU):
            acc = q[i]
            for j in range(NU):
                acc += H[i, j] * x[j]
            grad[i] = acc
        n_free = 0
        for i in range(NU):
            clamped = (x[i] <= lower[i] + 1e-12 and grad[i] > 0.0) or (
                x[i] >= upper[i] - 1e-12 and grad[i] < 0.0
            )
            free[i] = not clamped
            if free[i]:
                n_free += 1
        if n_free == 0:
            break
        gnorm = 0.0
        for i in range(NU):
            if free[i]:
                gnorm = max(gnorm, abs(grad[i]))
        if gnorm < 1e-10:
            break
        for i in range(NU):
            rhs[i, 0] = -grad[i]
        ok = _chol_solve_ws(H, free, rhs, step, L, y)
        if not ok:
            return False
        value = 0.0
        for i in range(NU):
            value += q[i] * x[i]
            for j in range(NU):
                value += 0.5 * x[i] * H[i, j] * x[j]
        alpha = 1.0
        improved = False
        for _ls in range(20):
            for i in range(NU):
                trial[i] = min(max(x[i] + alpha * step[i, 0], lower[i]), upper[i])
            tv = 0.0
            for i in range(NU):
                tv += q[i] * trial[i]
                for j in range(NU):
                    tv += 0.5 * trial[i] * H[i, j] * trial[j]
            expected = 0.0
            for i in range(NU):
                expected += grad[i] * (trial[i] - x[i])
            if tv - value <= 0.1 * expected:
                improved = True
                break
            alpha *= 0.5
        if not improved:
            break
        moved = 0.0
        for i in range(NU):
            moved = max(moved, abs(trial[i] - x[i]))
            x[i] = trial[i]
        if moved < 1e-12:
            break
    # Final free set at the solution.
    for i in range(NU):
        acc = q[i]
        for j in range(NU):
            acc += H[i, j] * x[j]
        free[i] = not ((x[i] <= lower[i] + 1e-12 and acc > 0.0) or (x[i] >= upper[i] - 1e-12 and acc < 0.0))
    return ok


@nb.njit(cache=True)
def _solve_one(x0, ref, W, xt, wt, qu, uh, ulo, uhi, a_ext, dt, U, X, max_iter, tol):
    """iLQR from the initial inputs ``U`` (H, 4), modified in place with ``X`` (H+1, 10).

    Returns (cost, iterations, converged).
    """
    horizon = U.shape[0]
    for k in range(horizon):
        for i in range(NU):
            U[k, i] = min(max(U[k, i], ulo[i]), uhi[i])
    _rollout(x0, U, a_ext, dt, X)
    J = _cost(X, U, ref, W, xt, wt, qu, uh)
    A = np.empty((horizon, NX, NX))
    B = np.empty((horizon, NX, NU))
    kff = np.zeros((horizon, NU))
    Kfb = np.zeros((horizon, NU, NX))
    Xn = np.empty_like(X)
    Un = np.empty_like(U)
    Vx = np.empty(NX)
    Vxx = np.empty((NX, NX))
    VA = np.empty((NX, NX))
    VB = np.empty((NX, NU))
    Qx = np.empty(NX)
    Qu = np.empty(NU)
    Qxx = np.empty((NX, NX))
    Quu = np.empty((NU, NU))
    Qux = np.empty((NU, NX))
    lower = np.empty(NU)
    upper = np.empty(NU)
    du = np.empty(NU)
    free = np.empty(NU, dtype=np.bool_)
    rhs = np.empty((NU, NX))
    kfb_k = np.empty((NU, NX))
    quu_du = np.empty(NU)
    quu_K = np.empty((NU, NX))
    k1 = np.empty(NX)
    k2 = np.empty(NX)
    k3 = np.empty(NX)
    k4 = np.empty(NX)
    tmp = np.empty(NX)
    fx, fu, kk, zs, dz, kd, acc_j = _jac_workspace()
    qp_grad = np.empty(NU)
    qp_step = np.empty((NU, 1))
    qp_rhs = np.empty((NU, 1))
    qp_trial = np.empty(NU)
    chol_L = np.zeros((NU, NU))
    chol_y = np.empty(NU)
    mu = 1e-6
    converged = False
    iterations = 0
    if not np.isfinite(J):
        return J, 0, False
    for it in range(max_iter):
        iterations = it + 1
        for k in range(horizon):
            _rk4_jac_ws(X[k], U[k], a_ext, dt, A[k], B[k], fx, fu, kk, zs, dz, kd, acc_j)
        backward_ok = False
        dv1 = 0.0
        dv2 = 0.0
        for _attempt in range(12):
            # terminal value: state cost on x_H plus the terminal target
            for i in range(NX):
                Vx[i] = 2.0 * W[horizon - 1, i] * (X[horizon, i] - ref[horizon - 1, i]) + 2.0 * wt[i] * (
                    X[horizon, i] - xt[i]
                )
                for j in range(NX):
                    Vxx[i, j] = 0.0
                Vxx[i, i] = 2.0 * (W[horizon - 1, i] + wt[i])
            dv1 = 0.0
            dv2 = 0.0
            backward_ok = True
            for k in range(horizon - 1, -1, -1):
                Ak = A[k]
                Bk = B[k]
                _mul_MA(Vxx, Ak, dt, VA)
                _mul_AtM(Ak, VA, dt, Qxx)
                _vec_times(Ak, Vx, Qx)
                for i in range(NX):
                    _row_times4(Vxx, i, Bk, VB, i)
                u0 = 2.0 * qu[0] * (U[k, 0] - uh[0])
                u1 = 2.0 * qu[1] * (U[k, 1] - uh[1])
                u2 = 2.0 * qu[2] * (U[k, 2] - uh[2])
                u3 = 2.0 * qu[3] * (U[k, 3] - uh[3])
                for m in range(NX):
                    vm = Vx[m]
                    u0 += Bk[m, 0] * vm
                    u1 += Bk[m, 1] * vm
                    u2 += Bk[m, 2] * vm
                    u3 += Bk[m, 3] * vm
                Qu[0], Qu[1], Qu[2], Qu[3] = u0, u1, u2, u3
                for i in range(NU):
                    _col_times(Bk, i, VB, Quu, i)
                    Quu[i, i] += 2.0 * qu[i] + mu
                    _col_times(Bk, i, VA, Qux, i)
                for i in range(NU):
                    lower[i] = ulo[i] - U[k, i]
                    upper[i] = uhi[i] - U[k, i]
                if not _box_qp_ws(
                    Quu,
                    Qu,
                    lower,
                    upper,
                    kff[k],
                    du,
                    free,
                    qp_grad,
                    qp_step,
                    qp_rhs,
                    qp_trial,
                    chol_L,
                    chol_y,
                ):
                    backward_ok = False
                    break
                for i in range(NU):
                    for j in range(NX):
                        rhs[i, j] = -Qux[i, j]
                if not _chol_solve_ws(Quu, free, rhs, kfb_k, chol_L, chol_y):
                    backward_ok = False
                    break
                for i in range(NU):
                    kff[k, i] = du[i]
                    for j in range(NX):
                        Kfb[k, i, j] = kfb_k[i, j] if free[i] else 0.0
                # expected change
                for i in range(NU):
                    dv1 += du[i] * Qu[i]
                    for j in range(NU):
                        dv2 += 0.5 * du[i] * Quu[i, j] * du[j]
                # value update: Vx = Qx + K'Quu k + K'Qu + Qux'k ; Vxx = Qxx + K'Quu K + K'Qux + Qux'K
                Kk = Kfb[k]
                # Vx = Qx + K'(Quu k + Qu) + Qux'k ;  Vxx = Qxx + K'(Quu K + Qux) + Qux'K
                for a in range(NU):
                    acc = Qu[a]
                    for b in range(NU):
                        acc += Quu[a, b] * du[b]
                    quu_du[a] = acc
                    for j in range(NX):
                        acc = Qux[a, j]
                        for b in range(NU):
                            acc += Quu[a, b] * Kk[b, j]
                        quu_K[a, j] = acc
                for i in range(NX):
                    acc = Qx[i]
                    for a in range(NU):
                        acc += Kk[a, i] * quu_du[a] + Qux[a, i] * du[a]
                    Vx[i] = acc
                for i in range(NX):
                    k0, k1_, k2_, k3_ = Kk[0, i], Kk[1, i], Kk[2, i], Kk[3, i]
                    x0_, x1_, x2_, x3_ = Qux[0, i], Qux[1, i], Qux[2, i], Qux[3, i]
                    j = i
                    while j + 1 < NX:  # two entries of the row side by side
                        a = Qxx[i, j]
                        b = Qxx[i, j + 1]
                        a += k0 * quu_K[0, j] + x0_ * Kk[0, j]
                        b += k0 * quu_K[0, j + 1] + x0_ * Kk[0, j + 1]
                        a += k1_ * quu_K[1, j] + x1_ * Kk[1, j]
                        b += k1_ * quu_K[1, j + 1] + x1_ * Kk[1, j + 1]
                        a += k2_ * quu_K[2, j] + x2_ * Kk[2, j]
                        b += k2_ * quu_K[2, j + 1] + x2_ * Kk[2, j + 1]
                        a += k3_ * quu_K[3, j] + x3_ * Kk[3, j]
                        b += k3_ * quu_K[3, j + 1] + x3_ * Kk[3, j + 1]
                        Vxx[i, j] = a
                        Vxx[j, i] = a
                        Vxx[i, j + 1] = b
                        Vxx[j + 1, i] = b
                        j += 2
                    if j < NX:
                        a = Qxx[i, j]
                        a += k0 * quu_K[0, j] + x0_ * Kk[0, j]
                        a += k1_ * quu_K[1, j] + x1_ * Kk[1, j]
                        a += k2_ * quu_K[2, j] + x2_ * Kk[2, j]
                        a += k3_ * quu_K[3, j] + x3_ * Kk[3, j]
                        Vxx[i, j] = a
                        Vxx[j, i] = a
                if k >= 1:
                    for i in range(NX):
                        Vx[i] += 2.0 * W[k - 1, i] * (X[k, i] - ref[k - 1, i])
                        Vxx[i, i] += 2.0 * W[k - 1, i]
            if backward_ok:
                break
            mu = max(mu * 10.0, 1e-4)
        if not backward_ok:
            break
        # forward pass with backtracking line search
        alpha = 1.0
        accepted = False
        Jn = J
        for _ls in range(10):
            Xn[0, :] = x0
            for k in range(horizon):
                f0 = U[k, 0] + alpha * kff[k, 0]
                f1 = U[k, 1] + alpha * kff[k, 1]
                f2 = U[k, 2] + alpha * kff[k, 2]
                f3 = U[k, 3] + alpha * kff[k, 3]
                for j in range(NX):
                    dx = Xn[k, j] - X[k, j]
                    f0 += Kfb[k, 0, j] * dx
                    f1 += Kfb[k, 1, j] * dx
                    f2 += Kfb[k, 2, j] * dx
                    f3 += Kfb[k, 3, j] * dx
                Un[k, 0] = min(max(f0, ulo[0]), uhi[0])
                Un[k, 1] = min(max(f1, ulo[1]), uhi[1])
                Un[k, 2] = min(max(f2, ulo[2]), uhi[2])
                Un[k, 3] = min(max(f3, ulo[3]), uhi[3])
                _rk4(Xn[k], Un[k], a_ext, dt, Xn[k + 1], k1, k2, k3, k4, tmp)
            Jn = _cost(Xn, Un, ref, W, xt, wt, qu, uh)
            expected = -(alpha * dv1 + alpha * alpha * dv2)
            if np.isfinite(Jn) and (J - Jn) > 1e-4 * max(expected, 0.0) and Jn < J:
                accepted = True
                break
            alpha *= 0.5
        if accepted:
            improvement = J - Jn
            X[:, :] = Xn
            U[:, :] = Un
            J = Jn
            mu = max(mu / 10.0, 1e-9)
            if improvement <= tol * max(J, 1e-9):
                converged = True
                break
        else:
            # No descent along the Newton direction: at a (numerical) stationary point if the
            # predicted decrease is tiny, else regularise more and retry.
            if -dv1 <= tol * max(J, 1e-9):
                converged = True
                break
            mu = max(mu * 10.0, 1e-4)
            if mu > 1e8:
                break
    return J, iterations, converged


@nb.njit(cache=True)
def _guess_cost(x0, Ug, ref, W, xt, wt, qu, uh, a_ext, dt, Xs):
    """Objective of the input sequence ``Ug`` (already within bounds); ``Xs`` is scratch."""
    _rollout(x0, Ug, a_ext, dt, Xs)
    return _cost(Xs, Ug, ref, W, xt, wt, qu, uh)


@nb.njit(cache=True)
def _solve_chain(
    x0,
    refs,
    Ws,
    xt,
    wts,
    qu,
    uh,
    ulo,
    uhi,
    a_ext,
    dt,
    U,
    X,
    order,
    start,
    stop,
    max_iter,
    tol,
    costs,
    iters,
    conv,
    pool,
    options,
):
    """Solve ``order[start:stop]`` in turn. Each candidate starts from the best, by its own
    objective, of: its guess ``U[b]``, the warm starts ``pool[options[b, :]]`` (``-1`` = none),
    and the solution of its predecessor in the chain (when that one converged)."""
    n_opt = options.shape[1]
    for pos in range(start, stop):
        b = order[pos]
        best = _guess_cost(x0, U[b], refs[b], Ws[b], xt, wts[b], qu, uh, a_ext, dt, X[b])
        if not np.isfinite(best):
            best = np.inf
        pick = -1
        for o in range(n_opt):
            idx = options[b, o]
            if idx >= 0:
                c = _guess_cost(x0, pool[idx], refs[b], Ws[b], xt, wts[b], qu, uh, a_ext, dt, X[b])
                if c < best:
                    best = c
                    pick = idx
        from_prev = False
        if pos > start:
            prev = order[pos - 1]
            if conv[prev]:
                c = _guess_cost(x0, U[prev], refs[b], Ws[b], xt, wts[b], qu, uh, a_ext, dt, X[b])
                if c < best:
                    best = c
                    from_prev = True
        if from_prev:
            U[b, :, :] = U[order[pos - 1]]
        elif pick >= 0:
            U[b, :, :] = pool[pick]
        J, it, ok = _solve_one(
            x0, refs[b], Ws[b], xt, wts[b], qu, uh, ulo, uhi, a_ext, dt, U[b], X[b], max_iter, tol
        )
        costs[b] = J
        iters[b] = it
        conv[b] = ok


@nb.njit(cache=True, parallel=True)
def _solve_chains(
    x0,
    refs,
    Ws,
    xt,
    wts,
    qu,
    uh,
    ulo,
    uhi,
    a_ext,
    dt,
    U,
    X,
    order,
    n_chains,
    max_iter,
    tol,
    costs,
    iters,
    conv,
    pool,
    options,
):
    n = order.shape[0]
    per_chain = (n + n_chains - 1) // n_chains
    for c in nb.prange(n_chains):
        start = c * per_chain
        stop = min(n, start + per_chain)
        _solve_chain(
            x0,
            refs,
            Ws,
            xt,
            wts,
            qu,
            uh,
            ulo,
            uhi,
            a_ext,
            dt,
            U,
            X,
            order,
            start,
            stop,
            max_iter,
            tol,
            costs,
            iters,
            conv,
            pool,
            options,
        )


def solve_batch(
    x0: np.ndarray,
    reference: np.ndarray,
    weight: np.ndarray,
    target: np.ndarray,
    terminal_weight: np.ndarray,
    inputs_guess: np.ndarray,
    q_input: np.ndarray,
    u_hover: np.ndarray,
    u_low: np.ndarray,
    u_high: np.ndarray,
    gravity: float,
    dt: float,
    order: np.ndarray | None = None,
    n_chains: int = 1,
    threads: int = 1,
    max_iter: int = 50,
    tol: float = 1e-7,
    pool: np.ndarray | None = None,
    options: np.ndarray | None = None,
    extra_acceleration: np.ndarray | None = None,
    kernel: str = "auto",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve B problems from one initial state ``x0``.

    reference, weight: (B, H, 10); terminal_weight: (B, 10); inputs_guess: (B, H, 4).
    ``order`` lists the candidates in solving order; they are split into ``n_chains``
    consecutive chains. Each candidate starts from whichever has the lowest objective of its
    own guess, the warm starts ``pool[options[b]]`` (pool (P, H, 4) input sequences within
    the bounds, options (B, K) indices, -1 = none) and its chain predecessor's solution (when
    that one converged). The chains run on up to ``threads`` threads; the result does not
    depend on ``threads``. ``extra_acceleration`` (3,) is a known constant acceleration
    (m/s^2, world frame) added to the model's, e.g. a privileged MPC's wind.
    Returns ``(states (B, H+1, 10), inputs (B, H, 4), cost (B,), iterations (B,),
    converged (B,))``; the cost is the unscaled MPC objective.

    ``kernel``: as in :func:`solve_problems`; laid out over problems, the chains are the lanes
    (4 chains per vector instruction), so ``"auto"`` uses it from :data:`LANES_FROM` chains on.
    Either kernel gives the same floats for the same chains.
    """
    if kernel not in ("auto", "scalar", "lanes"):
        raise ValueError(f"kernel must be 'auto', 'scalar' or 'lanes', got {kernel!r}")
    ensure_compiled()
    reference = _array(reference, dtype=np.float64)
    weight = _array(weight, dtype=np.float64)
    batch, horizon = reference.shape[:2]
    inputs = np.array(np.broadcast_to(inputs_guess, (batch, horizon, NU)), dtype=np.float64)
    inputs = _array(np.clip(inputs, u_low, u_high))
    states = np.empty((batch, horizon + 1, NX))
    wts = _array(np.broadcast_to(terminal_weight, (batch, NX)), dtype=np.float64)
    order = np.arange(batch) if order is None else _array(order, np.int64)
    if pool is None or options is None:
        pool = np.empty((0, horizon, NU))
        options = np.full((batch, 0), -1, dtype=np.int64)
    pool = _array(np.clip(_array(pool), u_low, u_high))
    options = _array(options, dtype=np.int64).reshape(batch, -1)
    costs = np.empty(batch)
    iters = np.zeros(batch, dtype=np.int64)
    conv = np.zeros(batch, dtype=np.bool_)
    n_chains = max(1, min(int(n_chains), batch))
    threads = max(1, min(int(threads), n_chains, max_threads()))
    common = (
        _array(x0),
        reference,
        weight,
        _array(target),
        wts,
        _array(q_input),
        _array(u_hover),
        _array(u_low),
        _array(u_high),
        _external_acceleration(gravity, extra_acceleration),
        float(dt),
        inputs,
        states,
        order,
    )
    tail = (int(max_iter), float(tol), costs, iters, conv, pool, options)
    if kernel == "lanes" or (kernel == "auto" and n_chains >= LANES_FROM):
        from hympc_env import ilqr_lanes

        x0s, target_s, u_high_s, a_ext_s = (
            _array(np.broadcast_to(common[i], (batch, common[i].shape[0]))) for i in (0, 3, 8, 9)
        )
        args = (x0s, reference, weight, target_s, wts, *common[5:8], u_high_s, a_ext_s, *common[10:13], *tail)
        chains = ilqr_lanes.chain_blocks(order, n_chains)
        threads = max(1, min(threads, chains.shape[0]))
        if threads == 1:
            ilqr_lanes._solve_chains_serial(args, chains)
        else:
            run_parallel(ilqr_lanes._solve_chains_parallel, threads, args, chains, threads)
        return states, inputs, costs, iters, conv
    if threads == 1:  # no parallel region: idle worker threads would spin on the other core
        per_chain = (batch + n_chains - 1) // n_chains
        for c in range(n_chains):
            _solve_chain(*common, c * per_chain, min(batch, (c + 1) * per_chain), *tail)
    else:
        run_parallel(_solve_chains, threads, *common, n_chains, *tail)
    return states, inputs, costs, iters, conv


@nb.njit(cache=True)
def _solve_problem(
    b,
    x0s,
    refs,
    Ws,
    xts,
    wts,
    qu,
    uh,
    ulo,
    uhis,
    a_exts,
    dt,
    U,
    X,
    max_iter,
    tol,
    costs,
    iters,
    conv,
    pool,
    options,
):
    """Problem ``b`` of :func:`_solve_problems`: start from the lowest-objective of its guess
    ``U[b]`` and its warm starts ``pool[options[b, :]]`` (``-1`` = none), then iterate."""
    best = _guess_cost(x0s[b], U[b], refs[b], Ws[b], xts[b], wts[b], qu, uh, a_exts[b], dt, X[b])
    if not np.isfinite(best):
        best = np.inf
    pick = -1
    for o in range(options.shape[1]):
        idx = options[b, o]
        if idx >= 0:
            c = _guess_cost(x0s[b], pool[idx], refs[b], Ws[b], xts[b], wts[b], qu, uh, a_exts[b], dt, X[b])
            if c < best:
                best = c
                pick = idx
    if pick >= 0:
        U[b, :, :] = pool[pick]
    J, it, ok = _solve_one(
        x0s[b], refs[b], Ws[b], xts[b], wts[b], qu, uh, ulo, uhis[b], a_exts[b], dt, U[b], X[b], max_iter, tol
    )
    costs[b] = J
    iters[b] = it
    conv[b] = ok


@nb.njit(cache=True)
def _solve_problems_serial(args):
    """:func:`_solve_problem` for every problem in turn; ``args`` its arguments after ``b``."""
    for b in range(args[0].shape[0]):
        _solve_problem(b, *args)


@nb.njit(cache=True, parallel=True)
def _solve_problems_parallel(args):
    """:func:`_solve_problem` for every problem, in parallel threads."""
    for b in nb.prange(args[0].shape[0]):
        _solve_problem(b, *args)


def solve_problems(
    x0: np.ndarray,
    reference: np.ndarray,
    weight: np.ndarray,
    target: np.ndarray,
    terminal_weight: np.ndarray,
    inputs_guess: np.ndarray,
    q_input: np.ndarray,
    u_hover: np.ndarray,
    u_low: np.ndarray,
    u_high: np.ndarray,
    external_acceleration: np.ndarray,
    dt: float,
    threads: int = 1,
    max_iter: int = 50,
    tol: float = 1e-7,
    pool: np.ndarray | None = None,
    options: np.ndarray | None = None,
    kernel: str = "auto",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve N independent problems, each from its own state: a vector env's step MPCs.

    x0, target, terminal_weight: (N, 10); reference, weight: (N, H, 10); inputs_guess:
    (N, H, 4); u_high: (N, 4) (a privileged problem may be told a lower thrust);
    external_acceleration: (N, 3) gravity plus any known extra acceleration (m/s^2, world
    frame). Problem ``b`` starts from the lowest-objective of its guess and ``pool[options[b]]``
    (pool (P, H, 4) within the bounds, options (N, K), -1 = none). The problems run on up to
    ``threads`` threads; the result does not depend on ``threads``, and problem ``b``'s result
    is the one :func:`solve_batch` gives for it alone. Returns ``(states (N, H+1, 10), inputs
    (N, H, 4), cost (N,), iterations (N,), converged (N,))``.

    ``kernel``: ``"scalar"`` solves one problem at a time (:func:`_solve_problem`), ``"lanes"``
    4 problems per vector instruction (:mod:`hympc_env.ilqr_lanes`, the same floats bit for
    bit, about 2x faster per problem), ``"auto"`` the lanes from :data:`LANES_FROM` problems on.
    """
    if kernel not in ("auto", "scalar", "lanes"):
        raise ValueError(f"kernel must be 'auto', 'scalar' or 'lanes', got {kernel!r}")
    ensure_compiled()
    x0 = _array(x0, dtype=np.float64)
    reference = _array(reference, dtype=np.float64)
    weight = _array(weight, dtype=np.float64)
    batch, horizon = reference.shape[:2]
    u_high = _array(np.broadcast_to(u_high, (batch, NU)), dtype=np.float64)
    inputs = _array(
        np.clip(
            np.array(inputs_guess, dtype=np.float64).reshape(batch, horizon, NU), u_low, u_high[:, None, :]
        )
    )
    states = np.empty((batch, horizon + 1, NX))
    if pool is None or options is None:
        pool = np.empty((0, horizon, NU))
        options = np.full((batch, 0), -1, dtype=np.int64)
    pool = _array(pool, dtype=np.float64)
    options = _array(options, dtype=np.int64).reshape(batch, -1)
    costs = np.empty(batch)
    iters = np.zeros(batch, dtype=np.int64)
    conv = np.zeros(batch, dtype=np.bool_)
    threads = max(1, min(int(threads), batch, max_threads()))
    args = (
        x0,
        reference,
        weight,
        _array(target, dtype=np.float64).reshape(batch, NX),
        _array(np.broadcast_to(terminal_weight, (batch, NX)), dtype=np.float64),
        _array(q_input),
        _array(u_hover),
        _array(u_low),
        u_high,
        _array(np.broadcast_to(external_acceleration, (batch, 3)), dtype=np.float64),
        float(dt),
        inputs,
        states,
        int(max_iter),
        float(tol),
        costs,
        iters,
        conv,
        pool,
        options,
    )
    if kernel == "lanes" or (kernel == "auto" and batch >= LANES_FROM):
        from hympc_env import ilqr_lanes

        blocks = max(1, min(threads, -(-batch // ilqr_lanes.LW)))
        if blocks == 1:
            ilqr_lanes._solve_blocks_serial(args)
        else:
            run_parallel(ilqr_lanes._solve_blocks_parallel, blocks, args, blocks)
    elif threads == 1:  # no parallel region: idle worker threads would spin on the other core
        _solve_problems_serial(args)
    else:
        run_parallel(_solve_problems_parallel, threads, args)
    return states, inputs, costs, iters, conv


LANES_FROM = 3
"""From this many problems :func:`solve_problems` solves them 4 at a time (one block of lanes
costs about two scalar solves)."""


def _array(a, dtype=np.float64) -> np.ndarray:
    """``a`` as the kernels take every array: C-contiguous, aligned and writable (copied when
    it is not, e.g. a broadcast view), so that every call has the argument types that
    :func:`warm_up` compiled and nothing compiles again."""
    return np.require(a, dtype, ("C", "A", "W"))


def _external_acceleration(gravity: float, extra: np.ndarray | None) -> np.ndarray:
    """Gravity ``[0, 0, -g]`` plus an optional extra acceleration (m/s^2)."""
    a_ext = np.array([0.0, 0.0, -float(gravity)])
    return a_ext if extra is None else a_ext + _array(extra).reshape(3)


class ILQRSolver(StepSolver):
    """The SPEC's MPC solved by :func:`solve_batch` (planning candidates) and
    :func:`solve_problems` (the step MPCs of ``problems`` envs in one call), with the interface
    of :class:`hympc_env.mpc.MPCSolver`; each problem keeps its warm starts
    (:class:`~hympc_env.mpc_problem.StepSolver`).

    A solve is ``ok`` when its result is finite; ``status`` says whether the iteration
    converged (``"converged"``) or stopped at the iteration limit (``"max_iter"``), in which
    case the improved, feasible plan is still used. Each problem carries its model (a known
    extra acceleration and maximum thrust: the privileged reference of SPEC section 10).
    """

    kind = "ilqr"

    def __init__(
        self,
        cfg,
        max_iter: int | None = None,
        tol: float | None = None,
        threads: int | None = None,
        problems: int = 1,
    ):
        mcfg = MPCConfig.from_env(cfg)
        super().__init__(mcfg, problems)
        self.max_iter = mcfg.max_iter if max_iter is None else max_iter
        self.tol = mcfg.tol if tol is None else tol
        if threads is None:
            threads = mcfg.threads if mcfg.threads is not None else max_threads()
        self.threads = max(1, int(threads))
        self._step_threads = ThreadChoice((1, self.threads) if mcfg.threads is None else (self.threads,))
        """The step problems' threads: with ``mpc_threads`` unset, one or all as measured faster
        (:mod:`hympc_env.thread_choice`); set, exactly that many."""
        self.chains = mcfg.plan_chains
        self.q_input = _array(mcfg.q_input)

    def solve_many(
        self,
        x0,
        reference,
        weight,
        target,
        terminal_weight,
        guess=None,
        order=None,
        max_iter=None,
        warm_pool=None,
        n_chains=None,
        tol=None,
        extra_acceleration=None,
        thrust_max=None,
    ):
        """Solve B candidates (leading axis of ``reference``, ``weight``, ``terminal_weight``)
        from ``x0``; candidates in ``order`` form ``n_chains`` chains (default
        ``plan_chains``). Each starts from the lowest-objective of ``guess`` (states, inputs;
        default hover), its chain predecessor's solution and, with ``warm_pool = (pool (P, H,
        4), options (B, K))``, the pool entries listed for it. ``max_iter`` and ``tol``
        override the solver's iteration limit and relative tolerance; ``extra_acceleration``
        (3,) and ``thrust_max`` the model (None: the SPEC's).
        Returns a list of :class:`~hympc_env.mpc_problem.MPCSolution` in the original order."""
        x0 = _array(x0)
        batch = np.shape(reference)[0]
        inputs_guess = (guess if guess is not None else self.initial_guess(x0))[1]
        if not finite_rows(1, x0, reference, weight, target, terminal_weight)[0]:
            states, inputs = self.initial_guess(x0) if guess is None else guess
            return [MPCSolution(states, inputs, False, NON_FINITE, 0.0, 0)] * batch
        chains = self.chains if n_chains is None else int(n_chains)
        start = time.perf_counter()
        states, inputs, cost, iters, conv = solve_batch(
            x0,
            reference,
            weight,
            target,
            terminal_weight,
            np.broadcast_to(inputs_guess, (batch, self.horizon, NU)),
            self.q_input,
            self.u_hover,
            self.u_low,
            self.upper_bound(thrust_max),
            self.mcfg.gravity_mps2,
            self.mcfg.dt_s,
            order=order,
            n_chains=chains,
            threads=self.threads,
            max_iter=self.max_iter if max_iter is None else max_iter,
            tol=self.tol if tol is None else float(tol),
            pool=None if warm_pool is None else warm_pool[0],
            options=None if warm_pool is None else warm_pool[1],
            extra_acceleration=extra_acceleration,
        )
        per_solve = (time.perf_counter() - start) * min(self.threads, chains, batch) / batch
        return _solutions(states, inputs, cost, iters, conv, per_solve)

    def solve(
        self,
        x0,
        reference,
        weight,
        target,
        terminal_weight,
        guess=None,
        warm_pool=None,
        extra_acceleration=None,
        thrust_max=None,
    ):
        """One problem; see :meth:`solve_many` (``warm_pool`` options of shape (1, K))."""
        return self.solve_many(
            x0,
            np.asarray(reference)[None],
            np.asarray(weight)[None],
            target,
            np.asarray(terminal_weight)[None],
            guess=guess,
            warm_pool=warm_pool,
            extra_acceleration=extra_acceleration,
            thrust_max=thrust_max,
        )[0]

    def _solve_problems(self, batch, guesses, pools):
        """All problems' step solves in one :func:`solve_problems` call (problems with
        non-finite parameters are not solved: they fail with their guess)."""
        out: list = [None] * batch.size
        finite = batch.finite()
        live = np.flatnonzero(finite)
        for i in np.flatnonzero(~finite):
            states, inputs = guesses[i] if guesses[i] is not None else self.initial_guess(batch.x0[i])
            out[i] = MPCSolution(states, inputs, False, NON_FINITE, 0.0, 0)
        if not live.size:
            return out
        uhis = np.tile(self._u_high, (live.size, 1))
        uhis[:, 0] = batch.thrust_max[live]
        u_guess = np.stack(
            [(guesses[i] if guesses[i] is not None else self.initial_guess(batch.x0[i]))[1] for i in live]
        )
        pool_parts, option_rows, offset = [], [], 0
        width = max((pools[i][1].shape[1] for i in live if pools[i] is not None), default=0)
        for row, i in enumerate(live):
            option = np.full(width, -1, dtype=np.int64)
            if pools[i] is not None:
                entries, chosen = pools[i]
                pool_parts.append(np.clip(entries, self.u_low, uhis[row]))
                option[: chosen.shape[1]] = chosen[0] + offset
                offset += entries.shape[0]
            option_rows.append(option)
        gravity = np.array([0.0, 0.0, -float(self.mcfg.gravity_mps2)])
        threads = self._step_threads.pick()
        start = time.perf_counter()
        states, inputs, cost, iters, conv = solve_problems(
            batch.x0[live],
            batch.reference[live],
            batch.weight[live],
            batch.target[live],
            batch.terminal_weight[live],
            u_guess,
            self.q_input,
            self.u_hover,
            self.u_low,
            uhis,
            gravity + batch.extra_acceleration[live],
            self.mcfg.dt_s,
            threads=threads,
            max_iter=self.max_iter,
            tol=self.tol,
            pool=np.concatenate(pool_parts) if pool_parts else None,
            options=np.stack(option_rows) if width else None,
        )
        wall = time.perf_counter() - start
        self._step_threads.record(wall, live.size)
        per_solve = wall * min(threads, live.size) / live.size
        for row, solution in enumerate(_solutions(states, inputs, cost, iters, conv, per_solve)):
            out[live[row]] = solution
        return out


def _solutions(states, inputs, cost, iters, conv, per_solve: float) -> list:
    """:class:`~hympc_env.mpc_problem.MPCSolution` per problem of a kernel's result."""
    out = []
    for b in range(states.shape[0]):
        finite = bool(np.isfinite(cost[b]) and np.all(np.isfinite(states[b])))
        status = "converged" if conv[b] else ("max_iter" if finite else "diverged")
        out.append(MPCSolution(states[b], inputs[b], finite, status, per_solve, int(iters[b])))
    return out


def rk4_jacobians(x: np.ndarray, u: np.ndarray, gravity: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (A, B) of one RK4 step (exposed for tests)."""
    ensure_compiled()
    A = np.empty((NX, NX))
    B = np.empty((NX, NU))
    _rk4_jac(
        _array(x),
        _array(u),
        _external_acceleration(gravity, None),
        float(dt),
        A,
        B,
    )
    return A, B


def rk4_step(
    x: np.ndarray, u: np.ndarray, gravity: float, dt: float, extra_acceleration: np.ndarray | None = None
) -> np.ndarray:
    """One RK4 step of this module's model (exposed for tests)."""
    ensure_compiled()
    out = np.empty(NX)
    _rk4(
        _array(x),
        _array(u),
        _external_acceleration(gravity, extra_acceleration),
        float(dt),
        out,
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
    )
    return out


KERNELS = (_solve_chain, _solve_chains, _solve_problems_serial, _solve_problems_parallel, _rk4, _rk4_jac)
"""The kernels called from Python (:func:`hympc_env.kernel_cache.ensure_compiled`)."""


def solve_tiny(n: int, kernel: str) -> None:
    """Solve ``n`` tiny problems (2 steps, 1 iteration, a warm-start pool) through
    :func:`solve_problems` and as ``n`` chains through :func:`solve_batch`, on one thread with
    ``kernel``: the warm-up of the kernels, with the argument types of the real calls."""
    horizon = 2
    x0 = np.zeros(NX)
    x0[2], x0[6] = 1.0, 1.0
    u_hover = np.array([9.81, 0.0, 0.0, 0.0])
    u_low, u_high = np.array([2.0, -6.0, -6.0, -6.0]), np.array([20.0, 6.0, 6.0, 6.0])
    bounds = (np.full(NU, 0.1), u_hover, u_low)
    reference = np.broadcast_to(x0, (n, horizon, NX)).copy()
    weight = np.ones((n, horizon, NX))
    guess = np.broadcast_to(u_hover, (n, horizon, NU)).copy()
    pool, options = guess[:1].copy(), np.zeros((n, 1), dtype=np.int64)
    solve_problems(
        np.tile(x0, (n, 1)), reference, weight, np.tile(x0, (n, 1)), np.ones((n, NX)), guess, *bounds,
        np.tile(u_high, (n, 1)), np.array([0.0, 0.0, -9.81]), 0.02, max_iter=1, pool=pool, options=options,
        kernel=kernel,
    )  # fmt: skip
    solve_batch(
        x0, reference, weight, x0, np.ones((n, NX)), guess, *bounds, u_high, 9.81, 0.02, n_chains=n,
        max_iter=1, pool=pool, options=options, kernel=kernel,
    )  # fmt: skip


def warm_up() -> None:
    """Compile every kernel of :data:`KERNELS` (or load it from the cache): the serial ones by
    running them once (:func:`solve_tiny`), the parallel ones for the same argument types
    without running them (no thread pool before a fork)."""
    solve_tiny(2, "scalar")
    compile_like(_solve_problems_parallel, _solve_problems_serial.signatures[0])
    chain = _solve_chain.signatures[0]  # (*common, start, stop, *tail)
    compile_like(_solve_chains, (*chain[:14], chain[14], *chain[16:]))
    x0, u_hover = (
        np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        np.array([9.81, 0.0, 0.0, 0.0]),
    )
    rk4_step(x0, u_hover, 9.81, 0.02)
    rk4_jacobians(x0, u_hover, 9.81, 0.02)
