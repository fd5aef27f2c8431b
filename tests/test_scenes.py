"""Scenes: obstacles kept away from the robot's bodies.  The exact clearances against closed
forms and Shapely, the planners' smooth form conservative against the exact one, plans
verified by the exact geometry, a collision named, bad scene files refused in one line."""

import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import yaml
from shapely.geometry import LineString, Point, Polygon

from workbench import load_problem, problem_from_dict, solve, controls
from workbench.inputs.errors import ProblemError
from workbench.problem.geometry import Hull, exact_clearance, smooth_clearance
from workbench.verification.verify import verify, violations

from conftest import ROOT

PARKING = ROOT / "problems" / "parking"


def _hull(points, radius=0.0):
    return Hull(tuple(ca.DM(p) for p in points), radius)


def _box(centre, heading, length, width):
    u = np.array([np.cos(heading), np.sin(heading)]) * length / 2
    n = np.array([-np.sin(heading), np.cos(heading)]) * width / 2
    c = np.asarray(centre, float)
    return _hull([c + u + n, c - u + n, c - u - n, c + u - n])


def _value(expr) -> float:
    return float(ca.evalf(ca.SX(expr)))


SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.mark.parametrize("point, radius, shape, expected", [
    ([0.5, 2.0], 0.0, [[0, 0], [1, 0]], 2.0),                  # above a segment's middle
    ([3.0, 4.0], 0.0, [[-5, 0], [0, 0]], 5.0),                 # beyond its end: 3-4-5
    ([3.0, 4.0], 0.5, [[-5, 0], [0, 0]], 4.5),                 # a circle of radius 0.5
    ([2.0, 0.5], 0.0, SQUARE, 1.0),                            # beside an edge
    ([2.0, 2.0], 0.0, SQUARE, np.sqrt(2.0)),                   # off a corner
    ([0.5, 0.25], 0.0, SQUARE, -0.25),                         # inside: minus the depth
    ([0.5, 0.5], 0.1, SQUARE, -0.6),                           # at the centre, inflated
])
def test_exact_clearance_of_a_point_against_closed_forms(point, radius, shape, expected):
    got = _value(exact_clearance(_hull([point], radius), _hull(shape)))
    assert got == pytest.approx(expected, abs=1e-14)


def test_exact_clearance_of_a_turned_box_against_closed_forms():
    """A box of 2 x 1 turned by 30 degrees about (1, 1): a point 0.7 beyond the middle of
    its long side, and one at distance (0.3, 0.4) off a corner in the box's axes (0.5)."""
    h = np.pi / 6
    u, n = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
    box = _box([1, 1], h, 2.0, 1.0)
    side = np.array([1, 1]) + (0.5 + 0.7) * n
    corner = np.array([1, 1]) + (1.0 + 0.3) * u + (0.5 + 0.4) * n
    assert _value(exact_clearance(_hull([side]), box)) == pytest.approx(0.7, abs=1e-14)
    assert _value(exact_clearance(_hull([corner], 0.1), box)) == pytest.approx(0.4, abs=1e-14)


def test_exact_clearance_of_a_capsule_from_a_sphere_in_space():
    """A link from the origin to (1, 0, 0) of radius 0.05 and a sphere of radius 0.2 at
    (0.5, 0.3, 0.4): distance 0.5 to the axis, clearance 0.25; past the end, at (2, 0, 0),
    1 - 0.25."""
    link = _hull([[0, 0, 0], [1, 0, 0]], 0.05)
    assert _value(exact_clearance(link, _hull([[0.5, 0.3, 0.4]], 0.2))) == \
        pytest.approx(0.25, abs=1e-14)
    assert _value(exact_clearance(link, _hull([[2, 0, 0]], 0.2))) == pytest.approx(0.75, abs=1e-14)


def _shapely(points):
    return Point(points[0]) if len(points) == 1 else LineString(points) if len(points) == 2 \
        else Polygon(points)


OBSTACLES = [([[0, 0], [1, 0], [1.3, 0.8], [0.2, 1.1]], 0.0),     # a convex quadrilateral
             ([[0.5, 0.5]], 0.3)]                                   # a circle


