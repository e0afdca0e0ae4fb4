"""The LAMMPS bridge: the deck writer (no LAMMPS needed) and comparisons that run `lmp` when installed.

Numbers are checked against formulas written here (restitution -> damping ratio, reduced masses,
LAMMPS' documented NULL defaults), not against the writer's own helpers."""
import math
import os

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Wall
from demlab.errors import SceneError
from demlab.export import lammps as L

needs_lmp = pytest.mark.skipif(L.lammps_available() is None,
                               reason="LAMMPS (lmp) is not installed: apt-get install -y lammps to run the comparisons")

KN = 1.0e5


def zeta(e):
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def deck(tmp_path, scene, **kw):
    paths = L.export_lammps(scene, str(tmp_path), **kw)
    return open(paths["input"]).read(), open(paths["data"]).read()


def lines_starting(text, prefix):
    return [ln for ln in text.splitlines() if ln.startswith(prefix)]


def floats(words):
    return [float(w) for w in words]


def box_scene(contact, walls=None, r=(0.5, 0.5, 0.5), **run):
    x = [[1.0 + 1.1 * k, 1.0] for k in range(len(r))]
    walls = walls if walls is not None else [Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((10.0, 0.0), (-1.0, 0.0)),
                                             Wall.line((0.0, 0.0), (0.0, 1.0))]
    return Scene(x=x, r=list(r), contact=contact, walls=walls,
                 run=Run(**dict(dict(gravity=(0.0, -10.0), dt=2.0e-4, steps=100, skin=0.3), **run)))


BENCH_LAW = dict(kn=KN, gamma_n_mass=200.0, kt=KN * 2.0 / 7.0, mu=0.5, gamma_t_mass=100.0)


# ---------------------------------------------------------------------- the deck, without LAMMPS
def test_deck_has_the_2d_disk_setup_and_run_settings(tmp_path):
    text, data = deck(tmp_path, box_scene(Contact(**BENCH_LAW)))
    for cmd in ("dimension 2", "atom_style sphere", "fix integrate all nve/sphere disc", "fix plane all enforce2d",
                "set type 1 density/disc 1.0", "timestep 0.0002", "neighbor 0.3 bin",
                "neigh_modify delay 0 every 1 check yes", "run 100", "comm_modify vel yes"):
        assert cmd in text, cmd
    assert "fix gravity all gravity 10.0 vector 0.0 -1.0 0.0" in text
    assert "dump traj all custom 100 traj.dump id x y vx vy omegaz radius" in text
    # enforce2d is the last force fix (after gravity and the walls)
    order = [ln.split()[1] for ln in lines_starting(text, "fix ")]
    assert order[-1] == "plane" and order.index("gravity") < order.index("wall0")
    # data file: id type diameter density x y z, diameters = 2 r
    atoms = data.split("Atoms # sphere")[1].split("Velocities")[0].split()
    rows = np.array(atoms, float).reshape(-1, 7)
    assert rows[:, 0].tolist() == [1, 2, 3] and np.allclose(rows[:, 2], 1.0) and np.allclose(rows[:, 4], [1.0, 2.1, 3.2])
    assert "3 atoms" in data and "1 atom types" in data


def test_mass_proportional_damping_maps_to_mass_velocity(tmp_path):
    text, _ = deck(tmp_path, box_scene(Contact(**BENCH_LAW)))
    (pc,) = lines_starting(text, "pair_coeff")
    w = pc.split()
    assert w[:4] == ["pair_coeff", "*", "*", "hooke"] and floats(w[4:6]) == [KN, 200.0]
    # granular's tangential dashpot is x_gammat * eta_n: 100 m* / (200 m*) = 0.5
    t = w.index("tangential")
    assert w[t + 1] == "linear_history" and floats(w[t + 2:t + 5]) == pytest.approx([KN * 2 / 7, 0.5, 0.5])
    assert w[-2:] == ["damping", "mass_velocity"]
    walls = lines_starting(text, "fix wall")
    assert [ln.split()[-3:] for ln in walls] == [["xplane", "0.0", "NULL"], ["xplane", "NULL", "10.0"],
                                                 ["yplane", "0.0", "NULL"]]


