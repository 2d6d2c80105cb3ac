"""Pick & place benchmarks (issue: pick & place station, items 3–5).

1. The industry's 25/305/25 mm cycle, planar part: the 305 mm (1.0007 ft)
   horizontal stroke out and back, rest to rest, with the thesis's fig. 19
   arm (robopt.model.thesis_arm(), ft-slug-s) under |T| <= 20 lb·ft on every
   motor, no payload.  Model: the two 25 mm vertical moves are not in the
   arm's plane and are neglected (charged 0 s); each stroke is a minimum-time
   septic joint-space move (rest to rest, closed form T = sqrt(peak ratio at
   T = 1)), link 0 pointed at each end point, elbow +1.  The stroke lies on
   the line x = X along y, centred on y = 0; X is scanned.
   Peers (published, at their rated payloads): Epson GX4 SCARA 0.33–0.35 s
   (2 kg), ABB IRB 360 delta about 0.375 s (1 kg).
2. Intercept planning time on examples/pickplace.toml (target <= 10 ms a plan).
3. A 10,000-product shift of examples/pickplace.toml (target <= 10 s).
4. (issue #13) The same stroke with the minimum-time moves of robopt.pickplace.optimal, all
   joints free, configurations free: bang-bang (``optimal``), continuous torque (``smooth``,
   piecewise-cubic angles) and a torque-rate bound (``jerk``), beside the septic moves, at
   several placements X; and the station with the move library (plan times, distance of the
   library's times from direct solves).  ``python bench/bench_pickplace.py optimal``.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from robopt.model import thesis_arm
from robopt.pickplace.intercept import earliest_intercept, grasp_state
from robopt.pickplace.moves import ArmModel, JointState, hold_toward, min_time_move, tracking_state
from robopt.pickplace.scenario import load_scenario
from robopt.pickplace.station import Station

STROKE_FT = 0.305 / 0.3048  # 1.0007 ft
TORQUE = 20.0  # lb*ft, each motor
SCENARIO = Path(__file__).resolve().parents[1] / "examples" / "pickplace.toml"


def stroke_cycle(x: float, torque: float = TORQUE, payload: float = 0.0, hold="toward") -> dict:
    """Minimum out-and-back time of the 305 mm stroke on the line x (ft).

    hold: "toward" points link 0 at each end point (the station's rule);
    "zero" holds link 0 at 0 rad at both ends (the thesis's θ2 = 0): only the
    last two links move.
    """
    m = ArmModel.of(thesis_arm(), torque, payload)
    a, b = np.array([x, -STROKE_FT / 2]), np.array([x, STROKE_FT / 2])
    ha, hb = (hold_toward(a), hold_toward(b)) if hold == "toward" else (0.0, 0.0)
    qa = tracking_state(m.arm, a, (0, 0), ha).q
    qb = tracking_state(m.arm, b, (0, 0), hb).q
    out = min_time_move(m, JointState.rest(qa), JointState.rest(qb)).T
    back = min_time_move(m, JointState.rest(qb), JointState.rest(qa)).T
    return {"x": x, "out": out, "back": back, "cycle": out + back}


def main():
    print(f"305 mm stroke = {STROKE_FT:.4f} ft, thesis fig. 19 arm, |T| <= {TORQUE:g} lb*ft, "
          "z-moves neglected, septic rest-to-rest moves")
    rows = []
    for hold in ("toward", "zero"):
        for x in (2.0, 2.25, 2.5, 2.75, 3.0, 3.2):
            try:
                r = stroke_cycle(x, hold=hold)
            except Exception as exc:  # noqa: BLE001 - unreachable placement
                print(f"  link 0 {hold}, x = {x:.2f} ft: {exc}")
                continue
            r["hold"] = hold
            rows.append(r)
            print(f"  link 0 {hold:6s}, stroke on x = {x:.2f} ft: out {r['out']:.4f} s, "
                  f"back {r['back']:.4f} s, cycle {r['cycle']:.4f} s")
    best = min(rows, key=lambda r: r["cycle"])
    print(f"  best of the scan: {best['cycle']:.4f} s (link 0 {best['hold']}, x = {best['x']:.2f} ft)"
          f"; Epson GX4 0.33-0.35 s at 2 kg; ABB IRB 360 about 0.375 s at 1 kg")
    r1 = stroke_cycle(best["x"], payload=1.0 / 14.5939, hold=best["hold"])
    print(f"  with a 1 kg payload (0.0685 slug), same placement: {r1['cycle']:.4f} s")
    for tq in (50.0, 100.0):
        r2 = stroke_cycle(best["x"], torque=tq, hold=best["hold"])
        print(f"  |T| <= {tq:g} lb*ft, same placement: {r2['cycle']:.4f} s")

    sc = load_scenario(SCENARIO)
    st = Station(sc)
    home = st.home
    times = []
    rng = np.random.default_rng(0)
    for y0 in rng.uniform(-1.5, 0.0, 200):
        t0 = time.perf_counter()
        earliest_intercept(st.empty, home, 0.0, sc.belt, float(y0), sc.speed, sc.grasp_dwell,
                           sc.elbow, dwell_model=st.loaded)
        times.append(time.perf_counter() - t0)
    print(f"intercept plan from home, 200 detections: median {1e3 * statistics.median(times):.2f} ms, "
          f"max {1e3 * max(times):.2f} ms (target <= 10 ms)")
    st.run(50, 1)
    t0 = time.perf_counter()
    res = st.run(10_000, 1, keep=False)
    wall = time.perf_counter() - t0
    print(f"10,000 products (p = {sc.reject_probability:g}, policy {sc.policy}): {wall:.2f} s wall "
          f"(target <= 10 s); rejects {res.rejects}, caught {res.caught}, missed {res.missed}, "
          f"cycle mean {res.cycle_time_mean:.3f} s max {res.cycle_time_max:.3f} s, utilisation "
          f"{100 * res.utilisation:.1f} %, belt slowed {res.belt_slowdown_time:.0f} s of "
          f"{res.duration:.0f} s, throughput loss {100 * res.throughput_loss:.2f} %, "
          f"plan mean {1e3 * res.plan_time_mean:.2f} ms max {1e3 * res.plan_time_max:.2f} ms")


def optimal_strokes(xs=(1.5, 2.0, 2.5, 3.2), jerk=2000.0):
    from robopt.pickplace.optimal import point_move
    arm = thesis_arm()
    print(f"305 mm stroke out and back, rest to rest, |T| <= {TORQUE:g} lb*ft, fig. 19 arm; "
          f"Epson GX4 0.33-0.35 s (2 kg), ABB IRB 360 about 0.375 s (1 kg)")
    rows = []
    for x in xs:
        a, b = (x, -STROKE_FT / 2), (x, STROKE_FT / 2)
        t0 = time.perf_counter()
        opt = point_move(arm, a, b, TORQUE, back=True)
        t_opt = time.perf_counter() - t0
        sm = point_move(arm, a, b, TORQUE, back=True, order=3, max_starts=8)
        jk = point_move(arm, a, b, TORQUE, back=True, jerk_max=jerk, max_starts=8)
        seps = []
        for h in ("toward", "zero"):
            try:
                seps.append(stroke_cycle(x, hold=h)["cycle"])
            except Exception:  # noqa: BLE001 - the septic rule cannot reach this placement
                pass
        sep = min(seps) if seps else float("nan")
        rows.append((x, opt.T, sm.T, jk.T, sep))
        print(f"  X = {x:.2f} ft: optimal {opt.T:.4f} s ({t_opt:.1f} s, {opt.converged}/{opt.starts} "
              f"starts verified), smooth {sm.T:.4f} s (+{100 * (sm.T / opt.T - 1):.0f} %), "
              f"|dT/dt| <= {jerk:g} lb*ft/s {jk.T:.4f} s (+{100 * (jk.T / opt.T - 1):.0f} %), "
              f"septic {sep:.4f} s (x{sep / opt.T:.2f})")
    return rows


def library_station(cache_dir="/tmp/robopt-bench-moves", products=2000):
    sc = load_scenario(SCENARIO)
    t0 = time.perf_counter()
    st = Station(sc, "library", cache_dir=cache_dir, workers=2)
    print(f"move library for {SCENARIO.name}: built or loaded in {time.perf_counter() - t0:.1f} s "
          f"(cache {cache_dir})")
    for moves, s in (("smooth", Station(sc)), ("library", st)):
        s.run(50, 1)
        r = s.run(products, 1, keep=False)
        print(f"  {moves:8s} {products} products: caught {r.caught}/{r.rejects}, cycle mean "
              f"{r.cycle_time_mean:.3f} s max {r.cycle_time_max:.3f} s; plan median "
              f"{1e3 * r.plan_time_median:.2f} ms, max {1e3 * r.plan_time_max:.2f} ms; "
              f"fallbacks {r.fallbacks}; share intercept {100 * r.phase_share['intercept']:.1f} %, "
              f"carry {100 * r.phase_share['carry']:.1f} %, idle {100 * r.phase_share['idle']:.1f} %")
    # distance of the library's times from direct minimum-time solves, mid-cell
    from robopt.pickplace.optimal import End, min_time
    fam = st.lib["carry"]
    gaps = []
    for y in 0.5 * (fam.ys[1:] + fam.ys[:-1]):
        for v in 0.5 * (fam.vs[1:] + fam.vs[:-1]):
            p = sc.belt.point(y)
            g = tracking_state(sc.arm, p, sc.belt.velocity(v), hold_toward(p), sc.elbow)
            d = min_time(st.loaded.arm, End.joint(g.q, g.v),
                         End.joint(st.release_start.q, st.release_start.v),
                         st.loaded.torque_max, intervals=40)
            gaps.append(fam.time(y, v) / d.T - 1)
    gaps = np.array(gaps)
    print(f"  carry library time vs direct solve at {gaps.size} mid-cell points: median "
          f"{100 * np.median(gaps):+.1f} %, worst {100 * gaps.max():+.1f} % / {100 * gaps.min():+.1f} %")


if __name__ == "__main__":
    import sys
    if sys.argv[1:] == ["optimal"]:
        optimal_strokes()
        library_station()
    else:
        main()
