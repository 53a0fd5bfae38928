"""pytest tests of the Python package: every function, with good and bad input (bad input must
raise a Python exception, never crash the interpreter)."""

import pathlib

import numpy as np
import pytest

import mtlc

ROOT = pathlib.Path(__file__).resolve().parents[2]
MONITOR = ROOT / "specs" / "monitor.mtl"
PAPER = ROOT / "specs" / "paper.mtl"
LOOP = ROOT / "tests" / "fixtures" / "synth" / "two_explorers.mtl"
SMALL = "signal x, y;\nspec g = G[0, 2] (x > 0);\nspec u = (x > 0) U[0, 3] (y > 0);\n"


def trace(n=200, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    return {"time": t, "x": np.sin(t) + 0.3 * rng.standard_normal(n),
            "y": np.cos(0.3 * t) + 0.3 * rng.standard_normal(n)}


def test_compile_text_and_path():
    m = mtlc.compile(SMALL)
    assert m.specs == ["g", "u"]
    p = mtlc.compile(str(PAPER))
    assert "s1_phi1" in p.specs
    assert mtlc.compile(PAPER).specs == p.specs
    assert "Mission" in repr(m)


def test_report_is_python_data():
    p = mtlc.compile(PAPER)
    r = p.report
    rows = {row["spec"]: row for row in r["horizons"]["rows"]}
    assert rows["s1_phi1"]["steps"] == "unbounded"
    assert r["theorem"] is not None and r["dwell"] is not None
    small = mtlc.compile(SMALL).report
    assert {row["spec"]: row["steps"] for row in small["horizons"]["rows"]} == {
        "g": {"finite": 2}, "u": {"finite": 3}}


def test_compile_errors_carry_code_message_and_span():
    src = "signal x;\nspec s = G[0, 2] (y > 0);\n"
    with pytest.raises(mtlc.MtlcError) as e:
        mtlc.compile(src)
    err = e.value
    assert err.code == "E0201"
    assert "`y`" in err.message
    start, end, _ = err.labels[0]
    assert src[start:end] == "y"
    assert "did you mean" in str(err)
    with pytest.raises(mtlc.MtlcError) as e:
        mtlc.compile("spec = ;")
    assert e.value.code.startswith("E01")
    with pytest.raises(TypeError):
        mtlc.compile(42)
    with pytest.raises(OSError):
        mtlc.compile(pathlib.Path("/nonexistent/mission.mtl"))


def test_check_matches_the_definitions():
    m = mtlc.compile(SMALL)
    x = np.array([1.0, 2.0, 3.0, -1.0, 1.0])
    y = np.array([-1.0, -1.0, 1.0, -1.0, -1.0])
    r = m.check("g", {"x": x, "y": y})
    assert r["verdict"] == "satisfied"
    assert r["verdicts"].dtype == np.int8
    # G[0,2](x>0) at j needs x > 0 on j..j+2: [1,2,3] yes; [2,3,-1] no; ...; past the end open.
    assert r["verdicts"].tolist() == [1, -1, -1, -1, 0]
    assert r["robustness"] == (1.0, 1.0)
    assert r["fixed_at"] == 2
    assert r["robustness_strong"][0] == 1.0 and r["robustness_weak"][1] == -1.0
    assert np.isneginf(r["robustness_strong"][4])
    both = m.check(None, {"x": x, "y": y})
    assert set(both) == {"g", "u"}
    assert both["u"]["verdicts"].tolist()[0] == 1
    bad = m.check("g", {"x": -x, "y": y})
    assert bad["verdict"] == "violated" and bad["witness"]["index"] == 0


def test_check_accepts_dataframes_lists_and_other_dtypes():
    pd = pytest.importorskip("pandas")
    m = mtlc.compile(MONITOR)
    s = trace()
    df = pd.DataFrame(s)
    a = m.check("until_y", s)
    b = m.check("until_y", df)
    c = m.check("until_y", {"x": list(s["x"]), "y": s["y"].astype(np.float32)})
    assert a["verdicts"].tolist() == b["verdicts"].tolist()
    assert len(c["verdicts"]) == 200
    strided = {"x": np.repeat(s["x"], 2)[::2], "y": s["y"]}
    assert m.check("until_y", strided)["verdicts"].tolist() == a["verdicts"].tolist()


def test_check_bad_input_raises():
    m = mtlc.compile(SMALL)
    ok = np.ones(3)
    with pytest.raises(mtlc.MtlcError) as e:
        m.check("g", {"x": ok})
    assert e.value.code == "E0502" and "`y`" in e.value.message
    with pytest.raises(mtlc.MtlcError) as e:
        m.check("g", {"x": np.array([1.0, np.nan, 1.0]), "y": ok})
    assert e.value.code == "E0505"
    with pytest.raises(mtlc.MtlcError) as e:
        m.check("g", {"x": ok, "y": np.ones(4)})
    assert e.value.code == "E0503"
    with pytest.raises(mtlc.MtlcError) as e:
        m.check("nope", {"x": ok, "y": ok})
    assert e.value.code == "E0508"
    with pytest.raises(ValueError):
        m.check("g", {"x": np.ones((2, 2)), "y": ok})
    with pytest.raises(ValueError):
        m.check("g", {"x": ["a", "b", "c"], "y": ok})
    with pytest.raises(TypeError):
        m.check("g", 5)
    empty = m.check("g", {"x": np.array([]), "y": np.array([])})
    assert empty["verdict"] == "undetermined" and len(empty["verdicts"]) == 0


def test_columns():
    m = mtlc.compile(MONITOR)
    assert m.columns() == ["x", "y"]
    assert m.columns("positive") == ["x"]
    with pytest.raises(mtlc.MtlcError):
        m.columns("nope")


def test_monitor_streams_the_offline_verdicts():
    m = mtlc.compile(MONITOR)
    s = trace(500)
    offline = m.check(None, s)
    mon = m.monitor()
    assert mon.specs == m.specs and mon.columns == ["x", "y"]
    assert mon.bound is None, "`response` is unbounded"
    idx, ver = [], []
    for k in range(200):
        i, v = mon.push([s["x"][k], s["y"][k]])
        idx += i.tolist()
        ver += v.tolist()
    i, v = mon.push({"x": s["x"][200], "y": s["y"][200]})
    idx += i.tolist()
    ver += v.tolist()
    i, v = mon.extend({"x": s["x"][201:], "y": s["y"][201:]})
    idx += i.tolist()
    ver += v.tolist()
    i, v = mon.finish()
    idx += i.tolist()
    ver += v.tolist()
    assert idx == list(range(500))
    got = np.array(ver, dtype=np.int8)
    for k, name in enumerate(m.specs):
        assert got[:, k].tolist() == offline[name]["verdicts"].tolist(), name
    with pytest.raises(ValueError):
        mon.push([1.0, 1.0])


def test_monitor_memory_is_bounded_for_bounded_specs():
    m = mtlc.compile(MONITOR)
    mon = m.monitor("positive")
    assert mon.bound == 10
    for k in range(1000):
        mon.push([1.0 + (k % 3)])
        assert mon.retained <= 10


def test_monitor_bad_input_raises():
    m = mtlc.compile(MONITOR)
    mon = m.monitor("until_y")
    with pytest.raises(mtlc.MtlcError) as e:
        mon.push([1.0])
    assert e.value.code == "E0503"
    with pytest.raises(mtlc.MtlcError) as e:
        mon.push([1.0, float("inf")])
    assert e.value.code == "E0505"
    with pytest.raises(ValueError):
        mon.push({"x": 1.0})
    with pytest.raises(TypeError):
        mon.push("ab")
    with pytest.raises(ValueError):
        mon.extend({"x": np.ones(3), "y": np.ones(2)})
    with pytest.raises(mtlc.MtlcError):
        m.monitor("nope")


def test_emit_formats():
    p = mtlc.compile(PAPER)
    lp = p.emit("s1_phi1", "lp", horizon=3)
    assert lp.startswith("\\") or "Minimize" in lp or "minimize" in lp.lower()
    assert "ROWS" in p.emit("s1_phi1", "mps", horizon=3)
    assert p.emit("s1_phi1", "json", horizon=3).lstrip().startswith("{")
    assert len(p.emit("s1_phi1", "text", horizon=3)) > 0
    with pytest.raises(ValueError):
        p.emit("s1_phi1", "xlsx", horizon=3)
    with pytest.raises(ValueError):
        p.emit(None, "lp")
    with pytest.raises(mtlc.MtlcError):
        p.emit("nope", "lp")
    with pytest.raises(mtlc.MtlcError):
        mtlc.compile(MONITOR).emit("positive", "lp")


def test_synth_returns_the_plan_as_arrays():
    p = mtlc.compile(PAPER)
    r = p.synth("s1_phi1", horizon=3)
    assert r["horizon"] == 3
    assert r["status"]
    assert r["stopped_by"] in ("proven", "node_limit")
    # The default limit counts nodes: the same call gives the same plan.
    again = p.synth("s1_phi1", horizon=3)
    assert (again["nodes"], again["objective"]) == (r["nodes"], r["objective"])
    small = p.synth("s1_phi1", horizon=3, node_limit=1)
    assert small["nodes"] <= 1
    assert p.synth("s1_phi1", horizon=3, time_limit=20.0)["status"]
    if r["inputs"] is not None:
        assert r["inputs"].shape[1] == 4 and r["outputs"].shape == (4, 3)
        assert r["satisfied"]
    with pytest.raises(ValueError):
        p.synth("s1_phi1", horizon=3, time_limit=-1.0)
    with pytest.raises(ValueError):
        p.synth("s1_phi1", horizon=3, node_limit=0)
    with pytest.raises(mtlc.MtlcError):
        mtlc.compile(MONITOR).synth("positive")


def test_simulate_runs_the_closed_loop():
    m = mtlc.compile(LOOP)
    r = m.simulate(horizon=4, steps=30, seed=5)
    trace = r["trace"]
    assert list(trace)[:3] == ["time", "relay.x", "relay.y"]
    rows = len(trace["time"])
    assert 1 <= rows <= 31
    assert all(a.dtype == np.float64 and a.shape == (rows,) for a in trace.values())
    assert r["summary"]["meta"]["horizon"] == 4 and r["summary"]["meta"]["seed"] == 5
    assert r["summary"]["last_step"] == rows - 1
    solves = r["solves"]
    assert solves[0]["step"] == 0 and solves[0]["reason"] == "initial"
    assert len(solves) == r["verdict"]["solves"] == r["summary"]["solves"]
    assert all(s["seconds"] >= 0 and s["status"] and s["stopped_by"] for s in solves)
    assert r["summary"]["meta"]["solve_limits"]["time_limit_s"] is None
    assert [e["name"] for e in r["verdict"]["explorers"]] == ["a", "b"]
    assert r["verdict"]["weakly_satisfied"]
    # The realised trace re-checks to the verdict the run reported.
    again = m.check("serve", trace)
    assert again["verdict"] == r["verdict"]["verdict"]
    assert again["robustness"] == r["verdict"]["robustness"]
    # Deterministic for a seed; another seed moves the explorers differently.
    same = m.simulate(horizon=4, steps=30, seed=5)["trace"]
    assert all(np.array_equal(trace[k], same[k]) for k in trace)
    other = m.simulate(horizon=4, steps=30, seed=6)["trace"]
    k = min(rows, len(other["a.x"]))
    assert not np.array_equal(trace["a.x"][:k], other["a.x"][:k])


def test_simulate_bad_input_raises():
    m = mtlc.compile(LOOP)
    for bad in ({"time_limit": -1.0}, {"time_limit": float("nan")}, {"gap": -1.0},
                {"node_limit": 0},
                {"steps": 0}, {"steps": 10**7}):
        with pytest.raises(ValueError):
            m.simulate(**bad)
    with pytest.raises(mtlc.MtlcError) as e:
        m.simulate(horizon=0)
    assert e.value.code.startswith("E")
    with pytest.raises(mtlc.MtlcError):
        m.simulate("nope")
    with pytest.raises(mtlc.MtlcError):
        mtlc.compile(MONITOR).simulate("positive")
    with pytest.raises(OverflowError):
        m.simulate(seed=-1)


def test_verdict_names():
    assert mtlc.VERDICTS == {1: "satisfied", 0: "undetermined", -1: "violated"}


def test_signals_must_be_a_mapping():
    m = mtlc.compile(SMALL)
    for bad in (5, "xy", None):
        with pytest.raises(TypeError):
            m.check("g", bad)
        with pytest.raises(TypeError):
            m.monitor("g").extend(bad)