def test_hooke_style_is_the_peer_benchmark_law(tmp_path):
    """The benchmark peer (demlab.bench.LAMMPS_DECK): gran/hooke/history 1.0e5 NULL 200.0 NULL 0.5 1, where LAMMPS
    documents kt = NULL as 2/7 kn and gamma_t = NULL as gamma_n / 2; the export writes every number."""
    text, _ = deck(tmp_path, box_scene(Contact(**BENCH_LAW)), pair="hooke")
    (ps,) = lines_starting(text, "pair_style")
    w = ps.split()
    assert w[1] == "gran/hooke/history" and "NULL" not in w
    assert floats(w[2:8]) == pytest.approx([1.0e5, 2.0 / 7.0 * 1.0e5, 200.0, 0.5 * 200.0, 0.5, 1])
    for ln in lines_starting(text, "fix wall"):
        assert ln.split()[3:10] == ["wall/gran", "hooke/history"] + w[2:7]


def test_restitution_gives_per_type_damping_from_the_reduced_mass(tmp_path):
    e = 0.3
    r = (0.5, 0.25, 0.5)
    text, data = deck(tmp_path, box_scene(Contact(kn=KN, restitution=e), r=r))
    m = {1: math.pi * 0.25 ** 2, 2: math.pi * 0.5 ** 2}          # types sorted by radius
    coeffs = {tuple(map(int, ln.split()[1:3])): float(ln.split()[5]) for ln in lines_starting(text, "pair_coeff")}
    assert set(coeffs) == {(1, 1), (1, 2), (2, 2)}
    for (I, J), eta in coeffs.items():
        m_eff = m[I] * m[J] / (m[I] + m[J])
        assert eta == pytest.approx(2 * zeta(e) * math.sqrt(m_eff * KN), rel=1e-12)
    # against a wall m* = m_i: one wall fix per type and wall
    for T in (1, 2):
        (ln,) = [x for x in lines_starting(text, f"fix wall2_t{T} ")]
        assert ln.split()[2] == f"t{T}" and float(ln.split()[7]) == pytest.approx(2 * zeta(e) * math.sqrt(m[T] * KN))
    assert "damping velocity" in text and "group t2 type 2" in text
    types = np.array(data.split("Atoms # sphere")[1].split("Velocities")[0].split(), float).reshape(-1, 7)[:, 1]
    assert types.tolist() == [2, 1, 2]


def test_constant_gamma_n_is_one_type_with_damping_velocity(tmp_path):
    text, _ = deck(tmp_path, box_scene(Contact(kn=KN, gamma_n=3.0, kt=2e4, mu=0.4, gamma_t=1.5), r=(0.5, 0.3, 0.4)))
    (pc,) = lines_starting(text, "pair_coeff")
    w = pc.split()
    assert floats(w[4:6]) == [KN, 3.0] and w[-1] == "velocity"
    assert float(w[w.index("linear_history") + 2]) == pytest.approx(0.5)


def test_frictionless_and_rolling(tmp_path):
    text, _ = deck(tmp_path, box_scene(Contact(kn=KN, gamma_n_mass=50.0)))
    assert "tangential linear_nohistory 0.0 0.0" in text and "rolling" not in text
    # demlab's default k_r = k_t R*^2 is LAMMPS' k_roll = k_t for every pair (one type)
    text, _ = deck(tmp_path / "roll", box_scene(Contact(kn=KN, gamma_n_mass=50.0, kt=2e4, mu=0.5, mu_roll=0.1),
                                               r=(0.5, 0.3, 0.4)))
    (pc,) = lines_starting(text, "pair_coeff")
    w = pc.split()
    assert floats(w[w.index("sds") + 1:w.index("sds") + 4]) == [2e4, 0.0, 0.1]
    # an explicit k_r (moment per radian) is k_roll = k_r / R*^2, per pair of sizes
    text, _ = deck(tmp_path / "kr", box_scene(Contact(kn=KN, gamma_n_mass=50.0, kt=2e4, mu=0.5, mu_roll=0.1,
                                                      k_roll=7.0), r=(0.5, 0.25, 0.5)))
    for ln in lines_starting(text, "pair_coeff"):
        I, J = map(int, ln.split()[1:3])
        ri, rj = {1: 0.25, 2: 0.5}[I], {1: 0.25, 2: 0.5}[J]
        w = ln.split()
        assert float(w[w.index("sds") + 1]) == pytest.approx(7.0 / (ri * rj / (ri + rj)) ** 2)


