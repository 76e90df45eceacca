"""Plots of result documents with matplotlib (Debian python3-matplotlib).

Each function takes a result document (a dict or a ``Result``) and RETURNS
a matplotlib Figure; nothing is written unless you save it::

    from rotorclient import plot
    fig = plot.orbit(result)                 # in Jupyter: shown inline
    plot.save(fig, "orbit.pdf")              # .png (dpi=), .pdf, .svg

  orbit        y against x of each output node (µm), with the stator
               clearance circle and centre of each rubbing disk
  spectrum     amplitude against order, x and y; axis to the last
               significant peak (``max_order=``), ``log=True``
  bifurcation  Poincaré points against the swept parameter by regime;
               failed points marked at their value, counted, with reasons
  waterfall    order-by-parameter heat map of the amplitude (``log=``)
  campbell     damped natural frequencies and damping ratio over speed,
               the 1x line (``lines=(0.5, 1, 2)`` for more), critical speeds
  mode_shapes  the mode shape at each critical speed of a Campbell diagram
               (signed semi-major axis along the shaft)
  regime_map   a heat map of regime labels over two parameters
  unbalance_response  the Bode plot of the linear unbalance response: the
               orbit's semi-major axis (log) and the phase of x (degrees)
               against speed, one curve per node and excitation line
  frequency_response  the receptances (m/N, log) and their phase against
               the excitation frequency, x and y of each node, to the unit
               force at the sweep's input
  critical_speed_map  the undamped critical speeds against the support
               stiffness (log-log), the swept bearings' own stiffness over
               speed, and where the modes meet them
  model        a drawing of the rotor (rotorclient.draw)
  continuation, periodic, stability   plot_stability.py (docs/stability.md)

``plot_result(result, out_dir, stem)`` draws every plot the result has
and saves them (the CLI's ``plot``).  Titles state speed, attitude, G and
the swept parameter; legends sit outside the data.

Backend: matplotlib's own choice, except that Agg is selected when there
is no display and no Jupyter kernel (a script on a server), so that
nothing is forced on a notebook or a desktop session.  matplotlib is
imported only when plotting; without it ``MatplotlibMissing`` says how to
install it.
"""
import math
import os
import sys

from . import model as model_mod
from .result import Result, failure_text, param_unit

UM = 1e6  # metres to micrometres

INSTALL_HINT = ("matplotlib is needed for plots: install it with\n"
                "  sudo apt-get install python3-matplotlib\n"
                "and run with the system Python: /usr/bin/python3 -m rotorclient plot ...\n"
                "(or: pip install matplotlib, for the Python you use)")

REGIME_COLOURS = {"period-1": "#1f77b4", "period-n": "#2ca02c", "quasi-periodic": "#ff7f0e",
                  "chaotic": "#d62728", "unresolved": "#7f7f7f", "failed": "#000000"}
OTHER_REGIME = "#bcbd22"   # a label this client does not know yet
FAILED_COLOUR = "#d62728"
LINEAR_ANALYSES = ("campbell", "unbalance_response", "critical_speed_map")   # no run speed, no rub
LINEAR_AT_SPEED = ("frequency_response",)   # linear, at the run speed: no rub
LINE_STYLES = ("-", "--", "-.", ":")   # unbalance response: one per excitation line
FORMATS = ("png", "pdf", "svg")
SIGNIFICANT = 0.01   # a peak of at least 1 % of the largest amplitude counts
MAX_REASONS = 6      # failure reasons written under a plot


class MatplotlibMissing(RuntimeError):
    """matplotlib cannot be imported; the message says how to install it."""


def in_jupyter():
    """True inside a Jupyter (IPython) kernel."""
    return "ipykernel" in sys.modules


def has_display():
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or \
        sys.platform in ("darwin", "win32")


def _pyplot():
    try:
        import matplotlib
        if not os.environ.get("MPLBACKEND") and not in_jupyter() and not has_display():
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MatplotlibMissing(INSTALL_HINT) from None
    return plt


def _new_figure(figsize, **kw):
    """A figure with constrained layout (legends outside the axes fit)."""
    return _pyplot().figure(figsize=figsize, layout="constrained", **kw)


def _finish(fig):
    """Returns fig.  A figure that no GUI will show (Agg, or Jupyter, which
    displays the returned figure itself) is released from pyplot, so that
    many plots do not pile up; on a desktop backend it stays for
    plt.show()."""
    plt = _pyplot()
    import matplotlib
    backend = matplotlib.get_backend().lower()
    if in_jupyter() or backend in ("agg", "pdf", "svg", "ps", "cairo", "template"):
        plt.close(fig)
    return fig


def _legend_outside(ax, **kw):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  fontsize="small", **kw)


def save(fig, path, dpi=150):
    """Saves fig as PNG (at dpi), PDF or SVG by path's extension; returns
    path."""
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in FORMATS:
        raise ValueError("%s: save as .png, .pdf or .svg" % path)
    fig.savefig(path, dpi=dpi, format=ext)
    return path


# ---- titles -------------------------------------------------------------

def _fmt(v):
    return "%g" % v


