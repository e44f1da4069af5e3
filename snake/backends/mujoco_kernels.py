"""Compiled per-control-step work on MuJoCo: the planar readout, the contact diagnostics and the divergence
checks, as numba kernels over MjData's arrays (prepared index arrays, nothing looked up by name).

:class:`snake.backends.mujoco_readout.MujocoReadout` (used by the MuJoCo backend and the dm_control
environment alike) hands the readout kernels views of ``MjData`` arrays and the index arrays it built once from
the model's names; every kernel returns fresh arrays (never views into ``MjData``).

Ground frame: every kernel that reads a direction or a position takes the terrain's reference ground frame
``ground_R`` (3, 3), whose columns are the ground's x, y and normal axes in world coordinates, and its origin
``ground_o`` (3,) m. Quantities are expressed in that frame (p_g = R^T (p - o), directions and velocities R^T v),
so heading, relative angles, rolls and tilt are relative to the ground plane. ``flat=True`` (R = I, o = 0) skips
the transform, so flat ground reads exactly what the world arrays hold.
"""

from __future__ import annotations

import math

import numpy as np

from snake.core.angles import wrap_angle_scalar
from snake.core.jit import njit
from snake.core.linalg import gram_det3

__all__ = [
    "track_angles",
    "planar_readout",
    "unit_motion",
    "measured_motion",
    "contact_forces",
    "joint_pitch",
    "check_state",
    "CHECK_OK",
    "CHECK_NONFINITE_QPOS",
    "CHECK_NONFINITE_QVEL",
    "CHECK_WARNING",
    "CHECK_RUNAWAY",
    "CHECK_TILT",
]

#: Codes of :func:`check_state`.
CHECK_OK = 0
CHECK_NONFINITE_QPOS = 1
CHECK_NONFINITE_QVEL = 2
CHECK_WARNING = 3
CHECK_RUNAWAY = 4
CHECK_TILT = 5


@njit
def _ground(xmat: np.ndarray, body: int, row: int, col: int, R: np.ndarray, flat: bool) -> float:
    """Component ``row`` (ground frame) of column ``col`` (a body axis) of body ``body``'s frame: (R^T M)[row, col]."""
    if flat:
        return xmat[body, 3 * row + col]
    return R[0, row] * xmat[body, col] + R[1, row] * xmat[body, 3 + col] + R[2, row] * xmat[body, 6 + col]


@njit
def _rotate_to_ground(v0: float, v1: float, v2: float, R: np.ndarray, flat: bool, out: np.ndarray) -> None:
    """out (3,) = R^T v (v given by components)."""
    if flat:
        out[0], out[1], out[2] = v0, v1, v2
        return
    for i in range(3):
        out[i] = R[0, i] * v0 + R[1, i] * v1 + R[2, i] * v2


@njit
def track_angles(xmat: np.ndarray, head: int, roll_bodies: np.ndarray, ground_R: np.ndarray, flat: bool,
                 heading: float, rolls: np.ndarray) -> tuple[float, np.ndarray]:
    """Advance the unwrapped head heading [rad] and world rolls (n,) rad by their wrapped change since the last
    call: heading = angle of the head's +y axis in the ground plane; roll of unit i = angle of its +z axis about
    its own axis from the ground normal (atan2 of the normal components of the body x and z axes).

    xmat: (nbody, 9) MjData.xmat; roll_bodies: (n,) body ids. Returns (heading, rolls (n,) new array)."""
    out = np.empty(rolls.shape[0])
    return track_angles_into(xmat, head, roll_bodies, ground_R, flat, heading, rolls, out), out


@njit
def track_angles_into(xmat: np.ndarray, head: int, roll_bodies: np.ndarray, ground_R: np.ndarray, flat: bool,
                      heading: float, rolls: np.ndarray, out: np.ndarray) -> float:
    """:func:`track_angles` with the rolls written into out (n,) (may not be ``rolls`` itself): the heading."""
    measured = math.atan2(_ground(xmat, head, 1, 1, ground_R, flat), _ground(xmat, head, 0, 1, ground_R, flat))
    heading = heading + wrap_angle_scalar(measured - heading)
    for i in range(rolls.shape[0]):
        b = roll_bodies[i]
        roll = math.atan2(-_ground(xmat, b, 2, 0, ground_R, flat), _ground(xmat, b, 2, 2, ground_R, flat))
        out[i] = rolls[i] + wrap_angle_scalar(roll - rolls[i])
    return heading