def _random_bodies(rng, count):
    """(kind, corners or ends (k, 2), radius, parameters) of random boxes, circles and
    capsules; parameters (cx, cy, a, b, c, radius): a box's heading, length, width, a
    capsule's other end (cx + a, cy + b)."""
    out = []
    for i in range(count):
        c, kind = rng.uniform(-1.0, 2.0, 2), i % 3
        if kind == 0:
            h, l, w = rng.uniform(0, 2 * np.pi), rng.uniform(0.1, 1.0), rng.uniform(0.1, 0.5)
            u = np.array([np.cos(h), np.sin(h)]) * l / 2
            n = np.array([-np.sin(h), np.cos(h)]) * w / 2
            out.append((kind, [c + u + n, c - u + n, c - u - n, c + u - n], 0.0,
                        [*c, h, l, w, 0.0]))
        elif kind == 1:
            r = rng.uniform(0.0, 0.3)
            out.append((kind, [c], r, [*c, 0, 0, 0, r]))
        else:
            d, r = rng.uniform(-0.6, 0.6, 2), rng.uniform(0.0, 0.2)
            out.append((kind, [c, c + d], r, [*c, *d, 0, r]))
    return out


def _clearance_functions():
    """kind -> Function(parameters) -> (exact, smooth) against each obstacle."""
    p = ca.SX.sym("p", 6)
    c, h, l, w = p[:2], p[2], p[3], p[4]
    u, n = ca.vertcat(ca.cos(h), ca.sin(h)) * l / 2, ca.vertcat(-ca.sin(h), ca.cos(h)) * w / 2
    bodies = [Hull((c + u + n, c - u + n, c - u - n, c + u - n)), Hull((c,), p[5]),
              Hull((c, c + p[2:4]), p[5])]
    out = []
    for body in bodies:
        rows = []
        for corners, r in OBSTACLES:
            obstacle = _hull(corners, r)
            rows += [exact_clearance(body, obstacle), smooth_clearance(body, obstacle)]
        out.append(ca.Function("clearance", [p], [ca.vertcat(*rows)]))
    return out


def test_exact_clearance_matches_shapely_and_the_smooth_form_is_conservative():
    """On 900 random bodies (boxes, circles, capsules) against a polygon and a circle: the
    exact clearance equals Shapely's distance minus the radii wherever the shapes are
    apart and is <= -radii where they meet; the smooth form is positive only where the
    exact one is (it never says free where the bodies collide), and the separating-axis
    form (a box or polygon involved) is below the exact clearance everywhere."""
    rng = np.random.default_rng(23)
    functions = _clearance_functions()
    checked = {"apart": 0, "touching": 0, "free_smooth": 0}
    for kind, points, radius, params in _random_bodies(rng, 900):
        values = np.array(functions[kind](params)).ravel()
        g_body = _shapely(points)
        for k, (corners, r) in enumerate(OBSTACLES):
            exact, smooth = values[2 * k], values[2 * k + 1]
            g_obs = _shapely(corners)
            if g_body.intersects(g_obs):
                checked["touching"] += 1
                assert exact <= 1e-12 - radius - r
            else:
                checked["apart"] += 1
                assert exact == pytest.approx(g_body.distance(g_obs) - radius - r, abs=1e-12)
            if smooth > 0:
                checked["free_smooth"] += 1
                assert exact > 0
            if len(points) > 2 or len(corners) > 2:          # the separating-axis form
                assert smooth <= exact + 1e-12
    assert min(checked.values()) > 50                   # every case was met often


def test_smooth_box_form_over_approximation_is_bounded():
    """Far from corners the separating-axis form loses only its soft bounds: a box of
    0.8 x 0.4 whose long side is 0.3 from a wall's edge has smooth clearance within
    ln(2 * 4)/400 + 2 ln(4)/400 of 0.3, and below it."""
    wall = _hull([[-3, -0.8], [3, -0.8], [3, -0.5], [-3, -0.5]])
    exact = _value(exact_clearance(_box([0, 0], 0.0, 0.8, 0.4), wall))
    smooth = _value(smooth_clearance(_box([0, 0], 0.0, 0.8, 0.4), wall))
    assert exact == pytest.approx(0.3, abs=1e-14)
    assert 0.3 - (np.log(8) + 2 * np.log(4)) / 400 <= smooth < 0.3


def _scene_problem(scene, model="kinematic_car", start=(0, 0, 0, 0), goal=(2, 0, 0, 0),
                   T=4.0, **extra):
    data = {"model": model, "horizon": T, "start": list(start), "goal": list(goal),
            "scene": scene, **extra}
    return problem_from_dict(data, base_dir=PARKING)


