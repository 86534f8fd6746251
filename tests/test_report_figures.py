"""Issue 15: the report's figures read like the paper and hold their layout.

Static figures (matplotlib): no two text boxes overlap (the renderer's bounding boxes), the
reference is drawn last and on top, angles in degrees, log axes labelled, legends off the
data. Interactive figures (Plotly specs): the reference is each panel's last trace, no
panel overlays more than four curves, hover labels carry units, the ramp scale is printed.
Data behind them: the decimated runs are the 10 ms logs bit for bit, the input envelope
holds every control step, RMSE against the scale matches direct runs, and the closed-loop
damping matches the analytic damping of the cascade's outer loop.
"""

import itertools
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.text import Text  # noqa: E402

import quadbench as qb  # noqa: E402
from quadbench.control.registry import controller_spec  # noqa: E402
from quadbench.experiments.damping import LOW_DAMPING, closed_loop_damping  # noqa: E402
from quadbench.experiments.paper import (  # noqa: E402
    COLLAPSE_RADIUS,
    FIGURE_SET,
    RAMP_SCALE,
    decimate,
    input_trace,
    run_paper,
)
from quadbench.report import plots  # noqa: E402
from quadbench.report.figures import COLORS, all_figures, publication_style  # noqa: E402
from quadbench.report.interactive import DataStore  # noqa: E402
from quadbench.report.style import hex_color  # noqa: E402


@pytest.fixture(scope="module")
def res():
    # bsc "tuned" to a lightly damped outer loop: Kd = k1 + k2 = 0.6 on Kp = 1 + k1 k2 = 1.05,
    # ζ ≈ 0.29 < 0.3 (docs/model.md §5): the fair comparison must flag it
    tuned = {"bsc": controller_spec("bsc").default_gains().with_values(k1_xy=0.5, k2_xy=0.1)}
    tuning = {"bsc": {"objective": 0.1, "default_objective": 0.4, "trials": 3,
                      "scenarios": ["paper-nominal:1.0"], "setting": "ideal"}}
    return run_paper(quick=True, tuned=tuned, tuning=tuning)


@pytest.fixture(scope="module")
def figures(res):
    figs = all_figures(res)
    with publication_style():
        for _, _, fig in figs:
            fig.canvas.draw()
    yield figs
    for _, _, fig in figs:
        plt.close(fig)


# -- static figures -----------------------------------------------------------------------
def _drawn_texts(fig):
    """Every text the renderer draws: titles, labels, tick labels in view, legends."""
    out = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for axis in [a for a in (getattr(ax, n, None) for n in ("xaxis", "yaxis", "zaxis"))
                     if a is not None]:
            lo, hi = sorted(axis.get_view_interval())
            span = hi - lo
            for tick in axis.get_major_ticks():
                loc = tick.get_loc()
                if loc is None or not (lo - 1e-9 * span <= loc <= hi + 1e-9 * span):
                    continue  # outside the view: not drawn
                for lab in (tick.label1, tick.label2):
                    if lab.get_visible() and lab.get_text().strip():
                        out.append(lab)
            for t in (axis.label, axis.get_offset_text()):
                if t.get_visible() and t.get_text().strip():
                    out.append(t)
        for t in (ax.title, ax._left_title, ax._right_title):
            if t.get_visible() and t.get_text().strip():
                out.append(t)
    for t in fig.findobj(Text):
        if t.figure is fig and t.get_visible() and t.get_text().strip() and t not in out \
                and not any(t in ax.findobj(Text) for ax in fig.axes):
            out.append(t)  # suptitle, legend texts
    return out


def test_no_two_text_boxes_of_a_static_figure_overlap(figures):
    bad = []
    for stem, _, fig in figures:
        renderer = fig.canvas.get_renderer()
        boxes = [(t, t.get_window_extent(renderer)) for t in _drawn_texts(fig)]
        assert len(boxes) > 10, stem
        for (ta, a), (tb, b) in itertools.combinations(boxes, 2):
            w = min(a.x1, b.x1) - max(a.x0, b.x0)
            h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if w > 0.5 and h > 0.5:
                bad.append(f"{stem}: {ta.get_text()!r} overlaps {tb.get_text()!r}")
        # nothing outside the canvas either
        W, H = fig.canvas.get_width_height()
        for t, bb in boxes:
            if bb.x0 < -1 or bb.y0 < -1 or bb.x1 > W + 1 or bb.y1 > H + 1:
                bad.append(f"{stem}: {t.get_text()!r} is cut at the edge")
    assert not bad, "\n".join(bad[:20])


