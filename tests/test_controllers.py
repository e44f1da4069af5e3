"""Control laws: the constraint rows each law claims hold for the u it returns, null-space terms lie in the
null space they claim, eta is the gradient of V, and bad input raises a clear ValueError."""

import numpy as np
import pytest

from controllers import make_controller
from controllers.base import Geometry, SolveSettings
from controllers.composite import motion_rows_pinv
from controllers.manipulability import PotentialWeights, potential, potential_gradient
from snake.core.kinematics import constraint_matrices, drive_matrix
from snake.core.linalg import gram_det3
from snake.core.targets import LineTarget
from snake.scenarios import ControllerSpec, Scenario, get_scenario, paper_initial_angles

L, R = 0.05, 0.1
# Identities below hold in exact arithmetic; the matrices have entries <= n * 2l ~ 1 and condition numbers
# < 1e4 at these random shapes, so rounding leaves < 1e-11. FD of V: central difference, step 1e-6 rad.
IDENTITY_TOL = 1e-10
FD_REL_TOL = 1e-6


def state(rng, n):
    omega = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi)])
    return omega, rng.uniform(-1.0, 1.0, n), np.zeros(n)


def build(law, n=6, **options):
    options.setdefault("gain", np.ones(3))
    return make_controller(
        law,
        geometry=Geometry(n_units=n, half_length=L, roll_radius=R),
        target=LineTarget(),
        **options,
    )


def motion_groups(ctrl):
    """The grouped law's groups as 0-based unit arrays, read from what its kernel receives (packed.index_a: the
    group of each unit)."""
    group_of = ctrl.packed.index_a
    return [np.flatnonzero(group_of == g) for g in range(int(group_of.max()) + 1)]


def command(ctrl, t, omega):
    """v of eq. (8) computed independently: omegadot_d - K (omega - omega_d) with wrapped heading."""
    err = omega - ctrl.target.pose(t)
    err[2] = np.angle(np.exp(1j * err[2]))
    return ctrl.target.rate(t) - ctrl.gain * err


@pytest.mark.parametrize("n", [3, 6, 9])
def test_eq8_joints_only_satisfies_every_row(n):
    rng = np.random.default_rng(n)
    ctrl = build("eq8", n, drive="joints")
    for _ in range(5):
        omega, phi, gamma = state(rng, n)
        u = ctrl(0.3, omega, phi, gamma)
        A, B = constraint_matrices(omega, phi, L)
        np.testing.assert_array_equal(u[n:], 0.0)
        np.testing.assert_allclose(B @ u[:n], A @ command(ctrl, 0.3, omega), atol=IDENTITY_TOL)


def test_eq8_full_drive_is_minimum_norm_solution():
    rng = np.random.default_rng(1)
    ctrl = build("eq8", drive="full")
    omega, phi, gamma = state(rng, 6)
    u = ctrl(0.0, omega, phi, gamma)
    A, B = constraint_matrices(omega, phi, L)
    D = drive_matrix(B, R)
    v = command(ctrl, 0.0, omega)
    np.testing.assert_allclose(D @ u, A @ v, atol=IDENTITY_TOL)
    np.testing.assert_allclose(u, np.linalg.lstsq(D, A @ v, rcond=None)[0], atol=IDENTITY_TOL)


def test_eq13_roll_only_keeps_joints_still():
    rng = np.random.default_rng(2)
    ctrl = build("roll_only", xi=1.0)
    omega, phi, gamma = state(rng, 6)
    u = ctrl(0.0, omega, phi, gamma)
    A, _ = constraint_matrices(omega, phi, L)
    np.testing.assert_array_equal(u[:6], 0.0)
    np.testing.assert_allclose(R * u[6:], A @ command(ctrl, 0.0, omega), atol=IDENTITY_TOL)


@pytest.mark.parametrize("split,head_factor", [("normalised", 1.0), ("complementary", 1.0), ("literal", 2.0)])
@pytest.mark.parametrize("rows", [(1, 3, 5), (2, 4, 5), (1,), ()])
def test_eq11_14_composite_rows_hold_and_null_space_is_null(rows, split, head_factor):
    """All n rows hold with omegadot = head_factor * v (xi = 1); the eps term lies in null(B_m)."""
    rng = np.random.default_rng(3)
    n = 6
    with_null = build("composite", n, configuration_rows=rows, eps=0.05, xi=1.0, split=split)
    without = build("composite", n, configuration_rows=rows, eps=0.0, xi=1.0, split=split)
    for _ in range(4):
        omega, phi, gamma = state(rng, n)
        u = with_null(0.0, omega, phi, gamma)
        A, B = constraint_matrices(omega, phi, L)
        v = command(with_null, 0.0, omega)
        np.testing.assert_allclose(drive_matrix(B, R) @ u, A @ (head_factor * v), atol=IDENTITY_TOL)
        m = with_null.packed.index_b  # the motion rows, 0-based
        delta = u[:n] - without(0.0, omega, phi, gamma)[:n]
        if m.size < n:  # null(B_m) is trivial when every row is a motion row (B is invertible)
            assert np.linalg.norm(delta) > 1e-6  # the null-space term is really there
        np.testing.assert_allclose(B[m] @ delta, 0.0, atol=IDENTITY_TOL)