WALL = {"obstacles": [{"name": "wall", "polygon": [[1.2, -0.5], [1.6, -0.5], [1.6, 0.5],
                                                     [1.2, 0.5]]}]}


def test_a_control_that_drives_the_car_into_an_obstacle_is_flagged_with_its_name():
    """The car (box from 0.15 behind the rear axle to 0.65 ahead of it, 0.4 wide) driven
    straight at v = 0.5 for 4 s through a wall 0.4 thick (1.2 <= x <= 1.6): its front
    enters at t = 1.1; the overlap along x, min(front - 1.2, 1.6 - rear), is largest, 0.6,
    when front + rear = 2.8, rear axle at 1.15, t = 2.3.  Verification names wall/car with
    that depth and time; at t = 1 the clearance is the gap 1.2 - (x + 0.65)."""
    problem = _scene_problem(WALL)
    control = controls.piecewise_constant([0.0, 4.0], [[0.5, 0.0]])
    v = verify(problem, control)
    broken = violations(problem, v)
    assert [m["constraint"] for m in broken] == ["wall/car"]
    assert broken[0]["margin"] == pytest.approx(-0.6, abs=1e-8)
    assert broken[0]["time"] == pytest.approx(2.3, abs=1e-3)
    model = problem.model
    g = ca.Function("g", [model.q, model.u],
                    [problem.constraints.g(model, model.q, model.u, exact=True)])
    k = int(np.argmin(np.abs(v.t - 1.0)))
    assert float(g(v.q[k], [0.5, 0])[-1]) == pytest.approx(1.2 - (v.q[k, 0] + 0.65), abs=1e-12)


def test_a_body_clipping_a_post_fails_where_its_reference_point_passes():
    """The car drives along y = 0 past a post of radius 0.05 at (1, 0.22): 0.22 from the
    rear axle's path, so a keep-out circle of the path point passes (margin 0.22^2 -
    0.05^2), but the box's side (y = 0.2) passes 0.03 into the post."""
    post = {"obstacles": [{"name": "post", "circle": {"center": [1.0, 0.22], "radius": 0.05}}]}
    point = {"path": [{"name": "point", "circle": {"center": [1.0, 0.22], "radius": 0.05}}]}
    problem = _scene_problem(post, constraints=point)
    v = verify(problem, controls.piecewise_constant([0.0, 4.0], [[0.5, 0.0]]))
    margin = {m["constraint"]: m["margin"] for m in v.margins}
    assert margin["point"] == pytest.approx(0.22 ** 2 - 0.05 ** 2, abs=1e-9)
    assert margin["post/car"] == pytest.approx(0.22 - 0.2 - 0.05, abs=1e-9)
    assert [m["constraint"] for m in violations(problem, v)] == ["post/car"]


def test_a_unicycle_plan_through_three_obstacles_is_verified_by_the_exact_geometry():
    """ipopt plans the unicycle (a disc of radius 0.16) past two circles and a polygon; the
    verification's margins are positive and agree with Shapely on the re-simulated path."""
    scene = {"obstacles": [
        {"name": "a", "circle": {"center": [0.6, 0.0], "radius": 0.2}},
        {"name": "b", "circle": {"center": [1.4, 0.3], "radius": 0.2}},
        {"name": "c", "polygon": [[1.1, -0.6], [1.5, -0.6], [1.5, -0.15], [1.1, -0.15]]}]}
    problem = _scene_problem(scene, model="unicycle", start=(0, 0, 0), goal=(2, 0, 0), T=4.0,
                             solver={"name": "ipopt", "settings": {"N": 30}})
    result = solve(problem)
    assert result.success, result.message
    margins = {m["constraint"]: m["margin"] for m in result.verification.margins}
    assert set(margins) == {"a/base", "b/base", "c/base"}
    q = result.verification.q
    shapes = {"a": Point(0.6, 0.0).buffer(0.2, 256), "b": Point(1.4, 0.3).buffer(0.2, 256),
              "c": Polygon(scene["obstacles"][2]["polygon"])}
    for name, shape in shapes.items():
        sampled = min(shape.exterior.distance(Point(x, y)) for x, y in q[:, :2]) - 0.16
        assert margins[f"{name}/base"] >= -1e-6
        assert margins[f"{name}/base"] <= sampled + 1e-6      # the search finds the minimum
        assert margins[f"{name}/base"] == pytest.approx(sampled, abs=2e-3)