def test_legends_sit_above_the_panels_never_on_data(figures):
    for stem, _, fig in figures:
        renderer = fig.canvas.get_renderer()
        legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
        assert legends, stem
        for leg in legends:
            lb = leg.get_window_extent(renderer)
            for ax in fig.axes:
                if not ax.get_visible():
                    continue
                ab = ax.get_window_extent(renderer)
                assert min(lb.x1, ab.x1) <= max(lb.x0, ab.x0) or \
                    min(lb.y1, ab.y1) <= max(lb.y0, ab.y0), f"{stem}: a legend covers a panel"


def test_reference_is_drawn_last_and_on_top_in_every_panel(res, figures):
    sheets = {stem: fig for stem, _, fig in figures if stem.startswith("paper_")}
    # one figure set per controller of the paper's trio and bsc, without and with the ramp
    for c in FIGURE_SET:
        for scn in ("paper-nominal", "paper-ramp"):
            assert f"paper_{c}_{scn}" in sheets
    n_ref_panels = 0
    for stem, fig in sheets.items():
        for ax in fig.axes:
            refs = [ln for ln in ax.lines if ln.get_label() == "reference"
                    or (ln.get_linestyle() == "--" and ln.get_color() in ("#000000", "k"))]
            if not refs:
                continue
            n_ref_panels += 1
            ref = refs[0]
            assert ax.lines[-1] is ref, f"{stem}: the reference is not the last line"
            assert ref.get_zorder() >= max(a.get_zorder() for a in ax.get_children()
                                           if hasattr(a, "get_zorder") and a is not ref
                                           and a in ax.lines + ax.collections)
    # x, y, z, ψ on 8 sheets and the 4 3D paths on 2 figures
    assert n_ref_panels == 4 * 8 + 4 * 2


def test_angles_are_degrees_and_log_axes_are_labelled(figures):
    for stem, _, fig in figures:
        labels = [t.get_text() for t in _drawn_texts(fig)]
        assert not any("[rad" in s for s in labels), stem
        if stem.startswith("paper_") and "path3d" not in stem:
            assert any(s.startswith("ψ [") and "deg" in s for s in labels), stem
        for ax in fig.axes:
            if ax.get_visible() and ax.get_yscale() == "log":
                shared = [a for a in fig.axes if a.get_shared_y_axes().joined(a, ax)]
                assert any("log" in a.get_ylabel() for a in shared), stem


def test_ramp_scale_is_printed_on_every_ramp_figure(figures):
    for stem, _, fig in figures:
        if "ramp" in stem or stem.startswith(("compare_error", "compare_rmse")):
            text = " ".join(t.get_text() for t in _drawn_texts(fig))
            assert f"scale {RAMP_SCALE:g}" in text or "scale S" in text, stem


def test_every_controller_name_has_a_colour():
    assert COLORS["pd"] != COLORS["smc"]
    assert hex_color("a-plugin-controller").startswith("#")  # no KeyError for plugins
    assert COLORS["a-plugin-controller"] == COLORS["a-plugin-controller"]


# -- interactive figures ------------------------------------------------------------------
def _panels(spec):
    by_axes = {}
    for tr in spec["data"]:
        by_axes.setdefault((tr.get("xaxis", "x"), tr.get("yaxis", "y")), []).append(tr)
    return by_axes


