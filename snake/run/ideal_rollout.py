"""The ideal closed loop compiled: control law, command pipeline and the ideal model's RK4 in one numba loop.

:func:`ideal_rollout` does exactly what snake.run.simulate's Python loop does with a KinematicBackend and a
ShapedController (per sample: the law's discrete update, the law, the pipeline, eq. (7), the log row, then RK4
with law and pipeline at every stage), with Python touched only to start it, between chunks of
``CHUNK_STEPS`` steps to show progress, and to collect the log. The pieces are the kernels the Python path calls
too (controllers.compiled.law_command, snake.run.pipeline.shape_kernel, snake.backends.kinematic.model_derivative,
rk4_stage_state, rk4_combine), so both paths run the same arithmetic.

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

from controllers.base import Controller, LinearTarget
from controllers.compiled import GROUPED, law_advance, law_command, law_tag
from snake.backends.kinematic import KinematicBackend, model_derivative, rk4_combine, rk4_stage_state
from snake.core.jit import njit
from snake.run.pipeline import CommandPipeline, ShapedController, shape_kernel

__all__ = ["ideal_rollout", "batched_ideal_rollouts", "BatchedRollouts", "rollout_steps", "CHUNK_STEPS"]

OK, FAILED_OBSERVE, FAILED_STEP = 0, 1, 2  # rollout_steps status
CHUNK_STEPS = 1000  # control steps per compiled call between progress updates (10 s of a 0.01 s control step)
LOG_KEYS = ("t", "omega", "omega_d", "phi", "gamma", "u", "u_applied", "command_ramp", "command_scale",
            "phi_at_limit", "omegadot", "det_ATA", "residual", "damped", "motion_group", "det_ATA_motion")


@njit
def rollout_steps(tag, common, options, index_a, index_b, motion_group, h, start_ramp, lo, hi, limit, shell, C,
                  reuse, l, R, sigma_threshold, lambda_max, q, k_begin, k_end, n_samples, dt, log_t, log_omega,
                  log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp, log_scale, log_at_limit,
                  log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion, switch_times,
                  n_switches):
    """Samples k_begin..k_end - 1 of a run of n_samples: advance, observe (log row k), RK4 step (not after the
    last sample). Rows go into the log_* arrays (first axis: sample), switch times into switch_times.

    Each RK4 stage s = 0..3 (stage 0 is the logged observation) runs the law of ``tag``
    (controllers.compiled.law_command), the pipeline (shape_kernel) and eq. (7) (model_derivative) at (t_s, q_s);
    the stages share one call site, so numba compiles the stage once (docs/compiled.md).

    Returns (status, rows filled, q, motion group, n_switches, t of a failure): status OK, FAILED_OBSERVE
    (row k not written) or FAILED_STEP (row k written, a later stage's u was non-finite).
    """
    size = q.size
    n = (size - 3) // 2
    ks = np.empty((4, size))  # RK4 stage derivatives
    stage_dt = (0.0, dt / 2, dt / 2, dt)  # t_s - t and the c of q_s = q + c k_{s-1}
    for k in range(k_begin, k_end):
        t = k * dt
        new_group = law_advance(tag, common, options, index_a, motion_group, q[:3], q[3:3 + n])
        if new_group != motion_group:  # only a law with a discrete state switches
            motion_group = new_group
            switch_times[n_switches] = t
            n_switches += 1
        for s in range(4):
            ts = t + stage_dt[s]
            qs = q if s == 0 else rk4_stage_state(q, ks[s - 1], stage_dt[s])
            phi = qs[3:3 + n]
            gamma = qs[3 + n:]
            u, law_damped, _, det_motion, A, B = law_command(tag, common, options, index_a, index_b, motion_group,
                                                             ts, qs[:3], phi)
            finite = True
            for x in range(2 * n):
                finite = finite and math.isfinite(u[x])
            if not finite:
                if s == 0:
                    return FAILED_OBSERVE, k, q, motion_group, n_switches, t
                return FAILED_STEP, k + 1, q, motion_group, n_switches, ts
            u_applied, ramp, scale, at_limit = shape_kernel(ts, phi, gamma, u, h, start_ramp, lo, hi, limit, shell,
                                                            C)
            qdot, residual, det, head_damped = model_derivative(qs, u_applied, A, B, reuse, l, R, sigma_threshold,
                                                                lambda_max)
            for x in range(size):
                ks[s, x] = qdot[x]
            if s > 0:
                continue
            # the observation: log row k (element loops: numba's array-setitem shape checks cost seconds of
            # compilation)
            log_t[k] = t
            for x in range(3):
                log_omega[k, x] = q[x]
                log_omega_d[k, x] = common[x] + t * common[3 + x]  # omega_d(t) = start + t velocity
                log_omegadot[k, x] = qdot[x]
            for x in range(n):
                log_phi[k, x] = q[3 + x]
                log_gamma[k, x] = q[3 + n + x]
                log_at_limit[k, x] = at_limit[x]
            for x in range(2 * n):
                log_u[k, x] = u[x]
                log_u_applied[k, x] = u_applied[x]
            log_ramp[k] = ramp
            log_scale[k] = scale
            log_det[k] = det
            log_residual[k] = residual
            log_damped[k] = head_damped or law_damped
            log_group[k] = motion_group
            log_det_motion[k] = det_motion
            if k == n_samples - 1:
                return OK, k_end, q, motion_group, n_switches, np.nan
        q = rk4_combine(q, dt, ks[0], ks[1], ks[2], ks[3])
    return OK, k_end, q, motion_group, n_switches, np.nan


def _law_arguments(law: Controller) -> tuple:
    code, options, index_a, index_b = law.compiled_law()
    group = int(getattr(law, "motion_group", -1)) if code == GROUPED else -1
    return (law_tag(int(code), len(index_b)), law.common(), np.asarray(options, dtype=np.float64),
            np.asarray(index_a, dtype=np.int64), np.asarray(index_b, dtype=np.int64), group)


def _model_arguments(backend: KinematicBackend, law: Controller) -> tuple:
    reuse = law.geometry.half_length == backend.l
    return reuse, backend.l, backend.R, backend.solve.sigma_threshold, backend.solve.lambda_max


def _empty_log(shape: tuple[int, ...], n: int) -> dict[str, np.ndarray]:
    f, b, i = np.float64, np.bool_, np.int64
    layout = {"t": ((), f), "omega": ((3,), f), "omega_d": ((3,), f), "phi": ((n,), f), "gamma": ((n,), f),
              "u": ((2 * n,), f), "u_applied": ((2 * n,), f), "command_ramp": ((), f), "command_scale": ((), f),
              "phi_at_limit": ((n,), b), "omegadot": ((3,), f), "det_ATA": ((), f), "residual": ((), f),
              "damped": ((), b), "motion_group": ((), i), "det_ATA_motion": ((), f)}
    return {key: np.empty(shape + layout[key][0], dtype=layout[key][1]) for key in LOG_KEYS}


def _failure(controller: Controller, t: float) -> FloatingPointError:
    return FloatingPointError(f"{type(controller).__name__} produced a non-finite u at t = {t:.6g} s")


def ideal_rollout(backend: KinematicBackend, controller: ShapedController, n_samples: int,
                  on_progress: Callable[[int], None] | None = None) -> tuple[dict[str, np.ndarray],
                                                                              Exception | None]:
    """Run n_samples samples of the closed loop compiled from the backend's current state.

    Returns (log, failure): the log has snake.run.simulate's fields except switch_times, the rows filled so far;
    failure is the error that stopped the run, None where it finished. The backend ends at the last state and
    the law's discrete state (motion group, switch times) is what the Python loop would leave.
    """
    law = controller.law
    law_args = _law_arguments(law)
    pipe_args = controller.pipeline.compiled()
    model_args = _model_arguments(backend, law)
    log = _empty_log((n_samples,), backend.n)
    switch_times = np.empty(n_samples)
    group, n_switches, q = law_args[5], 0, backend.q.copy()
    status, filled, t_fail = OK, 0, math.nan
    for k_begin in range(0, n_samples, CHUNK_STEPS):
        k_end = min(k_begin + CHUNK_STEPS, n_samples)
        status, filled, q, group, n_switches, t_fail = rollout_steps(
            *law_args[:5], group, *pipe_args, *model_args, q, k_begin, k_end, n_samples, backend.control_dt,
            *log.values(), switch_times, n_switches)
        if on_progress is not None:
            on_progress(filled)
        if status != OK:
            break
    backend.set_q(q)
    if law_args[0].code == GROUPED:
        law.motion_group = int(group)
        law.switch_times = [float(x) for x in switch_times[:n_switches]]
    if filled < n_samples:
        log = {key: value[:filled].copy() for key, value in log.items()}
    return log, (_failure(law, t_fail) if status != OK else None)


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
def _batch_kernel(tag, members, common, options, n_options, index_a, n_a, index_b, n_b, groups, h, start_ramp,
                  lo, hi, limit, shell, C, reuse, l, R, sigma_threshold, lambda_max, q0, n_samples, dt, log_t,
                  log_omega, log_omega_d, log_phi, log_gamma, log_u, log_u_applied, log_ramp, log_scale,
                  log_at_limit, log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion,
                  switch_times, n_switches, status, filled):
    """Runs members (int64 indices into the first axis of every other array) of the law of ``tag``."""
    for j in prange(members.size):
        b = members[j]
        st, fi, _, _, ns, _ = rollout_steps(
            tag, common[b].copy(), options[b, :n_options[b]].copy(), index_a[b, :n_a[b]].copy(),
            index_b[b, :n_b[b]].copy(), groups[b], h, start_ramp, lo, hi, limit, shell, C, reuse[b], l, R,
            sigma_threshold, lambda_max, q0[b].copy(), 0, n_samples, n_samples, dt, log_t[b], log_omega[b],
            log_omega_d[b], log_phi[b], log_gamma[b], log_u[b], log_u_applied[b], log_ramp[b], log_scale[b],
            log_at_limit[b], log_omegadot[b], log_det[b], log_residual[b], log_damped[b], log_group[b],
            log_det_motion[b], switch_times[b], 0)
        status[b] = st
        filled[b] = fi
        n_switches[b] = ns


def _pad(rows: Sequence[np.ndarray], dtype) -> tuple[np.ndarray, np.ndarray]:
    width = max(1, max(r.size for r in rows))
    out = np.zeros((len(rows), width), dtype=dtype)
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out, np.array([r.size for r in rows], dtype=np.int64)


def batched_ideal_rollouts(laws: Sequence[Controller], initial_states: Sequence[np.ndarray],
                           backend: KinematicBackend, pipeline: CommandPipeline, n_samples: int,
                           workers: int | None = None) -> BatchedRollouts:
    """Run len(laws) ideal closed loops in parallel over ``workers`` threads (default: numba's), all with the
    same number of units n, n_samples samples, the backend's geometry, step and solve settings and one command
    pipeline. laws: controllers (after their reset(); any law, options, gains; straight-line targets, the ones
    the compiled laws know: a LinearTarget each); initial_states: q0 =
    [omega, phi, gamma] (3 + 2n,) each. Each run is bit-identical to :func:`ideal_rollout` of the same inputs.
    """
    curved = [k for k, law in enumerate(laws) if not isinstance(law.target, LinearTarget)]
    if curved:
        raise ValueError(f"batched_ideal_rollouts: laws {curved} have a target other than LinearTarget; the "
                         "compiled loop knows straight lines only (run them with snake.run.simulate)")
    if len(laws) != len(initial_states) or not laws:
        raise ValueError(f"need as many initial states as laws (>= 1), got {len(laws)} and {len(initial_states)}")
    q0 = np.array([np.asarray(q, dtype=np.float64) for q in initial_states])
    n = (q0.shape[1] - 3) // 2
    if q0.shape[1] != 3 + 2 * n or any(law.n_units != n for law in laws):
        raise ValueError(f"every law and initial state must have the same n units, got state size {q0.shape[1]}")
    args = [_law_arguments(law) for law in laws]
    codes = np.array([a[0].code for a in args], dtype=np.int64)
    common = np.array([a[1] for a in args])
    options, n_options = _pad([a[2] for a in args], np.float64)
    index_a, n_a = _pad([a[3] for a in args], np.int64)
    index_b, n_b = _pad([a[4] for a in args], np.int64)
    groups = np.array([a[5] for a in args], dtype=np.int64)
    reuse = np.array([law.geometry.half_length == backend.l for law in laws])
    runs = len(laws)
    log = _empty_log((runs, n_samples), n)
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
        for code in np.unique(codes):  # one compiled loop per law (controllers.compiled)
            members = np.flatnonzero(codes == code)
            tag = law_tag(int(code), int(n_b[members].max()))
            _batch_kernel(tag, members, common, options, n_options, index_a, n_a, index_b, n_b, groups,
                          *pipeline.compiled(), reuse, backend.l, backend.R, backend.solve.sigma_threshold,
                          backend.solve.lambda_max, q0, n_samples, backend.control_dt, *log.values(), switch_times,
                          n_switches, status, filled)
    finally:
        numba.set_parallel_chunksize(previous_chunk)
        numba.set_num_threads(previous)
    return BatchedRollouts(log=log, status=status, filled=filled,
                           switch_times=[switch_times[b, :n_switches[b]].copy() for b in range(runs)])
