"""`demlab report --quick`: the suite runs, writes its JSON and figure, and its numbers agree with
closed-form references (leapfrog's own discrete solution of the spring, Euler's free-fall sum)."""
import json
import math

import numpy as np
import pytest

from demlab import report


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    js = out / "records.json"
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = report.main(["--quick", "--out", str(out), "--json", str(js)])
    assert rc == 0
    records = json.loads(js.read_text())
    return dict(out=out, records=records, text=buf.getvalue())


def _series(records, case, integrator="leapfrog", precision="f64"):
    rows = [r for r in records if r["case"] == case and r["integrator"] == integrator and r["precision"] == precision]
    return sorted(rows, key=lambda r: r["dt"])


def test_json_records_have_the_fields(quick):
    recs = quick["records"]
    for key in ("case", "integrator", "broadphase", "precision", "dt", "error", "wall_s"):
        assert all(key in r for r in recs), key
    cases = {r["case"] for r in recs}
    assert {"free_fall", "spring", "restitution", "contact_time", "oblique", "incline_roll", "incline_slide"} <= cases
    assert all(r["wall_s"] > 0 and math.isfinite(r["error"]) for r in recs)


def test_figure_is_a_png(quick):
    from PIL import Image
    png = quick["out"] / "error_vs_runtime.png"
    with Image.open(png) as im:
        assert im.format == "PNG"
        assert im.size[0] > 800 and im.size[1] > 600


def test_table_printed_with_orders(quick):
    text = quick["text"]
    assert "steps/s" in text and "order" in text
    assert "exact (round-off)" in text


def test_free_fall_leapfrog_exact_and_euler_first_order(quick):
    lf = _series(quick["records"], "free_fall")
    assert lf and all(r["error"] < 1e-13 for r in lf)
    # symplectic Euler: x_N = -g dt^2 N (N + 1) / 2, a relative error of exactly 1 / N = dt / T
    se = _series(quick["records"], "free_fall", "symplectic_euler")
    for r in se:
        assert r["error"] == pytest.approx(r["dt"] / 1.0, rel=1e-9)


def test_spring_is_leapfrogs_discrete_solution_and_second_order(quick):
    """The leapfrog solution of x'' = -w^2 x from rest at x_0 = -A with v_1/2 = a_0 dt / 2 is
    x_k = -A cos(k theta), cos(theta) = 1 - (w dt)^2 / 2; whole-step v_k = (x_{k+1} - x_{k-1}) / (2 dt).
    The engine's error against the cosine must be that solution's error, to round-off."""
    m = math.pi * 0.25
    w = math.sqrt(report.SPRING_KN / m)
    A = 0.5 * m * report.G / report.SPRING_KN
    rows = _series(quick["records"], "spring")
    assert len(rows) >= 4
    for r in rows:
        dt, k = r["dt"], r["steps"]
        theta = math.acos(1.0 - 0.5 * (w * dt) ** 2)
        xk = -A * math.cos(k * theta)
        vk = A * (math.cos((k - 1) * theta) - math.cos((k + 1) * theta)) / (2 * dt)
        t = k * dt
        err = math.hypot(xk + A * math.cos(w * t), (vk - A * w * math.sin(w * t)) / w) / A
        assert r["error"] == pytest.approx(err, rel=1e-5, abs=1e-9)
    errs = np.array([r["error"] for r in rows])
    dts = np.array([r["dt"] for r in rows])
    slope = np.polyfit(np.log(dts[:-1]), np.log(errs[:-1]), 1)[0]
    assert 1.9 < slope < 2.1


def test_restitution_and_contact_time_close_to_the_formulas(quick):
    """e and t_c = pi / (omega_0 sqrt(1 - zeta^2)) at the finest dt; the table says contact
    resolution limits the restitution's convergence."""
    rest = _series(quick["records"], "restitution")
    tc = _series(quick["records"], "contact_time")
    assert rest[0]["error"] < 0.03
    assert tc[0]["error"] < 1e-3
    line = [ln for ln in quick["text"].splitlines() if ln.startswith("| restitution | leapfrog")][0]
    assert "contact resolution" in line


def test_oblique_and_incline_against_rigid_body_results(quick):
    ob = _series(quick["records"], "oblique")
    assert ob[0]["error"] < 1e-3
    # rolling: a = 2/3 g sin(theta) to 1e-3; sliding: g (sin - mu cos) to 1 % (the start transient)
    assert _series(quick["records"], "incline_roll")[0]["error"] < 1e-3
    assert _series(quick["records"], "incline_slide")[0]["error"] < 1e-2


def test_rsa_fraction_approaches_0547(quick):
    rsa = sorted([r for r in quick["records"] if r["case"] == "rsa"], key=lambda r: r["dt"])
    if not rsa:
        pytest.skip("demlab.packing not available: the rsa case is skipped by the report")
    # the largest box: within 3 % of 0.547, and the error falls as the box grows
    assert rsa[0]["error"] < 0.03
    assert rsa[0]["error"] < rsa[-1]["error"]


def test_orders_fit():
    recs = [report.Record("x", "leapfrog", "grid", "f64", dt, 3.0 * dt ** 2, 1.0, 1) for dt in (0.1, 0.05, 0.025)]
    slope, fine = report.orders(recs)[("x", "leapfrog", "grid", "f64")]
    assert slope == pytest.approx(2.0) and fine == pytest.approx(2.0)
    exact = [report.Record("y", "leapfrog", "grid", "f64", dt, 1e-16, 1.0, 1) for dt in (0.1, 0.05)]
    assert report.orders(exact)[("y", "leapfrog", "grid", "f64")][0] == "exact"