@njit
def _point_velocity(cvel: np.ndarray, subtree_com: np.ndarray, body_rootid: np.ndarray, body: int,
                    p0: float, p1: float, p2: float, ground_R: np.ndarray, flat: bool, out: np.ndarray) -> None:
    """Ground-frame linear velocity (3,) m/s of the world point p fixed to ``body``: v + w x r, r = p - com of
    the body's root subtree (cvel is the spatial velocity [rot; lin] about that com, as mj_objectVelocity)."""
    root = body_rootid[body]
    r0 = p0 - subtree_com[root, 0]
    r1 = p1 - subtree_com[root, 1]
    r2 = p2 - subtree_com[root, 2]
    w0, w1, w2 = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    v0 = cvel[body, 3] + (w1 * r2 - w2 * r1)
    v1 = cvel[body, 4] + (w2 * r0 - w0 * r2)
    v2 = cvel[body, 5] + (w0 * r1 - w1 * r0)
    _rotate_to_ground(v0, v1, v2, ground_R, flat, out)


@njit
def planar_readout(xmat: np.ndarray, xpos: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray,
                   site_xpos: np.ndarray, body_rootid: np.ndarray, head: int, link_bodies: np.ndarray,
                   roll_bodies: np.ndarray, centre_sites: np.ndarray, site_bodies: np.ndarray,
                   ground_R: np.ndarray, ground_o: np.ndarray, flat: bool, heading: float, rolls: np.ndarray):
    """The planar state of the snake in the ground frame, and what the diagnostics need, from MjData arrays.

    Eq. (4): omega = (x_h, y_h, theta_h), the head body's origin and the heading of its +y axis (unwrapped);
    phi_i = psi_i - psi_{i-1} (psi_0 = theta_h) from the link axes (+y of each unit body) projected on the ground
    plane, wrapped to (-pi, pi]; psi = theta_h + cumsum(phi) (unwrapped); gamma: world rolls (track_angles).

    Arrays: xmat (nbody, 9), xpos (nbody, 3), cvel (nbody, 6), subtree_com (nbody, 3), site_xpos (nsite, 3),
    body_rootid (nbody,); index arrays link_bodies, roll_bodies, centre_sites, site_bodies (n,).
    Returns (heading [rad], omega (3,) [m, m, rad], phi (n,) rad, gamma (n,) rad, psi (n,) rad, tilt (n,) rad
    (link axis out of the ground plane), unit_xy (n, 2) m, unit_velocity (n, 2) m/s, head_velocity (3,)
    [m/s, m/s, rad/s], psi_rate (n,) rad/s, roll_rate (n,) rad/s about each unit's own axis, axes_world (n, 3)
    the link axes in world coordinates). :func:`planar_readout_into` into new arrays."""
    n = link_bodies.shape[0]
    omega, phi, gamma, psi, tilt = np.empty(3), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    unit_xy, unit_velocity, head_velocity = np.empty((n, 2)), np.empty((n, 2)), np.empty(3)
    psi_rate, roll_rate, axes_world = np.empty(n), np.empty(n), np.empty((n, 3))
    heading = planar_readout_into(xmat, xpos, cvel, subtree_com, site_xpos, body_rootid, head, link_bodies,
                                  roll_bodies, centre_sites, site_bodies, ground_R, ground_o, flat, heading, rolls,
                                  omega, phi, gamma, psi, tilt, unit_xy, unit_velocity, head_velocity, psi_rate,
                                  roll_rate, axes_world)
    return (heading, omega, phi, gamma, psi, tilt, unit_xy, unit_velocity, head_velocity, psi_rate, roll_rate,
            axes_world)


