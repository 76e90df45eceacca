"""Result documents as Python objects: arrays and tables.

``Result`` is the result document itself (a dict: ``r["orbit"]`` works as
before) with accessors that give numbers as numpy arrays when numpy is
importable, else as lists (the client stays standard-library only)::

    r = client.result(job_id)          # or rotorclient.load("result.json")
    o = r.orbit("disk1")                # o.t, o.x, o.y (m), o.label
    s = r.spectrum()                    # s.order, s.freq_hz, s.amp_x, s.amp_y
    u = r.unbalance("disk1")            # u.speed, u.major (m), u.x_phase (rad), ...
    r.failures                          # failed sweep points
    r.table("spectrum")                 # {column: array}, columns as the CSV's
    r.to_dataframe()                    # pandas, when installed

The tables and their column names are those of the daemon's CSV
(``GET /v1/jobs/{id}/result?format=csv``, docs/api.md "CSV"), so that a
table read with ``pandas.read_csv`` and one from ``to_dataframe`` agree.
"""
import collections
import json

from . import model as model_mod

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - exercised by the stdlib test run
    _np = None

Series = collections.namedtuple("Series", "node label t x y")
Spectrum = collections.namedtuple("Spectrum", "node label f_rot_hz order freq_hz amp_x amp_y "
                                              "peaks_x peaks_y")
# one node of one excitation line of an unbalance response, per speed
Unbalance = collections.namedtuple("Unbalance", "node label line ratio speed x_amp x_phase y_amp "
                                                "y_phase major minor whirl_index")
UNBALANCE_COLUMNS = ("x_amp", "x_phase", "y_amp", "y_phase", "major", "minor", "whirl_index")

PARAM_UNITS = {"speed": "rad/s", "maneuver.v": "m/s", "v": "m/s", "m": "kg", "Id": "kg m^2",
               "Ip": "kg m^2", "e": "m", "phase": "rad", "delta": "m", "k_o": "N/m",
               "Kb": "N/m^1.5", "delta0": "m", "r_i": "m", "R_o": "m", "k": "N/m",
               "c": "N s/m", "kxx": "N/m", "kyy": "N/m", "kxy": "N/m", "kyx": "N/m",
               "cxx": "N s/m", "cyy": "N s/m", "cxy": "N s/m", "cyx": "N s/m", "L": "m",
               "R": "m", "r": "m", "E": "Pa", "rho": "kg/m^3", "g": "m/s^2", "x": "m",
               "y": "m", "z0": "m", "frequency": "rad/s", "alpha": "1/s", "beta": "s",
               "kx": "N/m", "ky": "N/m",
               "cx": "N s/m", "cy": "N s/m", "z": "m", "p_cav": "Pa"}
TABLES = ("orbit", "spectrum", "peaks", "poincare", "rub", "bearings", "bifurcation", "waterfall",
          "campbell", "regime_map", "sfd", "failures", "continuation", "bifurcation_points",
          "multipliers", "lyapunov", "unbalance_response", "unbalance_peaks",
          "campbell_shapes", "campbell_support_shapes", "campbell_crossings",
          "campbell_thresholds", "critical_speed_map",
          "support_intersections", "frequency_response", "frequency_peaks", "operating_points")
SWEEPS = ("bifurcation", "waterfall", "campbell", "regime_map", "unbalance_response",
          "critical_speed_map", "frequency_response")
# the sections whose failures are failed sweep points (r.sweep)
SWEEP_SECTIONS = ("bifurcation", "waterfall", "campbell", "unbalance_response",
                  "critical_speed_map", "frequency_response")


def param_unit(param):
    """The SI unit of a sweep parameter or model path ("" when dimensionless),
    as in the CSV headers."""
    if param == "G":
        return ""
    if param == "maneuver.v":
        return "m/s"
    if param.startswith("solver."):   # Newmark beta/gamma, tol: dimensionless
        return "m" if param == "solver.bound" else ""
    if param.startswith(("output.", "maneuver.")):
        return ""
    last = param.rpartition(".")[2]
    if "sfd." in param and last in ("c", "mu"):   # a damper's clearance, oil viscosity
        return "m" if last == "c" else "Pa s"
    return PARAM_UNITS.get(last, "")


def with_unit(name, unit):
    return "%s [%s]" % (name, unit) if unit else name


def param_header(param):
    """A parameter's column header: "speed [rad/s]", "G"."""
    return with_unit(param, param_unit(param))