def test_eq15_null_space_term_lies_in_null_D():
    rng = np.random.default_rng(4)
    ctrl = build("null_space", eps=0.05)
    plain = build("null_space", eps=0.0)
    omega, phi, gamma = state(rng, 6)
    u = ctrl(0.0, omega, phi, gamma)
    A, B = constraint_matrices(omega, phi, L)
    D = drive_matrix(B, R)
    np.testing.assert_allclose(D @ u, A @ command(ctrl, 0.0, omega), atol=IDENTITY_TOL)
    delta = u - plain(0.0, omega, phi, gamma)
    assert np.linalg.norm(delta) > 1e-6
    np.testing.assert_allclose(D @ delta, 0.0, atol=IDENTITY_TOL)


@pytest.mark.parametrize("n,rows_B,weights", [
    (6, [1, 3, 5], PotentialWeights.paper(L)),
    (6, None, PotentialWeights.paper(L)),
    (9, [0, 3, 6], PotentialWeights.paper(L)),
    (6, [1, 3, 5], PotentialWeights(a=0.0, b=0.5)),  # the B term alone, with a weight below 1
])
def test_eta_is_gradient_of_V_by_finite_differences(n, rows_B, weights):
    rng = np.random.default_rng(5 + n)
    rows_A = np.arange(n)
    rows_B = np.arange(n) if rows_B is None else np.array(rows_B)
    for _ in range(3):
        omega, phi, _ = state(rng, n)
        A, B = constraint_matrices(omega, phi, L)
        eta = potential_gradient(omega, phi, L, A, B, rows_A, rows_B, weights)
        fd = np.empty(n)
        for p in range(n):
            e = np.zeros(n)
            e[p] = 1e-6
            Vp = potential(*constraint_matrices(omega, phi + e, L), rows_A, rows_B, weights)
            Vm = potential(*constraint_matrices(omega, phi - e, L), rows_A, rows_B, weights)
            fd[p] = (Vp - Vm) / 2e-6
        np.testing.assert_allclose(eta, fd, rtol=FD_REL_TOL, atol=FD_REL_TOL * np.abs(fd).max())


def test_eta_full_B_term_is_zero_because_det_BBT_is_constant():
    rng = np.random.default_rng(11)
    omega, phi, _ = state(rng, 6)
    A, B = constraint_matrices(omega, phi, L)
    rows = np.arange(6)
    assert np.isclose(np.linalg.det(B @ B.T), L**12, rtol=1e-9)
    only_b = potential_gradient(omega, phi, L, A, B, rows, rows, PotentialWeights(a=0.0, b=0.1 / L**6))
    np.testing.assert_allclose(only_b, 0.0, atol=1e-9)


def test_eta_is_finite_at_an_exactly_singular_shape():
    """A straight snake: det(A^T A) = 0; the adjugate form of Jacobi's formula stays finite."""
    omega, phi = np.array([0.0, 0.0, np.pi]), np.zeros(6)
    A, B = constraint_matrices(omega, phi, L)
    assert abs(np.linalg.det(A.T @ A)) < 1e-15
    eta = potential_gradient(
        omega, phi, L, A, B, np.arange(6), np.array([1, 3, 5]), PotentialWeights.paper(L)
    )
    assert np.all(np.isfinite(eta))


def test_grouped_motion_group_rolls_are_zero_and_rows_hold():
    rng = np.random.default_rng(6)
    ctrl = build("grouped", 9)
    omega, phi, gamma = state(rng, 9)
    ctrl.reset(0.0, omega, phi, gamma)
    u = ctrl(0.0, omega, phi, gamma)
    A, B = constraint_matrices(omega, phi, L)
    m = motion_groups(ctrl)[ctrl.motion_group]
    np.testing.assert_array_equal(u[9:][m], 0.0)
    np.testing.assert_allclose(drive_matrix(B, R) @ u, A @ command(ctrl, 0.0, omega), atol=IDENTITY_TOL)