def test_grain_by_grain_density_keeps_the_areal_mass(tmp_path):
    rho = np.array([1.0, 2.5, 0.7])
    s = box_scene(Contact(**BENCH_LAW))
    s = Scene(x=s.x, r=[0.5, 0.4, 0.3], density=rho, contact=s.contact, walls=s.walls, run=s.run)
    text, data = deck(tmp_path, s)
    assert "density/disc" not in text
    rows = np.array(data.split("Atoms # sphere")[1].split("Velocities")[0].split(), float).reshape(-1, 7)
    r = rows[:, 2] / 2
    # read_data's mass is 4/3 pi r^3 (density column): it must equal demlab's rho pi r^2
    assert 4.0 / 3.0 * math.pi * r ** 3 * rows[:, 3] == pytest.approx(rho * math.pi * r ** 2, rel=1e-14)


def test_fixed_grains_and_moving_walls(tmp_path):
    n = np.array([-math.sin(0.3), math.cos(0.3)])
    walls = [Wall.line((0.0, 0.0), (0.0, 1.0), velocity=(1.5, 0.0)),        # conveyor: shear
             Wall.line((0.0, -5.0), n),                                      # tilted: a region plane
             Wall.line((20.0, 0.0), (-1.0, 0.0), velocity=(-0.25, 0.0))]    # a piston: a moving region
    s = box_scene(Contact(**BENCH_LAW), walls=walls, r=(0.5,) * 6)
    s = Scene(x=s.x, r=s.r, fixed=[0, 1, 2, 4], contact=s.contact, walls=s.walls, run=s.run)
    text, _ = deck(tmp_path, s)
    assert "group fixed id 1:3 5" in text
    assert lines_starting(text, "fix wall0")[0].endswith("yplane 0.0 NULL shear x 1.5")
    assert f"region plane1 plane 0.0 -5.0 0.0 {float(n[0])!r} {float(n[1])!r} 0.0 side in units box" in text
    assert lines_starting(text, "fix wall1")[0].split()[3] == "wall/gran/region"
    assert "variable plane2_dx equal -0.25*time" in text and "move v_plane2_dx v_plane2_dy NULL" in text
    order = [ln.split()[1] for ln in lines_starting(text, "fix ")]
    assert order.index("freeze") == len(order) - 2 and order[-1] == "plane"


@pytest.mark.parametrize("bad, match", [
    (dict(walls=[Wall.line((0.0, 0.0), (0.0, 1.0)), Wall.segment((0.0, 5.0), (4.0, 6.0))]), r"walls\[1\]: a segment"),
    (dict(run=dict(integrator="explicit_euler")), r"run.integrator = 'explicit_euler'"),
    (dict(run=dict(integrator="symplectic_euler")), r"run.integrator"),
    (dict(contact=Contact(kn=KN, restitution=0.5), r=tuple(0.3 + 0.01 * k for k in range(20))),
     r"contact.restitution: .* 20 distinct"),
    (dict(contact=Contact(kn=KN, kt=2e4, mu=0.5, gamma_t=1.0)), r"elastic normal contact"),
    (dict(contact=Contact(kn=KN, gamma_n_mass=1.0, kt=2e4, mu=0.5, mu_roll=0.1), pair="hooke"), r"no rolling"),
    (dict(contact=Contact(kn=KN, restitution=0.5), r=(0.5, 0.4, 0.3), pair="hooke"), r"--pair granular"),
    (dict(run=dict(steps=None)), r"give steps or duration"),
])
def test_what_lammps_cannot_express_is_an_error(tmp_path, bad, match):
    bad = dict(bad)
    pair = bad.pop("pair", "granular")
    run = dict(gravity=(0.0, -10.0), dt=2.0e-4, steps=100, skin=0.3)
    run.update(bad.pop("run", {}))
    r = bad.pop("r", (0.5, 0.5, 0.5))
    x = [[1.0 + 1.1 * k, 1.0] for k in range(len(r))]
    scene = Scene(x=x, r=list(r), contact=bad.pop("contact", Contact(**BENCH_LAW)),
                  walls=bad.pop("walls", [Wall.line((0.0, 0.0), (0.0, 1.0))]), run=Run(**run))
    with pytest.raises(SceneError, match=match):
        L.export_lammps(scene, str(tmp_path), pair=pair)
    assert not os.path.exists(tmp_path / "in.lammps")


