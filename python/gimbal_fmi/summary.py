"""A study's summary: percentiles per metric, yield against the specs with its confidence
interval, sensitivities (Sobol indices from SALib for a Sobol design, rank correlations for a
Monte Carlo), and the plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow as pa
from scipy.stats import spearmanr

from .study import Study

PERCENTILES = (5, 50, 95)
#: Two-sided 95 % normal quantile, for the yield's Wilson interval.
Z95 = 1.959963984540054


def wilson(passed: int, total: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a pass fraction (it stays inside [0, 1] and is honest at 0
    and 100 %, where the normal approximation claims certainty)."""
    if total == 0:
        return (math.nan, math.nan)
    p = passed / total
    centre = (p + z * z / (2 * total)) / (1 + z * z / total)
    half = z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / (1 + z * z / total)
    # At 0 and at 100 % the bound is the observed fraction itself (exactly, not to rounding).
    low = 0.0 if passed == 0 else max(0.0, centre - half)
    high = 1.0 if passed == total else min(1.0, centre + half)
    return (low, high)


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def spearman(x: np.ndarray, y: np.ndarray) -> float | None:
    """Spearman's rank correlation of the finite pairs (tied values share their mean rank, so
    the order of the rows does not matter); None when either does not vary."""
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return None
    return float(spearmanr(x[ok], y[ok]).statistic)


def _column(table: pa.Table, name: str) -> np.ndarray:
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False), dtype=float)


def _law_rows(table: pa.Table, law: str) -> pa.Table:
    laws = np.asarray(table.column("law").to_pylist())
    return table.take(np.flatnonzero(laws == law))


def sobol_indices(study: Study, rows: pa.Table, metric: str) -> dict:
    """First-order and total Sobol indices of `metric` for one law, with their 95 % confidence
    half-widths; the reason instead when some runs have no value."""
    from SALib.analyze import sobol

    y = _column(rows.sort_by("run"), metric)
    missing = int((~np.isfinite(y)).sum())
    if missing:
        return {"unavailable": f"{missing} of {len(y)} runs have no finite {metric} (not reached, unbounded or refused)"}
    if np.ptp(y) == 0:
        return {"unavailable": f"{metric} does not vary"}
    problem = study.problem()
    result = sobol.analyze(problem, y, calc_second_order=False, seed=study.seed)
    return {
        name: {
            "S1": float(result["S1"][i]),
            "S1_conf": float(result["S1_conf"][i]),
            "ST": float(result["ST"][i]),
            "ST_conf": float(result["ST_conf"][i]),
        }
        for i, name in enumerate(problem["names"])
    }


def summarise(study: Study, table: pa.Table) -> dict:
    """The summary of the results `table` of `study`, by law."""
    out: dict = {
        "study": study.name,
        "fingerprint": study.fingerprint(),
        "sampler": study.sampler if study.random else "grid",
        "runs": table.num_rows,
        "rank_by": study.rank_by,
        "specs": [
            {"metric": s.metric, "min": _finite(s.low), "max": _finite(s.high)} for s in study.specs
        ],
        "laws": {},
    }
    varied = [d.name for d in study.varied] + study.grid_names
    for law in study.laws:
        rows = _law_rows(table, law)
        errors = [e for e in rows.column("error").to_pylist() if e]
        law_out: dict = {"runs": rows.num_rows, "refused": len(errors)}
        if errors:
            law_out["first_refusal"] = errors[0]
        metrics = {}
        for m in study.metrics:
            y = _column(rows, m)
            ok = y[~np.isnan(y)]
            stats: dict[str, float] = {"n": int(len(ok)), "missing": int(len(y) - len(ok))}
            if np.isinf(ok).any():
                stats["infinite"] = int(np.isinf(ok).sum())
            if len(ok):
                stats.update({"mean": float(ok.mean()), "min": float(ok.min()), "max": float(ok.max())})
                # Empirical quantiles (no interpolation), defined with unbounded margins too.
                stats.update(
                    {f"p{p}": float(np.percentile(ok, p, method="inverted_cdf")) for p in PERCENTILES}
                )
            metrics[m] = stats
        law_out["metrics"] = metrics
        if study.specs:
            passed = int(np.sum(rows.column("pass").to_numpy(zero_copy_only=False)))
            total = rows.num_rows - len(errors)
            low, high = wilson(passed, total)
            law_out["yield"] = {
                "passed": passed,
                "of": total,
                "fraction": passed / total if total else None,
                "ci95": [_finite(low), _finite(high)],
                "note": "runs the FMUs refused are left out of the yield" if errors else None,
            }
            law_out["spec_pass"] = {
                s.metric: float(np.mean([s.passes(v) for v in _column(rows, s.metric)])) for s in study.specs
            }
        if study.sampler == "sobol":
            law_out["sobol"] = {m: sobol_indices(study, rows, m) for m in study.metrics}
        elif varied:
            law_out["rank_correlation"] = {
                m: {p: spearman(_column(rows, p), _column(rows, m)) for p in varied} for m in study.metrics
            }
        law_out["most_influential"] = {m: most_influential(law_out, m) for m in study.metrics}
        if study.rank_by:
            law_out["best"] = best_runs(study, rows)
        out["laws"][law] = law_out
    return _clean(out)


