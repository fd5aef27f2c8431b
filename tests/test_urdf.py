"""Free-floating planar robots from URDF: (21) out of the SRC's URDF (SymPy), the angular
momentum against Pinocchio's centroidal momentum, clear errors, and plans."""

import casadi as ca
import numpy as np
import pytest

from conftest import ROOT
from _t2_trig import vanishes_identically
from workbench.analysis.equivalence import sympy_symbols
from workbench.inputs.errors import InputError
from workbench.models import build_model, load_model
from workbench.models.urdf import load_urdf_model
from workbench.analysis.symbolic import to_sympy

ROBOTS = ROOT / "configs" / "robots"


def test_the_src_urdf_gives_exactly_21_as_derived_from_19():
    """f and G of the URDF model, its parameters renamed to the paper's, equal those of
    the library's SRC (the Lagrangian (19) with D, E, F of (20)): proved by SymPy with
    every parameter symbolic."""
    urdf, src = load_model(ROBOTS / "src.urdf", {"momentum": 0.02}), build_model("src_manipulator")
    assert urdf.state_names == src.state_names and urdf.control_names == src.control_names
    rename = {"m_base_link": "M", "I_base_link": "Ib", "m_link1": "m1", "cx_link1": "d1",
              "x_theta2": "l1", "m_link2": "m2", "cx_link2": "d2", "x_tool_joint": "l2", "p": "p"}
    assert set(rename) == set(urdf.parameter_values)
    for k, v in rename.items():                       # the URDF holds nhplan's defaults
        assert urdf.parameter_values[k] == src.parameter_values[v]
    old = ca.vertcat(*[urdf.params[i] for i in range(urdf.params.numel())])
    new = ca.vertcat(*[src.params[list(src.parameter_values).index(rename[k])]
                       for k in urdf.parameter_values])
    same = lambda e: ca.substitute(ca.substitute(e, old, new), urdf.q, src.q)  # noqa: E731
    numeric = lambda e: ca.substitute(e, src.params, ca.DM(list(src.parameter_values.values())))  # noqa: E731
    symbols = sympy_symbols(src, src.u)
    p = src.params[list(src.parameter_values).index("p")]

    def constraint(f, G):
        """The row A(q) of (21), A(q) q' = p, from phi' = f_1 + G_1 u = (p - A_theta u)/A_phi."""
        a_phi = p / f[0]
        return ca.horzcat(a_phi, -G[0, :] * a_phi)
    difference = to_sympy(constraint(same(urdf.f_sym), same(urdf.G_sym))
                          - constraint(src.f_sym, src.G_sym), symbols)
    assert all(vanishes_identically(e) for e in difference), difference
    fields = ca.Function("fg", [src.q], [numeric(same(urdf.f_sym) - src.f_sym),
                                         numeric(same(urdf.G_sym) - src.G_sym)])
    for q in np.random.default_rng(1).uniform(-3, 3, (5, 3)):     # hence the same f and G
        assert max(np.abs(np.array(d)).max() for d in fields(q)) < 1e-12
    tip = ca.Function("tip", [src.q], [numeric(same(urdf.outputs[k]) - src.outputs[k])
                                       for k in ("x_e", "y_e")])
    for q in np.random.default_rng(0).uniform(-3, 3, (5, 3)):        # the end effector too
        assert max(abs(float(d)) for d in tip(q)) < 1e-12


def test_the_identity_check_tells_zero_from_nonzero():
    """tests/_t2_trig.vanishes_identically, the proof above: identities of sums of angles
    and of rational functions hold, expressions that vanish at some angles only do not."""
    import sympy as sp
    a, b, m = sp.symbols("theta1 theta2 m", real=True)
    assert vanishes_identically(sp.sin(a + b) ** 2 + sp.cos(a + b) ** 2 - 1)
    assert vanishes_identically(m / (2 + sp.cos(a)) - m * (2 - sp.cos(a)) / (4 - sp.cos(a) ** 2))
    assert vanishes_identically(sp.cos(2 * a + b) - sp.cos(a) * sp.cos(a + b)
                                + sp.sin(a) * sp.sin(a + b))
    assert not vanishes_identically(sp.sin(a + b) - sp.sin(a) - sp.sin(b))
    assert not vanishes_identically(m * sp.sin(a) ** 2 - m * sp.cos(a) ** 2)