def test_read_lammps_dump_sorts_by_id_and_names_missing_columns(tmp_path):
    frame = ("ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS mm mm pp\n0 1\n0 1\n-0.5 0.5\n"
             "ITEM: ATOMS id radius x y vx vy omegaz\n3 0.3 3.0 0.3 -3 0 0.33\n1 0.1 1.0 0.1 -1 0 0.11\n"
             "2 0.2 2.0 0.2 -2 0 0.22\n")
    p = tmp_path / "traj.dump"
    p.write_text(frame.format(step=0) + frame.format(step=50))
    d = L.read_lammps_dump(str(p))
    assert d["step"].tolist() == [0, 50] and d["id"].tolist() == [1, 2, 3]
    assert d["x"].shape == (2, 3, 2) and d["x"][1, :, 0].tolist() == [1.0, 2.0, 3.0]
    assert d["v"][0, :, 0].tolist() == [-1.0, -2.0, -3.0] and d["omega"][0].tolist() == [0.11, 0.22, 0.33]
    assert d["r"].tolist() == [0.1, 0.2, 0.3]
    p.write_text(frame.format(step=0).replace(" omegaz", "").replace(" 0.33\n", "\n"))
    with pytest.raises(SceneError, match="omegaz"):
        L.read_lammps_dump(str(p))


def test_cli_export_writes_a_deck(tmp_path, capsys):
    s = box_scene(Contact(**BENCH_LAW))
    s.save(tmp_path / "scene.toml")
    from demlab.cli import main
    assert main(["export-lammps", str(tmp_path / "scene.toml"), str(tmp_path / "out")]) == 0
    assert "3 disks" in capsys.readouterr().out
    assert (tmp_path / "out" / "in.lammps").exists() and (tmp_path / "out" / "scene.data").exists()


# ---------------------------------------------------------------------- running LAMMPS
@pytest.fixture(scope="module")
def reference_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("lammps_ref")
    dirs = L.export_reference(str(out), ["impact", "wall_bounce", "incline_roll", "incline_slide"])
    return {os.path.basename(d): L.compare(d, verbose=False) for d in dirs}


@needs_lmp
@pytest.mark.parametrize("case", ["impact", "wall_bounce", "incline_roll", "incline_slide"])
def test_reference_cases_agree_within_one_percent(reference_results, case):
    res = reference_results[case]
    assert res["rows"]
    for row in res["rows"]:
        assert row["ok"], row
        # and each code matches the analytic value (restitution e, a = 2/3 g sin for rolling, ...)
        for code in ("demlab", "lammps"):
            assert row[code] == pytest.approx(row["expected"], rel=0.01), (code, row)


def test_the_deck_takes_the_time_step_demlab_takes(tmp_path):
    """dt_factor x the critical estimate: the deck's timestep is the one Simulation chooses."""
    from demlab import Simulation
    scene, _ = L.reference_cases(["impact"])["impact"]
    text, _ = deck(tmp_path, scene)
    (ts,) = lines_starting(text, "timestep")
    with Simulation(scene) as sim:
        assert float(ts.split()[1]) == sim.dt