@njit
def planar_readout_into(xmat: np.ndarray, xpos: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray,
                        site_xpos: np.ndarray, body_rootid: np.ndarray, head: int, link_bodies: np.ndarray,
                        roll_bodies: np.ndarray, centre_sites: np.ndarray, site_bodies: np.ndarray,
                        ground_R: np.ndarray, ground_o: np.ndarray, flat: bool, heading: float, rolls: np.ndarray,
                        omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray, psi: np.ndarray, tilt: np.ndarray,
                        unit_xy: np.ndarray, unit_velocity: np.ndarray, head_velocity: np.ndarray,
                        psi_rate: np.ndarray, roll_rate: np.ndarray, axes_world: np.ndarray) -> float:
    """:func:`planar_readout` into the caller's arrays omega ... axes_world (shapes as returned there; a Python
    caller's new arrays cost less than numba's boxing of returned ones): the heading [rad]."""
    n = link_bodies.shape[0]
    heading = track_angles_into(xmat, head, roll_bodies, ground_R, flat, heading, rolls, gamma)
    tmp = np.empty(3)
    prev = math.atan2(_ground(xmat, head, 1, 1, ground_R, flat), _ground(xmat, head, 0, 1, ground_R, flat))
    angle = heading
    for i in range(n):
        b = link_bodies[i]
        ax, ay, az = _ground(xmat, b, 0, 1, ground_R, flat), _ground(xmat, b, 1, 1, ground_R, flat), \
            _ground(xmat, b, 2, 1, ground_R, flat)
        for k in range(3):
            axes_world[i, k] = xmat[b, 3 * k + 1]
        wrapped = math.atan2(ay, ax)
        phi[i] = wrap_angle_scalar(wrapped - prev)
        prev = wrapped
        angle += phi[i]
        psi[i] = angle
        tilt[i] = math.asin(min(1.0, max(-1.0, az)))
        s = centre_sites[i]
        _rotate_to_ground(site_xpos[s, 0] - ground_o[0], site_xpos[s, 1] - ground_o[1],
                          site_xpos[s, 2] - ground_o[2], ground_R, flat, tmp)
        unit_xy[i, 0], unit_xy[i, 1] = tmp[0], tmp[1]
        _point_velocity(cvel, subtree_com, body_rootid, site_bodies[i], site_xpos[s, 0], site_xpos[s, 1],
                        site_xpos[s, 2], ground_R, flat, tmp)
        unit_velocity[i, 0], unit_velocity[i, 1] = tmp[0], tmp[1]
        _rotate_to_ground(cvel[b, 0], cvel[b, 1], cvel[b, 2], ground_R, flat, tmp)
        psi_rate[i] = tmp[2]
        r = roll_bodies[i]
        roll_rate[i] = cvel[r, 0] * xmat[r, 1] + cvel[r, 1] * xmat[r, 4] + cvel[r, 2] * xmat[r, 7]
    _rotate_to_ground(xpos[head, 0] - ground_o[0], xpos[head, 1] - ground_o[1], xpos[head, 2] - ground_o[2],
                      ground_R, flat, tmp)
    omega[0], omega[1], omega[2] = tmp[0], tmp[1], heading
    _point_velocity(cvel, subtree_com, body_rootid, head, xpos[head, 0], xpos[head, 1], xpos[head, 2],
                    ground_R, flat, tmp)
    head_velocity[0], head_velocity[1] = tmp[0], tmp[1]
    _rotate_to_ground(cvel[head, 0], cvel[head, 1], cvel[head, 2], ground_R, flat, tmp)
    head_velocity[2] = tmp[2]
    return heading


@njit
def unit_motion(psi: np.ndarray, unit_velocity: np.ndarray, roll_rate: np.ndarray, roll_radius: float) -> np.ndarray:
    """Eq. (5) on the measured motion, per unit: the centre velocity split into the lateral direction x_local =
    (sin psi, -cos psi) and the axial direction (cos psi, sin psi), R times the roll rate, and the slip
    lateral - R rollrate (0 = the ring rolls without slip).

    psi: (n,) rad link headings; unit_velocity: (n, 2) m/s unit centre velocities in the ground plane;
    roll_rate: (n,) rad/s about each unit's own axis; roll_radius: R m. Returns motion (4, n) m/s, rows
    lateral, axial, roll velocity, slip (a new array)."""
    n = psi.shape[0]
    motion = np.empty((4, n))
    for i in range(n):
        s, c = math.sin(psi[i]), math.cos(psi[i])
        motion[0, i] = unit_velocity[i, 0] * s - unit_velocity[i, 1] * c
        motion[1, i] = unit_velocity[i, 0] * c + unit_velocity[i, 1] * s
        motion[2, i] = roll_radius * roll_rate[i]
        motion[3, i] = motion[0, i] - motion[2, i]
    return motion


