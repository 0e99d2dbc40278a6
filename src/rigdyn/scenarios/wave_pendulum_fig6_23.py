"""Figs 6.23-6.24: PDFs of the rotation number R and of the control effort, Table 6.1 cases a-f.

For each case, N realisations (1000 in the thesis) of 100 s at a 1 ms step, each uncontrolled and
with the wait-and-act controller on the same wave and initial state (theta0 ~ U(-pi, pi),
theta'0 ~ U(-2, 2), the spec's default), as resumable jobs (:mod:`rigdyn.pendulum.study`). The thesis'
three claims are decided from the numbers with 95 % intervals: the controller shifts the PDF of R to the
right in every case (paired gains of mean R and of the fraction with R > 0.5 above 0); the improvement
is larger at low p (the gain in that fraction, case a minus case f, above 0); the effort falls as p
rises (every step to the next larger p lowers the mean effort, paired intervals below 0).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from scipy import stats

from rigdyn.analysis.statistics import quantile_interval
from rigdyn.execute import Execution
from rigdyn.pendulum.study import ROTATING, WaveStudyConfig, paired_gain, run_study
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register

__all__ = ["WavePendulumStudy", "study_metrics"]

FIG_6_24_EFFORT = (0.005, 0.04)  # the effort axis of Fig. 6.24
QUICK_REALISATIONS = 128
EFFORT_WHY = ("a model result against Fig. 6.24: the mean effort of all runs does not fall steadily with p (see the "
              "listing); the effort of the runs that keep rotating does (effort_of_rotating_runs_falls_as_p_rises, "
              "the reading of Sec. 6.11), which is presumably what the figure averages")


def _interval(values) -> str:
    v = np.asarray(values, dtype=float)
    return f"{v[0]:.4g} [{v[1]:.4g}, {v[2]:.4g}]"


def _scope(ds: xr.Dataset) -> str:
    n, seconds = ds.sizes["member"], ds.attrs.get("duration_tau", 0.0) / ds.attrs.get("natural_frequency_rad_s", 1.0)
    full = n >= 1000 and seconds >= 99.9
    return "" if full else (f" (reduced run: {n} realisations per case, {seconds:.0f} s each; "
                            "the thesis used 1000 x 100 s)")


def _rank_correlation(x, y) -> float:
    """Spearman's rank correlation (0 for constant y; the sign of the change for two points)."""
    if np.ptp(y) == 0:
        return 0.0
    if len(x) == 2:
        return float(np.sign((y[1] - y[0]) * (x[1] - x[0])))
    return float(stats.spearmanr(x, y).statistic)