def _single_disk_case(name, walls, x0, gravity, duration, checks, mu=0.5):
    law = dict(kn=KN, restitution=0.5, kt=KN * 2.0 / 7.0, mu=mu, gamma_t_mass=100.0)
    return Scene(x=[x0], r=[0.5], contact=Contact(**law), walls=walls,
                 run=Run(gravity=gravity, dt_factor=0.02, duration=duration, output_every=10 ** 6), name=name), checks


@needs_lmp
def test_tilted_wall_conveyor_and_piston_agree(tmp_path):
    """The LAMMPS walls that are not plain xplane/yplane: a region plane (tilted), shear (a conveyor),
    a region that moves along its normal (a piston)."""
    th, g, r = math.radians(20.0), 10.0, 0.5
    m = math.pi * r * r
    n = np.array([-math.sin(th), math.cos(th)])
    sink = m * g * math.cos(th) / KN
    a_roll = 2.0 / 3.0 * g * math.sin(th)
    # the conveyor (belt at 1.0, mu_c): slides with a = mu g, omega r = 2 mu g t until v + omega r = 1
    # at t_s = 1 / (3 mu g), then rolls on at v = 1/3, omega = 2/3 / r with no force
    mu_c = 0.2
    t_s = 1.0 / (3.0 * mu_c * g)
    cases = [
        _single_disk_case("tilted_wall", [Wall.line((0.0, 0.0), n)], n * (r - sink), (0.0, -g), 0.5,
                          [dict(name="distance", kind="displacement", direction=[-math.cos(th), -math.sin(th)],
                                expected=0.5 * a_roll * 0.25, tol=0.01),
                           dict(name="omega", kind="omega", expected=a_roll * 0.5 / r, tol=0.01)]),
        _single_disk_case("conveyor", [Wall.line((0.0, 0.0), (0.0, 1.0), velocity=(1.0, 0.0))], (0.0, r - m * g / KN),
                          (0.0, -g), 0.3, [dict(name="distance", kind="displacement", direction=[1, 0], tol=0.01,
                                                expected=0.5 * mu_c * g * t_s ** 2 + (0.3 - t_s) / 3.0),
                                           dict(name="omega", kind="omega", tol=0.01, expected=2.0 / 3.0 / r)], mu=mu_c),
        _single_disk_case("piston", [Wall.line((0.0, 0.0), (0.0, 1.0), velocity=(0.0, 0.5))], (0.0, 0.6), (0.0, -g), 0.15,
                          [dict(name="height", kind="position", direction=[0, 1], tol=0.01),
                           dict(name="velocity after the bounce", kind="velocity", direction=[0, 1], tol=0.01)]),
    ]
    for scene, checks in cases:
        d = str(tmp_path / scene.name)
        L.export_lammps(scene, d, checks=checks)
        res = L.compare(d, verbose=False)
        for row in res["rows"]:
            assert row["ok"], row
            if row["expected"] is not None:
                assert row["lammps"] == pytest.approx(row["expected"], rel=0.01)


@needs_lmp
def test_gran_hooke_deck_runs_the_same_physics(tmp_path):
    scene, checks = L.reference_cases(["incline_slide"])["incline_slide"]
    L.export_lammps(scene, str(tmp_path), pair="hooke", checks=checks)
    text = open(tmp_path / "in.lammps").read()
    assert "pair_style gran/hooke/history" in text
    res = L.compare(str(tmp_path), verbose=False)
    assert all(row["ok"] for row in res["rows"]), res["rows"]


@needs_lmp
@pytest.mark.slow
def test_settled_packing_fraction_and_coordination(tmp_path):
    pytest.importorskip("scipy")
    try:
        dirs = L.export_reference(str(tmp_path), ["packing"])
    except FileNotFoundError as exc:
        pytest.skip(f"the benchmark packing is not here: {exc}")
    res = L.compare(dirs[0], verbose=False)
    phi, z = res["rows"]
    assert phi["ok"] and z["ok"], res["rows"]
    assert 0.78 < phi["demlab"] < 0.88 and 3.0 < z["demlab"] < 4.5      # a dense frictional 2D packing
