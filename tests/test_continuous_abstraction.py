"""The continuous game's abstraction: its geometric claims, sampled, and its solver against an explicit one."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from continuous_explicit import box_box_gap, box_point_dist, box_vertices, solve_explicit
from shapely.geometry import LineString, Point
from shapely.geometry import box as sbox

from reachavoid.continuous.model.geometry import defender_move_ok, obstacle_union
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.abstraction import build_abstraction
from reachavoid.continuous.solve.game import pack, shift_bits, solve, unpack

OPEN = dict(domain=(0.0, 0.0, 6.0, 4.0), target=(4.0, 2.5), target_radius=0.2, capture_radius=0.9,
            attacker=(0.5, 0.5), defender=(5.5, 0.5))
WALL = dict(domain=[(0.0, 0.0), (8.0, 0.0), (8.0, 5.0), (3.0, 8.0), (0.0, 6.0)],
            obstacles=[[(2.0, 2.0), (5.0, 2.0), (5.0, 2.6), (2.6, 2.6), (2.6, 4.0), (2.0, 4.0)]],
            target=[(5.5, 3.0), (6.5, 3.2), (6.0, 4.0)], capture_radius=1.1,
            attacker=(1.0, 1.0), defender=(3.0, 5.0))
CASES = {
    "open": ContinuousScenario(**OPEN, resolution=12, defender_speed=1.25),
    "open_slow": ContinuousScenario(**OPEN, resolution=10, defender_speed=0.8, cells_per_period=3.0),
    "wall": ContinuousScenario(**WALL, resolution=11, tau=0.7),
    "block": ContinuousScenario(domain=(0.0, 0.0, 6.0, 4.0), obstacles=[[(2.5, 1.0), (3.5, 1.0), (3.5, 3.0), (2.5, 3.0)]],
                                target=(4.5, 2.0), target_radius=0.2, capture_radius=0.8, attacker=(0.5, 0.5),
                                defender=(1.5, 2.0), resolution=12, cells_per_period=3.0, defender_speed=1.25),
}


def test_bit_shift_and_pack_roundtrip() -> None:
    rng = np.random.default_rng(1)
    bits = rng.random((3, 200)) < 0.5
    words = pack(bits)
    assert np.array_equal(unpack(words, 200), bits)
    for s in (-130, -64, -7, 0, 5, 64, 71, 199, 250):
        want = np.zeros_like(bits)
        for k in range(200):
            if 0 <= k + s < 200:
                want[:, k] = bits[:, k + s]
        assert np.array_equal(unpack(shift_bits(words, s), 200), want), s


def _explicit_game(ab):
    """post_a, post_d, goal, safe from the docs' definitions, computed here from the boxes."""
    sc, g = ab.scenario, ab.grid
    h, tau = g.h, ab.tau
    xs, ys = zip(*sc.domain)
    eps = 1e-9 * max(max(xs) - min(xs), max(ys) - min(ys))  # the documented safety margin
    a_cells = np.nonzero(g.attacker)[0]
    d_cells = np.nonzero(g.defender)[0]
    ia = {c: k for k, c in enumerate(a_cells)}
    idd = {c: k for k, c in enumerate(d_cells)}
    squares = [(g.x0 + (c % g.nx) * h, g.y0 + (c // g.nx) * h,
                g.x0 + (c % g.nx + 1) * h, g.y0 + (c // g.nx + 1) * h) for c in range(g.size)]
    post_a = [[ia[b] for b in a_cells if box_box_gap(squares[a], squares[b]) <= sc.attacker_speed * tau + eps]
              for a in a_cells]
    flat = ab.moves[:, 0] * g.nx + ab.moves[:, 1]
    post_d = [[idd[d + f] for f, m in zip(flat, ab.move_mask) if m[d]] for d in d_cells]
    if sc.target_is_polygon:
        region = shapely.Polygon(sc.target)
        centre = ab.guard.centre
        rho = max(np.hypot(x - centre[0], y - centre[1]) for x, y in sc.target)
        tdist = [region.distance(sbox(*g.boxes[a])) for a in a_cells]
    else:
        centre, rho = sc.target, sc.target_radius
        tdist = [max(box_point_dist(g.boxes[a], centre) - rho, 0.0) for a in a_cells]
    obs = obstacle_union(sc)
    safe = np.array([t > sc.attacker_speed * tau + eps for t in tdist])
    goal = np.zeros((len(a_cells), len(d_cells)), bool)
    for kd, d in enumerate(d_cells):
        dv = box_vertices(g.boxes[d])
        far = max(np.hypot(x - centre[0], y - centre[1]) for x, y in dv)
        clear = obs is None or not shapely.MultiPoint(dv + [centre]).convex_hull.relate_pattern(obs, "T********")
        for ka, a in enumerate(a_cells):
            av = box_vertices(g.boxes[a])
            cap = max(np.hypot(p[0] - q[0], p[1] - q[1]) for p in av for q in dv) <= sc.capture_radius - eps
            guard = clear and rho <= sc.capture_radius and \
                max(far - (sc.capture_radius - rho), 0.0) / sc.defender_speed \
                <= tdist[ka] / sc.attacker_speed - eps / min(sc.attacker_speed, sc.defender_speed)
            goal[ka, kd] = cap or guard
    return a_cells, d_cells, post_a, post_d, goal, safe


@pytest.mark.parametrize("name", sorted(CASES))
def test_solver_matches_the_explicit_solver(name: str) -> None:
    ab = build_abstraction(CASES[name])
    a_cells, d_cells, post_a, post_d, goal, safe = _explicit_game(ab)
    want = solve_explicit(len(a_cells), len(d_cells), post_a, post_d, goal, safe)
    got = unpack(solve(ab).win, ab.grid.size)[np.ix_(a_cells, d_cells)]
    assert 0 < want.sum() < want.size  # a non-trivial game
    assert np.array_equal(got, want)


@pytest.mark.parametrize("name", sorted(CASES))
def test_defender_moves_are_feasible_from_every_point(name: str) -> None:
    """Every legal move: from sampled points of D (vertices included) the segment to C is short and free."""
    sc = CASES[name]
    ab = build_abstraction(sc)
    g = ab.grid
    obs = obstacle_union(sc)
    free = shapely.Polygon(sc.domain) if obs is None else shapely.Polygon(sc.domain).difference(obs)
    rng = np.random.default_rng(2)
    flat = ab.moves[:, 0] * g.nx + ab.moves[:, 1]
    reach = sc.defender_speed * ab.tau
    for k in rng.choice(len(ab.moves), size=min(12, len(ab.moves)), replace=False):
        for d in rng.choice(np.nonzero(ab.move_mask[k])[0], size=5):
            b, c = g.boxes[d], g.boxes[d + flat[k]]
            assert defender_move_ok(b, c, sc.defender_speed, ab.tau, sc.obstacles)
            pts = box_vertices(b) + [tuple(rng.uniform(b[:2], b[2:])) for _ in range(20)]
            for p in pts:
                q = (min(max(p[0], c[0]), c[2]), min(max(p[1], c[1]), c[3]))
                assert np.hypot(p[0] - q[0], p[1] - q[1]) <= reach + 1e-12
                seg = LineString([p, q]) if p != q else Point(p)
                assert free.covers(seg)


def test_a_move_through_an_obstacle_or_too_far_is_refused() -> None:
    sc = CASES["wall"]
    obs = obstacle_union(sc)
    assert not defender_move_ok((2.2, 1.5, 2.4, 1.7), (2.2, 2.7, 2.4, 2.9), 1.0, 5.0, obs)  # through the wall
    assert defender_move_ok((2.2, 1.5, 2.4, 1.7), (1.6, 1.5, 1.8, 1.7), 1.0, 1.0, obs)
    assert not defender_move_ok((0.0, 0.0, 1.0, 1.0), (1.0, 1.0, 2.0, 2.0), 1.0, 1.4, None)  # corner needs sqrt 2
    assert defender_move_ok((0.0, 0.0, 1.0, 1.0), (1.0, 1.0, 2.0, 2.0), 1.0, 1.42, None)


@pytest.mark.parametrize("name", sorted(CASES))
def test_attacker_successors_are_outer(name: str) -> None:
    """A free point reached within tau from a point of A lies only in cells of PostA(A)."""
    sc = CASES[name]
    ab = build_abstraction(sc)
    g = ab.grid
    rng = np.random.default_rng(3)
    stencil = {tuple(o) for o in ab.stencil.tolist()}
    a_cells = np.nonzero(g.attacker)[0]
    from reachavoid.continuous.model.geometry import in_free_space

    n = 4000
    a = rng.choice(a_cells, n)
    b = g.boxes[a]
    p = rng.uniform(b[:, :2], b[:, 2:])
    ang = rng.uniform(0, 2 * np.pi, n)
    length = sc.attacker_speed * ab.tau * np.where(rng.random(n) < 0.5, 1.0, rng.random(n))
    q = p + length[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
    keep = in_free_space(sc, q[:, 0], q[:, 1]) & in_free_space(sc, p[:, 0], p[:, 1])
    assert keep.sum() > n / 3
    covered = np.zeros(n, bool)
    for cells in g.cells_containing(q[:, 0], q[:, 1]):
        for k in np.nonzero(keep & (cells >= 0))[0]:
            c = int(cells[k])
            if g.attacker[c]:
                covered[k] = True
                off = (c // g.nx - a[k] // g.nx, c % g.nx - a[k] % g.nx)
                assert off in stencil, (a[k], c)
    assert covered[keep].all()  # every free point lies in some attacker cell


@pytest.mark.parametrize("name", sorted(CASES))
def test_terminal_and_safe_sets_hold_at_sampled_points(name: str) -> None:
    sc = CASES[name]
    ab = build_abstraction(sc)
    g = ab.grid
    rng = np.random.default_rng(4)
    tshape = shapely.Polygon(sc.target) if sc.target_is_polygon else Point(sc.target).buffer(sc.target_radius, 256)
    for a in rng.choice(np.nonzero(g.attacker & ~ab.touch)[0], 30):
        for p in rng.uniform(g.boxes[a, :2], g.boxes[a, 2:], (20, 2)):
            assert tshape.distance(Point(p)) > sc.attacker_speed * ab.tau
    rows = np.nonzero(g.attacker)[0]
    term = ab.terminal_rows(rows)
    cap = ab.capture_rows(rows)
    ka, kd = np.nonzero(term)
    pick = rng.choice(len(ka), size=min(300, len(ka)), replace=False)
    c = np.array(ab.guard.centre)
    for i in pick:
        a, d = rows[ka[i]], kd[i]
        pa = rng.uniform(g.boxes[a, :2], g.boxes[a, 2:], (10, 2))
        pd = rng.uniform(g.boxes[d, :2], g.boxes[d, 2:], (10, 2))
        if cap[ka[i], d]:
            assert (np.linalg.norm(pa - pd, axis=1) <= sc.capture_radius).all()
        else:  # the guard lemma's inequality at the points
            td = np.maximum(np.linalg.norm(pd - c, axis=1) - (sc.capture_radius - ab.guard.rho), 0) / sc.defender_speed
            ta = np.array([tshape.distance(Point(x)) for x in pa]) / sc.attacker_speed
            assert (td <= ta + 1e-6).all()


@pytest.mark.parametrize("name", sorted(CASES))
def test_planned_dilation_equals_the_plain_one(name: str) -> None:
    from reachavoid.continuous.solve.game import dilate, dilate_planned, dilation_plan

    ab = build_abstraction(CASES[name])
    g = ab.grid
    plan = dilation_plan(ab)
    rng = np.random.default_rng(5)
    z = pack(rng.random((40, g.size)) < 0.6)
    want = dilate(z, ab.moves[:, 0] * g.nx + ab.moves[:, 1], pack(ab.move_mask))
    assert np.array_equal(dilate_planned(z, plan), want)


@pytest.mark.parametrize("moore", [True, False])
@pytest.mark.slow
def test_solver_matches_omegas_generic_moore_solver(moore: bool) -> None:
    """The same finite game in omega (a Moore system, aut.moore = True), solved by gr1.solve_streett_game.

    Variables: attacker cell a (environment), defender cell d and a latch w of the
    terminal set (system); the system must keep w or G(a, d) or not touch(a), and
    w' <-> (w or G(a, d)). Its winning states with w = 0 are W.
    """
    from omega.games import gr1
    from omega.symbolic import temporal as trl

    ab = build_abstraction(CASES["block"])
    a_cells, d_cells, post_a, post_d, goal, safe = _explicit_game(ab)
    na, nd = len(a_cells), len(d_cells)
    aut = trl.Automaton()
    aut.declare_variables(a=(0, na - 1), d=(0, nd - 1), w=(0, 1))
    aut.varlist["env"] = ["a"]
    aut.varlist["sys"] = ["d", "w"]

    def any_of(pairs, x, y):
        u = aut.false
        for i, js in pairs:
            if js:
                u |= aut.add_expr(f"{x} = {i}") & aut.add_expr(" \\/ ".join(f"{y}' = {j}" for j in js))
        return u

    g = aut.false
    for i in range(na):
        js = np.nonzero(goal[i])[0]
        if js.size:
            g |= aut.add_expr(f"a = {i}") & aut.add_expr(" \\/ ".join(f"d = {j}" for j in js))
    touch = aut.false
    for i in np.nonzero(~safe)[0]:
        touch |= aut.add_expr(f"a = {i}")
    w0, w1 = aut.add_expr("w = 0"), aut.add_expr("w' = 1")
    aut.init["env"] = aut.true
    aut.init["sys"] = aut.true
    aut.action["env"] = any_of(enumerate(post_a), "a", "a")
    inv = ~w0 | g | ~touch
    latch = aut.bdd.apply("<=>", w1, ~w0 | g)
    aut.action["sys"] = any_of(enumerate(post_d), "d", "d") & latch & inv
    aut.win["<>[]"] = [aut.false]
    aut.win["[]<>"] = [aut.true]
    aut.moore = moore
    aut.plus_one = True
    z, _, _ = gr1.solve_streett_game(aut)
    got = np.zeros((na, nd), bool)
    for assignment in aut.pick_iter(z & w0, care_vars=["a", "d"]):
        if assignment["a"] < na and assignment["d"] < nd:
            got[assignment["a"], assignment["d"]] = True
    want = unpack(solve(ab).win, ab.grid.size)[np.ix_(a_cells, d_cells)]
    assert 0 < want.sum() < want.size and (want & ~goal).any()  # the game adds to the terminal set
    if moore:
        assert np.array_equal(got, want)
    else:
        assert (got >= want).all() and (got & ~want).any()
