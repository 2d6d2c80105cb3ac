"""Reports: figures hold the data, PNGs at the stated size, a self-contained HTML,
an animated GIF with the stated number of frames."""

from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robopt.analysis import analyse, to_dict
from robopt.model import arm_to_dict, thesis_arm
from robopt.report import build_report, parts_of, write_figures
from robopt.report.animation import animate
from robopt.report.figures import figures, render, synthesis_curves_figure, torque_figure
from robopt.simulate import simulate
from robopt.store import Store
from robopt.torque import FourierTorque

from reference import X_THESIS


def _result(web_speed=0.0, samples=41):
    arm = thesis_arm().with_(web_speed=web_speed)
    sim = simulate(arm, FourierTorque(tuple(X_THESIS), 3), t_end=0.3567, samples=samples)
    a = analyse(arm, sim)
    ee = np.asarray(a.kin.ee_rel.position[:, 0])
    idx = np.linspace(0, samples - 1, 11).astype(int)
    syn = {"x": list(X_THESIS), "desired": (ee[idx] + 0.01).tolist(), "generated": ee[idx].tolist(),
           "times": sim.t[idx].tolist(), "structural_error": 0.0011, "converged": True,
           "units": {"length": "ft", "torque": "lb*ft", "time": "s"}}
    d = to_dict(a, {"design": arm_to_dict(arm), "synthesis": syn,
                    "sizing": {"motor": ["T12", "T23", "T34"], "peak_torque": [30.0, 29.0, 15.0],
                               "rms_torque": [15.0, 16.0, 8.0], "peak_speed": [9.0, 8.0, 7.0],
                               "peak_power": [100.0, 90.0, 50.0],
                               "units": {"torque": "lb*ft", "speed": "rad/s", "power": "lb*ft/s"}},
                    "pick_place": {"items": 120, "picked": 117, "missed": 3, "rate_per_min": 58.5},
                    "cpu_seconds": {"synthesis": 0.4, "analysis": 0.01}})
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


@pytest.fixture(scope="module")
def result():
    from robopt.store import plain
    return plain(_result())


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.scripts, self.ids = [], [], 0, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag in ("a", "link"):
            self.links.append(a.get("href", ""))
        if tag == "script":
            self.scripts += 1
        if "id" in a:
            self.ids.append(a["id"])


def test_figures_plot_the_input_series(result):
    p = parts_of(result)
    fig = torque_figure(p.analysis, p.units)
    ax = fig.axes[0]
    T = np.asarray(result["torque"])
    assert len(ax.lines) == 3
    for j, line in enumerate(ax.lines):
        assert np.array_equal(line.get_xdata(), np.asarray(result["t"]))
        assert np.array_equal(line.get_ydata(), T[:, j])
    assert ax.get_ylabel() == "torque (lb*ft)" and ax.get_xlabel() == "time t (s)"
    sf = synthesis_curves_figure(p.synthesis, p.units)
    d = np.asarray(result["synthesis"]["desired"])
    assert np.array_equal(sf.axes[0].lines[0].get_xdata(), d[:, 0])
    assert np.array_equal(sf.axes[0].lines[0].get_ydata(), d[:, 1])
    names = [n for n, _, _ in figures(p)]
    assert names == ["torques", "angles", "speeds", "ee_speed", "pin_forces",
                     "synthesis_curves", "synthesis_errors", "sizing"]


def test_png_and_svg_files_at_stated_size_and_not_empty(result, tmp_path):
    files = write_figures(result, tmp_path, "png")
    assert len(files) == 8
    im = Image.open(tmp_path / "torques.png")
    assert im.size == (640, 360)
    px = np.asarray(im.convert("L"), dtype=float)
    plot_area = px[60:300, 100:600]  # inside the axes
    assert plot_area.std() > 10 and (plot_area < 200).mean() > 0.01  # curves drawn, not blank
    svg = render(torque_figure(parts_of(result).analysis, parts_of(result).units), "svg")
    assert svg.lstrip().startswith(b"<?xml") and b"<path" in svg


def test_html_report_is_self_contained(result, tmp_path):
    tm = {}
    html_path = build_report(result, tmp_path / "rep", timings=tm)  # its time: docs/benchmarks.md
    text = html_path.read_text(encoding="utf-8")
    c = _Collect()
    c.feed(text)
    c.close()
    assert c.scripts == 0
    assert "http://" not in text and "https://" not in text
    pngs = [s for s in c.imgs if s.startswith("data:image/png;base64,")]
    gifs = [s for s in c.imgs if s.startswith("data:image/gif;base64,")]
    assert len(pngs) == 8 and len(gifs) == 1 and len(c.imgs) == 9
    assert {"slide1", "slide2", "slide3", "sizing", "pickplace"} <= set(c.ids)
    assert "0.0011" in text and "rate_per_min" in text and "58.5" in text
    assert "CPU time per phase" in text
    gif = Image.open(tmp_path / "rep" / "animation.gif")
    assert gif.n_frames == 60 and gif.size == (500, 400)
    for name in ("run.json", "series.csv", "synthesis.csv"):
        assert (tmp_path / "rep" / name).exists() and name in c.links


