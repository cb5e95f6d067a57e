"""Verdicts: does a claim hold on a substrate, given the per-seed values of its samples?

Each relation has an effect with a 95% interval (`CONFIDENCE`): a bootstrap interval of a
ratio (or difference) of medians, of Spearman's rho, or of a median; a Clopper-Pearson interval
of a success rate. A claim *holds* when the interval lies on the claimed side (inside the
margin, for a no-effect claim), *fails* when it lies on the other side (wholly outside the
margin), and is *inconclusive* otherwise, or when a sample has fewer seeds than the claim
needs. The bootstrap draws from a fixed seed: the same values give the same verdict.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 4000
HOLDS, FAILS, INCONCLUSIVE = "holds", "fails", "inconclusive"


@dataclass(frozen=True)
class Verdict:
    verdict: str
    effect: str  # what the interval is of, e.g. "median ratio"
    estimate: float
    low: float
    high: float
    note: str = ""
    p_value: float | None = None

    def as_dict(self) -> dict:
        return {"verdict": self.verdict, "effect": self.effect, "estimate": self.estimate,
                "low": self.low, "high": self.high, "p_value": self.p_value, "note": self.note}


def judge(claim, values: list[list[float]]) -> Verdict:
    """The verdict of `claim` (a `physswarm.analysis.claims.Claim`) on per-sample, per-seed values."""
    samples = [np.asarray(v, float) for v in values]
    fewest = min(len(s) for s in samples)
    verdict = _RELATIONS[claim.relation](claim, samples)
    if fewest < claim.min_seeds:
        return Verdict(INCONCLUSIVE, verdict.effect, verdict.estimate, verdict.low, verdict.high,
                       f"{fewest} seeds per sample; the claim needs {claim.min_seeds}",
                       verdict.p_value)
    return verdict


def _side(low: float, high: float, holds_below: float | None = None,
          holds_above: float | None = None) -> str:
    """holds if the interval is wholly below `holds_below` (or above `holds_above`), fails if
    it is wholly on the other side of that bound."""
    if holds_below is not None:
        return HOLDS if high < holds_below else FAILS if low > holds_below else INCONCLUSIVE
    return HOLDS if low > holds_above else FAILS if high < holds_above else INCONCLUSIVE


def _bootstrap(statistic, samples: list[np.ndarray]) -> tuple[float, float, float]:
    """(estimate, low, high) of `statistic(*samples)`, resampling each sample's seeds."""
    rng = np.random.default_rng(20240515)
    draws = [s[rng.integers(0, len(s), size=(RESAMPLES, len(s)))] for s in samples]
    boot = statistic(*draws)
    tail = (1 - CONFIDENCE) / 2 * 100
    low, high = np.nanpercentile(boot, [tail, 100 - tail])
    return float(statistic(*(s[None, :] for s in samples))[0]), float(low), float(high)


def _medians_ratio(a, b):
    return np.median(a, axis=-1) / np.median(b, axis=-1)


def _medians_difference(a, b):
    return np.median(a, axis=-1) - np.median(b, axis=-1)


def compare(a: np.ndarray, b: np.ndarray) -> tuple[str, float, float, float, float]:
    """(effect, estimate, low, high, neutral value) of a against b: the ratio of medians where
    every value is positive, else their difference."""
    if (a > 0).all() and (b > 0).all():
        return ("median ratio", *_bootstrap(_medians_ratio, [a, b]), 1.0)
    return ("median difference", *_bootstrap(_medians_difference, [a, b]), 0.0)


def median_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """(estimate, low, high): the median of a minus the median of b, with its bootstrap interval."""
    return _bootstrap(_medians_difference, [np.asarray(a, float), np.asarray(b, float)])