def array(values):
    """A float array (numpy; None -> NaN), or the list itself without numpy."""
    if _np is None:
        return list(values)
    return _np.array([_np.nan if v is None else v for v in values], dtype=float)


def _column(values):
    """A table column: numbers as an array, anything else as a list."""
    if values and all(v is None or isinstance(v, (int, float)) and not isinstance(v, bool)
                      for v in values):
        return array(values)
    return list(values)


class Result(dict):
    """A result document (docs/api.md, "Result")."""

    @property
    def request(self):
        return self.get("request") or {}

    @property
    def analysis(self):
        return self.request.get("analysis") or next(
            (k for k in SWEEP_SECTIONS if k in self), "response")

    @property
    def model(self):
        """The request's (merged) model."""
        return model_mod.model_of(self) or {}

    @property
    def sweep(self):
        """The sweep section (bifurcation, waterfall, campbell,
        unbalance_response or critical_speed_map) or None."""
        for k in SWEEP_SECTIONS:
            if isinstance(self.get(k), dict):
                return self[k]
        return None

    @property
    def param(self):
        """The swept parameter's name, or None for a response."""
        s = self.sweep
        if s is None:
            return None
        return s.get("param") or (self.request.get("sweep") or {}).get("param") or "speed"

    @property
    def failures(self):
        """Failed sweep points: [{index, value, problem}] (problem: detail,
        cause, t, speed, whirl); a regime map's failed cells also have y
        (value is their x)."""
        s = self.sweep
        if s is None and isinstance(self.get("regime_map"), dict):
            s = self["regime_map"]
        return list(s.get("failures") or []) if s else []

    @property
    def point_count(self):
        """The sweep's points, or a regime map's cells (0 for a response)."""
        m = self.get("regime_map")
        if self.sweep is None and isinstance(m, dict):
            return (len((m.get("x") or {}).get("values") or []) *
                    len((m.get("y") or {}).get("values") or []))
        s = self.sweep or {}
        return len(s.get("values") or s.get("speeds") or [])

    @property
    def map_params(self):
        """A regime map's (x, y) parameter names, or None."""
        m = self.get("regime_map")
        if not isinstance(m, dict):
            return None
        return ((m.get("x") or {}).get("param") or "speed",
                (m.get("y") or {}).get("param") or "G")

    def nodes(self):
        return [o["node"] for o in self.get("orbit") or []]

    def _entry(self, member, node):
        entries = self.get(member) or []
        if not entries:
            raise KeyError("the result has no %s" % member)
        if node is None:
            return entries[0]
        for e in entries:
            if e.get("node") == node:
                return e
        raise KeyError("no %s of node %r (have: %s)"
                       % (member, node, ", ".join(e.get("node", "?") for e in entries)))

    def orbit(self, node=None):
        """Series(node, label, t [s], x [m], y [m]) of an output node (default
        the first)."""
        o = self._entry("orbit", node)
        return Series(o["node"], model_mod.entry_label(o, self.model), array(o["t"]),
                      array(o["x"]), array(o["y"]))

    def poincare(self, node=None):
        p = self._entry("poincare", node)
        return Series(p["node"], model_mod.entry_label(p, self.model), None, array(p["x"]),
                      array(p["y"]))

    def spectrum(self, node=None):
        s = self._entry("spectrum", node)
        return Spectrum(s["node"], model_mod.entry_label(s, self.model), s["f_rot_hz"],
                        array(s["order"]), array(s["freq_hz"]), array(s["amp_x"]),
                        array(s["amp_y"]), s.get("peaks_x") or [], s.get("peaks_y") or [])

    def unbalance(self, node=None, line=None):
        """Unbalance(node, label, line, ratio, speed [rad/s], x_amp [m],
        x_phase [rad], y_amp, y_phase, major, minor [m], whirl_index) of an
        output node (default the first) on an excitation line (its label,
        e.g. "1x", or its index; default the first); a failed speed is NaN
        (None without numpy)."""
        u = self.get("unbalance_response")
        if not isinstance(u, dict) or not u.get("lines"):
            raise KeyError("the result has no unbalance_response")
        lines = u["lines"]
        if line is None:
            ln = lines[0]
        elif isinstance(line, int):
            ln = lines[line]
        else:
            ln = next((x for x in lines if x.get("label") == line), None)
            if ln is None:
                raise KeyError("no line %r (have: %s)"
                               % (line, ", ".join(x.get("label", "?") for x in lines)))
        entries = ln.get("nodes") or []
        e = entries[0] if node is None and entries else next(
            (x for x in entries if x.get("node") == node), None)
        if e is None:
            raise KeyError("no unbalance response of node %r (have: %s)"
                           % (node, ", ".join(x.get("node", "?") for x in entries)))
        return Unbalance(e["node"], model_mod.entry_label(e, self.model), ln.get("label"),
                         ln.get("ratio"), array(u.get("speeds") or []),
                         *(array(e.get(k) or []) for k in UNBALANCE_COLUMNS))

    def tables(self):
        """The names of the tables this result has (as the CSV's)."""
        return [t for t in TABLES if self._rows(t) is not None]

    def default_table(self):
        for t in SWEEPS + ("continuation",):
            if t in self:
                return t
        return "multipliers" if "periodic" in self else "orbit"

    def table(self, name=None):
        """One table as an ordered {column: array or list}; name as in the
        CSV (default: the analysis's main table)."""
        name = name or self.default_table()
        got = self._rows(name)
        if got is None:
            raise KeyError("the result has no table %r (it has: %s)"
                           % (name, ", ".join(self.tables()) or "none"))
        header, rows = got
        cols = list(zip(*rows)) if rows else [()] * len(header)
        return collections.OrderedDict((h, _column(list(c))) for h, c in zip(header, cols))

    def to_dataframe(self, name=None):
        """The table as a pandas DataFrame (pandas must be installed)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas: sudo apt-get install python3-pandas "
                              "(or pip install pandas)") from None
        return pd.DataFrame(self.table(name))

    # The rows of each table: (header, [row tuples]); None when absent.
    def _rows(self, name):
        fn = getattr(self, "_rows_" + name, None) if name in TABLES else None
        return fn() if fn else None

    def _rows_orbit(self):
        if not isinstance(self.get("orbit"), list):
            return None
        rows = [(o.get("node"), t, x, y) for o in self["orbit"]
                for t, x, y in zip(o.get("t", []), o.get("x", []), o.get("y", []))]
        return ["node", "t [s]", "x [m]", "y [m]"], rows

    def _rows_spectrum(self):
        if not isinstance(self.get("spectrum"), list):
            return None
        rows = [(s.get("node"), o, f, ax, ay) for s in self["spectrum"]
                for o, f, ax, ay in zip(s.get("order", []), s.get("freq_hz", []),
                                        s.get("amp_x", []), s.get("amp_y", []))]
        return ["node", "order", "freq [Hz]", "amp_x [m]", "amp_y [m]"], rows

    def _rows_peaks(self):
        if not isinstance(self.get("spectrum"), list):
            return None
        rows = [(s.get("node"), comp, p.get("order"), p.get("freq_hz"), p.get("amp"),
                 p.get("label")) for s in self["spectrum"] for comp in ("x", "y")
                for p in s.get("peaks_" + comp) or []]
        return ["node", "component", "order", "freq [Hz]", "amp [m]", "label"], rows

    def _rows_poincare(self):
        pc = self.get("poincare")
        if not isinstance(pc, list):   # a periodic orbit's points per revolution
            pc = (self.get("periodic") or {}).get("poincare")
        if not isinstance(pc, list):
            return None
        rows = [(p.get("node"), k, x, y) for p in pc
                for k, (x, y) in enumerate(zip(p.get("x", []), p.get("y", [])))]
        return ["node", "revolution", "x [m]", "y [m]"], rows

    def _rows_rub(self):
        if not isinstance(self.get("rub"), dict):
            return None
        rows = [(d, r.get("contact_fraction"), r.get("max_normal_force"))
                for d, r in self["rub"].items()]
        return ["disk", "contact_fraction", "max_normal_force [N]"], rows

    def _rows_bearings(self):
        if not isinstance(self.get("bearings"), dict):
            return None
        rest = (self.get("model") or {}).get("bearing_loads") or {}
        rows = [(n, (rest.get(n) or {}).get("x"), (rest.get(n) or {}).get("y"), b.get("mean_x"),
                 b.get("mean_y"), b.get("max")) for n, b in self["bearings"].items()]
        return ["bearing", "static_x [N]", "static_y [N]", "mean_x [N]", "mean_y [N]",
                "max [N]"], rows

    def _failure(self, i):
        for f in self.failures:
            if f.get("index") == i:
                return f
        return None

    def _rows_bifurcation(self):
        b = self.get("bifurcation")
        if not isinstance(b, dict):
            return None
        rows = []
        for i, v in enumerate(b.get("values", [])):
            pts = (b.get("points") or [])[i] if i < len(b.get("points") or []) else []
            fl = self._failure(i)
            base = (i, v, b["regime"][i], b["period"][i], None if fl else b["p2p"][i])
            detail = (fl.get("problem") or {}).get("detail") if fl else None
            if pts:
                rows.extend(base + (k, p, detail) for k, p in enumerate(pts))
            else:
                rows.append(base + (None, None, detail))
        header = ["index", self._section_param_header(b), "regime", "period", "p2p [m]", "point",
                  with_unit(b.get("dof") or "value", "m"), "problem"]
        return header, rows

    def _rows_waterfall(self):
        w = self.get("waterfall")
        if not isinstance(w, dict):
            return None
        key = "amp_y" if "amp_y" in w else "amp_x"
        rows = []
        for i, v in enumerate(w.get("values", [])):
            row = w[key][i] if i < len(w.get(key, [])) else []
            fl = self._failure(i)
            detail = (fl.get("problem") or {}).get("detail") if fl else None
            if row:
                rows.extend((i, v, o, a, detail) for o, a in zip(w["order"], row))
            else:
                rows.append((i, v, None, None, detail))
        return ["index", self._section_param_header(w), "order", with_unit(key, "m"), "problem"], rows

    def _rows_campbell(self):
        c = self.get("campbell")
        if not isinstance(c, dict):
            return None
        rows = [(m, mode.get("whirl"), s, mode["freq"][i], mode["zeta"][i],
                 _at(mode.get("log_dec"), i), mode["whirl_index"][i])
                for m, mode in enumerate(c.get("modes", []))
                for i, s in enumerate(c.get("speeds", []))]
        return ["mode", "whirl", "speed [rad/s]", "freq [rad/s]", "zeta", "log_dec",
                "whirl_index"], rows

    def _rows_campbell_crossings(self):
        c = self.get("campbell")
        if not isinstance(c, dict):
            return None
        keys = ("speed", "mode", "whirl", "whirl_index", "zeta", "log_dec", "refined",
                "amplification_factor", "separation_margin", "required_separation_margin",
                "meets_separation_margin")
        lines = c.get("lines") or [{"label": "1x", "ratio": 1, "crossings": c.get("crossings")}]
        rows = [(ln.get("label"), ln.get("ratio"), i) + tuple(x.get(k) for k in keys)
                for ln in lines for i, x in enumerate(ln.get("crossings") or [])]
        return ["line", "ratio", "crossing", "speed [rad/s]", "mode", "whirl", "whirl_index",
                "zeta", "log_dec", "refined", "amplification_factor", "separation_margin [%]",
                "required_separation_margin [%]", "meets_separation_margin"], rows

    def _rows_campbell_support_shapes(self):
        c = self.get("campbell")
        if not isinstance(c, dict):
            return None
        keys = ("x_re", "x_im", "y_re", "y_im", "major", "whirl_index")
        nodes = c.get("support_nodes") or []
        rows = [(i, x.get("speed"), x.get("whirl"), nd.get("node"), nd.get("z")) +
                tuple(_at(x["shape"]["supports"].get(key), k) for key in keys)
                for i, x in enumerate(c.get("crossings") or [])
                if isinstance((x.get("shape") or {}).get("supports"), dict)
                for k, nd in enumerate(nodes)]
        return ["crossing", "speed [rad/s]", "whirl", "node", "z [m]", "x_re", "x_im", "y_re",
                "y_im", "major", "whirl_index"], rows

    def _rows_operating_points(self):
        """linearisation "loaded": per speed and bearing its load, its shaft
        node's position and its damper's eccentricity ratio (a failed
        speed: one row with its speed only)."""
        sec = ops = None
        for name in ("campbell", "unbalance_response", "frequency_response"):
            sec = self.get(name)
            if isinstance(sec, dict) and (isinstance(sec.get("operating_points"), list) or
                                          "operating_point" in sec):
                ops = sec.get("operating_points")
                break
        else:
            return None
        one = sec.get("operating_point")
        speeds = sec.get("speeds") if isinstance(sec.get("speeds"), list) else []
        pairs = [(sec.get("speed"), one)] if not isinstance(ops, list) else \
            [(speeds[i] if i < len(speeds) else None, op) for i, op in enumerate(ops)]
        rows = []
        for speed, op in pairs:
            if not isinstance(op, dict):
                rows.append((speed,) + (None,) * 6)
                continue
            st, sfd = op.get("static") or {}, op.get("sfd") or {}
            for b, f in (op.get("bearing_loads") or {}).items():
                rows.append((speed, b, f.get("x"), f.get("y"), (st.get(b) or {}).get("x"),
                             (st.get(b) or {}).get("y"), (sfd.get(b) or {}).get("eps")))
        return ["speed [rad/s]", "bearing", "load_x [N]", "load_y [N]", "x [m]", "y [m]",
                "sfd_eps"], rows

    def _rows_campbell_thresholds(self):
        c = self.get("campbell")
        if not isinstance(c, dict):
            return None
        keys = ("speed", "mode", "freq", "whirl", "whirl_index", "onset", "refined")
        rows = [(i,) + tuple(x.get(k) for k in keys)
                for i, x in enumerate(c.get("stability_thresholds") or [])]
        return ["threshold", "speed [rad/s]", "mode", "freq [rad/s]", "whirl", "whirl_index",
                "onset", "refined"], rows

    def _rows_campbell_shapes(self):
        c = self.get("campbell")
        if not isinstance(c, dict):
            return None
        keys = ("x_re", "x_im", "y_re", "y_im", "major", "whirl_index")
        nodes = c.get("shape_nodes") or []
        rows = [(i, x.get("speed"), x.get("whirl"), nd.get("shaft"), nd.get("shaft_node"),
                 nd.get("z")) + tuple(_at(x["shape"].get(key), k) for key in keys)
                for i, x in enumerate(c.get("crossings") or []) if isinstance(x.get("shape"), dict)
                for k, nd in enumerate(nodes)]
        return ["crossing", "speed [rad/s]", "whirl", "shaft", "shaft_node", "z [m]",
                "x_re", "x_im", "y_re", "y_im", "major", "whirl_index"], rows

    def _rows_unbalance_response(self):
        u = self.get("unbalance_response")
        if not isinstance(u, dict):
            return None
        speeds = u.get("speeds") or []
        rows = [(ln.get("label"), ln.get("ratio"), e.get("node"), s) +
                tuple(_at(e.get(k), i) for k in UNBALANCE_COLUMNS)
                for ln in u.get("lines") or [] for e in ln.get("nodes") or []
                for i, s in enumerate(speeds)]
        return ["line", "ratio", "node", "speed [rad/s]", "x_amp [m]", "x_phase [rad]",
                "y_amp [m]", "y_phase [rad]", "major [m]", "minor [m]", "whirl_index"], rows

    def _rows_unbalance_peaks(self):
        u = self.get("unbalance_response")
        if not isinstance(u, dict):
            return None
        rows = [(ln.get("label"), ln.get("ratio"), e.get("node")) + _peak_row(p, "speed") +
                tuple(p.get(k) for k in ("separation_margin", "required_separation_margin",
                                         "meets_separation_margin"))
                for ln in u.get("lines") or [] for e in ln.get("nodes") or []
                for p in e.get("peaks") or []]
        return ["line", "ratio", "node", "speed [rad/s]", "amplitude [m]",
                "half_power_low [rad/s]", "half_power_high [rad/s]", "amplification_factor",
                "refined", "separation_margin [%]", "required_separation_margin [%]",
                "meets_separation_margin"], rows

    def _rows_critical_speed_map(self):
        c = self.get("critical_speed_map")
        if not isinstance(c, dict):
            return None
        rows = []
        lines = [("1x", c.get("critical") or [], True)] + [
            (ln.get("label"), ln.get("critical") or [], False) for ln in c.get("lines") or []]
        for label, crit, empty in lines:
            for i, (k, row) in enumerate(zip(c.get("stiffness") or [], crit)):
                if row:
                    rows.extend((label, i, k, j, x.get("speed"), x.get("whirl_index"),
                                 x.get("refined"), None) for j, x in enumerate(row))
                elif empty:
                    fl = self._failure(i)
                    rows.append((label, i, k, None, None, None, None,
                                 (fl.get("problem") or {}).get("detail") if fl else None))
        return ["line", "index", "k [N/m]", "mode", "speed [rad/s]", "whirl_index", "refined",
                "problem"], rows

    def _rows_frequency_response(self):
        fr = self.get("frequency_response")
        if not isinstance(fr, dict):
            return None
        ws = fr.get("frequencies") or []
        rows = [(e.get("node"), w) + tuple(_at(e.get(k), i) for k in
                                           ("x_amp", "x_phase", "y_amp", "y_phase"))
                for e in fr.get("nodes") or [] for i, w in enumerate(ws)]
        return ["node", "frequency [rad/s]", "x_amp [m/N]", "x_phase [rad]", "y_amp [m/N]",
                "y_phase [rad]"], rows

    def _rows_frequency_peaks(self):
        fr = self.get("frequency_response")
        if not isinstance(fr, dict):
            return None
        rows = [(e.get("node"), d) + _peak_row(p, "frequency")
                for e in fr.get("nodes") or [] for d in ("x", "y")
                for p in e.get(d + "_peaks") or []]
        return ["node", "direction", "frequency [rad/s]", "amplitude [m/N]",
                "half_power_low [rad/s]", "half_power_high [rad/s]", "amplification_factor",
                "refined"], rows

    def _rows_support_intersections(self):
        c = self.get("critical_speed_map")
        if not isinstance(c, dict):
            return None
        rows = [(x.get("bearing"), x.get("direction"), x.get("mode"), x.get("stiffness"),
                 x.get("speed"), x.get("refined")) for x in c.get("intersections") or []]
        return ["bearing", "direction", "mode", "k [N/m]", "speed [rad/s]", "refined"], rows

    def _rows_failures(self):
        sec = next((self[k] for k in SWEEPS if isinstance(self.get(k), dict)), None)
        if sec is None:
            return None
        rows = [(f.get("index"), f.get("value")) + tuple(
            (f.get("problem") or {}).get(k) for k in ("cause", "where", "t", "speed", "whirl",
                                                      "detail"))
            for f in sec.get("failures") or []]
        return ["index", self._section_param_header(sec), "cause", "where", "at t [s]",
                "at speed [rad/s]", "whirl", "detail"], rows

    def _section_param_header(self, sec):
        """A section's parameter with its unit: its own "param" (a regime
        map's x axis), else the request's, else speed (as the CSV's)."""
        p = (sec.get("param") or (sec.get("x") or {}).get("param")
             or (self.request.get("sweep") or {}).get("param") or "speed")
        return param_header(p)

    def _rows_regime_map(self):
        m = self.get("regime_map")
        if not isinstance(m, dict):
            return None
        ax, ay = m.get("x") or {}, m.get("y") or {}
        cols = ["regime", "period", "p2p", "contact_fraction", "max_normal_force",
                "section_revs"]
        header = ["index", param_header(ax.get("param", "")), param_header(ay.get("param", "")),
                  "regime",
                  "period", "p2p [m]", "contact_fraction", "max_normal_force [N]",
                  "section_revs"]
        if isinstance(m.get("lambda1"), list):
            cols += ["lambda1", "lambda1_error", "regime_heuristic"]
            header += ["lambda1 [1/s]", "lambda1_error [1/s]", "regime_heuristic"]
        header.append("problem")
        fails = {f.get("index"): f for f in m.get("failures") or []}
        xs, ys = ax.get("values") or [], ay.get("values") or []
        rows = []
        for iy, y in enumerate(ys):
            for ix, x in enumerate(xs):
                c = iy * len(xs) + ix
                fl = fails.get(c)
                rows.append((c, x, y) + tuple(_cell(m.get(k), iy, ix) for k in cols) +
                            (((fl.get("problem") or {}).get("detail") if fl else None),))
        return header, rows

    def _rows_sfd(self):
        d = self.get("sfd")
        if not isinstance(d, dict) or not d:
            return None
        rows = [(name, t, e) for name, o in d.items()
                for t, e in zip(o.get("t") or [], o.get("eps") or [])]
        return ["bearing", "t [s]", "eps"], rows

    def _branches(self):
        """The continuation's branches [(name, branch)]: primary, then doubled."""
        c = self["continuation"]
        out = [("primary", c)]
        if isinstance(c.get("doubled"), dict):
            out.append(("doubled", c["doubled"]))
        return out

    def _rows_continuation(self):
        c = self.get("continuation")
        if not isinstance(c, dict):
            return None
        cols = ["point", "norm", "p2p", "stable", "unstable_count", "lambda1", "segment",
                "iterations", "residual"]
        rows = [(name, i, v) + tuple(_at(b.get(k), i) for k in cols)
                for name, b in self._branches() for i, v in enumerate(b.get("values") or [])]
        header = ["branch", "index", self._section_param_header(c),
                  with_unit(c.get("dof") or "point", "m"), "norm [m]", "p2p [m]", "stable",
                  "unstable_count", "lambda1 [1/s]", "segment", "iterations", "residual"]
        return header, rows

    def _rows_bifurcation_points(self):
        c = self.get("continuation")
        if not isinstance(c, dict):
            return None
        rows = []
        for name, b in self._branches():
            for bp in b.get("bifurcations") or []:
                between = bp.get("between") or []
                mu = bp.get("multiplier") or {}
                rows.append((name, bp.get("type"), bp.get("param"), _at(between, 0),
                             _at(between, 1)) + tuple(mu.get(k) for k in
                                                      ("re", "im", "modulus", "argument")))
        return ["branch", "type", self._section_param_header(c), "between_i", "between_j",
                "re", "im", "modulus", "argument"], rows

    def _rows_multipliers(self):
        per, c = self.get("periodic"), self.get("continuation")
        if isinstance(per, dict):
            rows = [(k, m.get("re"), m.get("im"), m.get("modulus"), m.get("argument"))
                    for k, m in enumerate(per.get("multipliers") or [])]
            return ["k", "re", "im", "modulus", "argument"], rows
        if not isinstance(c, dict):
            return None
        rows = [(name, i, v, k, m.get("modulus"), m.get("argument"))
                for name, b in self._branches() for i, v in enumerate(b.get("values") or [])
                for k, m in enumerate(_at(b.get("multipliers"), i) or [])]
        return ["branch", "index", self._section_param_header(c), "k", "modulus",
                "argument"], rows

    def _rows_lyapunov(self):
        ly, b = self.get("lyapunov"), self.get("bifurcation")
        if isinstance(ly, dict):
            ex, er = ly.get("exponents") or [], ly.get("errors") or []
            return (["k", "exponent [1/s]", "error [1/s]"],
                    [(k, e, _at(er, k)) for k, e in enumerate(ex)])
        bly = b.get("lyapunov") if isinstance(b, dict) else None
        if not isinstance(bly, dict):
            return None
        ex, er = bly.get("exponents") or [], bly.get("errors") or []
        rows = [(i, v, k, e, _at(_at(er, i), k))
                for i, v in enumerate(b.get("values") or []) for k, e in enumerate(_at(ex, i) or [])]
        return ["index", self._section_param_header(b), "k", "exponent [1/s]",
                "error [1/s]"], rows


def _at(seq, i):
    """seq[i], or None when seq is no list or too short."""
    return seq[i] if isinstance(seq, list) and 0 <= i < len(seq) else None


def _peak_row(p, at):
    """A resonance peak's columns: its value (member at), amplitude, the
    half-power values, amplification factor and refined."""
    return (p.get(at), p.get("amplitude")) + tuple(_at(p.get("half_power"), i) for i in (0, 1)) + \
        (p.get("amplification_factor"), p.get("refined"))


def _cell(grid, iy, ix):
    """grid[iy][ix] of a regime map's grid, or None."""
    return _at(_at(grid, iy), ix)


def load(path):
    """A result document from a JSON file as a Result."""
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    return Result(doc)


def failure_text(failure, param="speed", param_y=None):
    """One line for a failed sweep point: its parameter value and its reason
    (cause, time, whirl), e.g. ``speed = 1500 rad/s: diverged at t = 0.0121
    s, whirl forward``; a regime map's cell also names its y value."""
    p = failure.get("problem") or {}
    unit = param_unit(param)
    head = "%s = %g%s" % (param, failure.get("value", float("nan")), " " + unit if unit else "")
    if param_y and "y" in failure:
        unit_y = param_unit(param_y)
        head += ", %s = %g%s" % (param_y, failure["y"], " " + unit_y if unit_y else "")
    cause = p.get("cause") or p.get("title") or "failed"
    parts = [cause]
    if p.get("t"):
        parts[0] += " at t = %.4g s" % p["t"]
    if p.get("whirl"):
        parts.append("whirl " + p["whirl"])
    return "%s: %s" % (head, ", ".join(parts))
