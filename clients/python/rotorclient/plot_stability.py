"""Stability plots of result documents (docs/stability.md), with matplotlib.

  continuation  the branch of periodic orbits over the parameter: the
                Poincare point of the kept DOF, stable solid, unstable
                dashed, bifurcation points marked and named; under it
                lambda1 = ln|mu_max| / T.  Given a bifurcation result of the
                same parameter (``overlay``), its brute-force points
                are drawn behind the branch and its QR lambda1 (with error
                bars) joins the lower panel.
  periodic      the Floquet multipliers on the unit circle
  stability     a bifurcation result with Lyapunov exponents: the diagram
                by regime (lambda1's labels) and lambda1 +- error under it,
                the points where the old heuristic says otherwise ringed

``plot.py`` registers these kinds; ``python3 -m rotorclient.plot_stability
CONTINUATION.json [BIFURCATION.json] -o OUT.png`` draws the overlay.
"""
import argparse
import json
import math
import sys

UM = 1e6
BIF_STYLE = {"fold": ("^", "#d62728"), "period-doubling": ("D", "#9467bd"),
             "neimark-sacker": ("o", "#ff7f0e"), "branch-point": ("s", "#8c564b")}
BRANCH_COLOURS = ["#000000", "#1f77b4"]


def _runs(flags):
    """Index ranges [i, j] (inclusive) of equal consecutive flags."""
    out, start = [], 0
    for k in range(1, len(flags) + 1):
        if k == len(flags) or flags[k] != flags[start]:
            out.append((start, k - 1, flags[start]))
            start = k
    return out


def pieces(branch, ys):
    """The branch as polylines [(xs, ys, stable)]: a piece per stretch of
    equal stability within a segment; where stability changes between two
    points the line is split at the bifurcation found between them (at the
    middle when there is none); a new segment (a jump) breaks the line."""
    xs, st, seg = branch["values"], branch["stable"], branch["segment"]
    at = {b["between"][0]: b["param"] for b in branch.get("bifurcations", [])}
    out, cur = [], None
    for k in range(len(xs)):
        if cur is None:
            cur = ([xs[k]], [ys[k]], st[k])
            continue
        if seg[k] != seg[k - 1]:
            out.append(cur)
            cur = ([xs[k]], [ys[k]], st[k])
            continue
        if st[k] == cur[2]:
            cur[0].append(xs[k])
            cur[1].append(ys[k])
            continue
        x = at.get(k - 1, 0.5 * (xs[k - 1] + xs[k]))
        t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]) if xs[k] != xs[k - 1] else 0.5
        y = ys[k - 1] + t * (ys[k] - ys[k - 1])
        cur[0].append(x)
        cur[1].append(y)
        out.append(cur)
        cur = ([x, xs[k]], [y, ys[k]], st[k])
    if cur is not None:
        out.append(cur)
    return out


def draw_branch(ax, branch, colour="#000000", label="branch"):
    """The branch's Poincare points against the parameter, stable solid,
    unstable dashed: the point at t = 0, and for a period of up to 8
    revolutions the point of every revolution (a period-2 orbit is two
    lines); over longer periods the band the revolutions' points cover.
    Bifurcation points are marked and named.  Returns how many."""
    secs = branch.get("section") or [[v] for v in branch["point"]]
    n_sec = min(len(s) for s in secs) if secs else 1
    lines = range(n_sec) if n_sec <= 8 else [0]
    seen = set()
    for q in lines:
        ys = [s[q] * UM if q < len(s) else math.nan for s in secs]
        for px, py, stable in pieces(branch, ys):
            ax.plot(px, py, "-" if stable else "--", color=colour, lw=1.4,
                    label=None if stable in seen else
                    "%s, %s" % (label, "stable" if stable else "unstable"))
            seen.add(stable)
    if n_sec > 8:
        lo = [min(s) * UM for s in secs]
        hi = [max(s) * UM for s in secs]
        ax.fill_between(branch["values"], lo, hi, color=colour, alpha=0.15, lw=0,
                        label="%s, the %d revolutions" % (label, n_sec))
    xs, ys = branch["values"], [s[0] * UM for s in secs]
    drawn = 0
    for b in branch.get("bifurcations", []):
        i, j = b["between"]
        t = (b["param"] - xs[i]) / (xs[j] - xs[i]) if xs[j] != xs[i] else 0.5
        y = ys[i] + t * (ys[j] - ys[i])
        marker, c = BIF_STYLE.get(b["type"], ("x", "#000000"))
        ax.plot([b["param"]], [y], marker, color=c, ms=8, mec="k", zorder=5)
        ax.annotate("%s %.4g" % (b["type"], b["param"]), (b["param"], y),
                    textcoords="offset points", xytext=(5, 6), fontsize="x-small", color=c)
        drawn += 1
    return drawn


def draw_brute_force(ax, bif):
    """A bifurcation result's Poincare points, by regime, faint."""
    by = {}
    for v, pts, reg in zip(bif["values"], bif["points"], bif["regime"]):
        xs, ys = by.setdefault(reg, ([], []))
        xs.extend([v] * len(pts))
        ys.extend(p * UM for p in pts)
    for reg, (xs, ys) in sorted(by.items()):
        ax.scatter(xs, ys, s=3, alpha=0.45, color=base.REGIME_COLOURS.get(reg, "#bcbd22"),
                   label="brute force: " + reg, zorder=1)