def test_animation_on_a_moving_web_moves(tmp_path):
    from robopt.store import plain
    r = plain(_result(web_speed=2.0, samples=21))
    info = animate(parts_of(r), tmp_path, frames=8)
    gif = Image.open(info["gif"])
    assert gif.n_frames == 8
    frames = []
    for i in range(8):
        gif.seek(i)
        frames.append(np.asarray(gif.convert("L"), dtype=float))
    # the band (right of the arm's base) changes between frames: stripes, curves move
    assert all(np.abs(frames[i + 1] - frames[i]).mean() > 0.05 for i in range(7))


def test_synthesis_only_result_is_animated_by_simulating(tmp_path):
    arm = thesis_arm()
    syn = {"x": list(X_THESIS), "desired": [[3.5, 0.0], [2.6, 0.7]], "generated": [[3.5, 0.0], [2.61, 0.69]],
           "times": [0.0, 0.3567], "theta0_deg": [0.0, 0.0, 0.0], "structural_error": 1e-4,
           "units": {"length": "ft"}}
    rec = {"id": 3, "kind": "synthesis", "status": "done", "result": syn,
           "design": {"name": "arm", "version": 1, "data": arm_to_dict(arm)}, "cpu": {"synthesis": 1.5},
           "summary": {}, "params": {"segments": 20}}
    text = build_report(rec, tmp_path, frames=6).read_text()
    assert "data:image/gif;base64," in text and "Run 3: synthesis" in text
    assert Image.open(tmp_path / "animation.gif").n_frames == 6


def test_report_without_design_or_motion_still_builds(tmp_path):
    syn = {"desired": [[0, 0], [1, 1]], "generated": [[0, 0], [1, 1.1]], "times": [0, 1]}
    text = build_report(syn, tmp_path).read_text()
    assert "No animation" in text and "data:image/png" in text
    assert not (tmp_path / "animation.gif").exists()


def test_report_of_a_stored_run(result, tmp_path):
    with Store(tmp_path / "s.db") as s:
        d = s.save_design("thesis", result["design"])
        rid = s.start_run("demo", d, params={"segments": 20})
        s.finish_run(rid, result, {"synthesis": 0.4, "analysis": 0.01}, {"structural_error": 0.0011})
        rec = s.get_run(rid)
    text = build_report(rec, tmp_path / "r", animate=False, figure_format="svg").read_text()
    assert f"Run {rid}: demo" in text and "thesis v1" in text and "figures/torques.svg" in text
    assert "Animation not requested" in text


def test_report_of_real_pickplace_output(tmp_path, capsys):
    # The pick & place statistics come from `robopt pickplace --json` itself, not
    # from a hand-made dict: the report must show its counts.
    import json
    from robopt.cli import main
    from robopt.report import build_report
    from reference import EXAMPLES
    assert main(["pickplace", str(EXAMPLES / "pickplace.toml"), "--products", "40", "--seed", "3",
                 "--search-products", "0", "--json"]) in (0, 1)
    data = json.loads(capsys.readouterr().out)
    html = build_report(data, tmp_path / "pp", animate=False).read_text()
    for key in ("products", "rejects", "caught", "missed"):
        assert key in html
    assert f">{data['caught']}<" in html.replace(" ", "")


@pytest.fixture(scope="module")
def stored_sim(tmp_path_factory):
    """A real run: `robopt simulate --store` (thesis X, 21 samples)."""
    import json
    from robopt.cli import main
    from reference import EXAMPLES
    db = tmp_path_factory.mktemp("sim") / "s.db"
    assert main(["simulate", str(EXAMPLES / "thesis-1984.toml"), "--fourier", ",".join(map(str, X_THESIS)),
                 "--t-end", "0.3567", "--samples", "21", "--store", str(db), "--json"]) == 0
    return str(db), 1


def test_failed_report_writes_nothing(stored_sim, tmp_path, monkeypatch, capsys):
    from robopt.cli import main
    import robopt.report.html as html_mod
    db, rid = stored_sim

    def broken(*a, **k):
        raise RuntimeError("forced failure while writing the page")
    monkeypatch.setattr(html_mod, "page", broken)
    out = tmp_path / "new"
    with pytest.raises(RuntimeError, match="forced"):
        main(["report", str(rid), "--store", db, "--out", str(out), "--frames", "4"])
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == []          # no temporary folder left
    # an existing report folder keeps its old files, and gets none of the new ones
    old = tmp_path / "old"
    old.mkdir()
    (old / "report.html").write_text("OLD")
    with pytest.raises(RuntimeError, match="forced"):
        main(["report", str(rid), "--store", db, "--out", str(old), "--no-animation"])
    assert [p.name for p in old.iterdir()] == ["report.html"] and (old / "report.html").read_text() == "OLD"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"]
    monkeypatch.undo()
    assert main(["report", str(rid), "--store", db, "--out", str(old), "--no-animation"]) == 0
    capsys.readouterr()
    assert (old / "report.html").read_text().startswith("<!DOCTYPE html>")
    assert (old / "series.csv").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["old"]