def test_grouped_switches_to_best_group_below_threshold():
    """takeover="best": the group with the largest det takes over, only if it beats the current one."""
    ctrl = build("grouped", 9, threshold=1e-3, takeover="best")
    omega, phi = np.array([0.0, 0.0, np.pi]), np.array(paper_initial_angles(9))
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    A, _ = constraint_matrices(omega, phi, L)
    dets = [np.linalg.det(A[g].T @ A[g]) for g in motion_groups(ctrl)]
    assert ctrl.motion_group == int(np.argmax(dets))
    ctrl = build("grouped", 9, threshold=10.0 * max(dets), takeover="best")  # every group below: keep the best
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    assert ctrl.motion_group == int(np.argmax(dets))
    ctrl.advance(0.1, omega, phi, np.zeros(9))
    assert ctrl.motion_group == int(np.argmax(dets)) and ctrl.switch_times == []
    ctrl.state = int(np.argmin(dets))  # the worst group below threshold hands over to the best
    ctrl.advance(0.2, omega, phi, np.zeros(9))
    assert ctrl.motion_group == int(np.argmax(dets)) and ctrl.switch_times == [0.2]


def test_damped_solve_returns_finite_u_at_singular_matrix():
    """eq8 with the joints drive inverts B (always invertible); the head solve inverts A. At a straight shape
    A is singular: the ideal backend's damped solve returns a finite head velocity and flags it."""
    from snake.backends.kinematic import head_velocity

    omega, phi = np.array([0.0, 0.0, np.pi]), np.zeros(6)
    A, B = constraint_matrices(omega, phi, L)
    u = np.concatenate([np.ones(6), np.ones(6)])
    omegadot, residual, damped = head_velocity(A, B, R, u, SolveSettings())
    assert damped and np.all(np.isfinite(omegadot)) and np.isfinite(residual)


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda: Geometry(n_units=2), "n_units"),
        (lambda: Geometry(n_units=6, half_length=0.0), "half_length"),
        (lambda: Geometry(n_units=6, half_length=float("nan")), "half_length"),
        (lambda: Geometry(n_units=6, roll_radius=-0.1), "roll_radius"),
        (lambda: build("composite", configuration_rows=(0, 3)), "configuration_rows"),
        (lambda: build("composite", configuration_rows=(1, 7)), "configuration_rows"),
        (lambda: build("composite", configuration_rows=(1, 1)), "duplicates"),
        (lambda: build("composite", configuration_rows=(1, 2, 3, 4)), "at least 3"),
        (lambda: build("grouped", 9, groups=((1, 2, 3), (4, 5, 6), (7, 8, 8))), "partition"),
        (lambda: build("grouped", 9, threshold=0.0), "threshold"),
        (lambda: build("eq8", drive="wheels"), "drive"),
        (lambda: build("no_such_law"), "unknown control law"),
        (lambda: build("eq8", bogus=1), "bogus is not an option of law 'eq8'"),
        (lambda: get_scenario("fig99"), "unknown scenario"),
        (lambda: get_scenario("fig9").replace(omega0=(0.0, float("inf"), 0.0)), "omega0"),
        (lambda: get_scenario("fig9").replace(phi0=(2.0,) * 6), "phi0"),
        (lambda: get_scenario("fig9").replace(duration=-1.0), "duration"),
        (
            lambda: Scenario(
                name="x",
                title="x",
                geometry=Geometry(n_units=3),
                phi0=(0.1, 0.1, 0.1),
                controller=ControllerSpec(law="composite", options=(("configuration_rows", (1,)),)),
            ),
            "at least 3",
        ),
    ],
)
def test_bad_input_raises_value_error_naming_parameter(make, message):
    with pytest.raises(ValueError, match=message):
        make()


# The shares (joint, roll) of v on the motion rows, written from the table of docs/paper-notes.md, decision 5,
# not from the controller: the head velocity implied by the motion rows is (joint + roll) v.
DOCUMENTED_SHARES = {
    "literal": lambda xi: (1.0, xi),
    "normalised": lambda xi: (1.0 / (1.0 + xi), xi / (1.0 + xi)),
    "complementary": lambda xi: (1.0 - xi, xi),
}