def draw_lambda1(ax, cont=None, bif=None):
    """lambda1 against the parameter: the branch's (ln|mu_max|/T, stable
    solid, unstable dashed) and the brute force's QR values with errors."""
    if cont:
        for n, br in enumerate([cont] + ([cont["doubled"]] if cont.get("doubled") else [])):
            for k, (px, py, st) in enumerate(pieces(br, br["lambda1"])):
                ax.plot(px, py, "-" if st else "--", color=BRANCH_COLOURS[n % 2], lw=1.2,
                        label=("Floquet ln|μ|/T" + (" (doubled)" if n else ""))
                        if k == 0 else None)
    if bif and bif.get("lyapunov"):
        xs, ls, es = [], [], []
        for v, e, r in zip(bif["values"], bif["lyapunov"]["exponents"],
                           bif["lyapunov"]["errors"]):
            if e:
                xs.append(v)
                ls.append(e[0])
                es.append(r[0])
        ax.errorbar(xs, ls, yerr=es, fmt=".", ms=3, lw=0.6, color="#d62728",
                    label="QR λ1 ± error")
    ax.axhline(0, color="#7f7f7f", lw=0.8)
    ax.set_ylabel("λ1 (1/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small")


def overlay(cont_result, bif_result=None, figsize=(8.5, 7)):
    """The continuation over the brute-force diagram (bif_result, may be
    None), lambda1 under it; returns the Figure."""
    c = cont_result["continuation"]
    bif = bif_result.get("bifurcation") if bif_result else None
    fig = base._new_figure(figsize)
    ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.4))
    if bif:
        draw_brute_force(ax, bif)
    draw_branch(ax, c, BRANCH_COLOURS[0], "T = %d rev" % c["period_revs"])
    if c.get("doubled"):
        draw_branch(ax, c["doubled"], BRANCH_COLOURS[1], "T = %d rev" % c["doubled"]["period_revs"])
    ax.set_ylabel("Poincaré point, " + base.dof_label(c["dof"]))
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small", markerscale=2, loc="best")
    ax.set_title("Continuation: " + base.title(cont_result), fontsize="medium")
    draw_lambda1(ax2, c, bif)
    ax2.set_xlabel(base.param_label(c["param"]))
    lo = min(c["values"] + (bif["values"] if bif else []))
    hi = max(c["values"] + (bif["values"] if bif else []))
    ax2.set_xlim(lo, hi)
    return base._finish(fig)


def continuation(result, figsize=(8.5, 7)):
    """The branch of a continuation result, lambda1 under it."""
    return overlay(result, None, figsize)


def periodic(result, figsize=(5.5, 5.5)):
    """Floquet multipliers in the complex plane with the unit circle."""
    p = result["periodic"]
    fig = base._new_figure(figsize)
    ax = fig.add_subplot()
    t = [2 * math.pi * k / 200 for k in range(201)]
    ax.plot([math.cos(a) for a in t], [math.sin(a) for a in t], "k-", lw=0.8)
    re = [m["re"] for m in p["multipliers"]]
    im = [m["im"] for m in p["multipliers"]]
    ax.plot(re, im, "o", ms=5, color="#1f77b4",
            label="%d physical multipliers" % len(re))
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("Re μ")
    ax.set_ylabel("Im μ")
    ax.legend(fontsize="small", title="%s, %d unresolved removed" % (
        "stable" if p["stable"] else "unstable", p["numerical_multipliers"]["count"]))
    ax.set_title("Floquet multipliers, T = %d rev: %s" % (p["period_revs"],
                                                          base.title(result)),
                 fontsize="medium")
    return base._finish(fig)


def stability(result, figsize=(8.5, 7)):
    """A bifurcation with Lyapunov exponents: the diagram by (lambda1)
    regime, lambda1 under it, disagreements with the heuristic ringed."""
    b = result["bifurcation"]
    fig = base._new_figure(figsize)
    ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.4))
    draw_brute_force(ax, b)
    for v, pts, r, h in zip(b["values"], b["points"], b["regime"], b["regime_heuristic"]):
        if r != h and pts:
            ax.plot([v], [max(pts) * UM], "o", mfc="none", mec="k", ms=7)
    ax.set_ylabel("Poincaré points, " + base.dof_label(b["dof"]))
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small", markerscale=3)
    ax.set_title("Bifurcation, labels from λ1 (ringed: the heuristic differs): "
                 + base.title(result), fontsize="medium")
    draw_lambda1(ax2, None, b)
    ax2.set_xlabel(base.param_label(b["param"]))
    return base._finish(fig)


PLOTS = {"continuation": continuation, "periodic": periodic, "stability": stability}


def has(kind, result):
    """Whether result has material for kind (the "stability" plot needs a
    bifurcation with Lyapunov exponents)."""
    if kind == "stability":
        return bool((result.get("bifurcation") or {}).get("lyapunov"))
    if kind == "mode_shapes":
        return any(isinstance(x.get("shape"), dict) and x.get("whirl") == "forward"
                   for x in (result.get("campbell") or {}).get("crossings") or [])
    return bool(result.get(kind))


# plot.py imports this module to register PLOTS; imported last, plot is
# whole by the time any function here runs, whichever was imported first
from . import plot as base  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description="continuation over a brute-force diagram")
    ap.add_argument("continuation")
    ap.add_argument("bifurcation", nargs="?")
    ap.add_argument("-o", "--output", default="continuation.png")
    a = ap.parse_args(argv)
    with open(a.continuation) as f:
        cont = json.load(f)
    bif = None
    if a.bifurcation:
        with open(a.bifurcation) as f:
            bif = json.load(f)
    try:
        print(base.save(overlay(cont, bif), a.output))
    except base.MatplotlibMissing as e:
        print(e, file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
