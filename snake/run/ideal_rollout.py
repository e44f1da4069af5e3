"""The ideal closed loop compiled: control law, command pipeline and the ideal model's RK4 in one numba loop.

:func:`ideal_rollout` does exactly what snake.run.simulate's Python loop does with a KinematicBackend and a
ShapedController (per sample: the law's discrete update, the law, the pipeline, eq. (7), the log row, then RK4
with law and pipeline at every stage), with Python touched only to start it, between chunks of
``CHUNK_STEPS`` steps to show progress, and to collect the log. The pieces are the kernels the Python path calls
too, in their buffered forms (controllers.compiled.law_command_into, snake.run.pipeline.shape_kernel_into,
snake.backends.kinematic.model_derivative_into, rk4_stage_state_into, rk4_combine: the same arithmetic in arrays
made once per call instead of per stage), so both paths run the same arithmetic.

:func:`batched_ideal_rollouts` runs many such rollouts (different initial shapes, gains, law options, laws) in
parallel over the cores (numba ``prange``) and returns stacked logs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numba import prange

from controllers.base import TargetPath
from controllers.compiled import advanced_state, law_command_into, law_workspace
from snake.backends.kinematic import (
    KinematicBackend,
    lifted_model_derivative,
    model_derivative,
    model_derivative_into,
    rk4_combine,
    rk4_combine_into,
    rk4_stage_state,
    rk4_stage_state_into,
)
from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import constraint_matrices_into
from snake.io.log_schema import empty_lift_log, empty_log
from snake.run.pipeline import CommandPipeline, ShapedController, shape_kernel_into

__all__ = ["ideal_rollout", "batched_ideal_rollouts", "BatchedRollouts", "rollout_steps", "target_table",
           "CHUNK_STEPS"]

OK, FAILED_OBSERVE, FAILED_STEP = 0, 1, 2  # rollout_steps status
CHUNK_STEPS = 1000  # control steps per compiled call between progress updates (10 s of a 0.01 s control step)
STAGE_COLUMN = (0, 1, 1, 2)  # RK4 stage -> column of the target table (stages 1 and 2 share t + dt/2)


def target_table(target: TargetPath, k_begin: int, k_end: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The target at every time the ideal loop evaluates the law in samples k_begin..k_end - 1:
    (omega_d (K, 3, 3) [m, m, rad], omegadot_d (K, 3, 3) [m/s, m/s, rad/s]), [k, c] at t_k + (0, dt/2, dt)[c],
    t_k = k dt, the very floats the loop computes (so any target, evaluated here in Python, reaches compiled
    code exactly)."""
    t = np.arange(k_begin, k_end) * dt
    times = np.stack([t + 0.0, t + dt / 2, t + dt], axis=1)
    pose, rate = target.evaluate(times.reshape(-1))
    shape = (k_end - k_begin, 3, 3)
    return (np.ascontiguousarray(np.asarray(pose, dtype=np.float64).reshape(shape)),
            np.ascontiguousarray(np.asarray(rate, dtype=np.float64).reshape(shape)))