def best_runs(study: Study, rows: pa.Table, count: int = 5) -> list[dict]:
    """The `count` passing runs with the lowest `rank_by`: their run, parameters and metrics."""
    names = [n for n in study.parameter_names()]
    passing = [r for r in rows.to_pylist() if r["pass"] and r["error"] is None and math.isfinite(r[study.rank_by])]
    # Ties (times come in whole samples) go to the better of the other metrics, in their order.
    order = [study.rank_by, *(m for m in study.metrics if m != study.rank_by)]
    passing.sort(key=lambda r: tuple(float(r[m]) for m in order))
    return [{k: r[k] for k in ["run", *names, *study.metrics]} for r in passing[:count]]


def most_influential(law_out: dict, metric: str) -> str | None:
    """The parameter with the largest total Sobol index (or |rank correlation|) for `metric`."""
    scored = {p: abs(v[0]) for p, v in sensitivity(law_out, metric).items()}
    return max(scored, key=lambda p: scored[p]) if scored else None


def _clean(value):
    """NaN as None and infinities as "inf"/"-inf", so the summary is valid JSON."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def comparison(summary: dict) -> list[str]:
    """The laws side by side, one row each: the yield and every metric's median."""
    laws = summary["laws"]
    metrics = list(next(iter(laws.values()))["metrics"])
    head = ["law", "yield % (95 % CI)", *(m if m == "saturated" else f"{m} p50" for m in metrics)]
    rows = []
    for law, s in laws.items():
        y = s.get("yield")
        cell = "-"
        if y and y["fraction"] is not None:
            lo, hi = y["ci95"]
            cell = f"{y['fraction'] * 100:.1f} ({lo * 100:.1f}-{hi * 100:.1f})"
        values = []
        for m in metrics:
            st = s["metrics"][m]
            values.append(f"{st['mean'] * 100:.0f} %" if m == "saturated" and st.get("mean") is not None else _fmt(st.get("p50")))
        rows.append([law, cell, *values])
    widths = [max(len(r[k]) for r in [head, *rows]) for k in range(len(head))]
    line = lambda r: "  " + "  ".join(c.rjust(w) if k else c.ljust(w) for k, (c, w) in enumerate(zip(r, widths)))
    return [line(head), *map(line, rows)]


def table(summary: dict) -> str:
    """The summary as text: the laws side by side (with more than one), then one block per law,
    a line per metric."""
    lines = [f"study {summary['study']}: {summary['runs']} runs ({summary['sampler']})"]
    if len(summary["laws"]) > 1:
        lines += ["", "the laws side by side (medians; saturated: share of the runs):", *comparison(summary)]
    for law, s in summary["laws"].items():
        head = f"\n{law}: {s['runs']} runs"
        if s["refused"]:
            head += f", {s['refused']} refused by the FMUs (first: {s.get('first_refusal')})"
        lines.append(head)
        if "yield" in s:
            y = s["yield"]
            lo, hi = y["ci95"]
            lines.append(
                f"  yield {_fmt(y['fraction'] * 100 if y['fraction'] is not None else None)} % "
                f"({y['passed']}/{y['of']}; 95 % CI {_fmt(lo * 100 if lo is not None else None)}"
                f"-{_fmt(hi * 100 if hi is not None else None)} %)"
            )
        lines.append(f"  {'metric':26} {'p5':>10} {'p50':>10} {'p95':>10} {'missing':>8}  most influential")
        for m, st in s["metrics"].items():
            if m == "saturated" and st.get("mean") is not None:
                lines.append(f"  {m:26} in {st['mean'] * 100:.1f} % of the runs")
                continue
            unbounded = f" ({st['infinite']} unbounded)" if st.get("infinite") else ""
            lines.append(
                f"  {m:26} {_fmt(st.get('p5')):>10} {_fmt(st.get('p50')):>10} {_fmt(st.get('p95')):>10}"
                f" {st['missing']:>8}  {_fmt(s['most_influential'].get(m))}{unbounded}"
            )
        if "best" in s:
            lines.append(f"  best passing runs by {summary['rank_by']}:")
            for r in s["best"]:
                lines.append("    " + ", ".join(f"{k} {_fmt(v)}" for k, v in r.items()))
    return "\n".join(lines)