def test_interactive_reference_is_the_last_trace_of_every_panel(res):
    store = DataStore()
    n = 0
    for c in FIGURE_SET:
        for scn in ("paper-nominal", "paper-ramp"):
            spec = plots.paper_sheet(store, res, c, scn)
            panels = _panels(spec)
            with_ref = [p for p in panels.values() if any(t["name"] == "reference" for t in p)]
            assert len(with_ref) == 4  # x, y, z, ψ
            for p in with_ref:
                n += 1
                assert p[-1]["name"] == "reference" and p[-1]["line"]["dash"] == "dash"
            # hover labels carry units; the heading is in degrees
            hovers = [t["hovertemplate"] for t in spec["data"]]
            assert any(" deg<br>" in h for h in hovers) and any(" m<br>" in h for h in hovers)
            assert any(" N·m<br>" in h for h in hovers)
            labels = [a["text"] for a in spec["layout"]["annotations"]]
            assert not any("[rad" in t for t in labels)
            assert any(t.startswith("ψ [") and "deg" in t for t in labels)
    assert n == 4 * 2 * len(FIGURE_SET)


def test_no_comparison_panel_overlays_more_than_four_curves(res):
    store = DataStore()
    specs = [plots.breaking_bars(store, res), plots.rmse_scale(store, res),
             plots.error_multiples(store, res, "ideal"), plots.tilt_multiples(store, res, "ideal"),
             plots.literal_onset(store, res), plots.fair_bars(store, res)]
    for spec in specs:
        for key, traces in _panels(spec).items():
            # curves: a two-point segment (a range mark) or a legend key is none
            lines = [t for t in traces if t["type"] == "scatter"
                     and t.get("visible", True) is True and not
                     (isinstance(t["x"], list) and len(t["x"]) <= 2)]
            assert len(lines) <= 4, (spec["layout"]["title"]["text"], key, len(lines))
        # log axes only where the label says so (axis titles are annotations beside them)
        titles = {a["yref"].split()[0]: a["text"] for a in spec["layout"]["annotations"]
                  if a.get("textangle") == -90}
        logs = [k for k, ax in spec["layout"].items()
                if k.startswith("yaxis") and ax.get("type") == "log"]
        for k in logs:
            if "y" + k[5:] in titles:
                assert "log" in titles["y" + k[5:]]
        assert not logs or any("y" + k[5:] in titles for k in logs)
    # every controller appears, toggleable (meta.controller) in the comparison
    names = {t["meta"]["controller"] for t in specs[1]["data"]}
    assert names == set(res.controllers)


def test_rmse_scale_runs_from_zero_past_the_bound(res):
    spec = plots.rmse_scale(DataStore(), res)
    bound = max(res.feasibility[s]["s_max"] for s in ("ideal", "physical"))
    assert spec["layout"]["xaxis"]["range"][0] == 0 and spec["layout"]["xaxis"]["range"][1] > bound


# -- the data behind the figures ----------------------------------------------------------
def test_decimated_full_rate_run_is_the_10_ms_log_bit_for_bit():
    full = qb.simulate("smc", "paper-ramp", disturbance_scale=RAMP_SCALE, log_every=1,
                       duration=3.0)
    ten = qb.simulate("smc", "paper-ramp", disturbance_scale=RAMP_SCALE, log_every=10,
                      duration=3.0)
    d = decimate(full, 10, "paper-ramp")
    for name in ("t", "x", "u", "ref", "aux", "s"):
        assert np.array_equal(getattr(d, name), getattr(ten, name)), name
    assert d.metrics == ten.metrics


def test_input_envelope_holds_every_control_step_and_shows_smc_chattering():
    smc = qb.simulate("smc", "paper-nominal", log_every=1, duration=2.5)
    bsc = qb.simulate("bsc", "paper-nominal", log_every=1, duration=2.5)
    tr = input_trace(smc, window=20, zoom=(2.0, 2.2))
    assert np.all(tr.low <= tr.mean) and np.all(tr.mean <= tr.high)
    # every raw sample lies in its window's band (independent of the reduction)
    k = np.arange(tr.t.size * 20) // 20
    assert np.all(smc.u[:k.size] >= tr.low[k] - 1e-15)
    assert np.all(smc.u[:k.size] <= tr.high[k] + 1e-15)
    np.testing.assert_allclose(tr.mean[3], smc.u[60:80].mean(axis=0), rtol=1e-12)
    assert tr.zoom_t[0] >= 2.0 and tr.zoom_t[-1] <= 2.2 and tr.zoom_u.shape == (201, 4)
    band = lambda r: np.median((input_trace(r).high - input_trace(r).low)[:, 1])  # noqa: E731
    assert band(smc) > 100 * band(bsc)  # the chattering band is there, bsc's is not