def test_the_three_link_urdf_is_the_library_model():
    urdf, lib = load_model(ROBOTS / "three_link.urdf", {"momentum": 0.02}), build_model("three_link")
    f1 = ca.Function("a", [urdf.q], [urdf.f, urdf.G, urdf.output_function(urdf.q)[0]])
    f2 = ca.Function("b", [lib.q], [lib.f, lib.G, lib.output_function(lib.q)[0]])
    for q in np.random.default_rng(1).uniform(-3, 3, (20, 4)):
        for a, b in zip(f1(q), f2(q)):
            assert np.allclose(np.array(a), np.array(b), rtol=0, atol=1e-12)


def random_urdf(rng, tree=False) -> str:
    """A planar robot with random masses, inertias, centre-of-mass offsets (in and out of
    the plane), joint origins with yaw, axes +z and -z, and optionally a second arm."""
    def inertial(m, c):
        i = rng.uniform(0.01, 0.5, 3)
        return (f"<inertial><origin xyz='{c[0]} {c[1]} {c[2]}' rpy='0 0 {rng.uniform(-1, 1)}'/>"
                f"<mass value='{m}'/><inertia ixx='{i[0]}' ixy='0' ixz='0' iyy='{i[1]}' iyz='0' "
                f"izz='{i[2]}'/></inertial>")
    links = [f"<link name='base'>{inertial(rng.uniform(20, 80), rng.uniform(-0.1, 0.1, 3))}</link>"]
    joints = []
    arms = [("a", 3), ("b", 2)] if tree else [("a", 3)]
    for arm, count in arms:
        parent = "base"
        for k in range(count):
            name = f"{arm}{k}"
            links.append(f"<link name='l{name}'>{inertial(rng.uniform(0.5, 5), rng.uniform(-0.3, 0.5, 3))}</link>")
            o = rng.uniform(-0.5, 0.5, 3)
            joints.append(f"<joint name='q{name}' type='revolute'><parent link='{parent}'/>"
                          f"<child link='l{name}'/><origin xyz='{o[0]} {o[1]} {o[2]}' "
                          f"rpy='0 0 {rng.uniform(-1, 1)}'/><axis xyz='0 0 {rng.choice([-1, 1])}'/>"
                          f"<limit lower='-3' upper='3' effort='1' velocity='1'/></joint>")
            parent = f"l{name}"
    return f"<?xml version='1.0'?><robot name='r'>{''.join(links)}{''.join(joints)}</robot>"