def sensitivity(law_out: dict, metric: str) -> dict[str, tuple[float, float]]:
    """Per parameter: (total Sobol index, first-order index) for a Sobol design, or (rank
    correlation, 0) for a Monte Carlo; parameters without a value are left out."""
    if "sobol" in law_out:
        indices = law_out["sobol"].get(metric, {})
        return {p: (v["ST"], v["S1"]) for p, v in indices.items() if isinstance(v, dict)}
    corr = law_out.get("rank_correlation", {}).get(metric, {})
    return {p: (v, 0.0) for p, v in corr.items() if v is not None}


class _Panels:
    """One PNG of a panel per metric, three to a row, for `plots`."""

    def __init__(self, plt, count: int):
        self.plt = plt
        self.cols = min(3, count) or 1
        rows = max(1, math.ceil(count / self.cols))
        self.fig, axes = plt.subplots(rows, self.cols, figsize=(5 * self.cols, 3.4 * rows), squeeze=False)
        self.axes = list(axes.flat)
        self.count = count

    def save(self, title: str, path: Path) -> Path:
        for ax in self.axes:
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
        for ax in self.axes[self.count:]:
            ax.axis("off")
        self.fig.suptitle(title)
        self.fig.tight_layout()
        self.fig.savefig(path, dpi=110)
        self.plt.close(self.fig)
        return path


COLOURS = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00"]  # Okabe-Ito


def plots(study: Study, table_: pa.Table, summary: dict, folder: Path) -> list[Path]:
    """Histograms per metric (one colour per law), the sensitivities (Sobol ST and S1 bars, or
    rank correlations as a tornado), and each metric against its most influential parameter."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    metrics = [m for m in study.metrics if m != "saturated"]
    laws = list(zip(study.laws, COLOURS))

    panels = _Panels(plt, len(metrics))
    for ax, m in zip(panels.axes, metrics):
        for law, colour in laws:
            y = _column(_law_rows(table_, law), m)
            y = y[np.isfinite(y)]
            if len(y):
                ax.hist(y, bins=30, alpha=0.55, color=colour, label=law)
        for spec in study.specs:
            for limit in (spec.low, spec.high):
                if spec.metric == m and math.isfinite(limit):
                    ax.axvline(limit, color="black", linestyle="--", linewidth=1, label="spec")
        ax.set_xlabel(m)
        ax.set_ylabel("runs")
    written = [panels.save(f"{study.name}: distributions ({table_.num_rows} runs)", folder / "histograms.png")]

    varied = [d.name for d in study.varied] + study.grid_names
    if not varied:
        return written
    panels = _Panels(plt, len(metrics))
    width = 0.8 / max(1, len(study.laws))
    for ax, m in zip(panels.axes, metrics):
        scores = {law: sensitivity(summary["laws"][law], m) for law in study.laws}
        # One order for every law: the parameters by their largest effect in any law, smallest first.
        names = sorted(varied, key=lambda p: max(abs(scores[law].get(p, (0.0, 0.0))[0]) for law in study.laws))
        for i, (law, colour) in enumerate(laws):
            pos = np.arange(len(names)) + i * width
            main = [scores[law].get(p, (0.0, 0.0))[0] for p in names]
            if study.sampler == "sobol":
                first = [scores[law].get(p, (0.0, 0.0))[1] for p in names]
                ax.barh(pos, main, height=width, color=colour, alpha=0.45, label=f"{law} ST")
                ax.barh(pos, first, height=width * 0.5, color=colour, label=f"{law} S1")
            else:
                ax.barh(pos, main, height=width, color=colour, label=law)
        ax.axvline(0, color="black", linewidth=0.8)
        ax.set_xlabel(f"{'Sobol index' if study.sampler == 'sobol' else 'rank correlation'} of {m}")
        ax.set_yticks(np.arange(len(names)) + width * (len(study.laws) - 1) / 2, names, fontsize=7)
    kind = "Sobol indices" if study.sampler == "sobol" else "tornado (Spearman rank correlation)"
    written.append(panels.save(f"{study.name}: {kind}", folder / "sensitivity.png"))

    panels = _Panels(plt, len(metrics))
    for ax, m in zip(panels.axes, metrics):
        for law, colour in laws:
            p = summary["laws"][law]["most_influential"].get(m)
            nominal = {**study.nominals, **{d.name: d.nominal for d in study.varied}}.get(p or "", 0.0)
            if p is not None and nominal != 0.0:
                rows = _law_rows(table_, law)
                deviation = 100.0 * (_column(rows, p) / nominal - 1.0)
                ax.scatter(deviation, _column(rows, m), s=6, alpha=0.6, color=colour, label=f"{law} vs {p}")
        ax.set_ylabel(m)
        ax.set_xlabel("most influential parameter, deviation from nominal (%)")
    title = f"{study.name}: each metric against its most influential parameter"
    written.append(panels.save(title, folder / "influence.png"))
    return written
