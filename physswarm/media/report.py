"""The validation report: one HTML page (a Jinja2 template), its figures and videos.

Everything is read from the store and the evaluated claims (`physswarm.analysis.validate`), so
`physswarm report STORE` rebuilds the page without running anything.
"""

from __future__ import annotations

import html
import json
import shutil
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import physswarm
from physswarm.analysis import validate
from physswarm.core.files import replacing, write_atomic
from physswarm.analysis import compare
from physswarm.analysis.regress import seed_range
from physswarm.batch.store import RunKey, Store
from physswarm.core import registry

#: The report's provenance as data (command, time, version, model code), beside its page.
PROVENANCE = "provenance.json"
SUBSTRATE_COLOURS = {"lattice": "#1f77b4", "physics": "#ff7f0e"}
VERDICT_CLASS = {"holds": "holds", "fails": "fails", "inconclusive": "inconclusive"}


@dataclass(frozen=True)
class ReportMedia:
    """The report's recording of a run: an H.264 video following the group, and snapshots of
    the steps `snapshots[digest]` (picklable, so that any executor can record)."""

    snapshots: dict

    def observers(self, key: RunKey, folder: Path) -> list:
        from physswarm.media.recording import DEFAULT_EVERY, DEFAULT_FPS, Recording
        from physswarm.media.render import DEFAULT_SIZE, FOLLOW, Renderer
        from physswarm.media.video import VideoWriter, resolve_codec

        caption = (f"{key.world} · {key.substrate} · "
                   f"{registry.controller_label(key.params['controller'])} · seed {key.seed}")
        # the run's defaults: at 960 x 704 the follow view shows the light case's light from
        # about step 150 (at 640 x 480 only late in the run)
        video = VideoWriter(folder / "video.mp4", DEFAULT_SIZE, DEFAULT_FPS, resolve_codec("h264"))
        return [Recording(Renderer(DEFAULT_SIZE, caption=caption, view=FOLLOW), video,
                          DEFAULT_EVERY, self.snapshots.get(key.digest, ()), folder)]


def media_for(battery: validate.Battery):
    from physswarm.batch.executor import Media

    runs = validate.media_runs(battery)
    return Media(files=("video.mp4",),
                 observers=ReportMedia({k.digest: s for k, s in runs.items()}).observers)