def swept_text(result):
    """'G swept 2.5…10' / 'speed Ω swept 500…3000 rad/s', or '' for a
    response."""
    r = result if isinstance(result, Result) else Result(result)
    sec = r.sweep
    if sec is None:
        return ""
    param = r.param
    values = (sec.get("values") or sec.get("stiffness") or sec.get("frequencies") or
              sec.get("speeds") or [])
    unit = param_unit(param)
    name = {"speed": "speed Ω", "G": "G", "maneuver.v": "flight speed v",
            "k": "support stiffness k", "frequency": "frequency ω"}.get(param, param)
    if not values:
        return "%s swept" % name
    lo, hi = values[0], values[-1]
    return "%s swept %s…%s%s (%d points)" % (name, _fmt(lo), _fmt(hi), " " + unit if unit else "",
                                             len(values))


def title(result):
    """The conditions of a result in one line: speed (unless swept),
    attitude and G (unless swept), rub, the swept parameter."""
    r = result if isinstance(result, Result) else Result(result)
    req = r.request
    param = r.param
    parts = []
    if param:
        parts.append(swept_text(r))
    linear = req.get("analysis") in LINEAR_ANALYSES
    if not linear and param != "speed" and "speed" in req:
        parts.append("Ω = %s rad/s" % _fmt(req["speed"]))
    att = req.get("attitude", "none")
    if att != "none":
        parts.append(att if param == "G" else "%s, G = %s" % (att, _fmt(req.get("G", 0))))
    elif param != "G" and not linear:
        parts.append("no maneuver")
    rub = [d for d, on in sorted((req.get("rub") or {}).items()) if on]
    linear = linear or req.get("analysis") in LINEAR_AT_SPEED
    if rub and not linear:
        parts.append("rub " + ", ".join(rub))
    elif not linear and "rub" in req:
        parts.append("no rub")
    return " · ".join(parts) or "paper model"


def param_label(param):
    """Axis label with unit for a sweep parameter."""
    special = {"speed": "speed Ω (rad/s)", "G": "maneuver load G",
               "maneuver.v": "flight speed v (m/s)"}
    if param in special:
        return special[param]
    unit = param_unit(param)
    return "%s (%s)" % (param, unit) if unit else param


def dof_label(dof, model=None):
    """Axis label for a DOF such as disk1.y, with its shaft when known."""
    return "%s (µm)" % model_mod.dof_label(dof, model)


# ---- failed points ------------------------------------------------------------

def _mark_failures(fig, ax, r, values_of=None):
    """Marks each failed sweep point at its parameter value (a cross on the
    bottom of the axes and a dotted line), counts them in the legend and
    writes their reasons under the plot; returns the count."""
    failures = r.failures
    if not failures:
        return 0
    import matplotlib.transforms as mtransforms
    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    xs = [f["value"] for f in failures]
    for x in xs:
        ax.axvline(x, color=FAILED_COLOUR, lw=0.6, ls=":", alpha=0.7)
    ax.scatter(xs, [0.02] * len(xs), transform=trans, marker="x", s=36, color=FAILED_COLOUR,
               zorder=5, clip_on=False, label="failed (%d of %d)" % (
                   len(failures), len(values_of or r.sweep.get("values") or
                                      r.sweep.get("speeds") or [])),
               gid="failed-points")
    lines = [failure_text(f, r.param) for f in failures[:MAX_REASONS]]
    if len(failures) > MAX_REASONS:
        lines.append("… and %d more (rotorclient result --csv --table failures)"
                     % (len(failures) - MAX_REASONS))
    fig.text(0.01, 0.0, "Failed points:\n" + "\n".join(lines), fontsize="x-small",
             color=FAILED_COLOUR, va="bottom", ha="left", gid="failure-reasons")
    return len(failures)


def _reserve_reason_space(fig, r):
    n = min(len(r.failures), MAX_REASONS + 1)
    if n:
        fig.get_layout_engine().set(rect=(0, 0.04 + 0.028 * (n + 1), 1, 1 - 0.04 - 0.028 * (n + 1)))


# ---- the plots ------------------------------------------------------------------

def orbit(result, nodes=None, clearance=True, figsize=(7.5, 5.5)):
    """y against x (µm) of the output nodes (default all), equal scales; for
    a rubbing disk the stator clearance circle (radius: the disk's rub
    delta) about the stator centre ("rest": its static position, "axis":
    the origin, or {x, y})."""
    r = Result(result)
    fig = _new_figure(figsize)
    ax = fig.add_subplot()
    colours = _pyplot().rcParams["axes.prop_cycle"].by_key()["color"]
    entries = [o for o in r.get("orbit") or [] if not nodes or o["node"] in nodes]
    if not entries:
        raise ValueError("the result has no orbit%s" % (" of %s" % ", ".join(nodes) if nodes else ""))
    for i, o in enumerate(entries):
        c = colours[i % len(colours)]
        ax.plot([v * UM for v in o["x"]], [v * UM for v in o["y"]], lw=0.8, color=c,
                label=model_mod.entry_label(o, r.model))
        cl = model_mod.clearance(r, o["node"]) if clearance else None
        if cl:
            import matplotlib.patches as mpatches
            cx, cy, rad = cl
            ax.add_patch(mpatches.Circle((cx * UM, cy * UM), rad * UM, fill=False, ls="--",
                                         lw=1.0, color=c, gid="clearance-" + o["node"],
                                         label="%s clearance (δ = %g µm)" % (o["node"], rad * UM)))
            ax.plot([cx * UM], [cy * UM], marker="+", ms=10, color=c, ls="none",
                    gid="stator-" + o["node"], label="%s stator centre" % o["node"])
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    ax.set_title("Orbit: " + title(r), fontsize="medium")
    return _finish(fig)