@pytest.mark.parametrize("split", sorted(DOCUMENTED_SHARES))
@pytest.mark.parametrize("xi", [1.0, 0.4])
@pytest.mark.parametrize("rows", [(1, 3, 5), (2, 4, 5)])
@pytest.mark.parametrize("eps", [0.0, 0.05, 1.0])
def test_eq11_14_composite_split_matches_its_defining_equations(split, xi, rows, eps):
    """Each term of eq. (11)-(14) for each reading, rebuilt from numpy's SVD pseudo-inverse:
    (11) u1 = B_m^+ A_m (c_j v) + eps (I - B_m^+ B_m) eta, (13) R u2_m = c_r A_m v,
    (12) R u2_s = A_s (c_j + c_r) v - B_s u1, with (c_j, c_r) the documented shares of the reading."""
    rng = np.random.default_rng(12)
    n = 6
    ctrl = build("composite", n, configuration_rows=rows, eps=eps, xi=xi, split=split)
    c_j, c_r = DOCUMENTED_SHARES[split](xi)
    s = np.array(sorted(r - 1 for r in rows))
    m = np.setdiff1d(np.arange(n), s)
    for _ in range(3):
        omega, phi, gamma = state(rng, n)
        u = ctrl(0.0, omega, phi, gamma)
        A, B = constraint_matrices(omega, phi, L)
        v = command(ctrl, 0.0, omega)
        Bm_pinv = np.linalg.pinv(B[m])
        eta = potential_gradient(omega, phi, L, A, B, np.arange(n), m, PotentialWeights.paper(L))
        u1 = Bm_pinv @ (c_j * A[m] @ v) + eps * (eta - Bm_pinv @ B[m] @ eta)
        np.testing.assert_allclose(u[:n], u1, atol=IDENTITY_TOL)
        np.testing.assert_allclose(R * u[n:][m], c_r * A[m] @ v, atol=IDENTITY_TOL)
        np.testing.assert_allclose(R * u[n:][s], A[s] @ ((c_j + c_r) * v) - B[s] @ u1, atol=IDENTITY_TOL)
        # the joints of the motion rows deliver exactly their share: B_m u1 = c_j A_m v (the eps term is null)
        np.testing.assert_allclose(B[m] @ u[:n], c_j * A[m] @ v, atol=IDENTITY_TOL)


def test_eq11_complementary_with_xi_one_leaves_the_joints_only_the_null_space_term():
    """The paper's xi = 1 in the complementary reading: c_j = 0, so u1 is the eps term alone, in null(B_m)."""
    rng = np.random.default_rng(13)
    ctrl = build("composite", 6, configuration_rows=(1, 3, 5), eps=0.0, xi=1.0, split="complementary")
    omega, phi, gamma = state(rng, 6)
    np.testing.assert_allclose(ctrl(0.0, omega, phi, gamma)[:6], 0.0, atol=IDENTITY_TOL)


def test_grouped_takeover_next_hands_over_round_robin():
    """takeover="next": a motion group below the threshold hands over to the next group in order, whatever the
    next group's det (here every group is below: "best" would keep the group), and keeps it while above."""
    omega, phi = np.array([0.0, 0.0, np.pi]), np.array(paper_initial_angles(9))
    A, _ = constraint_matrices(omega, phi, L)
    ctrl = build("grouped", 9, threshold=1e-3, takeover="next")
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    dets = [np.linalg.det(A[g].T @ A[g]) for g in motion_groups(ctrl)]
    first = ctrl.motion_group
    ctrl = build("grouped", 9, threshold=0.5 * min(dets), takeover="next")  # every group above: no switch
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    ctrl.state = first
    ctrl.advance(0.1, omega, phi, np.zeros(9))
    assert ctrl.motion_group == first and ctrl.switch_times == []
    ctrl = build("grouped", 9, threshold=10.0 * max(dets), takeover="next")  # every group below: round robin,
    ctrl.reset(0.0, omega, phi, np.zeros(9))  # one step per advance
    ctrl.state = first
    order = []
    for k in range(4):
        ctrl.advance(0.2 + 0.1 * k, omega, phi, np.zeros(9))
        order.append(ctrl.motion_group)
    assert order == [(first + k + 1) % 3 for k in range(4)]
    np.testing.assert_allclose(ctrl.switch_times, [0.2, 0.3, 0.4, 0.5])
    u = ctrl(0.6, omega, phi, np.zeros(9))  # compute() uses the group advance() chose: its rolls are still
    np.testing.assert_array_equal(u[9:][motion_groups(ctrl)[ctrl.motion_group]], 0.0)
    assert ctrl.info.motion_group == ctrl.motion_group
    m = motion_groups(ctrl)[ctrl.motion_group]
    assert ctrl.info.det_ATA_motion == pytest.approx(np.linalg.det(A[m].T @ A[m]), rel=1e-12)


@pytest.mark.parametrize("takeover", ["best", "next"])
def test_grouped_group_exactly_at_the_threshold_keeps_the_motion(takeover):
    """Section 5: a group whose det(A_m^T A_m) falls *below* the threshold hands over; at it, it stays."""
    omega, phi = np.array([0.0, 0.0, np.pi]), np.array(paper_initial_angles(9))
    ctrl = build("grouped", 9, takeover=takeover)
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    A, _ = constraint_matrices(omega, phi, L)
    first = ctrl.motion_group
    m = motion_groups(ctrl)[first]
    # the controller's own expression (snake.core.linalg.gram_det3): "at the threshold" must be exact, and
    # numpy's LU determinant differs from the cofactor expansion in the last bits
    ctrl = build("grouped", 9, takeover=takeover, threshold=float(gram_det3(np.ascontiguousarray(A[m]))))
    ctrl.reset(0.0, omega, phi, np.zeros(9))
    ctrl.state = first
    ctrl.advance(0.1, omega, phi, np.zeros(9))
    assert ctrl.motion_group == first and ctrl.switch_times == []