@njit
def rollout_steps(tag, common, floats, index_a, index_b, state, h, start_ramp, lo, hi, limit, shell, C, reuse, l,
                  R, sigma_threshold, lambda_max, target_pose, target_rate, q, k_begin, k_end, n_samples, dt,
                  log_t, log_omega, log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp, log_scale,
                  log_at_limit, log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion,
                  log_task_scale, log_saturated, switch_times, n_switches):
    """Samples k_begin..k_end - 1 of a run of n_samples: advance, observe (log row k), RK4 step (not after the
    last sample). Rows go into the log_* arrays (first axis: sample), switch times into switch_times;
    target_pose, target_rate: :func:`target_table` of these samples (first axis: k - k_begin).

    Each RK4 stage s = 0..3 (stage 0 is the logged observation) runs the law of ``tag``
    (controllers.compiled.law_command_into), the pipeline (shape_kernel_into) and eq. (7) (model_derivative_into)
    at (t_s, q_s), in buffers made here once per call; the stages share one call site, so numba compiles the
    stage once (docs/compiled.md). The steps run in :func:`rollout_loop`, which counts no references (one
    function with its stage: numba optimises a callee again in every caller's module, so a stage of its own
    cost ~10 s more compile time per law).

    Returns (status, rows filled, q, law state, n_switches, t of a failure): status OK, FAILED_OBSERVE
    (row k not written) or FAILED_STEP (row k written, a later stage's u was non-finite); q (3 + 2n,) is a new
    array, the state at the last row filled.
    """
    law_work, buffers = rollout_buffers(tag, floats, index_a, index_b, (q.size - 3) // 2)
    q_now = q.copy()
    status, filled, state, n_switches, t_fail = rollout_loop(
        tag, common, floats, index_a, index_b, state, h, start_ramp, lo, hi, limit, shell, C, reuse, l, R,
        sigma_threshold, lambda_max, target_pose, target_rate, q_now, k_begin, k_end, n_samples, dt, log_t,
        log_omega, log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp, log_scale, log_at_limit,
        log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion, log_task_scale, log_saturated,
        switch_times, n_switches, law_work, buffers)
    return status, filled, q_now, state, n_switches, t_fail


@njit
def rollout_buffers(tag, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray, n: int):
    """The buffers :func:`rollout_loop` works in for the law of ``tag`` on n units: (law_work
    (controllers.compiled.law_workspace), (ks (4, 3 + 2n), q_s, q_next (3 + 2n,), u, u_applied (2n,), at_limit (n,)
    bool, A (n, 3), B (n, n), cos psi, sin psi, D u (n,), omegadot (3,))). Every stage works in them: a numba
    array costs ~0.1 us to make and free, and a stage made ~35 of them (docs/compiled.md)."""
    size = 3 + 2 * n
    return law_workspace(tag, floats, index_a, index_b, n), (
        np.empty((4, size)), np.empty(size), np.empty(size), np.empty(2 * n), np.empty(2 * n),
        np.empty(n, dtype=np.bool_), np.empty((n, 3)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n),
        np.empty(3))


@njit_borrowing
def rollout_loop(tag, common, floats, index_a, index_b, state, h, start_ramp, lo, hi, limit, shell, C, reuse, l, R,
                 sigma_threshold, lambda_max, target_pose, target_rate, q, k_begin, k_end, n_samples, dt, log_t,
                 log_omega, log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp, log_scale, log_at_limit,
                 log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion, log_task_scale,
                 log_saturated, switch_times, n_switches, law_work, buffers):
    """The steps of :func:`rollout_steps` in the buffers of :func:`rollout_buffers` (law_work, buffers), q
    (3 + 2n,) advanced in place. Counts no references (snake.core.jit.njit_borrowing). Returns (status, rows
    filled, law state, n_switches, t of a failure). Called from :func:`rollout_steps` and the batch kernel only:
    called from Python, its arrays would reach the counting kernels it calls without numba's memory records
    (a run of fig9's law on 9 units then crashed the interpreter at exit)."""
    size = q.size
    n = (size - 3) // 2
    ks, q_stage, q_next, u, shaped, at_limit, A_own, B_own, c_own, s_own, Du, omegadot = buffers
    stage_dt = (0.0, dt / 2, dt / 2, dt)  # t_s - t and the c of q_s = q + c k_{s-1}
    stage_column = (0, 1, 1, 2)
    for k in range(k_begin, k_end):
        t = k * dt
        row = k - k_begin
        new_state = advanced_state(tag, common, floats, index_a, index_b, state, q[:3], q[3:3 + n])
        if new_state != state:  # only a law with a discrete state switches
            state = new_state
            switch_times[n_switches] = t
            n_switches += 1
        for s in range(4):
            ts = t + stage_dt[s]
            # RK4 stage s of the step from q: the law of ``tag`` (controllers.compiled.law_command_into) at
            # q_s = q + c ks[s - 1] tracking the target at ts, the pipeline (shape_kernel_into), eq. (7)
            # (model_derivative_into) into ks[s]
            qs = q
            if s > 0:
                rk4_stage_state_into(q, ks[s - 1], stage_dt[s], q_stage)
                qs = q_stage
            phi = qs[3:3 + n]
            gamma = qs[3 + n:]
            c = stage_column[s]
            u_law, law_damped, _, det_motion, A, B, task_scale, saturated = law_command_into(
                tag, common, floats, index_a, index_b, state, target_pose[row, c], target_rate[row, c], qs[:3], phi,
                law_work)
            finite = True
            for x in range(2 * n):
                u[x] = u_law[x]
                finite = finite and math.isfinite(u[x])
            if not finite:
                if s == 0:
                    return FAILED_OBSERVE, k, state, n_switches, t
                return FAILED_STEP, k + 1, state, n_switches, ts
            ramp, scale = shape_kernel_into(ts, phi, gamma, u, h, start_ramp, lo, hi, limit, shell, C, shaped,
                                            at_limit)
            if not reuse:  # the law's l is not the backend's: eq. (6) again with the backend's
                constraint_matrices_into(qs[2], phi, l, c_own, s_own, A_own, B_own)
                A = A_own
                B = B_own
            residual, det, head_damped = model_derivative_into(qs, shaped, A, B, True, l, R, sigma_threshold,
                                                               lambda_max, Du, omegadot, ks[s])
            if s > 0:
                continue
            # the observation: log row k (element loops: numba's array-setitem shape checks cost seconds of
            # compilation)
            log_t[k] = t
            for x in range(3):
                log_omega[k, x] = q[x]
                log_omega_d[k, x] = target_pose[row, 0, x]
                log_omegadot[k, x] = ks[0, x]
            for x in range(n):
                log_phi[k, x] = q[3 + x]
                log_gamma[k, x] = q[3 + n + x]
                log_at_limit[k, x] = at_limit[x]
            for x in range(2 * n):
                log_u[k, x] = u[x]
                log_u_applied[k, x] = shaped[x]
            log_ramp[k] = ramp
            log_scale[k] = scale
            log_det[k] = det
            log_residual[k] = residual
            log_damped[k] = head_damped or law_damped
            log_group[k] = state
            log_det_motion[k] = det_motion
            log_task_scale[k] = task_scale
            log_saturated[k] = saturated
            if k == n_samples - 1:
                return OK, k_end, state, n_switches, np.nan
        rk4_combine_into(q, dt, ks[0], ks[1], ks[2], ks[3], q_next)
        for x in range(size):
            q[x] = q_next[x]
    return OK, k_end, state, n_switches, np.nan


def python_rollout_steps(controller: ShapedController, backend: KinematicBackend, q: np.ndarray, k_begin: int,
                         k_end: int, n_samples: int, log: dict[str, np.ndarray]) -> tuple[int, int, np.ndarray, float,
                                                                                          Exception | None]:
    """:func:`rollout_steps` for a law without a kernel (a user law, the serpenoid gait): the same step, the
    law and the pipeline called from Python at every RK4 stage, the model's kernels as compiled. Returns
    (status, rows filled, q, t of a failure, the law's exception or None)."""
    law = controller.law
    dt = backend.control_dt
    n = (q.size - 3) // 2
    ks = np.empty((4, q.size))
    stage_dt = (0.0, dt / 2, dt / 2, dt)
    reuse_l = law.geometry.half_length == backend.l
    no_A, no_B = np.zeros((0, 3)), np.zeros((0, 0))
    for k in range(k_begin, k_end):
        t = k * dt
        controller.advance(t, q[:3], q[3:3 + n], q[3 + n:])
        for s in range(4):
            ts = t + stage_dt[s]
            qs = q if s == 0 else rk4_stage_state(q, ks[s - 1], stage_dt[s])
            try:
                u_applied = controller(ts, qs[:3], qs[3:3 + n], qs[3 + n:])
            except (RuntimeError, FloatingPointError) as exc:
                return (FAILED_OBSERVE, k, q, ts, exc) if s == 0 else (FAILED_STEP, k + 1, q, ts, exc)
            info = law.info
            if info.lift is not None:  # a lifting law: eq. (7') on the grounded rows
                qdot, residual, det, head_damped = lifted_model_derivative(
                    qs, np.ascontiguousarray(u_applied, dtype=np.float64), info.lift, info.lift_rate,
                    info.lifted, backend.l, backend.R, backend.solve.sigma_threshold, backend.solve.lambda_max)
            else:
                reuse = reuse_l and info.A is not None
                A, B = (info.A, info.B) if reuse else (no_A, no_B)
                qdot, residual, det, head_damped = model_derivative(
                    qs, np.ascontiguousarray(u_applied, dtype=np.float64), A, B, reuse, backend.l, backend.R,
                    backend.solve.sigma_threshold, backend.solve.lambda_max)
            ks[s] = qdot
            if s > 0:
                continue
            shaped = controller.last
            log["t"][k] = t
            log["omega"][k] = q[:3]
            log["omega_d"][k] = law.target.pose(t)
            log["phi"][k] = q[3:3 + n]
            log["gamma"][k] = q[3 + n:]
            log["u"][k] = shaped.u
            log["u_applied"][k] = shaped.u_applied
            log["command_ramp"][k] = shaped.ramp
            log["command_scale"][k] = shaped.scale
            log["phi_at_limit"][k] = shaped.at_limit
            log["omegadot"][k] = qdot[:3]
            log["det_ATA"][k] = det
            log["residual"][k] = residual
            log["damped"][k] = bool(head_damped) or info.damped
            log["motion_group"][k] = info.motion_group
            log["det_ATA_motion"][k] = info.det_ATA_motion
            log["task_scale"][k] = info.task_scale
            log["limit_saturated"][k] = info.limit_saturated
            if "lifted" in log:  # a lifting law's own fields (snake.io.log_schema.LIFT_FIELDS)
                log["lifted"][k] = False if info.lifted is None else info.lifted
                log["lift"][k] = 0.0 if info.lift is None else info.lift
            if k == n_samples - 1:
                return OK, k_end, q, math.nan, None
        q = rk4_combine(q, dt, ks[0], ks[1], ks[2], ks[3])
    return OK, k_end, q, math.nan, None


def _law_arguments(law) -> tuple:
    p = law.packed
    return (p.tag, law.common(), np.asarray(p.floats, dtype=np.float64), np.asarray(p.index_a, dtype=np.int64),
            np.asarray(p.index_b, dtype=np.int64), int(law.state))


def _model_arguments(backend: KinematicBackend, law) -> tuple:
    reuse = law.geometry.half_length == backend.l
    return reuse, backend.l, backend.R, backend.solve.sigma_threshold, backend.solve.lambda_max


def _failure(controller, t: float) -> FloatingPointError:
    return FloatingPointError(f"law {controller.name!r} produced a non-finite u at t = {t:.6g} s")


def _compiled_failure(controller, t_begin: float, t_end: float, exc: BaseException) -> FloatingPointError:
    """One line for an error raised inside :func:`rollout_steps` between t_begin and t_end s: the original error
    (numba reports some as ``SystemError: CPUDispatcher(...) returned a result with an exception set``, the
    original being its cause)."""
    inner = (exc.__cause__ or exc.__context__ or exc) if isinstance(exc, SystemError) else exc
    text = " ".join(str(inner).split()) or "no message"
    return FloatingPointError(f"law {controller.name!r} failed in the compiled loop between t = {t_begin:.6g} s "
                              f"and {t_end:.6g} s: {type(inner).__name__}: {text[:200]}")


def ideal_rollout(backend: KinematicBackend, controller: ShapedController, n_samples: int,
                  on_progress: Callable[[int], None] | None = None) -> tuple[dict[str, np.ndarray],
                                                                              Exception | None]:
    """Run n_samples samples of the ideal closed loop from the backend's current state: compiled
    (:func:`rollout_steps`) for a law with a kernel, else the same step with the law called from Python
    (:func:`python_rollout_steps`). Any target: the compiled loop reads it from :func:`target_table`.

    Returns (log, failure): the log has snake.io.log_schema's common fields except switch_times, the rows filled
    so far; failure is the error that stopped the run, None where it finished. The backend ends at the last
    state and the law's discrete state (state, switch times) is what the Python loop would leave.
    """
    law = controller.law
    log = empty_log((n_samples,), backend.n)
    if getattr(law, "lifts", False):  # a lifting law (controllers.python_law): its lifts are logged too
        log.update(empty_lift_log((n_samples,), backend.n))
    q = backend.q.copy()
    status, filled, t_fail, failure = OK, 0, math.nan, None
    if law.compiled:
        law_args = _law_arguments(law)
        pipe_args = controller.pipeline.compiled()
        model_args = _model_arguments(backend, law)
        switch_times = np.empty(n_samples)
        state, n_switches = law_args[5], 0
    for k_begin in range(0, n_samples, CHUNK_STEPS):
        k_end = min(k_begin + CHUNK_STEPS, n_samples)
        if law.compiled:
            pose, rate = target_table(law.target, k_begin, k_end, backend.control_dt)
            try:
                status, filled, q, state, n_switches, t_fail = rollout_steps(
                    *law_args[:5], state, *pipe_args, *model_args, pose, rate, q, k_begin, k_end, n_samples,
                    backend.control_dt, *log.values(), switch_times, n_switches)
            except Exception as exc:  # noqa: BLE001  (raised in compiled code: numba may wrap it in SystemError)
                status, filled = FAILED_OBSERVE, k_begin  # rows of this chunk are not known to be complete
                failure = _compiled_failure(law, k_begin * backend.control_dt, k_end * backend.control_dt, exc)
            if status != OK and failure is None:
                failure = _failure(law, t_fail)
        else:
            status, filled, q, t_fail, failure = python_rollout_steps(controller, backend, q, k_begin, k_end,
                                                                      n_samples, log)
        if on_progress is not None:
            on_progress(filled)
        if status != OK:
            break
    backend.set_q(q)
    if law.compiled:
        law.state = int(state)
        law.switch_times = [float(x) for x in switch_times[:n_switches]]
    if filled < n_samples:
        log = {key: value[:filled].copy() for key, value in log.items()}
    return log, failure


@dataclass(frozen=True)
class BatchedRollouts:
    """Stacked logs of :func:`batched_ideal_rollouts`: log[key] has shape (runs, T, ...) (snake.run.simulate's
    fields); status (runs,) 0 = finished, else stopped by a non-finite u after filled[b] rows (the rest of
    that run's rows are unspecified); switch_times[b] the motion-group switch times of run b [s]."""

    log: dict[str, np.ndarray]
    status: np.ndarray
    filled: np.ndarray
    switch_times: list[np.ndarray]


@njit(parallel=True)
def _batch_kernel(tag, members, common, floats, n_floats, index_a, n_a, index_b, n_b, states, h, start_ramp,
                  lo, hi, limit, shell, C, reuse, l, R, sigma_threshold, lambda_max, target_pose, target_rate, q0,
                  n_samples, dt, log_t, log_omega, log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp,
                  log_scale, log_at_limit, log_omegadot, log_det, log_residual, log_damped, log_group,
                  log_det_motion, log_task_scale, log_saturated, switch_times, n_switches, status, filled):
    """Runs members (int64 indices into the first axis of every other array) of the law of ``tag``."""
    for j in prange(members.size):
        b = members[j]
        floats_b = floats[b, :n_floats[b]].copy()
        index_a_b = index_a[b, :n_a[b]].copy()
        index_b_b = index_b[b, :n_b[b]].copy()
        law_work, buffers = rollout_buffers(tag, floats_b, index_a_b, index_b_b, (q0.shape[1] - 3) // 2)
        st, fi, _, ns, _ = rollout_loop(
            tag, common[b].copy(), floats_b, index_a_b, index_b_b, states[b], h, start_ramp, lo, hi, limit, shell, C,
            reuse[b], l, R, sigma_threshold, lambda_max, target_pose[b], target_rate[b], q0[b].copy(), 0, n_samples,
            n_samples, dt,
            log_t[b], log_omega[b], log_omega_d[b], log_phi[b], log_gamma[b], log_u[b], log_u_applied[b],
            log_ramp[b], log_scale[b], log_at_limit[b], log_omegadot[b], log_det[b], log_residual[b],
            log_damped[b], log_group[b], log_det_motion[b], log_task_scale[b], log_saturated[b], switch_times[b], 0,
            law_work, buffers)
        status[b] = st
        filled[b] = fi
        n_switches[b] = ns


def _pad(rows: Sequence[np.ndarray], dtype) -> tuple[np.ndarray, np.ndarray]:
    width = max(1, max(r.size for r in rows))
    out = np.zeros((len(rows), width), dtype=dtype)
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out, np.array([r.size for r in rows], dtype=np.int64)


def batched_ideal_rollouts(laws: Sequence, initial_states: Sequence[np.ndarray], backend: KinematicBackend,
                           pipeline: CommandPipeline, n_samples: int, workers: int | None = None) -> BatchedRollouts:
    """Run len(laws) ideal closed loops in parallel over ``workers`` threads (default: numba's), all with the
    same number of units n, n_samples samples, the backend's geometry, step and solve settings and one command
    pipeline. laws: compiled controllers (controllers.base.Controller, after their reset(); any law, options,
    gains and target); initial_states: q0 = [omega, phi, gamma] (3 + 2n,) each. Each run is bit-identical to
    :func:`ideal_rollout` of the same inputs.
    """
    python = [k for k, law in enumerate(laws) if not law.compiled]
    if python:
        raise ValueError(f"batched_ideal_rollouts: laws {python} have no kernel (a Python law); run them with "
                         "snake.run.simulate")
    if len(laws) != len(initial_states) or not laws:
        raise ValueError(f"need as many initial states as laws (>= 1), got {len(laws)} and {len(initial_states)}")
    q0 = np.array([np.asarray(q, dtype=np.float64) for q in initial_states])
    n = (q0.shape[1] - 3) // 2
    if q0.shape[1] != 3 + 2 * n or any(law.n_units != n for law in laws):
        raise ValueError(f"every law and initial state must have the same n units, got state size {q0.shape[1]}")
    limits = pipeline.law_limits()
    for law in laws:  # as ShapedController does: each law resolves its u inside the pipeline's limits
        law.limits = limits
    args = [_law_arguments(law) for law in laws]
    kinds = [type(a[0]) for a in args]
    common = np.array([a[1] for a in args])
    floats, n_floats = _pad([a[2] for a in args], np.float64)
    index_a, n_a = _pad([a[3] for a in args], np.int64)
    index_b, n_b = _pad([a[4] for a in args], np.int64)
    states = np.array([a[5] for a in args], dtype=np.int64)
    reuse = np.array([law.geometry.half_length == backend.l for law in laws])
    tables = [target_table(law.target, 0, n_samples, backend.control_dt) for law in laws]
    target_pose = np.array([tb[0] for tb in tables])
    target_rate = np.array([tb[1] for tb in tables])
    runs = len(laws)
    log = empty_log((runs, n_samples), n)
    switch_times = np.zeros((runs, n_samples))
    n_switches = np.zeros(runs, dtype=np.int64)
    status = np.zeros(runs, dtype=np.int64)
    filled = np.zeros(runs, dtype=np.int64)
    previous = numba.get_num_threads()
    if workers is not None:
        numba.set_num_threads(int(workers))
    # hand out runs one at a time (not in equal static blocks): a thread that starts late on a busy machine, or
    # runs that stop early, leave the others to the threads that are free
    previous_chunk = numba.set_parallel_chunksize(1)
    try:
        for kind in dict.fromkeys(kinds):  # one compiled loop per law (and compiled variant): controllers.compiled
            members = np.array([b for b in range(runs) if kinds[b] is kind], dtype=np.int64)
            _batch_kernel(args[members[0]][0], members, common, floats, n_floats, index_a, n_a, index_b, n_b,
                          states, *pipeline.compiled(), reuse, backend.l, backend.R, backend.solve.sigma_threshold,
                          backend.solve.lambda_max, target_pose, target_rate, q0, n_samples, backend.control_dt,
                          *log.values(), switch_times, n_switches, status, filled)
    finally:
        numba.set_parallel_chunksize(previous_chunk)
        numba.set_num_threads(previous)
    return BatchedRollouts(log=log, status=status, filled=filled,
                           switch_times=[switch_times[b, :n_switches[b]].copy() for b in range(runs)])