def significant_order(spec, fraction=SIGNIFICANT):
    """The order of the last peak (x or y) of at least fraction × the
    largest amplitude of the spectrum: where the axis can end."""
    amps = [a for a in list(spec["amp_x"]) + list(spec["amp_y"]) if a is not None]
    top = max(amps) if amps else 0.0
    orders = [p["order"] for p in (spec.get("peaks_x") or []) + (spec.get("peaks_y") or [])
              if top > 0 and p["amp"] >= fraction * top]
    return max(orders) if orders else None


def spectrum(result, log=False, max_order=None, figsize=(8, 3.4)):
    """Amplitude (µm) against order (multiples of the rotation frequency),
    x and y, one panel per output node.  The order axis ends a little past
    the last significant peak (>= 1 % of the largest amplitude) unless
    max_order is given; log=True for a logarithmic amplitude axis."""
    r = Result(result)
    specs = r.get("spectrum") or []
    if not specs:
        raise ValueError("the result has no spectrum")
    fig = _new_figure((figsize[0], figsize[1] * len(specs)))
    axes = fig.subplots(len(specs), 1, squeeze=False)[:, 0]
    for ax, s in zip(axes, specs):
        for comp, colour in (("x", "#1f77b4"), ("y", "#ff7f0e")):
            amp = [v * UM for v in s["amp_" + comp]]
            ax.plot(s["order"], amp, lw=0.9, color=colour, label=comp)
        top_order = max_order
        if top_order is None:
            last = significant_order(s)
            top_order = max(1.5, 1.15 * last + 0.25) if last is not None else s["order"][-1]
        top_order = min(top_order, s["order"][-1]) if s["order"] else top_order
        ax.set_xlim(0, top_order)
        amps = [v * UM for v in list(s["amp_x"]) + list(s["amp_y"]) if v]
        if log:
            ax.set_yscale("log")
            if amps:
                ax.set_ylim(max(amps) * 1e-5, max(amps) * 2)
        for comp in ("x", "y"):
            top = max(amps) / UM if amps else 0
            for p in s.get("peaks_" + comp) or []:
                if p["order"] <= top_order and top and p["amp"] >= SIGNIFICANT * top and comp == "y":
                    ax.annotate(p.get("label") or "%.3g" % p["order"],
                                (p["order"], p["amp"] * UM), textcoords="offset points",
                                xytext=(0, 4), ha="center", fontsize="x-small")
        ax.set_xlabel("order (multiples of f = %.2f Hz)" % s["f_rot_hz"])
        ax.set_ylabel("amplitude (µm)")
        ax.grid(alpha=0.3, which="both" if log else "major")
        _legend_outside(ax, title=model_mod.entry_label(s, r.model))
    axes[0].set_title("Spectrum: " + title(r), fontsize="medium")
    return _finish(fig)


def bifurcation(result, figsize=(9, 5)):
    """Poincaré points of the sweep's DOF against the swept parameter,
    coloured by regime (an unknown regime label gets a colour of its
    own); failed points marked at their value with their reasons."""
    r = Result(result)
    b = r["bifurcation"]
    fig = _new_figure(figsize)
    _reserve_reason_space(fig, r)
    ax = fig.add_subplot()
    by_regime = {}
    for value, pts, regime in zip(b["values"], b["points"], b["regime"]):
        xs, ys = by_regime.setdefault(regime, ([], []))
        xs.extend([value] * len(pts))
        ys.extend(p * UM for p in pts)
    for regime, (xs, ys) in sorted(by_regime.items()):
        if regime == "failed":
            continue
        ax.scatter(xs, ys, s=4, color=REGIME_COLOURS.get(regime, OTHER_REGIME), label=regime,
                   gid="regime-" + regime)
    if b["values"]:
        lo, hi = min(b["values"]), max(b["values"])
        pad = 0.02 * (hi - lo or 1)
        ax.set_xlim(lo - pad, hi + pad)
    _mark_failures(fig, ax, r)
    ax.set_xlabel(param_label(b["param"]))
    ax.set_ylabel("Poincaré points, " + dof_label(b["dof"], r.model))
    ax.grid(alpha=0.3)
    _legend_outside(ax, markerscale=3)
    ax.set_title("Bifurcation: " + title(r), fontsize="medium")
    return _finish(fig)


def _edges(values):
    """Cell edges around sorted centre values (for a heat map)."""
    if len(values) == 1:
        d = abs(values[0]) * 0.1 or 0.5
        return [values[0] - d, values[0] + d]
    mids = [(a + b) / 2 for a, b in zip(values, values[1:])]
    return [values[0] - (mids[0] - values[0])] + mids + [values[-1] + (values[-1] - mids[-1])]


