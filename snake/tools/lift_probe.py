"""What the MuJoCo model can lift: the pitch joints of one group of units raise them off the ground while the
snake stands still (the sinus-lifting conjecture of the paper's section 5; ``docs/sinus-lifting.md``, section
"What the MuJoCo model can lift").

The snake of a paper scenario (default fig12: head + 9 units, the initial arc phi_0 = [pi/10 .. pi/18], world
rolls 0) is posed on the ground and held, then the units of one group (1-based paper numbers, default
{2, 5, 8}) are lifted as tents (:func:`snake.core.lifted.tent_lift`: unit i rises by the lift angle e, unit i + 1
comes back down, unit i + 2 is flat on the ground again) through a sequence of increasing angles. The joint
targets of every level are the lifted decoupling of eq. (1)-(3) (:func:`snake.core.lifted.joint_angles_lifted`:
the azimuths of the arc kept, the elevations of the tents, world rolls 0); the probe drives the model's motors
directly, as the MuJoCo backend's joint servo does (:mod:`snake.backends.joint_servo`): joint-rate feed-forward
plus a position correction, mapped through the coupled drive (:mod:`snake.model.coupling`) to the velocity
actuators' ctrl. Between levels the angle follows a cosine ramp; at each level it is held, and the last part of
the hold is averaged.

Measured per level (contact forces by ``mujoco.mj_contactForce``): the ground normal force on each unit's ring
and on the head's three supports, the lowest point of each ring above the ground (the ellipsoid rollers' support
function), the measured elevation of each unit axis against the commanded one, the tilt of the head's up axis,
the static stability margin (signed distance of the centre of mass from the edge of the convex hull of the
loaded ground contacts, positive inside), how far the head and the centre of mass moved during the hold, the
ring-ring (self) contact force, the largest motor force and the largest pitch tracking error.

``python -m snake.tools.lift_probe [--group 2,5,8] [--levels 0,0.1,0.2,0.3] [--ramp-time S] [--hold-time S]
[--average-time S] [--hold-rolls] [--json]``. Plain dicts, nothing
here is used by the simulator.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from dataclasses import dataclass

import mujoco
import numpy as np

from snake.core.angles import wrap_angle
from snake.core.lifted import elevations, joint_angles_lifted, reduced_constraint_matrices, tent_lift
from snake.model import names
from snake.model.builder import build_model
from snake.model.coupling import actuator_targets_from_joint_rates, coupling_matrix
from snake.model.pose import qpos_for_planar_state
from snake.model.query import actuator_ids
from snake.run.runner import model_params_for, scenario_for_geometry
from snake.scenarios.catalog import get_scenario

__all__ = ["LiftProbeSettings", "lift_probe", "support_margin", "sway_period", "main"]

#: a ground contact carries load above this normal force [N] (it enters the support polygon)
LOADED = 1e-3


@dataclass(frozen=True, kw_only=True)
class LiftProbeSettings:
    """What :func:`lift_probe` does.

    scenario: paper scenario whose snake and initial shape are used; geometry: a preset of
    snake.model.params.GEOMETRIES or None (the scenario's geometry, the `paper` preset); group: 1-based units
    to lift, each as a tent over it and its successor (gaps of >= 2 between them); levels: lift angles e [rad],
    increasing, >= 0, the first usually 0 (the planar baseline); settle_time: s held at the planar pose before
    the first level; ramp_time: s of cosine ramp from one level to the next; hold_time: s at each level;
    average_time: s at the end of each hold that are averaged (<= hold_time); position_gain: 1/s, the joint
    servo's position correction (the MuJoCo backend's default); roll_compensation: while the lift changes, the
    grounded units roll as eq. (7) of the grounded rows asks for a still head and a still bend,
    R rhodot_g = -L_g liftdot (:func:`snake.core.lifted.reduced_constraint_matrices`), so that they follow
    the shortening ground projection of the tents sideways; False holds every world roll at its initial value.
    """

    scenario: str = "fig12"
    geometry: str | None = None
    group: tuple[int, ...] = (2, 5, 8)
    levels: tuple[float, ...] = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
    settle_time: float = 0.5
    ramp_time: float = 0.4
    hold_time: float = 0.6
    average_time: float = 0.2
    position_gain: float = 20.0
    roll_compensation: bool = True

    def __post_init__(self) -> None:
        for name in ("settle_time", "ramp_time", "hold_time", "average_time", "position_gain"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if not 0 < self.average_time <= self.hold_time:
            raise ValueError(f"average_time must lie in (0, hold_time = {self.hold_time}] s, got {self.average_time}")
        if not self.levels or any(not (math.isfinite(e) and 0 <= e < math.pi / 2) for e in self.levels):
            raise ValueError(f"levels must be lift angles in [0, pi/2) rad, got {self.levels!r}")
        if any(b < a for a, b in zip(self.levels, self.levels[1:])):
            raise ValueError(f"levels must not decrease, got {self.levels!r}")
        if not self.group or any(not (isinstance(u, int) and u >= 1) for u in self.group):
            raise ValueError(f"group must be 1-based unit numbers, got {self.group!r}")


def support_margin(point: np.ndarray, contacts: np.ndarray) -> float:
    """Signed distance [m] of ``point`` (2,) from the boundary of the convex hull of ``contacts`` (k, 2) m:
    positive inside, negative outside; -inf with fewer than 3 points (monotone-chain hull)."""
    pts = np.unique(np.round(np.asarray(contacts, dtype=float), 12), axis=0)
    if len(pts) < 3:
        return -math.inf
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[np.ndarray] = []
    upper: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    hull = np.array(lower[:-1] + upper[:-1])  # counter-clockwise
    if len(hull) < 3:
        return -math.inf
    edges = np.roll(hull, -1, axis=0) - hull
    normal = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1)[:, None]  # outward
    signed = np.einsum("ij,ij->i", np.asarray(point)[None, :] - hull, normal)
    if np.all(signed <= 0):
        return float(-np.max(signed))
    # outside: the distance to the nearest edge segment
    best = math.inf
    for a, e in zip(hull, edges):
        t = min(1.0, max(0.0, float(np.dot(point - a, e) / np.dot(e, e))))
        best = min(best, float(np.linalg.norm(point - (a + t * e))))
    return -best


def sway_period(signal: np.ndarray, dt: float) -> float:
    """Mean period [s] of an oscillating ``signal`` (k,) sampled every ``dt`` s: the mean spacing of its upward
    crossings of its mean (linearly interpolated), each counted once the signal has gone from below -h to
    above +h, h = 0.2 standard deviations (against noise); nan with fewer than 2 crossings."""
    x = np.asarray(signal, dtype=float) - np.mean(signal)
    band = 0.2 * float(np.std(x))
    crossings = []
    armed = False
    last_up = math.nan
    for k in range(1, x.size):
        if x[k - 1] <= 0.0 < x[k]:
            last_up = k - 1 + x[k - 1] / (x[k - 1] - x[k])
        if x[k] < -band:
            armed = True
        elif x[k] > band and armed:
            crossings.append(last_up)
            armed = False
    return float(np.mean(np.diff(crossings)) * dt) if len(crossings) >= 2 else math.nan


class _Probe:
    """The compiled model, its indices and the per-step measurement (built once per probe)."""

    def __init__(self, settings: LiftProbeSettings) -> None:
        scenario = get_scenario(settings.scenario)
        if settings.geometry is not None:
            scenario = scenario_for_geometry(scenario, settings.geometry)
        self.params = model_params_for(scenario, geometry=settings.geometry)
        p = self.params
        if p.robot != "omni":
            raise ValueError("the lift probe needs the omni robot")
        self.model, _ = build_model(p)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.n = n = p.n_units
        self.omega, self.phi, self.rho = scenario.initial_state()
        units = tuple(u - 1 for u in settings.group)
        if any(u >= n for u in units):
            raise ValueError(f"group {settings.group} has units beyond the snake's {n}")
        self.units = units
        _, self.lifted = tent_lift(n, units, 0.1)
        joints = [[m.joint(j) for j in names.unit_joints(i)] for i in range(n)]
        self.qadr = np.array([[int(j.qposadr[0]) for j in row] for row in joints])
        self.actuators = actuator_ids(m, n, p)
        self.C = coupling_matrix(p)
        self.unit_bodies = np.array([m.body(names.unit_body(i)).id for i in range(n)])
        self.head_body = m.body(names.HEAD_BODY).id
        # link of every geom: 0 head, i + 1 unit i (its rollers too), -1 world
        link_of = {self.head_body: 0} | {int(b): i + 1 for i, b in enumerate(self.unit_bodies)}
        body_link = np.full(m.nbody, -1)
        for b in range(1, m.nbody):  # parents come before children
            body_link[b] = link_of.get(b, body_link[m.body_parentid[b]])
        self.geom_link = body_link[m.geom_bodyid]
        self.supports = np.array([m.geom(names.head_support_geom(k)).id for k in range(3)])
        self.rollers = np.array([[m.geom(names.roller_geom(i, j)).id for j in range(p.n_rollers)]
                                 for i in range(n)])
        self.weight = float(np.sum(m.body_mass[1:])) * float(np.linalg.norm(m.opt.gravity))

    def targets(self, e: float, rho: np.ndarray) -> np.ndarray:
        """Joint angles (n, 3) rad (roll, pitch, yaw) of the arc with the group's tents at lift angle e and the
        world rolls rho (n,) rad."""
        lift, _ = tent_lift(self.n, self.units, e)
        return joint_angles_lifted(self.phi, lift, rho, self.params.layout)

    def roll_step(self, a: float, b: float) -> np.ndarray:
        """Change of the world rolls (n,) rad while the lift angle goes from a to b [rad] with the head and the
        bend still: eq. (7) of the grounded rows, R drho_g = -L_g dlift (L_g at the midpoint); 0 on lifted
        units."""
        lift_a, _ = tent_lift(self.n, self.units, a)
        lift_b, _ = tent_lift(self.n, self.units, b)
        lift_mid, _ = tent_lift(self.n, self.units, 0.5 * (a + b))
        _, _, L_g = reduced_constraint_matrices(self.omega, self.phi, lift_mid, self.lifted,
                                                self.params.half_length)
        out = np.zeros(self.n)
        out[~self.lifted] = -(L_g @ (lift_b - lift_a)) / self.params.roll_radius
        return out

    def commanded_elevations(self, e: float) -> np.ndarray:
        return elevations(tent_lift(self.n, self.units, e)[0])

    def sample(self) -> dict:
        """Contact forces and poses of the current state (mj_contactForce on every contact)."""
        m, d = self.model, self.data
        n = self.n
        normal = np.zeros(n + 1)  # ground normal force per link, 0 = head
        support = np.zeros(3)
        self_force = 0.0
        points = []
        f = np.zeros(6)
        for k in range(d.ncon):
            c = d.contact[k]
            g1, g2 = int(c.geom1), int(c.geom2)
            l1, l2 = self.geom_link[g1], self.geom_link[g2]
            mujoco.mj_contactForce(m, d, k, f)
            if (l1 < 0) == (l2 < 0):  # robot-robot (world-world does not occur)
                self_force += f[0]
                continue
            robot = g2 if l1 < 0 else g1
            normal[self.geom_link[robot]] += f[0]
            hit = np.flatnonzero(self.supports == robot)
            if hit.size:
                support[hit[0]] += f[0]
            if f[0] > LOADED:
                points.append(c.pos[:2].copy())
        # lowest point of each ring: min over its ellipsoid rollers of z_centre - sqrt(sum_k R_2k^2 s_k^2)
        xmat = d.geom_xmat[self.rollers].reshape(n, -1, 3, 3)
        size = m.geom_size[self.rollers]
        reach = np.sqrt(np.einsum("ijk,ijk->ij", xmat[:, :, 2, :] ** 2, size**2))
        clearance = np.min(d.geom_xpos[self.rollers][:, :, 2] - reach, axis=1)
        axes = d.xmat[self.unit_bodies].reshape(n, 3, 3)[:, :, 1]
        head = d.xmat[self.head_body].reshape(3, 3)
        com = d.subtree_com[self.head_body][:2].copy()
        margin = support_margin(com, np.array(points)) if points else -math.inf
        return {
            "normal": normal, "support": support, "self_force": self_force, "clearance": clearance,
            "elevation": np.arcsin(np.clip(axes[:, 2], -1, 1)),
            "head_tilt": math.acos(min(1.0, max(-1.0, head[2, 2]))),
            "head_elevation": math.asin(min(1.0, max(-1.0, head[2, 1]))),
            "com": com, "head": d.xpos[self.head_body][:2].copy(), "margin": margin,
            "motor": float(np.max(np.abs(d.actuator_force))) if m.nu else 0.0,
        }


def lift_probe(settings: LiftProbeSettings | None = None) -> dict:
    """Run the probe (module docstring). Returns a dict: the settings, the snake's weight [N], the tented and the
    grounded units (1-based), and one entry per level with

    * lift e [rad]; elevation_commanded, elevation_measured (n,) rad;
    * normal_force (n,) N per unit, head_force N and head_support_force (3,) N; total_normal N;
    * clearance (n,) m, the lowest point of each ring (minimum over the window); off_ground: 1-based units with
      normal force below LOADED and clearance > 0; grounded_share, head_share of the total normal force;
    * grounded_tilt_max, head_tilt, head_elevation [rad]; margin [m] (minimum over the window, :func:`support_margin`);
    * over the hold: head_drift, com_drift [m] (start to end), head_excursion [m] and heading_excursion [rad] (the
      largest distance from the start), heading_pp_start, heading_pp_end [rad] (peak-to-peak over the first and the
      last averaging window), sway_period [s] (:func:`sway_period` of the heading);
    * head_offset [m], heading_offset [rad]: the window's mean head point and heading from where they stood after
      settling; rho (n,) rad, the world rolls the grounded units were given;
    * self_contact_force [N] (ring-ring, maximum), motor_force_max [N m], pitch_error_max [rad].

    Forces and elevations are averaged over the last average_time of the hold.
    """
    s = settings or LiftProbeSettings()
    probe = _Probe(s)
    m, d = probe.model, probe.data
    dt = m.opt.timestep
    mujoco.mj_resetData(m, d)
    d.qpos[:] = qpos_for_planar_state(m, probe.params, probe.omega, probe.phi, probe.rho)
    mujoco.mj_forward(m, d)

    def drive(q_now: np.ndarray, q_next: np.ndarray) -> None:
        rates = (q_next - q_now) / dt + s.position_gain * (q_now - d.qpos[probe.qadr])
        d.ctrl[probe.actuators] = actuator_targets_from_joint_rates(rates, C=probe.C)
        mujoco.mj_step(m, d)

    rho = probe.rho.astype(float).copy()
    q0 = probe.targets(s.levels[0], rho)
    for _ in range(int(round(s.settle_time / dt))):
        drive(q0, q0)
    levels = []
    previous = s.levels[0]
    origin = d.xpos[probe.head_body][:2].copy()  # the head point after settling
    y_axis = d.xmat[probe.head_body].reshape(3, 3)[:, 1]
    heading0 = math.atan2(y_axis[1], y_axis[0])
    for e in s.levels:
        ramp = int(round(s.ramp_time / dt)) if e != previous else 0
        for k in range(ramp):
            a = previous + (e - previous) * 0.5 * (1 - math.cos(math.pi * k / ramp))
            b = previous + (e - previous) * 0.5 * (1 - math.cos(math.pi * (k + 1) / ramp))
            rho_next = rho + probe.roll_step(a, b) if s.roll_compensation else rho
            drive(probe.targets(a, rho), probe.targets(b, rho_next))
            rho = rho_next
        q = probe.targets(e, rho)
        hold = int(round(s.hold_time / dt))
        window = int(round(s.average_time / dt))
        samples = []
        path = np.empty((hold, 3))  # head point (x, y) m and heading rad over the hold
        pitch_error = 0.0
        for k in range(hold):
            drive(q, q)
            y_axis = d.xmat[probe.head_body].reshape(3, 3)[:, 1]
            path[k] = d.xpos[probe.head_body][0], d.xpos[probe.head_body][1], math.atan2(y_axis[1], y_axis[0])
            if k == 0:
                start_com = probe.sample()["com"]
            if k >= hold - window:
                samples.append(probe.sample())
                pitch_error = max(pitch_error, float(np.max(np.abs(q[:, 1] - d.qpos[probe.qadr[:, 1]]))))
        path[:, 2] = np.unwrap(path[:, 2])  # continuous through +-pi
        offset = float(np.linalg.norm(np.mean(path[-window:, :2], axis=0) - origin))
        levels.append(_summarise(probe, e, samples, path, start_com, pitch_error)
                      | {"rho": rho.tolist(), "head_offset": offset,
                         "heading_offset": float(wrap_angle(np.mean(path[-window:, 2]) - heading0))})
        previous = e
    return {
        "settings": dataclasses.asdict(s),
        "n_units": probe.n,
        "weight": probe.weight,
        "lifted_units": [int(i) + 1 for i in np.flatnonzero(probe.lifted)],
        "grounded_units": [int(i) + 1 for i in np.flatnonzero(~probe.lifted)],
        "levels": levels,
    }


def _summarise(probe: _Probe, e: float, samples: list[dict], path: np.ndarray, start_com: np.ndarray,
               pitch_error: float) -> dict:
    window = len(samples)  # the averaged steps, the last of the hold
    normal = np.mean([x["normal"] for x in samples], axis=0)
    clearance = np.min([x["clearance"] for x in samples], axis=0)
    off = (normal[1:] < LOADED) & (clearance > 0.0)
    grounded = ~probe.lifted
    last = samples[-1]
    return {
        "lift": e,
        "elevation_commanded": probe.commanded_elevations(e).tolist(),
        "elevation_measured": np.mean([x["elevation"] for x in samples], axis=0).tolist(),
        "normal_force": normal[1:].tolist(),
        "head_force": float(normal[0]),
        "head_support_force": np.mean([x["support"] for x in samples], axis=0).tolist(),
        "clearance": clearance.tolist(),
        "off_ground": [int(i) + 1 for i in np.flatnonzero(off)],
        "grounded_share": float(np.sum(normal[1:][grounded]) / np.sum(normal)),
        "head_share": float(normal[0] / np.sum(normal)),
        "total_normal": float(np.sum(normal)),
        "grounded_tilt_max": float(np.max(np.abs(np.array(last["elevation"])[grounded]))),
        "head_tilt": float(np.max([x["head_tilt"] for x in samples])),
        "head_elevation": float(np.mean([x["head_elevation"] for x in samples])),
        "margin": float(np.min([x["margin"] for x in samples])),
        "head_drift": float(np.linalg.norm(path[-1, :2] - path[0, :2])),
        "head_excursion": float(np.max(np.linalg.norm(path[:, :2] - path[0, :2], axis=1))),
        "heading_excursion": float(np.max(np.abs(path[:, 2] - path[0, 2]))),
        "heading_pp_start": float(np.ptp(path[:window, 2])),
        "heading_pp_end": float(np.ptp(path[-window:, 2])),
        "sway_period": sway_period(path[:, 2], probe.model.opt.timestep),
        "com_drift": float(np.linalg.norm(last["com"] - start_com)),
        "self_contact_force": float(np.max([x["self_force"] for x in samples])),
        "motor_force_max": float(np.max([x["motor"] for x in samples])),
        "pitch_error_max": pitch_error,
    }


def _format(result: dict) -> str:
    lines = [
        f"weight {result['weight']:.2f} N; lifted (tents) {result['lifted_units']}, grounded "
        f"{result['grounded_units']} + head",
        "e [rad] | normal force per unit 1..n [N] | head [N] (supports) | off ground | grounded+head share | "
        "min clearance of lifted [mm] | elevation error [mrad] | head tilt [mrad] | margin [mm] | drift head/com "
        "[mm] | head excursion [mm] / heading [mrad] | head offset [mm] / heading [mrad] | self contact [N] | "
        "motor max [N m]",
    ]
    lifted = np.array([u - 1 for u in result["lifted_units"]], dtype=int)
    for x in result["levels"]:
        err = np.max(np.abs(np.array(x["elevation_measured"]) - np.array(x["elevation_commanded"])))
        lines.append(
            f"{x['lift']:.2f} | {' '.join(f'{v:5.2f}' for v in x['normal_force'])} | {x['head_force']:.2f} "
            f"({' '.join(f'{v:.2f}' for v in x['head_support_force'])}) | {x['off_ground']} | "
            f"{100 * (x['grounded_share'] + x['head_share']):.1f} % | "
            f"{1e3 * np.min(np.array(x['clearance'])[lifted]):.2f} | {1e3 * err:.2f} | {1e3 * x['head_tilt']:.2f} | "
            f"{1e3 * x['margin']:.1f} | {1e3 * x['head_drift']:.3f}/{1e3 * x['com_drift']:.3f} | "
            f"{1e3 * x['head_excursion']:.3f}/{1e3 * x['heading_excursion']:.2f} | "
            f"{1e3 * x['head_offset']:.2f}/{1e3 * x['heading_offset']:.2f} | "
            f"{x['self_contact_force']:.2f} | {x['motor_force_max']:.3f}"
        )
    return "\n".join(lines)


def _numbers(text: str, kind):
    return tuple(kind(v) for v in text.split(",") if v.strip())


def main(argv: list[str] | None = None) -> int:
    """``python -m snake.tools.lift_probe``: print the probe's table (or its dict as JSON)."""
    parser = argparse.ArgumentParser(prog="python -m snake.tools.lift_probe",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="fig12")
    parser.add_argument("--geometry", default=None, help="geometry preset (default: the scenario's, paper)")
    parser.add_argument("--group", default="2,5,8", help="1-based units to lift as tents (default 2,5,8)")
    parser.add_argument("--levels", default=None, help="lift angles [rad], comma-separated, increasing")
    for name, value in (("ramp-time", 0.4), ("hold-time", 0.6), ("average-time", 0.2)):
        parser.add_argument(f"--{name}", type=float, default=value, help=f"s (default {value})")
    parser.add_argument("--hold-rolls", action="store_true",
                        help="hold every world roll while lifting (no eq. (7) roll compensation)")
    parser.add_argument("--json", action="store_true", help="print the result dict as JSON")
    args = parser.parse_args(argv)
    kwargs = {"scenario": args.scenario, "geometry": args.geometry, "group": _numbers(args.group, int),
              "roll_compensation": not args.hold_rolls, "ramp_time": args.ramp_time, "hold_time": args.hold_time,
              "average_time": args.average_time}
    if args.levels:
        kwargs["levels"] = _numbers(args.levels, float)
    result = lift_probe(LiftProbeSettings(**kwargs))
    print(json.dumps(result, indent=1) if args.json else _format(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