def mann_whitney_p(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Two-sided Mann-Whitney p of two samples along the last axis (1 where either is empty or
    every value ties); leading axes are independent pairs of samples (float for 1-d input)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if not (a.shape[-1] and b.shape[-1] and np.ptp(np.concatenate([a, b], axis=-1)) > 0):
        return np.ones(a.shape[:-1])[()]
    return stats.mannwhitneyu(a, b, alternative="two-sided", axis=-1).pvalue[()]


def rank_biserial(a: np.ndarray, b: np.ndarray) -> float:
    """Effect size of a against b: P(a > b) - P(a < b) over all pairs, -1..1 (0: no shift)."""
    if not (len(a) and len(b)):
        return 0.0
    diff = np.subtract.outer(np.asarray(a, float), np.asarray(b, float))
    return float(((diff > 0).sum() - (diff < 0).sum()) / diff.size)


def holm(p_values) -> np.ndarray:
    """Holm's step-down adjusted p-values along the last axis: rejecting where adjusted p <
    alpha keeps the chance of any false rejection among them at most alpha."""
    p = np.asarray(p_values, float)
    order = np.argsort(p, axis=-1, kind="stable")
    m = p.shape[-1]
    scaled = np.take_along_axis(p, order, axis=-1) * (m - np.arange(m))
    adjusted = np.empty_like(p)
    np.put_along_axis(adjusted, order, np.minimum(np.maximum.accumulate(scaled, axis=-1), 1.0),
                      axis=-1)
    return adjusted


def _ordered(claim, samples) -> Verdict:
    a, b = samples
    effect, estimate, low, high, neutral = compare(a, b)
    p = float(mann_whitney_p(a, b))
    side = (_side(low, high, holds_below=neutral) if claim.relation == "less"
            else _side(low, high, holds_above=neutral))
    return Verdict(side, effect, estimate, low, high, p_value=p)


def _equivalent(claim, samples) -> Verdict:
    """Every other sample's median within the margin of the first's."""
    band = (1 / (1 + claim.margin), 1 + claim.margin)
    worst, found = None, []
    for other in samples[1:]:
        effect, estimate, low, high, neutral = compare(other, samples[0])
        lo, hi = (band if neutral == 1.0 else (-claim.margin, claim.margin))
        inside = lo <= low and high <= hi
        outside = high < lo or low > hi
        found.append(HOLDS if inside else FAILS if outside else INCONCLUSIVE)
        distance = max(abs(np.log(estimate)) if neutral == 1.0 and estimate > 0 else
                       abs(estimate - neutral), 0)
        if worst is None or distance > worst[0]:
            worst = (distance, effect, estimate, low, high)
    verdict = FAILS if FAILS in found else HOLDS if all(v == HOLDS for v in found) else INCONCLUSIVE
    _, effect, estimate, low, high = worst
    return Verdict(verdict, f"{effect} (farthest sample)", estimate, low, high,
                   f"margin {claim.margin:g}")


def _trend(claim, samples) -> Verdict:
    x = np.concatenate([np.full(len(s), v) for s, v in zip(samples, claim.along)])

    def rho(*draws):
        y = np.concatenate(draws, axis=-1)
        xs = np.broadcast_to(x, y.shape)
        rx, ry = stats.rankdata(xs, axis=-1), stats.rankdata(y, axis=-1)
        rx, ry = rx - rx.mean(-1, keepdims=True), ry - ry.mean(-1, keepdims=True)
        norm = np.sqrt((rx * rx).sum(-1) * (ry * ry).sum(-1))
        with np.errstate(invalid="ignore", divide="ignore"):
            return (rx * ry).sum(-1) / norm

    estimate, low, high = _bootstrap(rho, samples)
    side = (_side(low, high, holds_above=0.0) if claim.relation == "increasing"
            else _side(low, high, holds_below=0.0))
    return Verdict(side, "Spearman rho", estimate, low, high)


def _threshold(claim, samples) -> Verdict:
    estimate, low, high = _bootstrap(lambda a: np.median(a, axis=-1), samples)
    side = (_side(low, high, holds_above=claim.than) if claim.relation == "above"
            else _side(low, high, holds_below=claim.than))
    return Verdict(side, "median", estimate, low, high, f"against {claim.than:g}")


def _rate(claim, samples) -> Verdict:
    (hits,) = samples
    n, k = len(hits), int((hits > 0).sum())
    if n == 0:
        return Verdict(INCONCLUSIVE, "success rate", float("nan"), 0.0, 1.0, "no runs")
    interval = stats.binomtest(k, n).proportion_ci(CONFIDENCE, method="exact")
    return Verdict(_side(interval.low, interval.high, holds_above=claim.than), "success rate",
                   k / n, float(interval.low), float(interval.high),
                   f"{k} of {n} seeds; against {claim.than:g}")


_RELATIONS = {"less": _ordered, "greater": _ordered, "equivalent": _equivalent,
              "increasing": _trend, "decreasing": _trend, "above": _threshold,
              "below": _threshold, "rate_above": _rate}


def substrate_ratio(physics: np.ndarray, lattice: np.ndarray) -> tuple[float, float, float] | None:
    """Physics / lattice ratio of medians with its interval (None where values are not all
    positive)."""
    physics, lattice = np.asarray(physics, float), np.asarray(lattice, float)
    if not (len(physics) and len(lattice) and (physics > 0).all() and (lattice > 0).all()):
        return None
    return _bootstrap(_medians_ratio, [physics, lattice])