def waterfall(result, log=False, figsize=(9, 5)):
    """The waterfall as a heat map: order (x) by swept parameter (y), colour
    the amplitude (µm; log=True: logarithmic colour scale).  A failed
    point's row is left empty and marked."""
    r = Result(result)
    w = r["waterfall"]
    comp = "amp_y" if "amp_y" in w else "amp_x"
    import numpy as np
    from matplotlib.colors import LogNorm
    values = list(w["values"])
    order = list(w["order"])
    idx = sorted(range(len(values)), key=lambda i: values[i])
    grid = np.full((len(values), len(order)), np.nan)
    for row_i, i in enumerate(idx):
        row = w[comp][i]
        if row:
            grid[row_i, :len(row)] = np.array(row[:len(order)]) * UM
    fig = _new_figure(figsize)
    _reserve_reason_space(fig, r)
    ax = fig.add_subplot()
    yv = [values[i] for i in idx]
    good = grid[np.isfinite(grid)]
    norm = None
    if log and good.size and good.max() > 0:
        norm = LogNorm(vmin=max(good.max() * 1e-5, good[good > 0].min()), vmax=good.max())
        grid = np.where(grid > 0, grid, np.nan)
    mesh = ax.pcolormesh(_edges(order) if len(order) > 1 else [0, 1], _edges(yv),
                         np.ma.masked_invalid(grid), shading="flat", cmap="viridis", norm=norm,
                         gid="waterfall-map")
    if good.size and len(order) > 1:
        # the order axis ends past the last order with a significant amplitude
        col_max = np.nanmax(np.where(np.isfinite(grid), grid, -np.inf), axis=0)
        sig = [o for o, a in zip(order, col_max) if a >= SIGNIFICANT * 5 * good.max()]
        if sig:
            ax.set_xlim(0, min(order[-1], max(1.5, 1.15 * max(sig) + 0.25)))
    fig.colorbar(mesh, ax=ax, label="amplitude %s (µm)" % model_mod.dof_label(w["dof"], r.model))
    if r.failures:
        import matplotlib.transforms as mtransforms
        trans = mtransforms.blended_transform_factory(ax.transAxes, ax.transData)
        fv = [f["value"] for f in r.failures]
        ax.scatter([0.01] * len(fv), fv, transform=trans, marker="x", s=36,
                   color=FAILED_COLOUR, clip_on=False, gid="failed-points",
                   label="failed (%d of %d)" % (len(fv), len(values)))
        for v in fv:
            ax.axhline(v, color=FAILED_COLOUR, lw=0.6, ls=":")
        lines = [failure_text(f, r.param) for f in r.failures[:MAX_REASONS]]
        fig.text(0.01, 0.0, "Failed points:\n" + "\n".join(lines), fontsize="x-small",
                 color=FAILED_COLOUR, va="bottom", gid="failure-reasons")
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), fontsize="small", frameon=False)
    ax.set_xlabel("order (multiples of f)")
    ax.set_ylabel(param_label(w["param"]))
    ax.set_title("Waterfall: " + title(r), fontsize="medium",
                 loc="right" if r.failures else "center")
    return _finish(fig)