def test_parking_problems_read_with_their_scenes():
    """Every parking problem names a scene of three or more obstacles; start and goal are
    clear of them (exact clearance > 0)."""
    for path in sorted(PARKING.glob("*.yaml")):
        problem = load_problem(path)
        scene = [c for c in problem.constraints.path if c.obstacle is not None]
        assert len({c.obstacle.name for c in scene}) >= 3, path.name
        model = problem.model
        g = ca.Function("g", [model.q], [ca.vertcat(*[c.exact for c in scene])])
        for q in (problem.q0, problem.qd):
            assert float(np.min(np.array(g(q)))) > 0, path.name


def test_scene_obstacles_are_drawn_once_each_with_their_names():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from workbench.report.style import keep_out_zones
    problem = load_problem(PARKING / "trailer_parallel.yaml")      # 3 obstacles x 2 bodies
    fig, ax = plt.subplots()
    keep_out_zones(ax, problem, problem.model.roles["path"])
    assert len(ax.patches) == 3
    assert sorted(t.get_text() for t in ax.texts) == ["car_ahead", "car_behind", "kerb"]
    corners = ax.patches[0].get_xy()[:4]
    assert np.allclose(corners, [[-2.0, -0.4], [-1.2, -0.4], [-1.2, 0.0], [-2.0, 0.0]])
    plt.close(fig)


