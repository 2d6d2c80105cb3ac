"""The self-contained HTML report: inline CSS, figures and animation embedded
as base64 data URIs, no scripts, nothing fetched from the network."""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math

from ..store import motor_names

from .content import Parts, unit_of, with_unit

CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:0;background:#f6f6f4;color:#222}
header{background:#23395b;color:#fff;padding:14px 24px}
header h1{margin:0;font-size:1.4em} header p{margin:4px 0 0;opacity:.85;font-size:.9em}
main{padding:8px 24px 24px;max-width:1400px}
section{background:#fff;border:1px solid #ddd;border-radius:6px;margin:16px 0;padding:10px 18px}
h2{font-size:1.15em;color:#23395b;border-bottom:1px solid #e3e3e3;padding-bottom:4px}
h3{font-size:1em;margin:14px 0 6px}
table{border-collapse:collapse;font-size:.85em;margin:6px 0 10px}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right;font-variant-numeric:tabular-nums}
th{background:#eef1f6} td.l,th.l{text-align:left}
.figs{display:flex;flex-wrap:wrap;gap:12px}
figure{margin:0} figcaption{font-size:.8em;color:#555;text-align:center}
.ok{color:#1a7f37;font-weight:600} .bad{color:#b42318;font-weight:600}
.note{color:#666;font-size:.9em} pre{font-size:.78em;background:#fafafa;padding:8px;overflow:auto}
"""


def data_uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def esc(x) -> str:
    return html.escape("" if x is None else str(x), quote=True)


def num(v, digits: int = 5) -> str:
    if isinstance(v, bool) or v is None:
        return esc(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return esc(v)
        return f"{v:.{digits}g}"
    return esc(v)


def table(head, rows, left_cols=1) -> str:
    def cell(tag, i, text):
        cls = ' class="l"' if i < left_cols else ""
        return f"<{tag}{cls}>{text}</{tag}>"
    h = "".join(cell("th", i, esc(c)) for i, c in enumerate(head))
    body = ["<tr>" + "".join(cell("td", i, num(c)) for i, c in enumerate(r)) + "</tr>" for r in rows]
    return f"<table><thead><tr>{h}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def kv_table(d: dict, head=("", "value")) -> str:
    return table(head, [(k, _scalar(v)) for k, v in d.items()])


def _scalar(v):
    if isinstance(v, (list, tuple)):
        return ", ".join(num(x) for x in v) if len(v) <= 12 else f"[{len(v)} values]"
    if isinstance(v, dict):
        return "; ".join(f"{k} = {num(x)}" for k, x in list(v.items())[:8])
    return v


def design_table(design: dict) -> str:
    """The design data like the thesis's fig. 19: per link L, m, I, r, θ0, ω0."""
    from .content import units_of
    u = units_of(design.get("units"))
    unit = {"ft": ("slug", "slug*ft^2"), "m": ("kg", "kg*m^2")}[u["length"]]
    links = design.get("link") or []
    ini = design.get("initial") or {}
    th, om = ini.get("theta_deg") or [], ini.get("omega") or []
    head = ["link", f"L ({u['length']})", f"m ({unit[0]})", f"I ({unit[1]})", f"r cg ({u['length']})",
            "θ0 (deg)", "ω0 (rad/s)"]
    extra = [k for k in ("theta_min_deg", "theta_max_deg", "torque_max", "speed_max")
             if any(k in lk for lk in links)]
    head += extra
    rows = []
    for i, lk in enumerate(links):
        rows.append([f"{i + 1}", lk.get("length"), lk.get("mass"), lk.get("inertia"), lk.get("cg"),
                     th[i] if i < len(th) else None, om[i] if i < len(om) else None]
                    + [lk.get(k) for k in extra])
    web = design.get("web") or {}
    misc = {"units": design.get("units"), "web speed V0" + f" ({u['speed']})": web.get("speed", 0.0)}
    if web.get("x") is not None:
        misc[f"conveyor line x ({u['length']})"] = web["x"]
    if design.get("gravity"):
        misc["gravity"] = design["gravity"]
    if design.get("load"):
        misc["end-effector load"] = design["load"]
    return table(head, rows) + kv_table(misc, ("", "value"))


def synthesis_rows(s: dict):
    d, g, t = s.get("desired") or [], s.get("generated") or [], s.get("times") or []
    rows = []
    for k in range(min(len(d), len(g))):
        e = math.hypot(d[k][0] - g[k][0], d[k][1] - g[k][1])
        rows.append([k, t[k] if k < len(t) else None, d[k][0], g[k][0], d[k][1], g[k][1], e])
    return rows


def key_figures(p: Parts) -> dict:
    out = {}
    s = p.synthesis
    if s:
        for k in ("structural_error", "initial_error", "position_rms", "converged", "nfev",
                  "segments", "terms", "message"):
            if k in s:
                u = unit_of(k, p.units)
                out[f"synthesis {k.replace('_', ' ')}" + (f" ({u})" if u else "")] = s[k]
    a = p.analysis
    if a and a.get("torque"):
        names = a.get("torque_names") or a.get("motors") or motor_names(len(a["torque"][0]))
        cols = list(zip(*a["torque"]))
        u = p.units.get("torque", "")
        out[f"peak |torque| ({u})"] = {nm: max(abs(v) for v in c) for nm, c in zip(names, cols)}
    if a and a.get("pin_force_magnitude"):
        names = a.get("pin_force_names") or ["F" + nm[1:] for nm in motor_names(len(a["pin_force_magnitude"][0]))]
        cols = list(zip(*a["pin_force_magnitude"]))
        out[f"peak pin force ({p.units.get('force', '')})"] = {nm: max(c) for nm, c in zip(names, cols)}
    if a and a.get("t"):
        out["motion time (s)"] = a["t"][-1] - a["t"][0]
    for k, v in p.summary.items():
        out.setdefault(with_unit(k, p.units), v)
    return out


def page(p: Parts, figs, anim: dict | None, anim_note: str, files: list[str],
         version: str = "") -> str:
    """The HTML text. ``figs``: [(name, caption, png bytes)]; ``anim``: gif bytes + info."""
    m = p.meta
    stamp = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    meta_bits = [f"{k} {esc(m[k])}" for k in ("status", "design", "path", "created", "finished")
                 if m.get(k)]
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{esc(p.title)}</title><style>{CSS}</style></head><body>",
           f"<header><h1>{esc(p.title)}</h1><p>{' · '.join(meta_bits)}</p></header><main>"]
    if m.get("status") == "failed" and m.get("message"):
        out.append(f'<section><p class="bad">failed: {esc(m["message"])}</p></section>')
    bynames = {n: (c, b) for n, c, b in figs}

    def fig_html(names):
        parts = []
        for n in names:
            if n in bynames:
                cap, data = bynames[n]
                parts.append(f'<figure id="fig-{esc(n)}"><img alt="{esc(cap)}" '
                             f'src="{data_uri(data, "image/png")}"><figcaption>{esc(cap)}</figcaption></figure>')
        return f'<div class="figs">{"".join(parts)}</div>' if parts else ""

    # slide 1
    out.append('<section id="slide1"><h2>1 · Design data and characteristic curves</h2>')
    if p.design:
        out.append("<h3>Design data (thesis fig. 19)</h3>" + design_table(p.design))
    kf = key_figures(p)
    if kf:
        out.append("<h3>Key figures</h3>" + kv_table(kf))
    if p.cpu:
        cpu = dict(p.cpu)
        cpu["total"] = sum(v for v in cpu.values() if isinstance(v, (int, float)))
        out.append("<h3>CPU time per phase (s)</h3>" + kv_table(cpu, ("phase", "CPU s")))
    if p.params:
        out.append("<h3>Run parameters</h3>" + kv_table({with_unit(k, p.units): v for k, v in p.params.items()}))
    out.append(fig_html(["torques", "angles", "speeds", "ee_speed", "pin_forces", "playback_errors"]))
    if p.analysis is None:
        out.append('<p class="note">No analysis series in this result.</p>')
    out.append("</section>")
    # slide 2
    out.append('<section id="slide2"><h2>2 · Animation</h2>')
    if anim:
        out.append(f'<figure><img alt="animation of the arm" src="{data_uri(anim["data"], "image/gif")}">'
                   f'<figcaption>{anim["frames"]} frames at {anim["fps"]} fps; the clock shows real time'
                   f"{' (' + format(anim['slow_motion'], '.1f') + 'x slow motion)' if anim['slow_motion'] > 1.05 else ''}"
                   "</figcaption></figure>")
        if anim.get("mp4"):
            out.append(f'<p><a href="{esc(anim["mp4"])}">MP4 video</a></p>')
    else:
        out.append(f'<p class="note">{esc(anim_note or "animation not built")}</p>')
    out.append("</section>")
    # slide 3
    s = p.synthesis
    if s:
        out.append('<section id="slide3"><h2>3 · Desired and generated curves</h2>')
        out.append(fig_html(["synthesis_curves", "synthesis_errors"]))
        L = p.units.get("length", "")
        out.append("<h3>Structural error (thesis table 5)</h3>" + table(
            ["k", "t (s)", f"XPU ({L})", f"XPG ({L})", f"YPU ({L})", f"YPG ({L})", f"|error| ({L})"],
            synthesis_rows(s)))
        if s.get("x") is not None:
            out.append("<h3>Design variables X</h3><p>" + ", ".join(num(v) for v in s["x"]) + "</p>")
        elif s.get("pieces"):
            # a launch first (on the moving web from rest): constant torques that bring the
            # tool to rest on the fabric, then the strokes
            lift = int(bool(s["pieces"][0].get("launch")))
            out.append(f"<h3>Design variables X, in {len(s['pieces']) - lift} strokes between the path's corners"
                       + (", after a launch" if lift else "") + "</h3>"
                       + table(["stroke", "t start (s)", "duration (s)", "K", "X"],
                               [["launch" if pc.get("launch") else j + 1 - lift,
                                 num(pc["t_start"]), num(pc["duration"]), pc["terms"],
                                 ", ".join(num(v) for v in pc["x"])]
                                for j, pc in enumerate(s["pieces"])]))
        out.append("</section>")
    z = p.sizing
    if z:
        out.append('<section id="sizing"><h2>Actuator sizing</h2>')
        zu = {**{k: v for k, v in p.units.items() if v}, "speed": "rad/s", **(z.get("units") or {})}
        cols = [("peak_torque", f"peak |T| ({zu.get('torque', '')})"),
                ("rms_torque", f"RMS T ({zu.get('torque', '')})"),
                ("peak_speed", f"peak |ω rel| ({zu.get('speed', 'rad/s')})"),
                ("peak_power", f"peak |P| ({zu.get('power', '')})")]
        cols = [c for c in cols if c[0] in z]
        names = (z.get("motor") or motor_names(len(z[cols[0][0]]))) if cols else []
        rows = [[nm] + [z[k][i] for k, _ in cols] for i, nm in enumerate(names)]
        out.append(table(["motor"] + [h for _, h in cols], rows) + fig_html(["sizing"]) + "</section>")
    if p.pick_place:
        pu = dict(p.units)
        own = (p.result or {}).get("units")
        own = own if isinstance(own, dict) else {}
        rows = {}
        for k, v in p.pick_place.items():
            u = own.get(k) if isinstance(own.get(k), str) else unit_of(k, pu)
            rows[f"{k} ({u})" if u else k] = v
        out.append('<section id="pickplace"><h2>Pick &amp; place statistics</h2>'
                   + kv_table(rows) + "</section>")
    if files:
        links = " · ".join(f'<a href="{esc(f)}">{esc(f)}</a>' for f in files)
        out.append(f'<section id="files"><h2>Data</h2><p>{links}</p></section>')
    out.append(f'</main><footer class="note" style="padding:0 24px 16px">robopt {esc(version)} · '
               f"report built {stamp}</footer></body></html>")
    return "\n".join(out)