@njit
def measured_motion(psi: np.ndarray, unit_velocity: np.ndarray, roll_rate: np.ndarray, roll_radius: float,
                    A: np.ndarray, B: np.ndarray, head_velocity: np.ndarray, psi_rate: np.ndarray,
                    actuator_force: np.ndarray, actuator_velocity: np.ndarray):
    """Eq. (5)-(7) on the measured motion, and the motors' power.

    Per unit: :func:`unit_motion` (lateral and axial velocity, R times the roll rate, slip). For the snake:
    |A omegadot - B phidot - R gammadot| (eq. (7)) with phidot_i = psi_rate_i - psi_rate_{i-1} (psi_rate_{-1} =
    the head's yaw rate), det(A^T A), and sum_k |f_k v_k| over the motors.

    psi: (n,) rad; unit_velocity: (n, 2) m/s; roll_rate: (n,) rad/s; roll_radius: m; A: (n, 3) [1, 1, m];
    B: (n, n) m; head_velocity: (3,) [m/s, m/s, rad/s]; psi_rate: (n,) rad/s; actuator_force, actuator_velocity:
    (nu,) N m, rad/s. Returns (motion (4, n) m/s, rows lateral, axial, roll velocity, slip; residual m/s;
    det(A^T A) m^2; power W)."""
    n = psi.shape[0]
    motion = unit_motion(psi, unit_velocity, roll_rate, roll_radius)
    total = 0.0
    for i in range(n):
        r = A[i, 0] * head_velocity[0] + A[i, 1] * head_velocity[1] + A[i, 2] * head_velocity[2] - motion[2, i]
        for j in range(n):
            phidot = psi_rate[j] - (head_velocity[2] if j == 0 else psi_rate[j - 1])
            r -= B[i, j] * phidot
        total += r * r
    power = 0.0
    for k in range(actuator_force.shape[0]):
        power += abs(actuator_force[k] * actuator_velocity[k])
    return motion, math.sqrt(total), gram_det3(A), power


@njit
def contact_forces(ncon: int, contact_geom: np.ndarray, efc_address: np.ndarray, contact_frame: np.ndarray,
                   contact_dim: np.ndarray, efc_force: np.ndarray, geom_unit: np.ndarray, geom_link: np.ndarray,
                   axes_world: np.ndarray):
    """Contact diagnostics of one state, for an elliptic friction cone (efc_force holds each contact's force in
    its contact frame: normal, then the tangents; the contact frame's rows are those directions in world).

    * axial force (n,) N: per unit, the ground-contact force on its rollers along the unit axis (a contact
      between a roller of unit i and a geom of no unit), signed as the force on the roller (MuJoCo's contact
      force acts on the second geom, so a roller as the first geom takes minus it);
    * neighbour force (n,) N: normal force between links k - 1 and k (paper joint k; link 0 is the head);
    * other force N: normal force between robot links further apart;
    * ground normal force (n,) N: per unit, the normal force of the contacts between its rollers and geoms of no
      unit (the ground).

    contact_geom: (ncon, 2); efc_address, contact_dim: (ncon,); contact_frame: (ncon, 9); geom_unit: (ngeom,)
    unit of each roller geom, -1 otherwise; geom_link: (ngeom,) link of each geom (0 head, i + 1 unit i, -1
    world); axes_world: (n, 3) the unit axes in world coordinates. Inactive contacts (efc_address < 0) add 0."""
    n = axes_world.shape[0]
    axial = np.zeros(n)
    neighbours = np.zeros(n)
    normal = np.zeros(n)
    other = 0.0
    for c in range(ncon):
        adr = efc_address[c]
        if adr < 0:
            continue
        g1, g2 = contact_geom[c, 0], contact_geom[c, 1]
        l1, l2 = geom_link[g1], geom_link[g2]
        if l1 >= 0 and l2 >= 0:
            a, b = min(l1, l2), max(l1, l2)
            if b - a == 1:
                neighbours[a] += efc_force[adr]
            else:
                other += efc_force[adr]
            continue
        unit = geom_unit[g2]
        sign = 1.0
        if unit < 0:
            unit = geom_unit[g1]
            sign = -1.0
        if unit < 0:
            continue
        along = 0.0
        for k in range(min(3, contact_dim[c])):  # force_world = frame^T f_local, projected on the axis
            row = (contact_frame[c, 3 * k] * axes_world[unit, 0] + contact_frame[c, 3 * k + 1] * axes_world[unit, 1]
                   + contact_frame[c, 3 * k + 2] * axes_world[unit, 2])
            along += efc_force[adr + k] * row
        axial[unit] += sign * along
        normal[unit] += efc_force[adr]  # the contact frame's first row is the normal: the force along it
    return axial, neighbours, other, normal