def build(results: list[dict], battery: validate.Battery, record: dict, store: Store,
          out: Path) -> Path:
    """Write DIR/index.html with its figures (DIR/figures) and videos (DIR/videos)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(exist_ok=True)
    (out / "videos").mkdir(exist_ok=True)
    claims = {c.id: c for c in battery.claims()}
    videos = _copy_videos(battery, store, out)
    sections, filmed = [], {}  # world -> the claim whose section shows its videos
    for r in results:
        claim = claims[r["id"]]
        figures = [_values_figure(r, out)]
        if claim.series:
            figures.append(_series_figure(claim, battery, store, out))
        if claim.panel is not None:
            figures.extend(_panels(claim, battery, store, out))
        first = filmed.setdefault(claim.world_name, claim.id)
        sections.append({**r, "figures": figures,
                         "videos": videos.get(claim.world_name, []) if first == claim.id else [],
                         "videos_in": None if first == claim.id else first})
    code = "; ".join(f"{s} {', '.join(sorted({k.code for k in battery.keys() if k.substrate == s}))}"
                     for s in battery.substrates)
    page = _environment().get_template("report.html.j2").render(
        sections=sections, substrates=battery.substrates, record=record,
        controllers=sorted({registry.controller_label(k.params["controller"])
                            for k in battery.keys()}),
        version=physswarm.__version__, quick=battery.quick, code=code,
        totals=_totals(results, battery.substrates))
    write_atomic(out / "index.html", page)
    # what the page's provenance shows, for the documentation's results page (`physswarm docs battery`)
    write_atomic(out / PROVENANCE, json.dumps({**record, "version": physswarm.__version__,
                                               "code": code}, indent=2) + "\n")
    return out / "index.html"


def _environment():
    """The Jinja2 environment of the page templates (templates/, which extend base.html.j2)."""
    from jinja2 import Environment, PackageLoader, select_autoescape

    env = Environment(loader=PackageLoader("physswarm.media", "templates"),
                      autoescape=select_autoescape(["html", "j2"]))
    env.filters["num"] = _number
    return env


def _number(value, digits: int = 3) -> str:
    if value is None:
        return "–"
    value = float(value)
    if not np.isfinite(value):
        return "–"
    return f"{value:.0f}" if abs(value) >= 10 ** digits else f"{value:.{digits}g}"


def _totals(results: list[dict], substrates) -> dict:
    counts = {s: {"holds": 0, "fails": 0, "inconclusive": 0} for s in substrates}
    for r in results:
        for s, entry in r["substrates"].items():
            counts[s][entry["verdict"]["verdict"]] += 1
    return counts


def _copy_videos(battery: validate.Battery, store: Store, out: Path) -> dict[str, list]:
    """DIR/videos/WORLD-SUBSTRATE.mp4 for the first media run of each world and substrate."""
    videos: dict[str, list] = {}
    seen = set()
    for key in validate.media_runs(battery):
        source = store.folder(key) / "video.mp4"
        if (key.world, key.substrate) in seen or not source.is_file():
            continue
        seen.add((key.world, key.substrate))
        name = f"{key.world}-{key.substrate}.mp4"
        shutil.copyfile(source, out / "videos" / name)
        videos.setdefault(key.world, []).append({"path": f"videos/{name}",
                                                 "substrate": key.substrate})
    return videos


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, out: Path, name: str) -> dict:
    with replacing(out / "figures" / name, ".tmp.png") as tmp:
        fig.savefig(tmp, format="png")
    return {"path": f"figures/{name}", "alt": name}


def _values_figure(r: dict, out: Path) -> dict:
    """Per sample, every seed's value on each substrate (and the paper's, where it has one)."""
    labels = r["samples"]
    fig = _figure(max(4.0, 1.2 * len(labels) + 2), 3.2)
    ax = fig.subplots()
    offsets = np.linspace(-0.15, 0.15, len(r["substrates"])) if len(r["substrates"]) > 1 else [0]
    for offset, (substrate, entry) in zip(offsets, r["substrates"].items()):
        for i, sample in enumerate(entry["samples"]):
            values = sample.get("values", [])
            jitter = np.linspace(-0.05, 0.05, len(values)) if len(values) > 1 else [0.0]
            ax.scatter(np.full(len(values), i + offset) + jitter, values, s=14, alpha=0.75,
                       color=SUBSTRATE_COLOURS.get(substrate), label=substrate if i == 0 else None)
            if values:
                ax.hlines(sample["median"], i + offset - 0.12, i + offset + 0.12,
                          color=SUBSTRATE_COLOURS.get(substrate), lw=2)
    if r["paper"] is not None:
        ax.scatter(range(len(labels)), r["paper"], marker="D", color="black", s=28, zorder=3,
                   label="paper")
    ax.set_xticks(range(len(labels)), labels, fontsize="small")
    ax.set_ylabel(", ".join(dict.fromkeys(r["metrics"])), fontsize="small")
    ax.set_title(textwrap.fill(f"{r['source']}: {r['text']}", 70), fontsize="small")
    ax.grid(True, axis="y", lw=0.4, alpha=0.5)
    ax.legend(fontsize="x-small", loc="best")
    return _save(fig, out, f"{r['id']}-values.png")


def _series_figure(claim, battery: validate.Battery, store: Store, out: Path) -> dict:
    """The claim's `series` column over time: median over seeds and the quartile band, for
    each sample on each substrate (e.g. Fig. 7C's shape index, Fig. 9's active count)."""
    column = claim.series
    fig = _figure(7.0, 3.4)
    ax = fig.subplots()
    styles = ["-", "--", ":", "-."]
    for substrate in battery.substrates:
        keys = claim.keys(substrate, battery.seed_list(claim))
        for i, (sample, sample_keys) in enumerate(zip(claim.samples, keys)):
            series = [[row[column] for row in store.get(k).rows] for k in sample_keys]
            length = min(len(s) for s in series)  # runs that stop at the light end early
            values = np.array([s[:length] for s in series], float)
            q1, median, q3 = np.percentile(values, [25, 50, 75], axis=0)
            colour = SUBSTRATE_COLOURS.get(substrate)
            ax.plot(np.arange(length), median, color=colour, ls=styles[i % 4], lw=1.2,
                    label=f"{substrate}: {sample.label}")
            ax.fill_between(np.arange(length), q1, q3, color=colour, alpha=0.15, lw=0)
    ax.set_xlabel("step (until the first seed of a sample stops)")
    ax.set_ylabel(column)
    ax.set_title(f"{claim.source}: {column} over time, median and quartiles over seeds",
                 fontsize="small")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize="x-small", loc="best")
    return _save(fig, out, f"{claim.id}-{column}.png")


def _panels(claim, battery: validate.Battery, store: Store, out: Path) -> list[dict]:
    """Every sample's group at the claim's `panel` step (seed 0), one row per substrate."""
    from physswarm.media.panel import PanelError, compose
    from physswarm.media.recording import snapshot_path

    figures = []
    for substrate in battery.substrates:
        keys = [k[0] for k in claim.keys(substrate, [0])]
        images = [snapshot_path(store.folder(k), claim.panel) for k in keys]
        if not all(p.is_file() for p in images):
            continue
        name = f"{claim.id}-panel-{substrate}.png"
        try:
            compose(images, out / "figures" / name, labels=[s.label for s in claim.samples],
                    cols=len(images), title=f"{substrate}: the group at step {claim.panel} "
                                            f"(seed 0)")
        except PanelError:
            continue
        figures.append({"path": f"figures/{name}", "alt": html.escape(name)})
    return figures


def comparison_page(comparison: compare.Comparison, command: str, out: Path) -> Path:
    """Write DIR/index.html: the comparison's table (as `compare.table` prints it), every seed's
    value of each metric per controller (DIR/figures/compare-SUBSTRATE.png) and its provenance."""
    (out / "figures").mkdir(parents=True, exist_ok=True)
    figures = [_comparison_figure(comparison, substrate, out)
               for substrate in comparison.substrates]
    rows = [{"substrate": r.substrate, "metric": compare.METRICS[r.metric], "label": r.label,
             **compare.cells(r)} for r in comparison.rows]
    page = _environment().get_template("compare.html.j2").render(
        c=comparison, rows=rows, figures=figures, command=command,
        version=physswarm.__version__, seeds=seed_range(list(comparison.seeds)),
        light="steps_to_light" in {r.metric for r in comparison.rows},
        names=dict(zip(comparison.labels, comparison.controllers)))
    write_atomic(out / "index.html", page)
    return out / "index.html"


def _comparison_figure(comparison: compare.Comparison, substrate: str, out: Path) -> dict:
    """Per metric, every seed's value for each controller and its median (a bar)."""
    metrics = list(dict.fromkeys(r.metric for r in comparison.rows if r.substrate == substrate))
    fig = _figure(2.4 * len(metrics) + 0.6, 3.0)
    axes = np.atleast_1d(fig.subplots(1, len(metrics)))
    for ax, metric in zip(axes, metrics):
        rows = [r for r in comparison.rows if r.substrate == substrate and r.metric == metric]
        for i, row in enumerate(rows):
            jitter = np.linspace(-0.12, 0.12, len(row.values)) if len(row.values) > 1 else [0.0]
            ax.scatter(i + np.asarray(jitter), row.values, s=12, alpha=0.75, color=f"C{i}")
            ax.hlines(row.quartiles[1], i - 0.2, i + 0.2, color=f"C{i}", lw=2)
        ax.set_xticks(range(len(rows)), [r.label for r in rows], fontsize="small")
        ax.set_title(compare.METRICS[metric], fontsize="small")
        ax.grid(True, axis="y", lw=0.4, alpha=0.5)
    fig.suptitle(f"{comparison.world} on {substrate}: every seed, and the median",
                 fontsize="small")
    return _save(fig, out, f"compare-{substrate}.png")