def test_rmse_against_scale_matches_direct_runs(res):
    for setting in ("ideal", "physical"):
        pts = res.rmse_vs_scale(setting, "pd")
        scales = [p[0] for p in pts]
        assert scales == sorted(set(scales)) and scales[0] == 0.0 and RAMP_SCALE in scales
        assert any(f for _, f, _ in pts) and not pts[0][1]  # it goes past the collapse
        kw = {"ideal": {"plant": "paper", "actuators": "ideal"},
              "physical": {"plant": "full", "actuators": "physical"}}[setting]
        for s, failed, rmse in (pts[1], pts[-1]):
            r = qb.simulate("pd", "paper-ramp", disturbance_scale=s, log_every=0, **kw)
            assert r.status.failed == failed
            assert r.metrics["rmse_pos"] == pytest.approx(rmse, rel=1e-12)


def test_closed_loop_damping_matches_the_outer_loop_theory():
    # backstepping's x channel is PD with Kp = 1 + k1 k2, Kd = k1 + k2 (docs/model.md §5):
    # with a fast attitude loop and command filter and well damped z and yaw, the slowest,
    # least damped pole is that loop's: ζ = (k1 + k2) / (2 √(1 + k1 k2)), ωn = √(1 + k1 k2)
    g = controller_spec("bsc").default_gains().with_values(
        k1_xy=1.0, k2_xy=0.2, k1_att=60.0, k2_att=60.0, k1_z=3.0, k2_z=3.0, filter_wn=200.0)
    d = closed_loop_damping("bsc", g)
    zeta = 1.2 / (2 * math.sqrt(1.2))
    assert d.zeta == pytest.approx(zeta, rel=0.02)
    assert d.wn == pytest.approx(math.sqrt(1.2), rel=0.02)
    assert d.zeta is not None and not d.low
    # a switching law has no linearisation: said, not a number
    smc = closed_loop_damping("smc")
    assert smc.zeta is None and "not differentiable" in smc.reason


def test_closed_loop_damping_agrees_with_a_simulated_step():
    # independent check: the logarithmic decrement of a simulated x offset at hover; a fast
    # command filter, so the outer loop is the PD of theory, ζ = kd / (2 √kp) = 0.2 (with
    # the default 50 rad/s filter its lag takes the damping down to about 0.16)
    g = controller_spec("pd").default_gains().with_values(kp_xy=4.0, kd_xy=0.8, filter_wn=500.0)
    d = closed_loop_damping("pd", g)
    from quadbench.trajectories import Hover

    x0 = np.zeros(12)
    x0[8], x0[10] = 0.01, 8.0
    r = qb.simulate("pd", "paper-nominal", gains=g, trajectory=Hover(x=0.0, y=8.0, z=0.0),
                    x0=x0, duration=12.0, log_every=1)
    x = r.x[:, 8]
    peaks = [i for i in range(1, x.size - 1) if abs(x[i]) > abs(x[i - 1])
             and abs(x[i]) >= abs(x[i + 1]) and abs(x[i]) > 1e-6]
    a = [abs(x[i]) for i in peaks[:3]]
    delta = math.log(a[0] / a[1])  # half-period decrement of |x|
    zeta_sim = delta / math.sqrt(math.pi**2 + delta**2)
    assert d.zeta == pytest.approx(zeta_sim, abs=0.03)
    assert d.zeta == pytest.approx(0.8 / (2 * math.sqrt(4.0)), abs=0.03)


def test_fair_comparison_flags_a_lightly_damped_tuned_result(res):
    row = next(r for r in res.fair if r.controller == "bsc")
    assert row.damping[0].zeta > LOW_DAMPING  # the defaults are well damped
    assert row.damping[1].zeta < LOW_DAMPING
    concerns = row.concerns()
    assert any("lightly damped" in c for c in concerns)
    before, after = row.metrics["breaking scale ideal"]
    assert any("lowers the breaking scale" in c for c in concerns) == (
        after < before * (1 - row.breaking_tol))
    untuned = next(r for r in res.fair if r.controller == "pd")
    assert untuned.concerns() == [] and untuned.damping[1] is None