def pinocchio_momentum(text, model, q, dq):
    """Pinocchio's centroidal momentum of the floating-base model of ``text`` at the
    configuration q and velocities dq of nhplan's model (phi, joint angles), the base's
    linear velocity chosen so that the linear momentum vanishes: (angular z, linear)."""
    import pinocchio as pin
    pm = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    data = pm.createData()
    qp, vp = pin.neutral(pm), np.zeros(pm.nv)
    qp[3:7] = [0, 0, np.sin(q[0] / 2), np.cos(q[0] / 2)]
    vp[5] = dq[0]
    for i, name in enumerate(model.state_names[1:], start=1):
        j = pm.joints[pm.getJointId(name)]
        if j.nq == 2:                                   # continuous joint: (cos, sin)
            qp[j.idx_q:j.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
        else:
            qp[j.idx_q] = q[i]
        vp[j.idx_v] = dq[i]

    def h(v_lin):
        v = vp.copy()
        v[0:3] = v_lin
        hg = pin.computeCentroidalMomentum(pm, data, qp, v)
        return np.array(hg.angular), np.array(hg.linear)

    _, l0 = h(np.zeros(3))
    cols = np.column_stack([h(e)[1] - l0 for e in np.eye(3)])
    v_lin = np.linalg.lstsq(cols, -l0, rcond=None)[0]
    angular, linear = h(v_lin)
    return angular[2], linear


@pytest.mark.parametrize("case", ["three_link", "random chain", "random tree", "src"])
def test_angular_momentum_agrees_with_pinocchio(tmp_path, case):
    """For random configurations, joint rates and momenta p, the base rate nhplan's model
    gives (the constraint dL/dphi' = p) makes Pinocchio's centroidal angular momentum p."""
    rng = np.random.default_rng({"three_link": 1, "random chain": 2, "random tree": 3, "src": 4}[case])
    if case in ("three_link", "src"):
        path = ROBOTS / f"{case}.urdf"
        text = path.read_text()
        options = {"momentum": 0.02}
    else:
        text = random_urdf(rng, tree=case == "random tree")
        path = tmp_path / "robot.urdf"
        path.write_text(text)
        options = {"momentum": 0.02, "end_effector": "la2"}
    model = load_urdf_model(path, options)
    worst = 0.0
    for _ in range(25):
        p = rng.uniform(-1, 1)
        m = model.with_parameters({"p": p})
        q = rng.uniform(-np.pi, np.pi, m.n)
        u = rng.uniform(-2, 2, m.m)
        dq = np.array(m.dynamics(q, u)).ravel()
        assert np.allclose(dq[1:], u)                        # the joints are the controls
        angular, linear = pinocchio_momentum(text, m, q, dq)
        assert np.abs(linear).max() < 1e-10
        worst = max(worst, abs(angular - p))
    assert worst < 1e-10, worst


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace("type='revolute'", "type='prismatic'", 1), "a prismatic joint cannot be represented"),
    (lambda t: t.replace("<axis xyz='0 0 1'/>", "<axis xyz='0 1 0'/>", 1).replace("<axis xyz='0 0 -1'/>", "<axis xyz='0 1 0'/>", 1), "is not normal to the plane xy"),
    (lambda t: t.replace("rpy='0 0 0.5'", "rpy='0.3 0 0.5'", 1), "rotates out of the plane"),
    (lambda t: t.replace("<link name='la1'>", "<link name='la1'><!--", 1).replace("</inertial></link><link name='la2'>", "</inertial>--></link><link name='la2'>", 1), "no <inertial>"),
    (lambda t: t.replace("<parent link='la0'/>", "<parent link='nowhere'/>", 1), "are not both defined"),
    (lambda t: "<?xml version='1.0'?><!DOCTYPE r [<!ENTITY a 'aaaa'>]>" + t.split("?>", 1)[1], "DOCTYPE or ENTITY"),
    (lambda t: t[:len(t) // 2], "not a readable URDF"),
])
def test_urdfs_nhplan_cannot_represent_get_one_clear_line(tmp_path, change, message):
    text = ("<?xml version='1.0'?><robot name='r'>"
            "<link name='base'><inertial><mass value='50'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='2'/></inertial></link>"
            + "".join(f"<link name='la{k}'><inertial><origin xyz='0.2 0 0'/><mass value='2'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='0.1'/></inertial></link>"
                      for k in range(3))
            + "".join(f"<joint name='qa{k}' type='revolute'><parent link='{'base' if k == 0 else f'la{k - 1}'}'/><child link='la{k}'/>"
                      f"<origin xyz='0.4 0 0' rpy='0 0 {0.5 if k == 1 else 0}'/><axis xyz='0 0 1'/><limit lower='-3' upper='3' effort='1' velocity='1'/></joint>"
                      for k in range(3))
            + "</robot>")
    good = tmp_path / "good.urdf"
    good.write_text(text)
    assert load_urdf_model(good).n == 4                      # the unchanged file loads
    bad = tmp_path / "bad.urdf"
    bad.write_text(change(text))
    with pytest.raises(InputError, match=message) as err:
        load_urdf_model(bad)
    assert "\n" not in str(err.value)


def test_a_tree_needs_its_end_effector_named(tmp_path):
    path = tmp_path / "tree.urdf"
    path.write_text(random_urdf(np.random.default_rng(5), tree=True))
    with pytest.raises(InputError, match=r"the tree has 2 tips \(links 'la2', 'lb1'\); name "
                       r"the end effector's link with the option end_effector"):
        load_urdf_model(path)
    with pytest.raises(InputError, match="base: 'la0' is not the root"):
        load_urdf_model(path, {"base": "la0", "end_effector": "la2"})
    model = load_urdf_model(path, {"end_effector": "lb1"})
    assert model.n == 6 and set(model.drawing) == {"base", "arm1", "arm2"}


def test_a_problem_plans_the_three_link_urdf_with_ipopt_and_lji(tmp_path):
    """Both planners on 10 intervals (the shipped settings have 100), the LJI without the
    energy yardstick (a coarse ipopt run)."""
    from workbench import load_problem, solve
    problem = load_problem(ROOT / "problems" / "urdf_three_link.yaml")
    assert problem.model.n == 4
    for name in ("ipopt", "lji"):
        result = solve(problem, name, {"N": 10}, yardstick=False)
        assert result.success, result.message
        assert result.endpoint_error <= 1e-8