def test_grouped_groups_are_paper_units_converted_to_zero_based_indices():
    from controllers.grouped import validate_groups

    groups = validate_groups(9, ((1, 4, 7), (2, 5, 8), (3, 6, 9)))
    assert [g.tolist() for g in groups] == [[0, 3, 6], [1, 4, 7], [2, 5, 8]]
    assert [g.tolist() for g in validate_groups(6, ((6, 2, 4), (1, 3, 5)))] == [[1, 3, 5], [0, 2, 4]]  # 2 groups


def test_eq15_null_space_law_by_value_and_its_term_ascends_V():
    """u = D^+ A v + eps (I - D^+ D) [eta; 0] with numpy's pseudo-inverse, at eps = 0.05 and 1; the eps term
    raises V to first order: dV = eta . dtheta = eps |P eta|^2 >= 0 (P the projector onto null(D), joint part)."""
    rng = np.random.default_rng(15)
    omega, phi, gamma = state(rng, 6)
    A, B = constraint_matrices(omega, phi, L)
    D = drive_matrix(B, R)
    D_pinv = np.linalg.pinv(D)
    eta = potential_gradient(omega, phi, L, A, B, np.arange(6), np.arange(6), PotentialWeights.paper(L))
    eta1 = np.concatenate([eta, np.zeros(6)])
    for eps in (0.05, 1.0):
        ctrl = build("null_space", eps=eps)
        u = ctrl(0.0, omega, phi, gamma)
        v = command(ctrl, 0.0, omega)
        np.testing.assert_allclose(u, D_pinv @ A @ v + eps * (eta1 - D_pinv @ D @ eta1), atol=IDENTITY_TOL)
        delta = u - build("null_space", eps=0.0)(0.0, omega, phi, gamma)
        assert eta @ delta[:6] > 0.0


def test_eq11_composite_null_space_term_ascends_V():
    """The eps term of eq. (11), eps (I - B_m^+ B_m) eta, raises V to first order: eta . delta = eps |P eta|^2."""
    rng = np.random.default_rng(16)
    for _ in range(3):
        omega, phi, gamma = state(rng, 6)
        delta = build("composite", eps=0.05)(0.0, omega, phi, gamma) - build("composite", eps=0.0)(
            0.0, omega, phi, gamma)
        A, B = constraint_matrices(omega, phi, L)
        m = np.array([1, 3, 5])
        eta = potential_gradient(omega, phi, L, A, B, np.arange(6), m, PotentialWeights.paper(L))
        assert eta @ delta[:6] > 0.0


def test_damped_solve_is_flagged_in_info_and_sigma_min_is_the_smallest_over_the_solves():
    """With a threshold above every singular value of B_m the composite law's solve is damped: info says so."""
    rng = np.random.default_rng(17)
    omega, phi, gamma = state(rng, 6)
    ctrl = build("composite", solve=SolveSettings(sigma_threshold=10.0, lambda_max=1e-2))
    ctrl(0.0, omega, phi, gamma)
    _, B = constraint_matrices(omega, phi, L)
    assert ctrl.info.damped is True
    assert ctrl.info.sigma_min == pytest.approx(np.linalg.svd(B[[1, 3, 5]], compute_uv=False).min(), rel=1e-12)
    ctrl.pinv(np.diag([1.0, 2.0]))  # a second, undamped solve keeps the flag and the smaller sigma_min
    assert ctrl.info.damped is True
    assert ctrl.info.sigma_min == pytest.approx(np.linalg.svd(B[[1, 3, 5]], compute_uv=False).min(), rel=1e-12)
    ctrl.pinv(np.diag([1e-4, 2.0]))
    assert ctrl.info.sigma_min == pytest.approx(1e-4)


def test_wrong_phi_shape_and_non_finite_command_raise_clear_errors():
    ctrl = build("eq8")
    with pytest.raises(ValueError, match=r"phi must have shape \(6,\), got \(5,\)"):
        ctrl(0.0, np.array([0.0, 0.0, np.pi]), np.zeros(5), np.zeros(6))
    with pytest.raises(FloatingPointError, match="law 'eq8' produced a non-finite u at t = 0.5 s"):
        ctrl(0.5, np.array([np.nan, 0.0, np.pi]), np.full(6, 0.3), np.zeros(6))