def test_static_figures_are_written_as_png_svg_and_pdf_at_one_width(res, tmp_path):
    import re

    from quadbench.report.figures import FULL_WIDTH, STYLE, figure_specs
    from quadbench.report.html import write_report

    specs = [f for f in figure_specs(res)
             if f[0] in ("paper_path3d_paper-ramp", "paper_smc_paper-ramp", "compare_breaking",
                         "literal_onset")]
    write_report(res, tmp_path, specs, formats=("png", "svg", "pdf"), jobs=2)
    width_pt = FULL_WIDTH * 72
    for stem, _, _ in specs:
        png = (tmp_path / "figures" / f"{stem}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert int.from_bytes(png[16:20], "big") == round(FULL_WIDTH * STYLE["savefig.dpi"])
        svg = (tmp_path / "figures" / f"{stem}.svg").read_text()
        assert re.search(r'<svg[^>]*width="([\d.]+)pt"', svg).group(1) == f"{width_pt:g}"
        assert "DejaVu Sans" in svg  # text kept as text in the figure's font
        pdf = (tmp_path / "figures" / f"{stem}.pdf").read_bytes()
        assert pdf[:5] == b"%PDF-"
        box = re.search(rb"/MediaBox \[ *0 0 ([\d.]+) ([\d.]+) *\]", pdf)
        assert float(box.group(1)) == pytest.approx(width_pt)


def test_pdf_fonts_are_subset_from_copies_without_the_layout_tables(tmp_path, monkeypatch):
    import io
    import zlib

    import matplotlib.pyplot as plt
    from fontTools.ttLib import TTFont
    from matplotlib import font_manager
    from matplotlib.backends import _backend_pdf_ps as pdfps

    from quadbench.report.pdffonts import LAYOUT_TABLES, _lean_copy, lean_pdf_fonts

    monkeypatch.setenv("QUADBENCH_CACHE_DIR", str(tmp_path))
    path = font_manager.findfont("DejaVu Sans")
    full, lean = TTFont(path), TTFont(_lean_copy(path, 0))
    # the same glyphs, numbered alike, with the same outlines and advances; no shaping tables
    assert lean.getGlyphOrder() == full.getGlyphOrder()
    assert all(t in full and t not in lean for t in LAYOUT_TABLES)
    for name in ("A", "psi", "degree", "minus"):
        assert lean["glyf"][name].getCoordinates(lean["glyf"])[0] == \
            full["glyf"][name].getCoordinates(full["glyf"])[0]
        assert lean["hmtx"][name] == full["hmtx"][name]
    # a PDF saved within: its fonts are subset from the copy and embedded as TrueType
    used = []
    original = pdfps.get_glyphs_subset
    monkeypatch.setattr(pdfps, "get_glyphs_subset",
                        lambda f, g: used.append(str(f)) or original(f, g))
    buf = io.BytesIO()
    with publication_style():  # TrueType (Type 42) fonts in PDFs
        fig, ax = plt.subplots()
        ax.set_xlabel("ψ [°] − 2 m")
        with lean_pdf_fonts():
            fig.savefig(buf, format="pdf")
        plt.close(fig)
    assert used
    assert all(u.startswith(str(tmp_path / "fonts")) for u in used)
    pdf = buf.getvalue()
    assert b"/CIDFontType2" in pdf and b"/FontFile2" in pdf
    # the embedded font programs hold the glyphs of the label
    import re

    glyphs: set[str] = set()
    refs = re.findall(rb"/FontFile2 (\d+) 0 R", pdf)
    assert refs
    for ref in refs:
        obj = pdf.index(b"\n" + ref + b" 0 obj")
        start = pdf.index(b"stream", obj) + len(b"stream\n")
        font = TTFont(io.BytesIO(zlib.decompressobj().decompress(pdf[start:])))
        assert not any(t in font for t in LAYOUT_TABLES)
        glyphs |= set(font.getGlyphOrder())
    assert {"psi", "degree", "minus", "two", "m"} <= glyphs


def test_figure_jobs_draw_the_state_they_forked_with_and_give_back_the_rest(tmp_path):
    # early workers see the results as they were when they started; figures they had not
    # begun are drawn by new workers, which see the results as they are then
    from quadbench.report.drawing import FigureJobs, write_figures

    state = {"title": "early"}

    def make():
        fig, ax = plt.subplots()
        ax.set_title(state["title"])
        return fig

    specs = [(f"f{i}", "", make) for i in range(6)]
    jobs = FigureJobs(specs[:3], ("svg",), tmp_path, 1)
    try:
        state["title"] = "late"
        pngs = write_figures(specs, ("svg",), tmp_path, 2, started=jobs)
        drawn_early = set(jobs.stems)
    finally:
        jobs.close()
    assert pngs == [None] * 6  # none of them is embedded in a page
    texts = {p.stem: p.read_text() for p in tmp_path.glob("*.svg")}
    assert set(texts) == {s for s, _c, _m in specs}  # each written once, all there
    said_early = {s for s, t in texts.items() if ">early<" in t}
    assert said_early == drawn_early and drawn_early <= {"f0", "f1", "f2"}
    assert all(">late<" in texts[s] for s in set(texts) - said_early)


# -- issue 29: decimation, colours, collapses, close-ups, labels, the new figures -----------
def _brute_buckets(x, columns, log_x=False):
    """Bucket of every sample, one at a time (the reduction's definition, not its code)."""
    xs = [math.log10(v) for v in x] if log_x else list(x)
    lo, hi = xs[0], xs[-1]
    return [min(int((v - lo) / (hi - lo) * columns), columns - 1) for v in xs]


@pytest.mark.parametrize("log_x", [False, True])
def test_decimation_keeps_every_columns_extremes_and_shrinks_a_long_series(log_x):
    from quadbench.report.interactive import minmax_indices

    rng = np.random.default_rng(29)
    n, columns = 30_000, 400
    x = np.sort(rng.uniform(1.0, 1000.0, n)) if log_x else np.sort(rng.uniform(0, 60, n))
    y = np.cumsum(rng.normal(size=n))
    y[8000:15000] = 2.5  # a constant stretch
    y[20000] = 80.0  # a spike of one sample
    idx = minmax_indices(x, y, columns, log_x=log_x)
    assert idx.size < n / 10 and np.all(np.diff(idx) > 0)
    assert idx[0] == 0 and idx[-1] == n - 1
    assert 20000 in idx  # the spike survives
    xd, yd = x[idx], y[idx]
    buckets = _brute_buckets(x, columns, log_x)
    members: dict[int, list[int]] = {}
    for i, b in enumerate(buckets):
        members.setdefault(b, []).append(i)
    for b, ii in members.items():
        # drawn as a line through the kept samples, each bucket reaches its own extremes
        drawn = np.interp(x[ii], xd, yd)
        assert drawn.max() == pytest.approx(max(y[ii]), abs=1e-12), b
        assert drawn.min() == pytest.approx(min(y[ii]), abs=1e-12), b
    # the constant stretch costs its two ends, not two samples per bucket
    assert np.sum(yd == 2.5) == 2
    # short series, and x that is not increasing, are kept whole
    assert minmax_indices(x[:1000], y[:1000], columns).size == 1000
    assert minmax_indices(x[::-1], y, columns).size == n


def test_decimation_keeps_a_gap_a_gap():
    from quadbench.report.interactive import minmax_indices

    x = np.linspace(0, 10, 20_000)
    y = np.sin(x)
    y[5020:5050] = np.nan  # a gap inside one pixel column (100 samples each here)
    y[12000:13000] = np.nan  # and one over ten columns
    idx = minmax_indices(x, y, 200)
    kept = y[idx]
    for start, end in ((5020, 5050), (12000, 13000)):
        inside = (idx >= start) & (idx < end)
        assert np.isnan(kept[inside]).any()  # the line breaks there
        before = np.flatnonzero(idx < start)[-1]
        assert idx[before] == start - 1 and np.isfinite(kept[before])


def test_no_controller_is_drawn_in_grey():
    from quadbench.report.style import CONTROLLER_ORDER, NO_DISTURBANCE

    def chroma(h):
        rgb = [int(h[i:i + 2], 16) for i in (1, 3, 5)]
        return max(rgb) - min(rgb)

    assert chroma(NO_DISTURBANCE) < 10  # grey means "without disturbance"
    for c in (*CONTROLLER_ORDER, "a-plugin-controller", "another-one"):
        assert chroma(hex_color(c)) >= 60, c
    colours = [hex_color(c) for c in CONTROLLER_ORDER]
    assert len(set(colours)) == len(colours)


def test_a_collapse_is_drawn_at_its_rmse_until_the_collapse(res):
    import quadbench as qb

    spec = plots.rmse_scale(DataStore(), res)
    assert not any(a.get("text") == "×" for a in spec["layout"]["annotations"])
    store = DataStore()
    spec = plots.rmse_scale(store, res)
    out = [t for t in spec["data"] if "left the tube" in t["name"]]
    assert out and all("RMSE until then" in t["name"] for t in out)
    tr = next(t for t in out if t["meta"]["controller"] == "pd" and t["name"].startswith("ideal"))
    xs, ys = store.values(tr["x"]), store.values(tr["y"])
    # the mark of the largest scale: that run, simulated here, left the tube with this RMSE
    k = int(np.argmax(xs))
    r = qb.simulate("pd", "paper-ramp", disturbance_scale=float(xs[k]), log_every=0,
                    plant="paper", actuators="ideal")
    assert r.status.failed
    assert r.metrics["rmse_pos"] == pytest.approx(float(ys[k]), rel=1e-6)
    # the static figure marks the same runs at the same heights (data coordinates)
    from quadbench.report.figures import fig_rmse_scale

    with publication_style():
        fig = fig_rmse_scale(res)
    try:
        ax = fig.axes[list(res.controllers).index("pd")]
        marks = [ln for ln in ax.lines if ln.get_marker() == "x"]
        assert marks and marks[0].get_transform() == ax.transData
        np.testing.assert_allclose(np.sort(marks[0].get_ydata()), np.sort(ys), rtol=1e-6)
    finally:
        plt.close(fig)


def test_close_up_axes_have_a_floor_so_round_off_reads_flat(res):
    from quadbench.report.style import CLOSEUP_FLOOR

    store = DataStore()
    for c, chatters in (("bsc", False), ("smc", True)):
        spec = plots.paper_sheet(store, res, c, "paper-nominal")
        panels = [t for t in spec["data"] if t["name"].startswith("1 ms steps")]
        assert len(panels) == 4
        inp = res.inputs[("paper-nominal", c)]
        t = panels[1]  # U2
        y = store.values(t["y"])
        lo, hi = spec["layout"]["yaxis" + t["yaxis"][1:]]["range"]
        dev = inp.zoom_u[:, 1] - inp.zoom_u[:, 1].mean()
        scale = np.max(np.abs(y)) / np.max(np.abs(dev)) if np.max(np.abs(dev)) else 1.0
        # the axis spans at least the floor of the input's range (in the axis' unit)
        span = (inp.high[:, 1].max() - inp.low[:, 1].min()) * scale
        assert hi - lo >= CLOSEUP_FLOOR * span * (1 - 1e-6)  # y is stored as float32
        filled = np.ptp(y) / (hi - lo)
        assert (filled > 0.5) if chatters else (filled < 1e-3), (c, filled)


def test_every_window_label_states_the_window_it_draws(res, figures):
    from quadbench.report.style import filter_seconds, filtered_mean

    inp = res.inputs[("paper-ramp", "smc")]
    window_ms = 1000 * inp.window
    assert window_ms == pytest.approx(20.0)
    # the moving mean's length, by brute force: a unit step through it rises over that many
    step = np.zeros((401, 1))
    step[200:] = 1.0
    t = inp.t[:401]
    rising = np.flatnonzero((filtered_mean(t, step)[:, 0] > 0) &
                            (filtered_mean(t, step)[:, 0] < 1)).size
    length = (rising + 1) * float(t[1] - t[0])
    assert filter_seconds(t) == pytest.approx(length)
    spec = plots.paper_sheet(DataStore(), res, "smc", "paper-ramp")
    names = {tr["name"] for tr in spec["data"]}
    assert f"{window_ms:.0f} ms mean" in names and f"{length:.2g} s moving mean" in names
    fig = dict((stem, f) for stem, _, f in figures)["paper_smc_paper-ramp"]
    texts = " ".join(t.get_text() for t in _drawn_texts(fig))
    assert f"{window_ms:.0f} ms mean" in texts and f"{length:.2g} s moving mean" in texts
    assert "60 ms" not in texts


def test_a_run_in_the_tube_is_said_to_stay_in_it(res, figures):
    spec = plots.paper_sheet(DataStore(), res, "bsc", "paper-nominal")
    assert res.runs[("ideal", "paper-nominal", "bsc")].ok
    title = spec["layout"]["title"]["text"]
    assert f"stayed in the {COLLAPSE_RADIUS:g} m tube" in title and "held" not in title
    for stem, _, fig in figures:
        texts = " ".join(t.get_text() for t in _drawn_texts(fig))
        assert "held)" not in texts and "held;" not in texts, stem


def test_breaking_bars_show_tube_exit_and_loss_of_control_apart(res, figures):
    store = DataStore()
    spec = plots.breaking_bars(store, res)
    loss = res.loss
    assert len(loss) == 2 * len(res.controllers)  # every law has its loss-of-control scale
    bars = [t for t in spec["data"] if t["type"] == "bar" and t.get("meta")]
    for setting, ax in (("ideal", "x"), ("physical", "x2")):
        for c in res.controllers:
            mine = [t for t in bars if t["meta"]["controller"] == c and t["xaxis"] == ax]
            tube = [t for t in mine if t["name"].startswith("tube exit")]
            lost = [t for t in mine if t["name"].startswith("loss of control")]
            b = res.breaking[(setting, c)]
            assert len(tube) == 1 and tube[0]["x"] == [b.scale]
            assert tube[0]["error_x"]["array"][0] == pytest.approx(b.bracket[1] - b.scale)
            assert tube[0]["error_x"]["arrayminus"][0] == pytest.approx(b.scale - b.bracket[0])
            lb = loss[(setting, c)]
            assert len(lost) == 1 and lost[0]["x"] == [lb.scale]
            assert lost[0]["error_x"]["array"][0] == pytest.approx(lb.bracket[1] - lb.scale)
            assert lost[0]["y"][0] < tube[0]["y"][0]  # two bars, never one
    # the static figure: one set of bars per kind and setting, with the same lengths
    fig = dict((stem, f) for stem, _, f in figures)["compare_breaking"]
    from matplotlib.container import BarContainer

    for ax, setting in zip(fig.axes[:2], ("ideal", "physical"), strict=True):
        sets = [cont for cont in ax.containers if isinstance(cont, BarContainer)]
        widths = [sorted(p.get_width() for p in cont) for cont in sets]
        assert sorted(res.breaking[(setting, c)].scale for c in res.controllers) in widths
        assert sorted(loss[(setting, c)].scale for c in res.controllers) in widths


def test_the_chattering_spectrum_figure(res, figures):
    store = DataStore()
    spec = plots.input_spectra(store, res)
    lines = [t for t in spec["data"] if t["type"] == "scatter"]
    assert {t["meta"]["controller"] for t in lines} == set(FIGURE_SET)
    assert all(spec["layout"][k]["type"] == "log" for k in ("xaxis", "yaxis", "xaxis2"))
    smc = next(t for t in lines if t["meta"]["controller"] == "smc" and t["xaxis"] == "x")
    inp = res.inputs[("paper-nominal", "smc")]
    f, a = store.values(smc["x"]), store.values(smc["y"])
    keep = inp.freq > 0
    np.testing.assert_allclose(f, inp.freq[keep], rtol=1e-6)
    np.testing.assert_allclose(a, inp.amp[keep, 1], rtol=1e-6)
    # switching puts energy at high frequency: above 100 Hz smc's U2 is far above bsc's
    bsc = next(t for t in lines if t["meta"]["controller"] == "bsc" and t["xaxis"] == "x")
    hi = f > 100
    assert np.median(a[hi]) > 1e3 * np.median(store.values(bsc["y"])[hi])
    fig = dict((stem, f) for stem, _, f in figures)["spectrum_u2"]
    assert [ax.get_xscale() for ax in fig.axes] == ["log", "log"]
    assert all(len(ax.lines) == len(FIGURE_SET) for ax in fig.axes)