def regime_map(result, figsize=(9, 5.5)):
    """A regime map as a heat map of labels: x by y, one colour per regime
    (the legend, outside the data, counts each); failed cells black."""
    r = Result(result)
    mp = r["regime_map"]
    import numpy as np
    from matplotlib.colors import ListedColormap
    xs, ys = list(mp["x"]["values"]), list(mp["y"]["values"])
    ox = sorted(range(len(xs)), key=lambda i: xs[i])
    oy = sorted(range(len(ys)), key=lambda i: ys[i])
    labels = sorted({lab for row in mp["regime"] for lab in row})
    colours = [REGIME_COLOURS.get(lab, "#000000" if lab == "failed" else OTHER_REGIME)
               for lab in labels]
    grid = np.array([[labels.index(mp["regime"][iy][ix]) for ix in ox] for iy in oy], dtype=float)
    fig = _new_figure(figsize)
    ax = fig.add_subplot()
    ax.pcolormesh(_edges([xs[i] for i in ox]), _edges([ys[i] for i in oy]), grid,
                  shading="flat", cmap=ListedColormap(colours), vmin=-0.5,
                  vmax=len(labels) - 0.5, gid="regime-map")
    from matplotlib.patches import Patch
    counts = mp.get("counts") or {}
    ax.legend(handles=[Patch(color=c, label="%s (%d)" % (lab, counts.get(lab, 0)))
                       for lab, c in zip(labels, colours)],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    ax.set_xlabel(param_label(mp["x"]["param"]))
    ax.set_ylabel(param_label(mp["y"]["param"]))
    req = r.request
    parts = []
    swept = (mp["x"]["param"], mp["y"]["param"])
    if "speed" not in swept and "speed" in req:
        parts.append("Ω = %s rad/s" % _fmt(req["speed"]))
    att = req.get("attitude", "none")
    if att != "none":
        parts.append(att if "G" in swept else "%s, G = %s" % (att, _fmt(req.get("G", 0))))
    rub = [d for d, on in sorted((req.get("rub") or {}).items()) if on]
    parts.append("rub " + ", ".join(rub) if rub else "no rub")
    ax.set_title("Regime map of %s: %s" % (model_mod.dof_label(mp["dof"], r.model),
                                           " · ".join(parts)), fontsize="medium")
    return _finish(fig)


def campbell(result, lines=(1,), zeta=True, figsize=(9, 6.5)):
    """Damped natural frequencies against speed (forward solid, backward
    dashed), the excitation lines f = k·Ω for k in lines (default 1x;
    e.g. lines=(0.5, 1, 2)), and the critical speeds; with zeta=True a
    second panel with each mode's damping ratio (below 0: unstable); the
    stability thresholds marked (x an onset, + a mode stable again)."""
    r = Result(result)
    c = r["campbell"]
    speeds = c["speeds"]
    fig = _new_figure(figsize)
    if zeta:
        ax, axz = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1))
    else:
        ax, axz = fig.add_subplot(), None
    labelled = set()
    for m in c["modes"]:
        whirl = m.get("whirl", "")
        freq = [math.nan if f is None else f for f in m["freq"]]
        style, colour = {"forward": ("-", "#1f77b4"), "backward": ("--", "#ff7f0e")}.get(
            whirl, (":", "#7f7f7f"))
        lab = None if whirl in labelled else "%s whirl" % (whirl or "mixed")
        ax.plot(speeds, freq, style, color=colour, lw=1, label=lab)
        if axz is not None:
            z = [math.nan if v is None else v for v in m.get("zeta") or []]
            if z:
                axz.plot(speeds, z, style, color=colour, lw=1, label=lab)
        labelled.add(whirl)
    top_f = max([f for m in c["modes"] for f in m["freq"] if f is not None] or [speeds[-1]])
    spool_lines = c.get("lines") or []
    for k in sorted(set(lines or ())):
        if any(abs(l.get("ratio", 0) - k) < 1e-12 for l in spool_lines):
            continue   # the result draws it with its spool's label below
        ax.plot([0, speeds[-1]], [0, k * speeds[-1]],
                "k-" if k == 1 else ("k:" if k < 1 else "k-."),
                lw=1.2 if k == 1 else 0.9, label="%gx (f = %gΩ)" % (k, k) if k != 1 else "1x (f = Ω)",
                gid="line-%gx" % k)
    for l in spool_lines:
        k = l.get("ratio", 1)
        ax.plot([0, speeds[-1]], [0, k * speeds[-1]], "-.", color="#555555", lw=0.9,
                label="%s line" % l.get("label", "%gx" % k), gid="line-%s" % l.get("label", k))
    for i, s in enumerate(c.get("critical_speeds", [])):
        ax.axvline(s, color="#d62728", lw=0.8, ls=":")
        ax.plot([s], [s], "o", color="#d62728", label="critical speed" if i == 0 else None)
        ax.annotate("%.0f" % s, (s, s), textcoords="offset points", xytext=(4, -12),
                    fontsize="small", color="#d62728")
    # where a mode's damping changes sign: x at the onset of an instability,
    # + where it regains its damping (on the frequency and the ζ panel)
    for i, t in enumerate(c.get("stability_thresholds") or []):
        onset = bool(t.get("onset"))
        mark = dict(marker="x" if onset else "+", color="#9467bd", ms=9, mew=2, ls="none")
        lab = "instability onset" if onset else "stable again"
        ax.plot([t["speed"]], [t["freq"]], gid="threshold-%d" % i,
                label=None if lab in labelled else lab, **mark)
        labelled.add(lab)
        ax.annotate("%.0f" % t["speed"], (t["speed"], t["freq"]), textcoords="offset points",
                    xytext=(5, 4), fontsize="small", color="#9467bd")
        if axz is not None:
            axz.plot([t["speed"]], [0], **mark)
    if r.failures:
        _mark_failures(fig, ax, r, values_of=speeds)
    ax.set_xlim(speeds[0], speeds[-1])
    ax.set_ylim(0, min(top_f, 3 * speeds[-1]) * 1.05)
    ax.set_ylabel("natural frequency (rad/s)")
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    ax.set_title("Campbell diagram: " + title(r), fontsize="medium")
    if axz is not None:
        axz.axhline(0, color="#d62728", lw=0.8)
        axz.set_ylabel("damping ratio ζ")
        axz.set_xlabel("speed Ω (rad/s)")
        axz.grid(alpha=0.3)
        axz.set_gid("zeta-axes")
    else:
        ax.set_xlabel("speed Ω (rad/s)")
    return _finish(fig)


def unwrap_degrees(phases):
    """Phases (rad; None where a speed failed or the amplitude is 0) in
    degrees, made continuous along the speeds (a jump of more than 180°
    between neighbours is taken as a wrap); None -> NaN."""
    out, prev, shift = [], None, 0.0
    for v in phases:
        if v is None:
            out.append(math.nan)
            continue
        d = math.degrees(v)
        if prev is not None:
            shift -= 360.0 * round((d + shift - prev) / 360.0)
        prev = d + shift
        out.append(prev)
    return out