def study_metrics(ds: xr.Dataset) -> dict[str, Quantity]:
    """The thesis' claims of Figs 6.23-6.24 decided from a study Dataset (:func:`run_study`)."""
    scope = _scope(ds)
    cases = [str(c) for c in ds["case"].values]
    out: dict[str, Quantity] = {}
    shifted = 0
    for case in cases:
        s = ds.sel(case=case)
        p = float(s["p"])
        mean_u, mean_c = s["mean_R"].values
        frac_u, frac_c = s["fraction_R_gt_half"].values
        gain_mean, gain_frac = s["gain_mean_R"].values, s["gain_fraction_R_gt_half"].values
        mean_ok, frac_ok = bool(gain_mean[1] > 0), bool(gain_frac[1] > 0)
        shifted += mean_ok and frac_ok
        mean_claim = (f"case {case} (p = {p}): the controller shifts the PDF of R to the right: mean R "
                      f"{_interval(mean_u)} uncontrolled, {_interval(mean_c)} controlled, paired gain "
                      f"{_interval(gain_mean)} > 0{scope}")
        frac_claim = (f"case {case} (p = {p}): more runs rotate with control: fraction with R > {ROTATING} "
                      f"{_interval(frac_u)} uncontrolled, {_interval(frac_c)} controlled, paired gain "
                      f"{_interval(gain_frac)} > 0{scope}")
        out[f"case_{case}_mean_R_uncontrolled"] = Quantity(None, mean_u[0], "1", None, claim=mean_claim, ok=mean_ok)
        out[f"case_{case}_mean_R_controlled"] = Quantity(None, mean_c[0], "1", None, claim=mean_claim, ok=mean_ok)
        out[f"case_{case}_fraction_R_gt_half_uncontrolled"] = Quantity(None, frac_u[0], "1", None, claim=frac_claim,
                                                                       ok=frac_ok)
        out[f"case_{case}_fraction_R_gt_half_controlled"] = Quantity(None, frac_c[0], "1", None, claim=frac_claim,
                                                                     ok=frac_ok)
    order = sorted(cases, key=lambda c: float(ds["p"].sel(case=c)))
    for i, case in enumerate(order):
        effort = ds["mean_effort"].sel(case=case).values
        if len(order) < 2:
            out[f"case_{case}_mean_effort"] = Quantity(
                None, effort[0], "1", None, ok=FIG_6_24_EFFORT[0] <= effort[0] <= FIG_6_24_EFFORT[1],
                claim=f"Fig. 6.24: mean effort {_interval(effort)} within the plotted 0.005-0.04{scope}")
            continue
        lower, higher = (order[i], order[i + 1]) if i + 1 < len(order) else (order[i - 1], order[i])
        step = paired_gain(ds["effort"].sel(case=lower).values, ds["effort"].sel(case=higher).values)
        out[f"case_{case}_mean_effort"] = Quantity(
            None, effort[0], "1", None, ok=bool(step[2] < 0), explanation=None if step[2] < 0 else EFFORT_WHY,
            claim=(f"Fig. 6.24: the effort falls as p rises: mean effort {_interval(effort)} in case {case}; from "
                   f"case {lower} (p = {float(ds['p'].sel(case=lower))}) to case {higher} "
                   f"(p = {float(ds['p'].sel(case=higher))}) it changes by {_interval(step)} (paired) < 0{scope}"))
    out["controller_shifts_pdf_right_cases"] = Quantity(
        None, shifted, "1", None, ok=shifted == len(cases),
        claim=f"Fig. 6.23: in all {len(cases)} cases the controller shifts the PDF of R to the right (both paired "
              f"gains, of mean R and of the fraction with R > {ROTATING}, above 0){scope}")
    if {"a", "f"} <= set(cases):
        gain = {c: (ds["rotation_number"].sel(case=c, variant="controlled").values > ROTATING).astype(float)
                - (ds["rotation_number"].sel(case=c, variant="uncontrolled").values > ROTATING) for c in ("a", "f")}
        diff = paired_gain(gain["f"], gain["a"])
        sequence = ", ".join(f"{c} {float(ds['gain_fraction_R_gt_half'].sel(case=c, statistic='estimate')):.3f}"
                             for c in order)
        out["improvement_larger_at_low_p"] = Quantity(
            None, diff[0], "1", None, ok=bool(diff[1] > 0),
            claim=(f"Fig. 6.23: the improvement is larger at low p: gain in the fraction with R > {ROTATING}, case a "
                   f"(p = 0.018) minus case f (p = 0.5612), {_interval(diff)} (paired) > 0; gains by p: "
                   f"{sequence}{scope}"))
    if len(order) >= 2:
        means = [float(ds["mean_effort"].sel(case=c, statistic="estimate")) for c in order]
        ps = [float(ds["p"].sel(case=c)) for c in order]
        rho = _rank_correlation(ps, means)
        steps = [paired_gain(ds["effort"].sel(case=a).values, ds["effort"].sel(case=b).values)
                 for a, b in zip(order[:-1], order[1:])]
        falling = sum(s[2] < 0 for s in steps)
        listing = ", ".join(f"{c} {m:.4f}" for c, m in zip(order, means))
        out["effort_falls_as_p_rises"] = Quantity(
            None, rho, "1", None, ok=falling == len(steps), explanation=None if falling == len(steps) else EFFORT_WHY,
            claim=(f"Fig. 6.24: when p increases the mean effort decreases: {falling} of {len(steps)} steps to the "
                   f"next larger p lower it significantly (paired 95 % intervals); mean efforts by p: {listing}; "
                   f"reproduced: Spearman rank correlation of p and mean effort (-1 = always falling){scope}"))
        # The conclusion's reading (Sec. 6.11): "the average of the control effort needed to keep R close to
        # one decreases": the median effort of the runs that rotate with control, with order-statistic intervals.
        kept = []
        for c in order:
            rotating = ds["rotation_number"].sel(case=c, variant="controlled").values > ROTATING
            e = ds["effort"].sel(case=c).values[rotating]
            kept.append(quantile_interval(e, 0.5) if e.size else None)
        if all(k is not None for k in kept):
            rises = sum(b.low > a.high for a, b in zip(kept[:-1], kept[1:]))
            overall = kept[-1].high < kept[0].low
            rho_kept = _rank_correlation(ps, [k.value for k in kept])
            listing = ", ".join(f"{c} {k.value:.4f} [{k.low:.4f}, {k.high:.4f}]" for c, k in zip(order, kept))
            out["effort_of_rotating_runs_falls_as_p_rises"] = Quantity(
                None, rho_kept, "1", None, ok=bool(overall and rises == 0),
                claim=(f"Sec. 6.11: the effort needed to keep R close to one decreases as p rises: median effort of "
                       f"the runs with controlled R > {ROTATING} by p: {listing}; no significant rise between "
                       f"neighbours ({rises} found) and lowest p above highest p; reproduced: Spearman rank "
                       f"correlation{scope}"))
        low, high = min(means), max(means)
        out["effort_within_fig_6_24_axis"] = Quantity(
            None, high, "1", None, ok=FIG_6_24_EFFORT[0] <= low and high <= FIG_6_24_EFFORT[1],
            claim=(f"Fig. 6.24: the mean efforts lie on its 0.005-0.04 axis (k_nd = k / w_n^2 reading): "
                   f"{low:.4f} to {high:.4f}; reproduced: the largest{scope}"))
    return out


