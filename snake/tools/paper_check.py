"""Every claim the paper makes of its cases and figures, measured: ``python -m snake paper-check``.

Each statement of Ye et al. (2004), sections 4 and 5 and the conclusions, about what its simulations show
becomes a measured property with a stated threshold (:data:`CLAIMS`). By default the check runs the paper's
model: the ideal backend with the bare command pipeline and the paper's parameters (the catalog scenarios
fig7-fig12, 60 s); ``--backend mujoco [--geometry paper|clear]`` measures the same claims on contact dynamics
(with the default command pipeline, which keeps the joints inside the robot's range). It prints a table (claim,
figure, what is measured, threshold, measured value, holds), ``--json`` prints it for machines, and the exit
status is 0 only when every claim holds. Nothing is written unless asked: ``--doc PATH`` writes the generated
page (docs/paper-check.md: the ideal, MuJoCo ``clear`` and MuJoCo ``paper`` columns side by side, and the
figures in the paper's layout beside it).

Measures, all after the start transient (t >= 10 s, the paper's K = 1 1/s decays the initial error by e^-10):

* joint reversal: an extremum of a joint angle, counted once the angle has moved 0.01 rad back from it (a turning
  point with hysteresis: MuJoCo's servo jitter and a frozen joint's rounding are no reversal); reversal rate =
  reversals of joints 2 and 4 per second (the paper plots those joints);
* regularity of a joint's swing: the coefficient of variation (std / mean) of the intervals between its
  reversals; a periodic swing has CV 0 and "more regular" is the lower CV (fewer than 3 reversals: undefined,
  the claim fails);
* tracking: the head's distance to omega_d's position [m] and the wrapped heading error [rad];
* singularity: det(A^T A) of all rows [m^2], against section 5's threshold 0.001 m^2;
* the rolls' share of the motion (Fig. 11): mean over samples of |R u2|^2 / (|B u1|^2 + |R u2|^2), the part of
  eq. (7)'s D u that the rolls carry;
* switching (section 5): the times and the order in which the groups take the motion role.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.compiled import law_advance, law_command
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices
from snake.run.pipeline import CommandPipeline, PipelineSettings
from snake.run.runner import make_backend, model_params_for, scenario_for_geometry
from snake.run.simulate import pipeline_for, simulate
from snake.scenarios import SCENARIOS, ControllerSpec, Scenario, get_scenario

__all__ = ["Claim", "CLAIMS", "Runs", "check", "table", "T_SETTLED", "REVERSAL_HYSTERESIS"]

T_SETTLED = 10.0  # s: measures start here (the transient e^-t of K = 1 1/s is e^-10 by then)
REVERSAL_HYSTERESIS = 0.01  # rad: a joint turns back once it has moved this far back from its extreme
TRACK_TOL = 1e-3  # m: "tracks omega_d": the head within 1 mm of the target after the transient
HEADING_TOL = 1e-3  # rad
SINGULAR = 1e-3  # m^2: section 5's det(A^T A) threshold, the paper's own line between singular and not
PAPER_JOINTS = (1, 3)  # 0-based: the paper plots joints 2 and 4


class Runs:
    """The logs the claims read, computed once each: scenario name -> (scenario, log) on one backend.

    backend: "kinematic" (the paper's model: bare pipeline) or "mujoco" (default pipeline); geometry: the MuJoCo
    model's preset (None: the scenario's, "paper"); duration: s (default the scenarios' 60 s); options: per
    scenario name, law options replacing the catalog's (a reading of the paper, snake.tools.paper_readings);
    limits: how the laws meet the joint range (snake.run.pipeline.PipelineSettings.limits); cache: a dict shared
    between Runs so that runs of the same scenario, options and settings are computed once."""

    def __init__(self, backend: str = "kinematic", geometry: str | None = None, duration: float | None = None,
                 progress: bool = False, *, options: dict[str, dict[str, Any]] | None = None,
                 limits: str = "avoid", cache: dict | None = None) -> None:
        if backend not in ("kinematic", "mujoco"):
            raise ValueError(f"backend must be kinematic or mujoco, got {backend!r}")
        self.backend, self.geometry, self.duration, self.progress = backend, geometry, duration, progress
        self.options = options or {}
        self.limits = limits
        self._cache = cache if cache is not None else {}
        self._logs: dict[str, tuple[Scenario, dict[str, np.ndarray]]] = {}

    def scenario(self, name: str, **options: Any) -> Scenario:
        """Catalog scenario ``name`` with its law's options replaced by ``options``."""
        scenario = get_scenario(name)
        if options:
            merged = {**scenario.controller.kwargs, **options}
            scenario = scenario.replace(controller=ControllerSpec(law=scenario.controller.law,
                                                                  options=tuple(merged.items())))
        if self.duration is not None:
            scenario = scenario.replace(duration=self.duration)
        if self.backend == "mujoco" and self.geometry is not None:
            scenario = scenario_for_geometry(scenario, self.geometry)
        return scenario

    def get(self, name: str) -> tuple[Scenario, dict[str, np.ndarray]]:
        if name not in self._logs:
            options = self.options.get(name, {})
            key = (self.backend, self.geometry, self.duration, self.limits, name, repr(sorted(options.items())))
            if key not in self._cache:
                scenario = self.scenario(name, **options)
                if self.backend == "kinematic":
                    backend = make_backend("kinematic", scenario)
                    pipeline = pipeline_for(scenario, PipelineSettings.bare(limits=self.limits))
                else:
                    model = model_params_for(scenario, geometry=self.geometry)
                    backend = make_backend("mujoco", scenario, model)
                    pipeline = CommandPipeline(PipelineSettings(limits=self.limits), model, scenario.control_dt)
                log = simulate(scenario, backend, pipeline=pipeline, progress=self.progress,
                               label=f"paper-check {name} {self.backend}")
                self._cache[key] = (scenario, log)
            self._logs[name] = self._cache[key]
        return self._logs[name]

    def log(self, name: str) -> dict[str, np.ndarray]:
        return self.get(name)[1]


# ------------------------------------------------------------------------------------------- measures
def _settled(log: dict[str, np.ndarray]) -> np.ndarray:
    return log["t"] >= T_SETTLED


def reversals(phi: np.ndarray, t: np.ndarray, hysteresis: float = REVERSAL_HYSTERESIS) -> np.ndarray:
    """Times [s] at which a joint angle series phi (T,) rad turns back: its extrema, each counted once the angle
    has moved ``hysteresis`` rad back from it (a turning point with hysteresis, so a servo's jitter or a frozen
    joint's rounding is no reversal)."""
    times = []
    k0 = 0  # the direction is set by the first move of more than the hysteresis from the start
    while k0 < phi.size and abs(phi[k0] - phi[0]) <= hysteresis:
        k0 += 1
    if k0 == phi.size:
        return np.zeros(0)
    direction = 1 if phi[k0] > phi[0] else -1
    extreme, k_extreme = phi[k0], k0
    for k in range(k0 + 1, phi.size):
        x = phi[k]
        if direction * (x - extreme) > 0:  # further in the current direction: a new extreme
            extreme, k_extreme = x, k
        elif direction * (extreme - x) > hysteresis:  # turned back by more than the hysteresis
            times.append(t[k_extreme])
            direction, extreme, k_extreme = -direction, x, k
    return np.asarray(times, dtype=float)


def reversal_rate(log: dict[str, np.ndarray]) -> float:
    """Reversals of joints 2 and 4 per second after T_SETTLED [1/s]."""
    keep = _settled(log)
    t = log["t"][keep]
    count = sum(reversals(log["phi"][keep, j], t).size for j in PAPER_JOINTS)
    return count / max(t[-1] - t[0], 1e-12)


def swing_cv(log: dict[str, np.ndarray]) -> float:
    """The larger CV of the intervals between reversals of joints 2 and 4 after T_SETTLED (nan: fewer than 3
    reversals of a joint)."""
    keep = _settled(log)
    t = log["t"][keep]
    cvs = []
    for j in PAPER_JOINTS:
        times = reversals(log["phi"][keep, j], t)
        if times.size < 3:
            return math.nan
        gaps = np.diff(times)
        cvs.append(float(np.std(gaps) / np.mean(gaps)))
    return max(cvs)


def tracking(log: dict[str, np.ndarray]) -> tuple[float, float]:
    """(max head position error [m], max wrapped heading error [rad]) after T_SETTLED."""
    keep = _settled(log)
    d = log["omega"][keep] - log["omega_d"][keep]
    pos = float(np.linalg.norm(d[:, :2], axis=1).max())
    heading = float(np.abs((d[:, 2] + np.pi) % (2 * np.pi) - np.pi).max())
    return pos, heading


def roll_share(log: dict[str, np.ndarray], scenario: Scenario) -> float:
    """Mean over samples after T_SETTLED of |R u2|^2 / (|B u1|^2 + |R u2|^2): the rolls' share of D u."""
    n, l, R = scenario.geometry.n_units, scenario.geometry.half_length, scenario.geometry.roll_radius
    shares = []
    for k in np.flatnonzero(_settled(log)):
        _, B = constraint_matrices(log["omega"][k], log["phi"][k], l)
        joints = B @ log["u_applied"][k, :n]
        rolls = R * log["u_applied"][k, n:]
        total = joints @ joints + rolls @ rolls
        if total > 0:
            shares.append(rolls @ rolls / total)
    return float(np.mean(shares)) if shares else math.nan


def switch_order_period(groups: np.ndarray, n_groups: int) -> bool:
    """Whether the motion groups taken in turn (groups: the group after each switch, in order) repeat one cycle
    through all n_groups groups."""
    if groups.size < n_groups:
        return False
    cycle = groups[:n_groups]
    return len(set(cycle.tolist())) == n_groups and all(groups[k] == cycle[k % n_groups] for k in range(groups.size))


def _groups_after_switches(log: dict[str, np.ndarray]) -> np.ndarray:
    g = log["motion_group"]
    changes = np.flatnonzero(g[1:] != g[:-1]) + 1
    return np.concatenate([g[:1], g[changes]])


@njit
def _law_calls(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi, reps):
    """reps control steps of one law as the compiled ideal loop computes them: its discrete update once and its
    command at the four RK4 stages; returns a checksum so nothing is optimised away."""
    acc = 0.0
    for _ in range(reps):
        g = law_advance(tag, common, floats, index_a, index_b, state, omega, phi)
        for _ in range(4):
            u = law_command(tag, common, floats, index_a, index_b, g, omega_d, omegadot_d, omega, phi)[0]
            acc += u[0]
    return acc


@functools.cache
def law_cost() -> dict[str, float]:
    """Time [us] of one control step of three laws on fig12's 10-link snake at its initial state, compiled (the
    discrete update once and the command at the four RK4 stages, what the ideal loop pays): the grouped alternation, the
    composite law on the same split (configuration set {1,4,7,2,5,8}, motion rows {3,6,9}: a grouped step with
    the null-space term added) and eq. (15). Median of 7 batches of 2000 calls after a warm-up."""
    base = get_scenario("fig12")
    variants = {
        "grouped": base,
        "composite": base.replace(controller=ControllerSpec(law="composite", options=(
            ("configuration_rows", (1, 2, 4, 5, 7, 8)), ("eps", 0.05), ("xi", 1.0)))),
        "null_space": base.replace(controller=ControllerSpec(law="null_space", options=(("eps", 0.05),))),
    }
    out = {}
    omega, phi, gamma = base.initial_state()
    omega_d, omegadot_d = base.target.at(0.0)
    for name, scenario in variants.items():
        law = scenario.make_controller()
        law.reset(0.0, omega, phi, gamma)
        p = law.packed
        args = (p.tag, law.common(), p.floats, p.index_a, p.index_b, law.state, omega_d, omegadot_d, omega, phi)
        _law_calls(*args, 10)
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            _law_calls(*args, 2000)
            times.append((time.perf_counter() - t0) / 2000 * 1e6)
        out[name] = float(np.median(times))
    return out


# ------------------------------------------------------------------------------------------- the claims
@dataclass(frozen=True)
class Claim:
    """One statement of the paper made measurable. evaluate(runs) -> (value text, holds)."""

    id: str
    figure: str
    paper: str
    measure: str
    threshold: str
    evaluate: Callable[[Runs], tuple[str, bool]]


def _c_fig7(runs: Runs) -> tuple[str, bool]:
    log = runs.log("fig7")
    late = log["t"] >= log["t"][-1] - 10.0
    det = float(log["det_ATA"][late].min())
    speed = float(np.linalg.norm(log["omegadot"][late, :2], axis=1).mean())
    return f"det {det:.2g} m^2, speed {1000 * speed:.2f} mm/s", det < 1e-6 and speed < 1e-3


def _c_fig8_rigid(runs: Runs) -> tuple[str, bool]:
    scenario, log = runs.get("fig8")
    change = float(np.abs(log["phi"] - np.asarray(scenario.phi0)).max())
    return f"{change:.2g} rad", change < 1e-6


def _c_tracks(name: str) -> Callable[[Runs], tuple[str, bool]]:
    def evaluate(runs: Runs) -> tuple[str, bool]:
        pos, heading = tracking(runs.log(name))
        return f"{1000 * pos:.3g} mm, {1000 * heading:.3g} mrad", pos < TRACK_TOL and heading < HEADING_TOL
    return evaluate


def _c_fig8_rolls(runs: Runs) -> tuple[str, bool]:
    scenario, log = runs.get("fig8")
    n = scenario.geometry.n_units
    turned = float(abs(log["omega"][-1, 2] - log["omega"][0, 2]))
    joints = float(np.abs(log["u_applied"][:, :n]).max())
    return f"joint rates {joints:.2g} rad/s, heading turned {turned:.2f} rad", joints < 1e-9 and turned > 0.5


def _c_nonsingular(name: str) -> Callable[[Runs], tuple[str, bool]]:
    def evaluate(runs: Runs) -> tuple[str, bool]:
        det = float(runs.log(name)["det_ATA"].min())
        return f"{det:.3g} m^2", det >= SINGULAR
    return evaluate


def _c_frequency(runs: Runs) -> tuple[str, bool]:
    f9, f10 = reversal_rate(runs.log("fig9")), reversal_rate(runs.log("fig10"))
    return f"fig9 {f9:.3f} /s, fig10 {f10:.3f} /s", f9 > f10 > 0.0


def _c_regular(runs: Runs) -> tuple[str, bool]:
    c9, c10 = swing_cv(runs.log("fig9")), swing_cv(runs.log("fig10"))
    holds = bool(np.isfinite(c9) and np.isfinite(c10) and c10 < c9)  # a frozen fig9 gives no comparison
    return f"CV fig9 {c9:.3g}, fig10 {c10:.3g}", holds


def _c_last_link(runs: Runs) -> tuple[str, bool]:
    rows = {name: tuple(runs.scenario(name).controller.kwargs.get("configuration_rows", ())) for name in
            ("fig9", "fig10")}
    n = runs.scenario("fig9").geometry.n_units
    return ", ".join(f"{k} s = {v}" for k, v in rows.items()), all(n not in v for v in rows.values())


def _c_fig11_rolls(runs: Runs) -> tuple[str, bool]:
    scenario, log = runs.get("fig11")
    share = roll_share(log, scenario)
    return f"{100 * share:.1f} %", share > 0.5


def _c_fig11_swing(runs: Runs) -> tuple[str, bool]:
    log = runs.log("fig11")
    ptp = np.ptp(log["phi"][_settled(log)], axis=0)
    return f"max {ptp.max():.3g} rad", float(ptp.max()) < 0.1


def _c_fig11_still(runs: Runs) -> tuple[str, bool]:
    log = runs.log("fig11")
    ptp = np.ptp(log["phi"][_settled(log)], axis=0)
    still = int(np.sum(ptp < 0.01))
    return f"{still} of {ptp.size} joints below 0.01 rad", still >= 1


def _c_fig12_switches(runs: Runs) -> tuple[str, bool]:
    count = int(runs.log("fig12")["switch_times"].size)
    return f"{count}", count >= 10


def _c_fig12_spacing(runs: Runs) -> tuple[str, bool]:
    times = runs.log("fig12")["switch_times"]
    gap = float(np.diff(np.concatenate([[0.0], times])).min()) if times.size else math.inf
    return f"{gap:.3g} s", gap >= 0.1


def _c_fig12_order(runs: Runs) -> tuple[str, bool]:
    scenario, log = runs.get("fig12")
    groups = _groups_after_switches(log)
    n_groups = len(scenario.controller.kwargs["groups"])
    holds = switch_order_period(groups, n_groups)
    shown = " ".join(str(int(g) + 1) for g in groups[:7]) + (" ..." if groups.size > 7 else "")
    return f"groups {shown}", holds


def _c_cost(runs: Runs) -> tuple[str, bool]:
    cost = law_cost()
    text = ", ".join(f"{k} {v:.1f} us" for k, v in cost.items())
    return text, cost["grouped"] < min(cost["composite"], cost["null_space"])


def _c_limits(runs: Runs) -> tuple[str, bool]:
    worst = {name: float(np.abs(runs.log(name)["phi"]).max()) for name in SCENARIOS}
    bad = [f"{k} {v:.2f}" for k, v in worst.items() if v >= math.pi / 2]
    text = "max " + f"{max(worst.values()):.2f} rad" + (f" (past: {', '.join(bad)})" if bad else "")
    return text, not bad


CLAIMS: tuple[Claim, ...] = (
    Claim("fig7-singular-stop", "Fig. 7", "eq. (8): after a while the snake reaches a singular shape and stops",
          "last 10 s: min det(A^T A); mean head speed", "det < 1e-6 m^2 and speed < 1 mm/s", _c_fig7),
    Claim("fig8-rigid", "Fig. 8", "u1 = 0, eq. (13), xi = 1: the snake keeps its initial shape",
          "max abs(phi - phi_0)", "< 1e-6 rad", _c_fig8_rigid),
    Claim("fig8-rolls-move", "Fig. 8", "the rolls alone turn and translate the snake (omnidirectional motion)",
          "max joint rate; heading turned", "joints 0 (< 1e-9 rad/s), heading turned > 0.5 rad", _c_fig8_rolls),
    Claim("fig8-tracks", "Fig. 8", "... onto the target", "head error after 10 s", "< 1 mm, < 1 mrad",
          _c_tracks("fig8")),
    Claim("fig9-tracks", "Fig. 9", "eq. (11)-(14): the snake moves effectively", "head error after 10 s",
          "< 1 mm, < 1 mrad", _c_tracks("fig9")),
    Claim("fig9-nonsingular", "Fig. 9", "... and avoids the singular shape", "min det(A^T A)", ">= 1e-3 m^2",
          _c_nonsingular("fig9")),
    Claim("fig10-tracks", "Fig. 10", "eq. (11)-(14): the snake moves effectively", "head error after 10 s",
          "< 1 mm, < 1 mrad", _c_tracks("fig10")),
    Claim("fig10-nonsingular", "Fig. 10", "... and avoids the singular shape", "min det(A^T A)", ">= 1e-3 m^2",
          _c_nonsingular("fig10")),
    Claim("fig9-vs-10-frequency", "Fig. 9, 10", "Fig. 9's angles change at a higher frequency",
          "reversals of joints 2, 4 per s after 10 s", "fig9 > fig10 > 0", _c_frequency),
    Claim("fig9-vs-10-regular", "Fig. 9, 10", "Fig. 10 makes the angle and motion changes more regular",
          "CV of the intervals between reversals (joints 2, 4)", "fig10 < fig9", _c_regular),
    Claim("case3-last-link", "Fig. 9, 10", "the last link always belongs to the motion matrix",
          "configuration rows s", "n not in s", _c_last_link),
    Claim("fig11-rolls-carry", "Fig. 11", "eq. (15): the motion is carried mainly by the rolls",
          "rolls' share abs(R u2)^2 / abs(D u)^2 after 10 s", "> 50 %", _c_fig11_rolls),
    Claim("fig11-small-swing", "Fig. 11", "the swing joints' ranges are very small",
          "largest joint range after 10 s", "< 0.1 rad", _c_fig11_swing),
    Claim("fig11-some-still", "Fig. 11", "some units keep their configuration (no swing)",
          "joints with range < 0.01 rad after 10 s", ">= 1", _c_fig11_still),
    Claim("fig12-tracks", "Fig. 12", "section 5: the grouped alternation moves effectively",
          "head error after 10 s", "< 1 mm, < 1 mrad", _c_tracks("fig12")),
    Claim("fig12-nonsingular", "Fig. 12", "... and is not singular", "min det(A^T A)", ">= 1e-3 m^2",
          _c_nonsingular("fig12")),
    Claim("fig12-alternates", "Fig. 12", "the groups alternate in the motion role", "switches in 60 s", ">= 10",
          _c_fig12_switches),
    Claim("fig12-spacing", "Fig. 12", "the motion is very regular: no chattering", "shortest interval between "
          "switches (the first from t = 0)", ">= 0.1 s", _c_fig12_spacing),
    Claim("fig12-order", "Fig. 12", "the motion is very regular: the roles pass in one order",
          "the motion group after each switch", "one repeating cycle through all groups", _c_fig12_order),
    Claim("sec5-cost", "section 5", "the grouped alternation computes no null space, so it costs less",
          "the law's compiled cost per control step on fig12's snake", "grouped < composite and null space",
          _c_cost),
    Claim("angle-limits", "section 4", "eps and xi are adjusted to the limits on the relative angles",
          "max abs(phi) over fig7-fig12", "< pi/2 (the yaw joint's and the decoupling's range)", _c_limits),
)


def check(runs: Runs, only: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Evaluate the claims (``only``: those ids; default all) on ``runs``: one dict per claim."""
    rows = []
    for claim in CLAIMS:
        if only and claim.id not in only:
            continue
        value, holds = claim.evaluate(runs)
        rows.append({"claim": claim.id, "figure": claim.figure, "paper": claim.paper, "measure": claim.measure,
                     "threshold": claim.threshold, "value": value, "holds": bool(holds)})
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """The check's Markdown table."""
    lines = ["| claim | figure | the paper | measured | threshold | value | holds |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| `{r['claim']}` | {r['figure']} | {r['paper']} | {r['measure']} | {r['threshold']} | "
                     f"{r['value']} | {'yes' if r['holds'] else '**no**'} |")
    return "\n".join(lines)