@pytest.mark.parametrize("law", ["eq8", "roll_only", "composite", "null_space", "grouped"])
def test_every_control_law_documents_its_equation_shapes_and_units(law):
    """House rule 1: the control law proper (its kernel, LawSpec.command) starts `Eq. (N):` and gives the shapes
    and units of its inputs and of u."""
    from controllers import LAWS

    doc = LAWS[law].command.__doc__ or ""
    assert doc.startswith("Eq. ("), doc
    for fragment in ("v: (3,)", "A: (n, 3)", "B: (n, n)", "(2n,) rad/s"):
        assert fragment in doc, (law, fragment)


def test_defaults_are_the_papers_section_4_values():
    """Section 4: l = 0.05 m, R = 0.1 m, K = diag(1, 1, 1), omega_d = [0.1 t, 0, pi], a = 1/l^2, b = 0.1/l^6,
    xi = 1 (Fig. 8-10), the singularity threshold det(A_m^T A_m) = 0.001 m^2 of section 5."""
    from controllers.base import Controller

    geometry = Geometry(n_units=6)
    assert (geometry.half_length, geometry.roll_radius) == (0.05, 0.1)
    target = LineTarget()
    np.testing.assert_array_equal(target.pose(2.0), [0.2, 0.0, np.pi])
    np.testing.assert_array_equal(target.rate(2.0), [0.1, 0.0, 0.0])
    assert PotentialWeights.paper(0.05) == PotentialWeights(a=1 / 0.05**2, b=0.1 / 0.05**6)
    assert PotentialWeights.paper(0.05).a == pytest.approx(400.0)
    assert PotentialWeights.paper(0.05).b == pytest.approx(0.1 / 1.5625e-8)  # l^6 = 1.5625e-8 m^6
    settings = SolveSettings()
    assert settings.sigma_threshold < geometry.half_length / 10  # exact at every shape the paper runs (docs)
    roll_only = make_controller("roll_only", geometry=geometry)
    assert roll_only.options.xi == 1.0
    omega0 = np.array([0.0, 0.0, np.pi])  # on the default target at t = 0: v = omegadot_d = (0.1, 0, 0)
    A, _ = constraint_matrices(omega0, np.full(6, 0.3), 0.05)
    np.testing.assert_allclose(roll_only(0.0, omega0, np.full(6, 0.3), np.zeros(6))[6:], A @ [0.1, 0.0, 0.0] / 0.1)
    composite = make_controller("composite", geometry=geometry)
    options = composite.options
    assert (options.xi, options.split, options.configuration_rows) == (1.0, "normalised", (1, 3, 5))
    assert options.eps == 0.05  # Fig. 9
    null_space = make_controller("null_space", geometry=geometry)
    assert null_space.options.eps == 0.05  # Fig. 11
    # weights=None stands for the paper's a = 1/l^2, b = 0.1/l^6: the default law gives the very u of the law
    # given those weights explicitly
    phi = np.full(6, 0.3) + 0.1 * np.arange(6)
    for law, ctrl in (("null_space", null_space), ("composite", composite)):
        explicit = make_controller(law, geometry=geometry, weights=PotentialWeights.paper(0.05))
        np.testing.assert_array_equal(ctrl(0.0, omega0, phi, np.zeros(6)), explicit(0.0, omega0, phi, np.zeros(6)))
    assert make_controller("eq8", geometry=geometry).options.drive == "joints"
    grouped = make_controller("grouped", geometry=Geometry(n_units=9))
    assert (grouped.options.threshold, grouped.options.takeover) == (1e-3, "cycle")  # docs/paper-notes.md, decision 6
    assert grouped.options.groups == ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    np.testing.assert_array_equal(composite.gain, [1.0, 1.0, 1.0])
    assert isinstance(composite, Controller)


def test_fresh_info_says_no_damping_and_no_motion_group():
    """After a call at a regular shape: damped False, motion_group -1 and det_ATA_motion nan for every law but
    the grouped one, sigma_min the smallest singular value of the inverted matrix."""
    rng = np.random.default_rng(14)
    omega, phi, gamma = state(rng, 6)
    ctrl = build("eq8", drive="joints")
    ctrl(0.0, omega, phi, gamma)
    _, B = constraint_matrices(omega, phi, L)
    assert ctrl.info.damped is False
    assert ctrl.info.motion_group == -1 and np.isnan(ctrl.info.det_ATA_motion)
    assert ctrl.info.sigma_min == pytest.approx(np.linalg.svd(B, compute_uv=False).min(), rel=1e-12)
    ctrl.reset(0.0, omega, phi, gamma)
    assert np.isnan(ctrl.info.sigma_min) and ctrl.info.A is None