def phase_degrees(phases, amps, unwrap=True):
    """Phases (rad, None where missing) in degrees, NaN where missing or
    where the amplitude is 0 (no motion, no phase); made continuous along
    the values with unwrap (else -180..180)."""
    phase = [None if p is None or not a else p for p, a in zip(phases, amps)]
    if unwrap:
        return unwrap_degrees(phase)
    return [math.nan if p is None else math.degrees(p) for p in phase]


def unbalance_response(result, nodes=None, unwrap=True, figsize=(9, 6.5)):
    """The Bode plot of an unbalance response: the semi-major axis of each
    output node's orbit ellipse (µm, log scale) and, below, the phase of
    its x motion (x(t) = x_amp cos(w t + x_phase), degrees; unwrap=False
    for the daemon's -180..180) against speed; one curve per node (colour)
    and excitation line (line style; "1x" alone for one shaft), each
    resonance peak marked with its half-power band and amplification
    factor.  nodes limits the curves; failed speeds are marked with their
    reasons."""
    r = Result(result)
    u = r["unbalance_response"]
    speeds = list(u["speeds"])
    fig = _new_figure(figsize)
    _reserve_reason_space(fig, r)
    ax, axp = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1))
    colours = _pyplot().rcParams["axes.prop_cycle"].by_key()["color"]
    lines = u.get("lines") or []
    drawn = 0
    for li, ln in enumerate(lines):
        style = LINE_STYLES[li % len(LINE_STYLES)]
        entries = [e for e in ln.get("nodes") or [] if not nodes or e["node"] in nodes]
        for ni, e in enumerate(entries):
            name = model_mod.entry_label(e, r.model)
            lab = name if len(lines) == 1 else "%s, %s" % (name, ln.get("label", "%gx" % ln["ratio"]))
            colour = colours[ni % len(colours)]
            gid = "bode-%s-%s" % (ln.get("label", li), e["node"])
            major = [math.nan if v is None or v <= 0 else v * UM for v in e["major"]]
            ax.plot(speeds, major, style, color=colour, lw=1.1, label=lab, gid=gid)
            # its resonance peaks (found between the speeds), with the
            # half-power band and API 684's amplification factor
            _peak_marks(ax, e.get("peaks"), "speed", UM, "AF", colour, gid)
            ph = phase_degrees(e["x_phase"], e["x_amp"], unwrap)
            axp.plot(speeds, ph, style, color=colour, lw=1.1, label=lab, gid=gid + "-phase")
            drawn += 1
    if not drawn:
        raise ValueError("the result has no unbalance response%s"
                         % (" of %s" % ", ".join(nodes) if nodes else ""))
    return _finish_bode(fig, ax, axp, r, speeds, unwrap, "orbit semi-major axis (µm)",
                        "Unbalance response: ", "phase of x (°)", "speed Ω (rad/s)")


def _finish_bode(fig, ax, axp, r, xs, unwrap, ylabel, what, phase_label, xlabel):
    """The two panels of a Bode plot once their curves are drawn: the
    amplitude's log axis, failed points, labels and legend; the phase's
    labels (and -180..180 ticks when not unwrapped)."""
    ax.set_yscale("log")
    if r.failures:
        _mark_failures(fig, ax, r, values_of=xs)
    if xs:
        ax.set_xlim(min(xs), max(xs))
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    _legend_outside(ax)
    ax.set_title(what + title(r), fontsize="medium")
    axp.set_ylabel(phase_label)
    axp.set_xlabel(xlabel)
    axp.grid(alpha=0.3)
    axp.set_gid("phase-axes")
    if not unwrap:
        axp.set_ylim(-185, 185)
        axp.set_yticks([-180, -90, 0, 90, 180])
    return _finish(fig)


def signed_shape(shape):
    """A mode shape's deflection along the shaft: each node's semi-major
    axis with the sign of its dominant component (x, or y where larger),
    which the result has made real and positive at the largest node."""
    out = []
    for xr, xi, yr, yi, m in zip(shape["x_re"], shape["x_im"], shape["y_re"], shape["y_im"],
                                 shape["major"]):
        re = xr if math.hypot(xr, xi) >= math.hypot(yr, yi) else yr
        out.append(-m if re < 0 else m)
    return out