@pytest.mark.parametrize("scene, message", [
    ({"obstacles": [{"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]},
     "scene: obstacles[0].polygon: not a convex polygon"),
    ({"obstacles": [{"polygon": [[0, 0], [1, 0]]}]},
     "scene: obstacles[0].polygon: expected at least three corners"),
    ({"obstacles": [{"circle": {"center": [0, 0], "radius": -1}}]},
     "scene: obstacles[0].circle.radius"),
    ({"obstacles": [{"name": "a", "circle": {"center": [3, 3], "radius": 1}},
                    {"name": "a", "circle": {"center": [5, 3], "radius": 1}}]},
     "the name 'a' is used twice"),
    ({"obstacles": [{"circle": {"center": [3, 3], "radius": 1}},
                    {"sphere": {"center": [3, 3, 1], "radius": 1}}]}, "a scene is one or the"),
    ({"obstacles": [{"sphere": {"center": [3, 3, 1], "radius": 1}}]}, "is planar"),
    ({"obstacles": [{"box": {}}]}, "scene: obstacles[0].box: unknown key"),
    ({"obstacles": []}, "scene: obstacles: expected a list of obstacles"),
    ({"obstacle": []}, "scene.obstacle: unknown key; did you mean 'obstacles'?"),
    ({"obstacles": [{"circle": {"center": [3, 3], "radius": 1}}], "bodies": ["wheel"]},
     "has no body 'wheel' (it has: car)"),
    ("missing.yaml", "missing.yaml"),
])
def test_bad_scenes_are_refused_in_one_line(scene, message):
    with pytest.raises(ProblemError) as info:
        _scene_problem(scene)
    text = str(info.value)
    assert message in text and "\n" not in text


def test_a_bad_scene_file_exits_2_with_one_line(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "s.yaml").write_text("obstacles:\n  - {polygon: [[0, 0], [1, 1], "
                                                "[1, 0], [0, 1]]}\n")
    problem = yaml.safe_load((PARKING / "car_parallel.yaml").read_text())
    problem["scene"] = "scenes/s.yaml"
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(problem))
    run = subprocess.run([sys.executable, "-m", "workbench.cli", "solve", str(tmp_path / "p.yaml"),
                          "--out", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "s.yaml: obstacles[0].polygon: not a convex polygon" in lines[0]
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("bodies, message", [
    ({"car": {"cube": {}}}, "bodies.car: expected one of circle, sphere, capsule, box"),
    ({"car": {"box": {"center": [0, 0], "heading": 0, "length": 1}}},
     "bodies.car.box.width: missing"),
    ({"car": {"capsule": {"points": [[0, 0]], "radius": 0.1}}}, "the two ends of the segment"),
    ({"car": {"circle": {"center": ["x", "y"], "radius": "nope"}}}, "nope"),
    ({"car": {"circle": {"center": ["x", "y"], "radius": -0.1}}}, "give a positive radius"),
])
def test_bad_bodies_in_a_model_file_are_refused(tmp_path, bodies, message):
    data = yaml.safe_load((ROOT / "workbench" / "library" / "models" / "unicycle.yaml").read_text())
    data.pop("feedbacks")
    data["bodies"] = bodies
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ProblemError) as info:
        _scene_problem(WALL, model={"file": str(tmp_path / "m.yaml")}, start=(0, 0, 0),
                       goal=(1, 0, 0))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_model_without_bodies_keeps_its_path_point_out():
    """brockett declares no bodies: its path point (x, y) is kept out, as a point."""
    problem = _scene_problem({"obstacles": [{"name": "o", "circle": {"center": [5, 5],
                                                                      "radius": 1}}]},
                             model="brockett", start=(0, 0, 0), goal=(1, 0, 0))
    (c,) = problem.constraints.path
    assert c.name == "o/x/y"
    g = ca.Function("g", [problem.model.q], [c.exact])
    assert float(g([5, 2, 7])) == pytest.approx(2.0, abs=1e-14)


def test_a_spatial_scene_keeps_an_arms_end_effector_out_of_a_sphere():
    """space_arm3 declares no bodies: a spatial scene's sphere keeps its point in space
    out; the exact clearance is |p - c| - r where the keep-out sphere of the same centre
    and radius gives |p - c|^2 - r^2 (the same zone, both written independently)."""
    data = yaml.safe_load((ROOT / "problems" / "spatial" / "keep_out_arm3.yaml").read_text())
    centre, r = [0.456, 0.006, -0.064], 0.1
    data["scene"] = {"obstacles": [{"name": "antenna", "sphere": {"center": centre,
                                                                   "radius": r}}]}
    problem = problem_from_dict(data, base_dir=ROOT / "problems" / "spatial")
    old, new = problem.constraints.path
    assert new.name == "antenna/x_e/y_e/z_e"
    model = problem.model
    g = ca.Function("g", [model.q], [old.expr, new.exact, new.expr])
    rng = np.random.default_rng(4)
    joints = np.array([0, 0, 0, 0, 1, 1, 1])            # the arm's joints moved at random
    for q in [problem.q0, problem.qd] + [problem.q0 + rng.normal(0, 0.5, 7) * joints
                                          for _ in range(5)]:
        squared, exact, smooth = (float(x) for x in g(q))
        assert exact == pytest.approx(np.sqrt(squared + r ** 2) - r, abs=1e-12)
        assert smooth == pytest.approx(squared, abs=1e-12)


def test_capsule_links_in_space_against_a_sphere(tmp_path):
    """A model file whose link is a capsule from the origin to (cos a, sin a, b) of radius
    0.05, against a sphere of radius 0.2 at (2, 0, 0): at a = b = 0 the link's end is 1
    from the centre (clearance 0.75); at a = pi/2 the nearest point is the origin (2 -
    0.25)."""
    (tmp_path / "link.yaml").write_text(
        "name: link\nstates: [a, b]\ncontrols: [da, db]\n"
        "affine: {G: {da: [1, 0], db: [0, 1]}}\n"
        "bodies:\n  link: {capsule: {points: [[0, 0, 0], [cos(a), sin(a), b]], radius: 0.05}}\n")
    sphere = {"name": "s", "sphere": {"center": [2, 0, 0], "radius": 0.2}}
    problem = problem_from_dict({"model": {"file": "link.yaml"}, "horizon": 1, "start": [0, 0],
                                 "goal": [1, 0], "scene": {"obstacles": [sphere]}},
                                base_dir=tmp_path)
    (c,) = problem.constraints.path
    g = ca.Function("g", [problem.model.q], [c.exact, c.expr])
    assert float(g([0, 0])[0]) == pytest.approx(0.75, abs=1e-14)
    assert float(g([np.pi / 2, 0])[0]) == pytest.approx(1.75, abs=1e-14)
    assert float(g([np.pi / 2, 0])[1]) == pytest.approx(4 - 0.25 ** 2, abs=1e-14)


def test_capsule_against_capsule_matches_shapely_and_is_conservative():
    """Self-collision's pair form: 300 random capsules against a fixed one; the exact
    clearance is Shapely's distance between the segments minus the radii where they do not
    cross, at most minus the radii where they do; the smooth form is never positive where
    the exact one is not, and below it."""
    p = ca.SX.sym("p", 5)
    fixed = _hull([[0, 0], [1, 0.3]], 0.05)
    moving = Hull((p[:2], p[:2] + p[2:4]), p[4])
    fn = ca.Function("pair", [p], [exact_clearance(moving, fixed), smooth_clearance(moving, fixed)])
    rng = np.random.default_rng(5)
    crossing = 0
    for _ in range(300):
        a, d, r = rng.uniform(-0.5, 1.5, 2), rng.uniform(-0.8, 0.8, 2), rng.uniform(0, 0.1)
        exact, smooth = (float(x) for x in fn([*a, *d, r]))
        segment, other = LineString([a, a + d]), LineString([[0, 0], [1, 0.3]])
        if segment.intersects(other):
            crossing += 1
            assert exact <= 1e-12 - r - 0.05
        else:
            assert exact == pytest.approx(segment.distance(other) - r - 0.05, abs=1e-12)
        assert smooth <= exact + 1e-12
    assert crossing > 20


def test_self_collision_of_an_arms_links(tmp_path):
    """A planar three-link arm (links of length 1 as capsules of radius 0.05): folded at
    theta = (0, pi/2, pi/2) its third link runs parallel to the first at distance 1
    (clearance 0.9 = 1 - 2 * 0.05); other foldings below, one through the first link."""
    (tmp_path / "arm.yaml").write_text(
        "name: arm\nstates: [t1, t2, t3]\ncontrols: [dt1, dt2, dt3]\n"
        "affine: {G: {dt1: [1, 0, 0], dt2: [0, 1, 0], dt3: [0, 0, 1]}}\n"
        "named: {x1: cos(t1), y1: sin(t1), x2: x1 + cos(t1 + t2), y2: y1 + sin(t1 + t2),\n"
        "        x3: x2 + cos(t1 + t2 + t3), y3: y2 + sin(t1 + t2 + t3)}\n"
        "bodies:\n"
        "  link1: {capsule: {points: [[0, 0], [x1, y1]], radius: 0.05}}\n"
        "  link2: {capsule: {points: [[x1, y1], [x2, y2]], radius: 0.05}}\n"
        "  link3: {capsule: {points: [[x2, y2], [x3, y3]], radius: 0.05}}\n")
    problem = problem_from_dict({"model": {"file": "arm.yaml"}, "horizon": 1,
                                 "start": [0, 1, 1], "goal": [0, 1, 1.2],
                                 "scene": {"obstacles": [],
                                           "self_collision": [["link1", "link3"]]}},
                                base_dir=tmp_path)
    (c,) = problem.constraints.path
    assert c.name == "link1/link3" and c.obstacle is None
    g = ca.Function("g", [problem.model.q], [c.exact, c.expr])
    exact, smooth = (float(x) for x in g([0, np.pi / 2, np.pi / 2]))
    assert exact == pytest.approx(0.9, abs=1e-12) and 0 < smooth <= exact
    # theta = (0, 3 pi/4, pi/2): link3 from (1 - s, s), s = 1/sqrt 2, towards the origin's
    # side; its line passes 1 - s from the origin, the first link's end
    exact, smooth = (float(x) for x in g([0, 3 * np.pi / 4, np.pi / 2]))
    assert exact == pytest.approx(1 - 1 / np.sqrt(2) - 0.1, abs=1e-12) and smooth <= exact
    # theta3 = 3 pi/4: link3 points straight down from (1 - s, s), through the first link
    exact, smooth = (float(x) for x in g([0, 3 * np.pi / 4, 3 * np.pi / 4]))
    assert exact < -0.1 and smooth < 0
    with pytest.raises(ProblemError, match="has no body 'link4'"):
        problem_from_dict({"model": {"file": "arm.yaml"}, "horizon": 1, "start": [0, 1, 1],
                           "goal": [0, 1, 1.2], "scene": {"obstacles": [], "self_collision":
                                                          [["link1", "link4"]]}},
                          base_dir=tmp_path)


def test_figure_limits_hold_the_obstacles_near_the_motion():
    """scene_points: the parallel scene's corners (and none of a far kerb's length) for a
    motion in [-1, 1] x [0, 0.6]: clipped to that box widened by half its size."""
    from workbench.report.style import scene_points
    problem = load_problem(PARKING / "car_parallel.yaml")
    pts = scene_points(problem, [-1.0, 0.0], [1.0, 0.6])
    assert pts.shape == (2, 12)
    assert np.allclose(pts.min(axis=1), [-2.0, -0.3]) and np.allclose(pts.max(axis=1), [2.0, 0.0])
    assert any(np.allclose(p, [-1.2, -0.3]) for p in pts.T)      # car_behind's clipped corner