@pytest.mark.parametrize("cls_name", ["Geometry", "LineTarget", "SolveSettings", "PotentialWeights"])
def test_configuration_dataclasses_are_frozen_and_keyword_only(cls_name):
    """House rule 5: configuration is frozen and keyword-only."""
    import dataclasses

    from controllers import base, manipulability
    from snake.core import targets

    cls = getattr(base, cls_name, None) or getattr(targets, cls_name, None) or getattr(manipulability, cls_name)
    params = cls.__dataclass_params__
    assert params.frozen
    assert all(f.kw_only for f in dataclasses.fields(cls))


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda: Geometry(n_units=True), "n_units must be an integer"),
        (lambda: Geometry(n_units=6.0), "n_units must be an integer"),
        (lambda: Geometry(n_units=6, half_length=-0.05), "half_length must be a finite number > 0 m,"),
        (lambda: Geometry(n_units=6, roll_radius=0.0), "roll_radius must be a finite number > 0 m,"),
        (lambda: LineTarget(start=(0.0, 0.0)), r"start must be 3 finite numbers \[m, m, rad\]"),
        (lambda: LineTarget(velocity=(0.1, float("nan"), 0.0)), "velocity must be 3 finite"),
        (lambda: build("eq8", gain=[1.0, -1.0, 1.0]), "gain must be 3 finite numbers >= 0"),
        (lambda: build("eq8", gain=[1.0, 1.0]), "gain must be 3 finite numbers >= 0"),
        (lambda: build("eq8", gain=[1.0, np.inf, 1.0]), "gain must be 3 finite numbers >= 0"),
        (lambda: build("composite", eps=float("nan")), "eps must be finite"),
        (lambda: build("composite", xi=float("inf")), "xi must be finite"),
        (lambda: build("composite", split="halves"), "split must be one of"),
        (lambda: build("composite", xi=-1.0), "xi must be > -1"),
        (lambda: build("null_space", eps=float("nan")), "eps must be finite"),
        (lambda: build("roll_only", xi=float("nan")), "xi must be finite"),
        (lambda: build("grouped", 9, takeover="random"), "takeover must be one of"),
        (lambda: build("grouped", 9, threshold=float("inf")), "threshold must be finite"),
        (lambda: build("grouped", 6, groups=((1, 2, 3, 4, 5, 6),)), "at least 2 groups"),
        (lambda: build("grouped", 6, groups=((1, 2, 3, 4), (5, 6))), "needs >= 3 units"),
        (lambda: PotentialWeights(a=-1.0, b=0.0), "potential weight a must be finite and >= 0"),
        (lambda: PotentialWeights(a=1.0, b=float("nan")), "potential weight b must be finite and >= 0"),
        (lambda: SolveSettings(sigma_threshold=0.0), "sigma_threshold must be a finite number > 0 m"),
        (lambda: SolveSettings(lambda_max=-1.0), "lambda_max must be a finite number > 0 m"),
    ],
)
def test_bad_configuration_raises_value_error_naming_field_and_unit(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_zero_gain_and_zero_potential_weight_are_valid():
    """K = 0 (open loop) and a = 0 or b = 0 (one term of V) are allowed: the bounds are >= 0, not > 0."""
    ctrl = build("eq8", gain=[0.0, 0.0, 0.0])
    np.testing.assert_array_equal(ctrl.gain, 0.0)
    assert PotentialWeights(a=0.0, b=0.0).a == 0.0


def test_split_rows_accepts_numpy_integers_and_gives_sorted_zero_based_rows():
    from controllers.composite import split_rows

    s, m = split_rows(6, (np.int64(5), 1, 3))
    np.testing.assert_array_equal(s, [0, 2, 4])
    np.testing.assert_array_equal(m, [1, 3, 5])
    s, m = split_rows(6, (6, 2, 4))  # row n is a valid paper row
    np.testing.assert_array_equal(s, [1, 3, 5])
    np.testing.assert_array_equal(m, [0, 2, 4])


def test_controller_without_a_control_law_cannot_be_built():
    """A law declared without its law proper (neither a compiled command nor a Python class) fails at its
    declaration, not mid-run; so does a compiled law without its pack and tags."""
    from controllers.law import LawOptions, LawSpec
    from controllers.resolved_rate import resolved_rate_command

    with pytest.raises(ValueError, match="give exactly one of command"):
        LawSpec(name="no_law", paper="x", options=LawOptions)
    with pytest.raises(ValueError, match="needs pack and its tag classes"):
        LawSpec(name="no_pack", paper="x", options=LawOptions, command=resolved_rate_command)


def composite_reference(ctrl, omega, phi):
    """Eq. (11)-(14) written from the formulas with numpy's SVD: B_m's damped pseudo-inverse built from
    np.linalg.svd (variable damping, snake.core.linalg's law), eta from its analytic gradient."""
    n = ctrl.n_units
    A, B = constraint_matrices(omega, phi, L)
    m, s = ctrl.packed.index_b, ctrl.packed.index_a  # motion rows, configuration rows (0-based)
    U, sv, Vt = np.linalg.svd(B[m], full_matrices=False)
    s0, lam_max = ctrl.solve.sigma_threshold, ctrl.solve.lambda_max
    lam2 = 0.0 if sv.min() >= s0 else lam_max**2 * (1 - (sv.min() / s0) ** 2)
    P = Vt.T @ np.diag(sv / (sv**2 + lam2)) @ U.T
    cj, cr = ctrl.options.shares()
    v = command(ctrl, 0.0, omega)
    weights = ctrl.options.weights or PotentialWeights.paper(L)
    eta = potential_gradient(omega, phi, L, A, B, np.arange(n), m, weights)
    u1 = P @ (cj * (A[m] @ v)) + ctrl.options.eps * (eta - P @ (B[m] @ eta))
    u2 = np.empty(n)
    u2[s] = (A[s] @ ((cj + cr) * v) - B[s] @ u1) / R
    u2[m] = cr * (A[m] @ v) / R
    return np.concatenate([u1, u2]), sv.min(), bool(lam2 > 0)


# Long snakes: the structured pseudo-inverse of B_m (controllers.composite.motion_rows_pinv) and numpy's SVD are
# both backward stable; cond(B_m) < 4e3 at n <= 50, and the null-space term subtracts B_m^+ B_m eta from eta
# (|eta| up to ~1e3 |u|), so the two u agree to ~4e3 * 1e3 eps ~ 1e-9 relative to max |u|. 1e-8 bounds it.
LONG_REL = 1e-8


@pytest.mark.parametrize("n", [7, 12, 30, 50])
@pytest.mark.parametrize("threshold", [1e-3, 3e-3])
def test_eq11_composite_of_a_long_snake_equals_the_svd_formula_damped_or_not(n, threshold):
    """The paper's configuration rows (1, 3, 5) on long snakes, where B_m has n - 3 rows: u equals the SVD-built
    formula, damped exactly where the SVD's sigma_min is below the threshold (n = 50 at the default 1e-3, from
    n = 30 at 3e-3), and info.sigma_min never exceeds the true smallest singular value."""
    rng = np.random.default_rng(n)
    phi0 = np.array(paper_initial_angles(n))
    damped_cases = []
    for trial in range(3):
        ctrl = build("composite", n, eps=0.05, solve=SolveSettings(sigma_threshold=threshold, lambda_max=1e-2))
        omega = np.array([0.1, -0.2, rng.uniform(-np.pi, np.pi)])
        phi = phi0 * (1 + 0.2 * trial) + 0.05 * rng.normal(size=n)
        u = ctrl(0.0, omega, phi, np.zeros(n))
        reference, sigma_min, damped = composite_reference(ctrl, omega, phi)
        np.testing.assert_allclose(u, reference, rtol=0, atol=LONG_REL * np.abs(reference).max())
        assert ctrl.info.damped is damped
        A, _ = constraint_matrices(omega, phi, L)  # the structured path answered (no SVD fallback)
        assert motion_rows_pinv(A, L, ctrl.packed.index_b, ctrl.packed.index_a, threshold, 1e-2)[0]
        assert ctrl.info.sigma_min <= sigma_min * (1 + 1e-12)
        if damped:
            assert ctrl.info.sigma_min == pytest.approx(sigma_min, rel=1e-9)
            damped_cases.append(n)
    assert bool(damped_cases) is (n == 50 or (n == 30 and threshold > 1e-3))


@pytest.mark.parametrize("rows", [(2, 4, 5), (1,), (), (1, 2, 3, 4, 5), (1, 9)])
@pytest.mark.parametrize("threshold", [1e-3, 5e-2])
def test_eq11_composite_with_any_configuration_rows_equals_the_svd_formula(rows, threshold):
    """n = 9 with other configuration sets than the paper's (none, one, five, the last unit), undamped and with a
    threshold above sigma_min(B_m) (damped): u equals the SVD-built formula and the damped flag agrees."""
    rng = np.random.default_rng(len(rows))
    n = 9
    for _ in range(3):
        ctrl = build("composite", n, configuration_rows=rows, eps=0.05,
                     solve=SolveSettings(sigma_threshold=threshold, lambda_max=1e-2))
        omega, phi, gamma = state(rng, n)
        u = ctrl(0.0, omega, phi, gamma)
        reference, _, damped = composite_reference(ctrl, omega, phi)
        np.testing.assert_allclose(u, reference, rtol=0, atol=LONG_REL * np.abs(reference).max())
        assert ctrl.info.damped is damped