def mode_shapes(result, forward_only=True, max_shapes=6, figsize=(9, 5)):
    """The mode shapes of a Campbell diagram's 1x crossings (the critical
    speeds; forward_only=False adds the backward ones): each node's orbit
    semi-major axis, signed by its phase, against its axial position z, one
    curve per crossing (and shaft), at most max_shapes, lowest speed
    first; the bearings' outer rings (squares) and casings (diamonds) at
    their z, in the same scale."""
    r = Result(result)
    c = r["campbell"]
    nodes = c.get("shape_nodes") or []
    xs = [x for x in c.get("crossings") or [] if isinstance(x.get("shape"), dict) and
          (x.get("whirl") == "forward" or not forward_only)][:max_shapes]
    if not xs:
        raise ValueError("the result has no mode shapes at its crossings")
    fig = _new_figure(figsize)
    ax = fig.add_subplot()
    shafts = sorted({n["shaft"] for n in nodes}, key=[n["shaft"] for n in nodes].index)
    drawn = set()   # support kinds in the legend
    for i, x in enumerate(xs):
        y = signed_shape(x["shape"])
        colour = "C%d" % (i % 10)
        for k, sh in enumerate(shafts):
            idx = [j for j, n in enumerate(nodes) if n["shaft"] == sh]
            lab = "%.0f rad/s, %s" % (x["speed"], x.get("whirl", ""))
            if len(shafts) > 1:
                lab += " (%s)" % sh
            ax.plot([nodes[j]["z"] for j in idx], [y[j] for j in idx], LINE_STYLES[k % 4],
                    marker="o", ms=3, color=colour, lw=1.2, label=lab,
                    gid="shape-%d-%s" % (i, sh))
        # the rings (squares) and casings (diamonds) at their z, in the same scale
        sup, sn = x["shape"].get("supports"), c.get("support_nodes") or []
        if isinstance(sup, dict) and sn:
            for n, v in zip(sn, signed_shape(sup)):
                kind = "ring" if "ring" in n else "casing"
                ax.plot([n["z"]], [v], "s" if kind == "ring" else "D", mfc="none", ms=6,
                        color=colour, ls="none", gid="support-%d-%s" % (i, n["node"]),
                        label=None if kind in drawn else kind)
                drawn.add(kind)
    ax.axhline(0, color="#555555", lw=0.6)
    ax.set_xlabel("axial position z (m)")
    ax.set_ylabel("semi-major axis, signed (largest = 1)")
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    ax.set_title("Mode shapes at the critical speeds: " + title(r), fontsize="medium")
    return _finish(fig)


def _peak_marks(ax, peaks, at, scale, factor, colour, gid):
    """Resonance peaks on a Bode amplitude plot: a triangle at each (member
    at, amplitude x scale), its half-power band at amplitude / sqrt 2 and
    its amplification factor labelled "<factor> value"; gids
    GID-peak-K and GID-band-K."""
    for k, pk in enumerate(peaks or []):
        y = pk["amplitude"] * scale
        ax.plot([pk[at]], [y], "v", color=colour, ms=5, gid="%s-peak-%d" % (gid, k))
        hp = pk.get("half_power") or [None, None]
        if None not in hp:
            ax.plot(hp, [y / math.sqrt(2)] * 2, "-", color=colour, lw=0.8, alpha=0.6,
                    gid="%s-band-%d" % (gid, k))
        if pk.get("amplification_factor") is not None:
            ax.annotate("%s %.3g" % (factor, pk["amplification_factor"]), (pk[at], y),
                        textcoords="offset points", xytext=(4, 4), fontsize="x-small",
                        color=colour)


def frequency_response(result, nodes=None, unwrap=True, figsize=(9, 6.5)):
    """The frequency response: the receptance of x (solid) and y (dashed)
    of each output node (m/N, log scale) to the unit force at the sweep's
    input against the excitation frequency, and below it their phase
    (degrees, made continuous unless unwrap=False); each receptance's
    resonance peaks marked with their half-power band and Q factor; failed
    frequencies marked."""
    r = Result(result)
    fr = r["frequency_response"]
    ws = list(fr["frequencies"])
    fig = _new_figure(figsize)
    _reserve_reason_space(fig, r)
    ax, axp = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1))
    drawn = 0
    for ni, e in enumerate(e for e in fr.get("nodes") or [] if not nodes or e["node"] in nodes):
        name = model_mod.entry_label(e, r.model)
        for comp, style in (("x", "-"), ("y", "--")):
            amp = [math.nan if v is None or v <= 0 else v for v in e[comp + "_amp"]]
            gid = "frf-%s-%s" % (e["node"], comp)
            ax.plot(ws, amp, style, color="C%d" % (ni % 10), lw=1.1,
                    label="%s %s / F" % (name, comp), gid=gid)
            _peak_marks(ax, e.get(comp + "_peaks"), "frequency", 1, "Q", "C%d" % (ni % 10), gid)
            ph = phase_degrees(e[comp + "_phase"], e[comp + "_amp"], unwrap)
            axp.plot(ws, ph, style, color="C%d" % (ni % 10), lw=1.1, gid=gid + "-phase")
            drawn += 1
    if not drawn:
        raise ValueError("the result has no frequency response%s"
                         % (" of %s" % ", ".join(nodes) if nodes else ""))
    return _finish_bode(fig, ax, axp, r, ws, unwrap,
                        "receptance to a force at %s (m/N)" % fr.get("input"),
                        "Frequency response: ", "phase (°)", "excitation frequency ω (rad/s)")