def test_failed_export_writes_nothing(stored_sim, tmp_path, monkeypatch):
    from robopt.cli import main
    import robopt.store as store_mod
    db, rid = stored_sim

    def broken(*a, **k):
        raise RuntimeError("forced failure in a table")
    monkeypatch.setattr(store_mod, "sizing_table", broken)
    with pytest.raises(RuntimeError, match="forced"):
        main(["runs", "export", str(rid), "--store", db, "--out", str(tmp_path / "ex")])
    assert list(tmp_path.iterdir()) == []


def test_report_mp4_decodes_to_the_frame_count(stored_sim, tmp_path, capsys):
    # MP4 with imageio-ffmpeg's bundled ffmpeg, read back with its reader: as many
    # frames as asked, the GIF's size (even), and the same picture as the GIF.
    import json
    import imageio_ffmpeg
    from robopt.cli import main
    db, rid = stored_sim
    out = tmp_path / "r"
    assert main(["report", str(rid), "--store", db, "--out", str(out), "--frames", "12", "--fps", "10",
                 "--mp4", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert str(out / "animation.mp4") in info["files"]
    reader = imageio_ffmpeg.read_frames(str(out / "animation.mp4"))
    meta = next(reader)
    frames = [np.frombuffer(f, dtype=np.uint8) for f in reader]
    w, h = meta["size"]
    assert len(frames) == 12 and meta["fps"] == pytest.approx(10)
    gif = Image.open(out / "animation.gif")
    assert (w, h) == (gif.size[0] - gif.size[0] % 2, gif.size[1] - gif.size[1] % 2)
    def gif_frame(i):
        gif.seek(i)
        return np.asarray(gif.convert("RGB"), dtype=float)[:h, :w]

    first, last = (frames[i].reshape(h, w, 3).astype(float) for i in (0, 11))
    # lossy H.264 of the same picture (measured mean |difference| 1.4 of 255): closer to
    # its own GIF frame than to the other end of the motion
    assert np.abs(first - gif_frame(0)).mean() < 2.5 and np.abs(last - gif_frame(11)).mean() < 2.5
    assert np.abs(first - gif_frame(0)).mean() < np.abs(first - gif_frame(11)).mean()
    assert 'href="animation.mp4"' in (out / "report.html").read_text()
    # mp4=False (report --no-mp4): the GIF only
    from robopt.store import Store
    with Store(db) as st:
        info = animate(parts_of(st.get_run(rid)), tmp_path / "g", frames=3, mp4=False)
    assert info["mp4"] is None and sorted(p.name for p in (tmp_path / "g").iterdir()) == ["animation.gif"]


@pytest.mark.parametrize("name,obj", [
    ("scalar t", {"t": 5, "theta_deg": [[1, 2]]}),
    ("ragged series", {"t": [0, 1], "theta_deg": [[1, 2], [3]], "torque": [[1], [2, 3]]}),
    ("series of another length", {"t": [0, 1, 2], "theta_deg": [[1], [2], [3]], "torque": [[1], [2]]}),
    ("sizing lists of two lengths", {"sizing": {"peak_torque": [1, 2], "rms_torque": [1]}}),
    ("sizing not numbers", {"sizing": {"peak_torque": "x"}}),
    ("points not (x, y)", {"desired": [[0, 0], [1]], "generated": "zz"}),
    ("times not numbers", {"desired": [[0, 0], [1, 1]], "generated": [[0, 0], [1, 1]], "times": "a"}),
    ("design not a design", {"t": [0, 1], "theta_deg": [[1, 2, 3], [1, 2, 3]], "design": {"link": "x"}}),
    ("catches not records", {"t": [0, 1], "theta_deg": [[1], [2]], "catches": [1, 2],
                             "missed_list": [{"product": [1]}]}),
])
def test_odd_result_files_report_without_traceback(tmp_path, capsys, name, obj):
    # any JSON object is reported: what cannot be drawn is left out, never a traceback
    import json
    from robopt.cli import main
    f = tmp_path / "odd.json"
    f.write_text(json.dumps(obj))
    assert main(["report", str(f), "--out", str(tmp_path / "r"), "--frames", "3", "--json"]) == 0, name
    info = json.loads(capsys.readouterr().out)
    html = Path(info["html"]).read_text()
    assert html.startswith("<!DOCTYPE html>") and ">nan<" not in html.lower()  # no NaN cell
    assert main(["runs", "export", "1", "--store", str(tmp_path / "none.db")]) == 2  # and no store: exit 2
