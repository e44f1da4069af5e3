"""The MuJoCo closed loop with one compiled call per control step: state read, checks, law, pipeline,
diagnostics, log row and joint servo in :func:`mujoco_sample`, then ``mj_step`` from Python.

:func:`mujoco_rollout` does what snake.run.simulate.step_loop does with a MujocoBackend and a compiled law
(per sample: the readout of the state the last step reached and its divergence checks, the law's discrete update,
the law and the command pipeline, eq. (5)-(7) on the measured motion and the contact forces, the log row, the
servo's motor ctrl, then the physics steps), with the same kernels in the same order, so the log is the same bit
for bit (tests/test_mujoco_rollout.py holds the two against each other). What it saves is Python: step_loop
spends ~200 us per control step around the kernels (a dozen numba calls, each boxing its arrays, a dict per log
row, the readout's and the record's objects) against ~1 ms of physics for fig9; here one call per step remains.

It runs where every piece has a kernel: a compiled law without lifts (controllers.base.Controller, not
overridden) behind the pipeline (snake.run.pipeline.ShapedController.is_compiled) on a MuJoCo model with an
elliptic friction cone (the contact forces are read from efc_force directly; a pyramidal cone goes through
mj_contactForce, in step_loop). snake.run.simulate picks it; everything else runs step_loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from controllers.compiled import law_advance
from snake.backends import mujoco_kernels as kernels
from snake.backends.joint_servo import servo_step_kernel
from snake.backends.mujoco_backend import MujocoBackend
from snake.backends.mujoco_readout import PlanarReadout
from snake.core.jit import njit
from snake.io.log_schema import COMMON, MUJOCO
from snake.run.pipeline import ShapedController, shaped_command_kernel
from snake.scenarios import Scenario

__all__ = ["mujoco_rollout", "mujoco_sample", "can_roll_out", "SAMPLE_OK", "SAMPLE_NONFINITE", "SAMPLE_CHECK"]

SAMPLE_OK, SAMPLE_NONFINITE, SAMPLE_CHECK = 0, 1, 2  # mujoco_sample's status
TARGET_CHUNK = 1000  # control steps of target tabulated at a time (snake.run.pipeline's _TargetSteps does the same)
PROGRESS_EVERY = 100  # samples between progress updates


def can_roll_out(backend: object, controller: object) -> bool:
    """Whether :func:`mujoco_rollout` can run this pair (module docstring): a MujocoBackend with an elliptic cone
    and a ShapedController whose law is compiled and lifts nothing."""
    return (isinstance(backend, MujocoBackend) and backend.elliptic_cone and isinstance(controller, ShapedController)
            and controller.is_compiled and not getattr(controller.law, "lifts", False))


@njit
def mujoco_sample(k, read, act, dt, tag, common, floats, index_a, index_b, state, omega_d_law, omegadot_d_law,
                  pipe, servo, views, contacts, readout, heading_rolls, log):
    """Sample k of the MuJoCo closed loop (module docstring), t = k dt s.

    read: the state was stepped since it was last read (k > 0): read it (the readout kernel; heading_rolls
    (2, 1 + n): row 0 the unwrapped heading [rad] and rolls (n,) rad of the last read, updated here, row 1 the
    read's input copy) and check it (status SAMPLE_CHECK: the checks failed, nothing else done). Then the law's
    discrete update (the new state returned), the law and the pipeline at (omega_d_law, omegadot_d_law) (3,)
    (status SAMPLE_NONFINITE: u is not finite, no row written), the diagnostics, log row k (``log``: the arrays
    of COMMON and MUJOCO in their order, the logged omega_d included) and, where ``act`` (every sample but the
    last), the servo step (its desired state in servo's buffers) and the motor ctrl written into MjData.

    pipe: snake.run.pipeline.CommandPipeline.compiled(); servo: (phi_d (n,), rho_d (n,), h, gain, phi_limit,
    shell, wheeled, C, qpos_adr (n, k), actuators (n, k), dof_adr (n, k)); views: MjData's arrays (qpos, qvel,
    xmat, xpos, cvel, subtree_com, site_xpos, actuator_force, actuator_velocity, ctrl, warning counts) and the
    readout's model indices; contacts: (ncon, geom, efc_address, frame, dim, efc_force) of this state;
    readout: its buffers. Returns (status, law state, check code, index, sub-index, value)."""
    (qpos, qvel, xmat, xpos, cvel, subtree_com, site_xpos, actuator_force, actuator_velocity, ctrl, warnings,
     body_rootid, head, link_bodies, roll_bodies, centre_sites, site_bodies, ground_R, ground_o, flat, watched,
     max_joint_speed, max_tilt, geom_unit, geom_link, roll_radius) = views
    (omega, phi, gamma, psi, tilt, unit_xy, unit_velocity, head_velocity, psi_rate, roll_rate, axes,
     u, A, B, shaped, at_limit) = readout
    phi_d, rho_d, h, gain, phi_limit, shell, wheeled, C, qpos_adr, actuators, dof_adr = servo
    n = phi.size
    t = k * dt
    if read:
        heading_rolls[1, 0] = heading_rolls[0, 0]  # the read's input (its output rolls may not alias it)
        for i in range(n):
            heading_rolls[1, 1 + i] = heading_rolls[0, 1 + i]
        rolls = heading_rolls[1, 1:]
        heading = kernels.planar_readout_into(
            xmat, xpos, cvel, subtree_com, site_xpos, body_rootid, head, link_bodies, roll_bodies, centre_sites,
            site_bodies, ground_R, ground_o, flat, heading_rolls[1, 0], rolls, omega, phi, gamma, psi, tilt,
            unit_xy, unit_velocity, head_velocity, psi_rate, roll_rate, axes)
        heading_rolls[0, 0] = heading
        for i in range(n):
            heading_rolls[0, 1 + i] = gamma[i]
        code, ci, ck, cv = kernels.check_state(qpos, qvel, warnings, watched, dof_adr, max_joint_speed, tilt,
                                               max_tilt)
        if code != kernels.CHECK_OK:
            return SAMPLE_CHECK, state, code, ci, ck, cv
    state = law_advance(tag, common, floats, index_a, index_b, state, omega, phi)
    damped, sigma_min, det_motion, task_scale, saturated, finite, ramp, scale = shaped_command_kernel(
        tag, common, floats, index_a, index_b, state, omega_d_law, omegadot_d_law, omega, phi, gamma, t, *pipe, u,
        A, B, shaped, at_limit)
    if not finite:
        return SAMPLE_NONFINITE, state, 0, 0, 0, 0.0
    motion, residual, det_ATA, power = kernels.measured_motion(psi, unit_velocity, roll_rate, roll_radius, A, B,
                                                               head_velocity, psi_rate, actuator_force,
                                                               actuator_velocity)
    ncon, c_geom, c_efc, c_frame, c_dim, efc_force = contacts
    axial, ring, other, normal = kernels.contact_forces(ncon, c_geom, c_efc, c_frame, c_dim, efc_force, geom_unit,
                                                        geom_link, axes)
    pitch = kernels.joint_pitch(xmat, head, axes, ground_R)
    (l_t, l_omega, l_omega_d, l_phi, l_gamma, l_u, l_u_applied, l_ramp, l_scale, l_at_limit, l_omegadot, l_det,
     l_residual, l_damped, l_group, l_det_motion, l_task_scale, l_saturated, l_unit_xy, l_lateral, l_axial_v,
     l_roll_v, l_slip, l_tilt, l_force, l_power, l_axial_f, l_phi_d, l_gamma_d, l_qpos, l_ring, l_other, l_normal,
     l_pitch) = log
    l_t[k] = t
    l_other[k] = other
    for x in range(3):
        l_omega[k, x] = omega[x]
        l_omegadot[k, x] = head_velocity[x]
    for x in range(2 * n):
        l_u[k, x] = u[x]
        l_u_applied[k, x] = shaped[x]
    for x in range(n):
        l_phi[k, x] = phi[x]
        l_gamma[k, x] = gamma[x]
        l_at_limit[k, x] = at_limit[x]
        l_unit_xy[k, x, 0] = unit_xy[x, 0]
        l_unit_xy[k, x, 1] = unit_xy[x, 1]
        l_lateral[k, x] = motion[0, x]
        l_axial_v[k, x] = motion[1, x]
        l_roll_v[k, x] = motion[2, x]
        l_slip[k, x] = motion[3, x]
        l_tilt[k, x] = tilt[x]
        l_axial_f[k, x] = axial[x]
        l_phi_d[k, x] = phi_d[x]
        l_gamma_d[k, x] = rho_d[x]
        l_ring[k, x] = ring[x]
        l_normal[k, x] = normal[x]
        l_pitch[k, x] = pitch[x]
    l_ramp[k] = ramp
    l_scale[k] = scale
    l_det[k] = det_ATA
    l_residual[k] = residual
    l_damped[k] = damped and not math.isnan(sigma_min)  # Controller.record_solve: no solve, not damped
    l_group[k] = state
    l_det_motion[k] = det_motion
    l_task_scale[k] = task_scale
    l_saturated[k] = saturated
    for x in range(actuator_force.size):
        l_force[k, x] = actuator_force[x]
    l_power[k] = power
    for x in range(qpos.size):
        l_qpos[k, x] = qpos[x]
    if not act:  # the last sample: nothing follows it
        return SAMPLE_OK, state, 0, 0, 0, 0.0
    # the servo over [t, t + dt): the measured joint angles, its desired state advanced, the motor ctrl
    cols = qpos_adr.shape[1]
    q_measured = np.empty((n, cols))
    for i in range(n):
        for j in range(cols):
            q_measured[i, j] = qpos[qpos_adr[i, j]]
    new_phi, new_rho, motor = servo_step_kernel(phi_d, rho_d, shaped, q_measured, h, gain, phi_limit, shell,
                                                wheeled, C)
    for i in range(n):
        phi_d[i] = new_phi[i]
        rho_d[i] = new_rho[i]
        for j in range(actuators.shape[1]):
            ctrl[actuators[i, j]] = motor[i, j]
    return SAMPLE_OK, state, 0, 0, 0, 0.0


def _entry_point(dispatcher, args: tuple) -> Callable:
    """The compiled entry of ``dispatcher`` for the types of ``args`` (already compiled or loaded by a call).
    Calling it skips the dispatcher's type resolution, which walks every element of a tuple argument in Python
    (~1 us each: ~100 us a call for mujoco_sample's ~110 arguments); the arguments are unboxed as in any call,
    so a later call must pass the same types (the loop does: the same arrays and scalars every step)."""
    types = tuple(dispatcher.typeof_pyval(a) for a in args)
    return dispatcher.overloads[types].entry_point


def _log_buffers(backend: MujocoBackend, n_samples: int) -> dict[str, np.ndarray]:
    """Uninitialised arrays of COMMON's and MUJOCO's fields for n_samples rows, in step_loop's key order."""
    n, m = backend.n, backend.model
    sizes = {"3": 3, "n": n, "2n": 2 * n, "2": 2, "n_motors": m.nu, "nq": m.nq}
    return {f.name: np.empty((n_samples, *(sizes[s] for s in f.shape)), dtype=f.dtype) for f in (*COMMON, *MUJOCO)}


def _resume(backend: MujocoBackend, heading_rolls: np.ndarray, servo_args: tuple, readout: tuple) -> None:
    """Hand the loop's last read and servo state back to the backend (MujocoBackend.resume)."""
    (omega, phi, gamma, psi, tilt, unit_xy, unit_velocity, head_velocity, psi_rate, roll_rate, axes) = readout[:11]
    last = PlanarReadout(omega=omega.copy(), phi=phi.copy(), gamma=gamma.copy(), psi=psi.copy(), tilt=tilt.copy(),
                         unit_xy=unit_xy.copy(), unit_velocity=unit_velocity.copy(),
                         head_velocity=head_velocity.copy(), psi_rate=psi_rate.copy(), roll_rate=roll_rate.copy(),
                         link_axes=axes.copy())
    backend.resume(heading_rolls[0, 0], heading_rolls[0, 1:], servo_args[0], servo_args[1], last)


def mujoco_rollout(scenario: Scenario, backend: MujocoBackend, controller: ShapedController, n_samples: int,
                   on_progress: Callable[[int], None] | None = None) -> tuple[dict[str, np.ndarray],
                                                                              Exception | None]:
    """Run n_samples samples of ``scenario``'s MuJoCo closed loop from the backend's state after reset (module
    docstring); the arguments and the result are snake.run.simulate.step_loop's, so the two loops are
    interchangeable: (log, failure), the rows filled and the error that stopped the run (None where it finished).
    The backend ends at the last state, the law at its last discrete state and switch times."""
    law = controller.law
    m, d = backend.model, backend.data
    dt = backend.control_dt
    n = backend.n
    p = law.packed
    common = law.common()
    state = int(law.state)
    views = backend.loop_views()
    servo_args = backend.servo_loop_arguments()
    r = backend.readout
    readout = (r.omega.copy(), r.phi.copy(), r.gamma.copy(), r.psi.copy(), r.tilt.copy(), r.unit_xy.copy(),
               r.unit_velocity.copy(), r.head_velocity.copy(), r.psi_rate.copy(), r.roll_rate.copy(),
               r.link_axes.copy(), np.empty(2 * n), np.empty((n, 3)), np.empty((n, n)), np.empty(2 * n),
               np.empty(n, dtype=np.bool_))
    heading_rolls = np.empty((2, 1 + n))
    heading_rolls[0, 0] = backend.heading
    heading_rolls[0, 1:] = backend.rolls
    heading_rolls[1] = heading_rolls[0]
    log = _log_buffers(backend, n_samples)
    # the logged target pose: what step_loop logs, scenario.target.pose at every sample time at once
    log["omega_d"][:] = np.asarray(scenario.target.pose(np.arange(n_samples) * dt), dtype=np.float64)
    log_arrays = tuple(log.values())
    pipe = controller.pipeline.compiled()
    target = law.target
    switch_times: list[float] = []
    filled = 0
    failure: Exception | None = None
    pose = rate = np.zeros((0, 3))
    begin = 0
    substeps = backend.substeps
    step = mujoco.mj_step
    sample = None
    try:
        for k in range(n_samples):
            row = k - begin
            if k == 0 or row >= pose.shape[0]:
                begin, row = k, 0
                pose, rate = target.evaluate((np.arange(k, k + TARGET_CHUNK) * dt).astype(np.float64))
                pose = np.ascontiguousarray(pose, dtype=np.float64)
                rate = np.ascontiguousarray(rate, dtype=np.float64)
            c = d.contact  # this state's contacts (contiguous copies: one compiled type whatever ncon is)
            contacts = (d.ncon, np.ascontiguousarray(c.geom), np.ascontiguousarray(c.efc_address),
                        np.ascontiguousarray(c.frame), np.ascontiguousarray(c.dim), d.efc_force)
            args = (k, k > 0, k < n_samples - 1, dt, p.tag, common, p.floats, p.index_a, p.index_b, state,
                    pose[row], rate[row], pipe, servo_args, views, contacts, readout, heading_rolls, log_arrays)
            if sample is None:  # the first call: through the dispatcher (compiles or loads), then its machine code
                status, new_state, code, _, _, _ = mujoco_sample(*args)
                sample = _entry_point(mujoco_sample, args)
            else:
                status, new_state, code, _, _, _ = sample(*args)
            if status == SAMPLE_CHECK:
                _resume(backend, heading_rolls, servo_args, readout)
                t = (k - 1) * dt + dt  # the time step_loop's check reports: the step's start plus control_dt
                try:
                    backend.check(t)
                except RuntimeError as exc:  # the backend's own exception and message
                    failure = exc
                else:  # the same kernel on the same readout: cannot pass there, but never end a run silently
                    failure = RuntimeError(f"t = {t:.3f} s: the compiled check failed (code {code}) where the "
                                           f"backend's passed")
                break
            if new_state != state:
                state = new_state
                switch_times.append(float(k * dt))
            if status == SAMPLE_NONFINITE:
                failure = FloatingPointError(f"law {law.name!r} produced a non-finite u at t = {k * dt:.6g} s")
                break
            filled = k + 1
            if k < n_samples - 1:
                step(m, d, substeps)
            if on_progress is not None and (filled % PROGRESS_EVERY == 0 or filled == n_samples):
                on_progress(filled)
    except BaseException:  # an error in MuJoCo or an interrupt: the backend still holds the last state read
        _resume(backend, heading_rolls, servo_args, readout)
        law.state = state
        raise
    if failure is None or isinstance(failure, FloatingPointError):
        _resume(backend, heading_rolls, servo_args, readout)
    law.state = state
    law.switch_times = list(law.switch_times) + switch_times
    if filled < n_samples:
        log = {key: value[:filled].copy() for key, value in log.items()}
    return log, failure