def critical_speed_map(result, figsize=(9, 6)):
    """The undamped critical speed map: each mode's critical speed against
    the support stiffness k (log-log, one curve per mode: the j-th lowest
    forward critical speed), the swept bearings' own stiffness against
    speed (kxx solid, kyy dashed, grey) and their meetings with the modes
    (circles, labelled with the speed); failed stiffnesses marked."""
    r = Result(result)
    c = r["critical_speed_map"]
    ks = list(c["stiffness"])
    fig = _new_figure(figsize)
    _reserve_reason_space(fig, r)
    ax = fig.add_subplot()
    for j, m in enumerate(c.get("modes") or []):
        sp = [math.nan if v is None else v for v in m["speed"]]
        ax.plot(ks, sp, "-", marker="o", ms=2.5, lw=1.3, color="C%d" % (j % 10),
                label="mode %d" % (j + 1), gid="csm-mode-%d" % j)
    # another spool's line (two spools): its j-th critical speed, dashed
    for li, ln in enumerate(c.get("lines") or []):
        crit = ln.get("critical") or []
        for j in range(max((len(row) for row in crit), default=0)):
            sp = [row[j]["speed"] if j < len(row) else math.nan for row in crit]
            ax.plot(ks, sp, LINE_STYLES[(li + 1) % len(LINE_STYLES)], lw=1.1,
                    color="C%d" % (j % 10), label="mode %d (%s)" % (j + 1, ln.get("label")),
                    gid="csm-line-%s-%d" % (ln.get("label"), j))
    speeds = c.get("speeds") or []
    for i, s in enumerate(c.get("support") or []):
        for key, style in (("kxx", "-"), ("kyy", "--")):
            if s.get(key):
                ax.plot(s[key], speeds, style, color="0.45", lw=1.0,
                        label="%s %s" % (s["bearing"], key) if i < 4 else None,
                        gid="csm-support-%s-%s" % (s["bearing"], key))
    for n, x in enumerate(c.get("intersections") or []):
        ax.plot([x["stiffness"]], [x["speed"]], "o", mfc="none", mec="k", ms=6,
                gid="csm-intersection-%d" % n)
        ax.annotate("%.0f" % x["speed"], (x["stiffness"], x["speed"]), textcoords="offset points",
                    xytext=(5, -10), fontsize="x-small")
    if r.failures:
        _mark_failures(fig, ax, r, values_of=ks)
    ax.set_xscale("log")
    ax.set_yscale("log")
    if ks:
        ax.set_xlim(min(ks), max(ks))
    crit = [v for m in c.get("modes") or [] for v in m["speed"] if v] + [
        x["speed"] for ln in c.get("lines") or [] for row in ln.get("critical") or []
        for x in row]
    if speeds and crit:
        ax.set_ylim(0.8 * min(crit), max(speeds))
    ax.set_xlabel("support stiffness k (N/m)")
    ax.set_ylabel("critical speed (rad/s)" if c.get("synchronous", True) else
                  "natural frequency at rest (rad/s)")
    ax.grid(alpha=0.3, which="both")
    _legend_outside(ax)
    ax.set_title("Undamped critical speed map: " + title(r), fontsize="medium")
    return _finish(fig)


def model(doc, figsize=None):
    """A drawing of the model of a result, request or model document
    (rotorclient.draw.draw)."""
    from . import draw
    return draw.draw(doc, figsize=figsize)



PLOTS = {"orbit": orbit, "spectrum": spectrum, "bifurcation": bifurcation,
         "waterfall": waterfall, "campbell": campbell, "mode_shapes": mode_shapes,
         "regime_map": regime_map, "unbalance_response": unbalance_response,
         "critical_speed_map": critical_speed_map, "frequency_response": frequency_response}
# continuation, periodic, stability: plot_stability.py (docs/stability.md)
from . import plot_stability  # noqa: E402
PLOTS.update(plot_stability.PLOTS)


def plot_result(result, out_dir, stem="result", kinds=None, formats=("png",), dpi=150,
                **options):
    """Draws the plots of ``kinds`` (default: every one the result has
    members for) and saves each as OUT_DIR/STEM-KIND.FORMAT for each format
    (png, pdf, svg); returns the paths.  options go to the plot functions
    that take them (log, max_order, lines, zeta)."""
    _pyplot()
    available = [k for k in PLOTS if plot_stability.has(k, result)]
    if not available:
        raise ValueError("nothing to plot: not a result document with orbit, spectrum, "
                         "bifurcation, waterfall, campbell, regime_map, unbalance_response, "
                         "critical_speed_map, frequency_response, "
                         "continuation or periodic")
    wanted = available if not kinds else [k for k in kinds if k in available]
    missing = sorted(set(kinds or []) - set(available))
    if missing:
        raise ValueError("the result has no %s (it has: %s)"
                         % (", ".join(missing), ", ".join(available) or "nothing to plot"))
    bad = sorted(set(formats) - set(FORMATS))
    if bad:
        raise ValueError("unknown format %s (png, pdf, svg)" % ", ".join(bad))
    os.makedirs(out_dir, exist_ok=True)
    import inspect
    plt = _pyplot()
    paths = []
    for k in wanted:
        fn = PLOTS[k]
        accepted = inspect.signature(fn).parameters
        fig = fn(result, **{o: v for o, v in options.items() if o in accepted and v is not None})
        for fmt in formats:
            paths.append(save(fig, os.path.join(out_dir, "%s-%s.%s" % (stem, k, fmt)), dpi=dpi))
        plt.close(fig)
    return paths