@njit
def joint_pitch(xmat: np.ndarray, head_body: int, axes_world: np.ndarray, ground_R: np.ndarray) -> np.ndarray:
    """Realised relative lift at each joint (n,) rad: asin of the ground-frame z of unit i's axis (axes_world
    (n, 3), world frame) minus that of link i - 1, the head's +y axis (column 1 of xmat[head_body], (nbody, 9))
    for joint 1. ground_R: (3, 3), the ground plane's frame (its column 2 is the plane's normal)."""
    n = axes_world.shape[0]
    out = np.empty(n)
    h = xmat[head_body]
    z = h[1] * ground_R[0, 2] + h[4] * ground_R[1, 2] + h[7] * ground_R[2, 2]
    previous = math.asin(min(max(z, -1.0), 1.0))
    for i in range(n):
        z = axes_world[i, 0] * ground_R[0, 2] + axes_world[i, 1] * ground_R[1, 2] + axes_world[i, 2] * ground_R[2, 2]
        elevation = math.asin(min(max(z, -1.0), 1.0))
        out[i] = elevation - previous
        previous = elevation
    return out


@njit
def check_state(qpos: np.ndarray, qvel: np.ndarray, warnings: np.ndarray, watched: np.ndarray, dof_adr: np.ndarray,
                max_joint_speed: float, tilt: np.ndarray, max_tilt: float) -> tuple[int, int, int, float]:
    """Divergence checks of one state, in this order: (code, index, sub-index, value).

    CHECK_NONFINITE_QPOS / _QVEL: the first non-finite qpos / qvel entry (index); CHECK_WARNING: the first
    warning of ``watched`` (k,) (indices into MjData.warning.number, ``warnings`` (mjNWARNING,)) that has fired
    (its position in watched, 0, its count); CHECK_RUNAWAY: the fastest joint of dof_adr (n, k) above
    max_joint_speed rad/s (unit index, joint index, |qvel|); CHECK_TILT: the unit of largest |tilt| (n,) rad
    above max_tilt rad (unit index, 0, |tilt|); CHECK_OK otherwise."""
    for i in range(qpos.shape[0]):
        if not math.isfinite(qpos[i]):
            return CHECK_NONFINITE_QPOS, i, 0, qpos[i]
    for i in range(qvel.shape[0]):
        if not math.isfinite(qvel[i]):
            return CHECK_NONFINITE_QVEL, i, 0, qvel[i]
    for i in range(watched.shape[0]):
        if warnings[watched[i]] > 0:
            return CHECK_WARNING, i, 0, float(warnings[watched[i]])
    best, bi, bk = -1.0, 0, 0
    for i in range(dof_adr.shape[0]):
        for k in range(dof_adr.shape[1]):
            speed = abs(qvel[dof_adr[i, k]])
            if speed > best:
                best, bi, bk = speed, i, k
    if best > max_joint_speed:
        return CHECK_RUNAWAY, bi, bk, best
    best, bi = -1.0, 0
    for i in range(tilt.shape[0]):
        if abs(tilt[i]) > best:
            best, bi = abs(tilt[i]), i
    if best > max_tilt:
        return CHECK_TILT, bi, 0, best
    return CHECK_OK, 0, 0, 0.0