@register
class WavePendulumStudy:
    id = "fig6.23"
    title = "Wave-excited pendulum: PDFs of R without and with wait-and-act control, and of the effort (Figs 6.23-6.24)"
    Config = WaveStudyConfig

    def quick_config(self) -> WaveStudyConfig:
        return WaveStudyConfig(realisations=QUICK_REALISATIONS, bootstrap=50)

    def run(self, config: WaveStudyConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        ds = run_study(config, workers=workers, execution=execution)
        ds.attrs.update(provenance(config, seed=config.seed))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return study_metrics(ds)

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        cases = [str(c) for c in ds["case"].values]
        fig = Figure(figsize=(10, 9.5))
        layout = [[f"R{i}" for i in range(j, j + 3)] for j in range(0, 6, 3)] + [["effort"] * 3]
        axes = fig.subplot_mosaic(layout)
        colours = {"uncontrolled": "tab:blue", "controlled": "tab:red"}
        for i, case in enumerate(cases[:6]):
            ax = axes[f"R{i}"]
            s = ds.sel(case=case)
            for variant, colour in colours.items():
                v = s.sel(variant=variant)
                ax.stairs(v["R_histogram_density"].values, ds["R_edges"].values, color=colour, alpha=0.35, fill=True)
                ax.plot(ds["R_grid"], v["R_kde_density"], color=colour, lw=1.2, label=variant)
                ax.fill_between(ds["R_grid"], v["R_kde_density_low"], v["R_kde_density_high"], color=colour,
                                alpha=0.2, lw=0)
            ax.set(xlabel="rotation number R [1]", ylabel="PDF of R [1]")
            ax.set_title(f"{case}) p = {float(s['p']):g}", fontsize=10)
            _scale_to_controlled(ax, s, ds["R_grid"].values, ds["R_edges"].values)
        axes["R0"].legend(fontsize=7, loc="center right")
        ax = axes["effort"]
        for case in cases:
            s = ds.sel(case=case)
            ax.plot(ds["effort_grid"], s["effort_kde_density"], lw=1.2, label=f"p = {float(s['p'])}")
        ax.set(xlabel="average control effort, mean of |u| [1]", ylabel="PDF of the effort [1]")
        ax.set_title(f"{setup.figure('Fig. 6.24: ')}control effort (controlled runs)", fontsize=10)
        ax.legend(fontsize=7)
        fig.suptitle(setup.title("Figs 6.23-6.24", f"PDF of R, {ds.sizes['member']} realisations per case "
                                 "(blue: uncontrolled, red: controlled; y axes scaled to the controlled PDF)"),
                     fontsize=10)
        fig.tight_layout()
        return fig


def _scale_to_controlled(ax, case: xr.Dataset, grid: np.ndarray, edges: np.ndarray) -> None:
    """Limit the y axis to the controlled PDF (its band and bars, the tallest bar at most twice the band), so
    that the uncontrolled spike at R = 0 does not flatten it; what is cut off is written in the panel."""
    controlled, uncontrolled = case.sel(variant="controlled"), case.sel(variant="uncontrolled")
    band = float(np.nanmax(controlled["R_kde_density_high"].values))
    bars = float(np.nanmax(controlled["R_histogram_density"].values))
    top = 1.15 * max(band, min(bars, 2 * band))
    if not np.isfinite(top) or top <= 0:
        return
    ax.set_ylim(0, top)
    cut = []
    for name, v in (("uncontrolled", uncontrolled), ("controlled", controlled)):
        bar = v["R_histogram_density"].values
        curve = v["R_kde_density"].values
        i, k = int(np.nanargmax(bar)), int(np.nanargmax(curve))
        if max(bar[i], curve[k]) > top:
            at = 0.5 * (edges[i] + edges[i + 1]) if bar[i] >= curve[k] else grid[k]
            cut.append(f"{name} up to {max(bar[i], curve[k]):.3g} at R = {at:.2f}")
    if cut:
        ax.text(0.1, 0.96, "cut off: " + "\n".join(cut), transform=ax.transAxes, ha="left", va="top", fontsize=6,
                bbox={"facecolor": "white", "edgecolor": "0.7", "lw": 0.5, "alpha": 0.85})
