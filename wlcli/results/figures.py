"""The paper's figures, and ours, from the run folders (matplotlib, PNG, headless).

    write_figures(loaded, out_dir) -> list of paths written

- figure1_house.png: a house snapshot with the Figure-1 status line (the paper's Figure 1),
  from the best negotiated collection (or the hand-coded program when none was searched).
- figure3_competition.png: negotiated W-learning's competition length over 200 steps of its
  best collection, and the histogram over the evaluation (the paper's Figure 3).
- search_curves.png: per generation the leader's mean over its draws and the generation's mean, then
  the pick's estimate and its held-out score with 95% intervals, one panel per searched method.
- scores.png: score per 100 steps with 95% intervals per method, the paper's figure beside.

A figure whose runs are missing is skipped (and named in the returned notes), not faked.
Files are written to a temporary name and renamed.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from wlcli.config import WorldConfig  # noqa: E402
from wlcli.experiment.stepper import Stepper  # noqa: E402
from wlcli.learning import Learnt  # noqa: E402
from wlcli.results.compare import PAPER_COMPETITION, ROW_ORDER, Loaded  # noqa: E402
from wlcli.selection.registry import METHODS, get_method  # noqa: E402
from wlcli.world import render as R  # noqa: E402
from wlcli.world.render import render_rgb, status_line  # noqa: E402

LEGEND_NAMES = {
    R.WALL: "wall",
    R.DOOR: "door",
    R.PLUG: "plug",
    R.DIRT: "dirt",
    R.FIRE: "fire",
    R.ANIMAT: "animat",
    R.FAMILY: "family (identified)",
    R.STRANGER: "stranger (identified)",
    R.UNKNOWN_HUMAN: "human, not yet identified",
}
"""What each colour of the house picture means (the colours are `render.COLOURS`)."""

FIG3_STEPS = 200
SNAPSHOT_STEP = 100


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def _best_collection(loaded: Loaded, method: str) -> tuple[Learnt, dict] | None:
    from wlcli.results.store import load_run

    rec = loaded.records.get(method)
    if rec is None or "_folder" not in rec or not (Path(rec["_folder"]) / "best").is_dir():
        return None
    return load_run(Path(rec["_folder"]) / "best")


def figure1(loaded: Loaded, path: Path, seed: int = 1) -> Path | None:
    found = _best_collection(loaded, "negotiated")
    if found is not None:
        learnt, config = found
        method, world = get_method("negotiated"), WorldConfig.from_dict(config["world"])
    else:
        method, world = get_method("hand-coded"), WorldConfig()
        learnt = Learnt("hand-coded", np.ones((1, 8)), np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 4), np.int64))
    stepper = Stepper(method, learnt, world, seed)
    for _ in range(SNAPSHOT_STEP):
        stepper.step()
    picture = render_rgb(stepper.batch.snapshot(0), cell_px=24)
    t = stepper.step()
    fig, ax = plt.subplots(figsize=(6, 6.4))
    ax.imshow(picture)
    ax.set_axis_off()
    ax.set_title(f"{method.title}: the house at step {t.step}", fontsize=10)
    line = status_line(t.step, t.state, t.action, t.next_state, t.winner)
    fig.text(0.5, 0.04, line, ha="center", family="monospace", fontsize=10)
    handles = [
        matplotlib.patches.Patch(facecolor=np.array(R.COLOURS[ch]) / 255.0, edgecolor="0.3", label=name)
        for ch, name in LEGEND_NAMES.items()
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return _save(fig, path)


def figure3(loaded: Loaded, path: Path, seed: int = 1) -> Path | None:
    found = _best_collection(loaded, "negotiated")
    rec = loaded.records.get("negotiated")
    if found is None or rec is None:
        return None
    learnt, config = found
    stepper = Stepper(get_method("negotiated"), learnt, WorldConfig.from_dict(config["world"]), seed)
    lengths = [stepper.step().rounds for _ in range(FIG3_STEPS)]
    hist = {int(k): v for k, v in rec["summary"].get("competition_length", {}).items()}
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6), gridspec_kw={"width_ratios": [2, 1]})
    a.step(range(FIG3_STEPS), lengths, where="mid", lw=1)
    a.set_xlabel("time step")
    a.set_ylabel("competition length (rounds)")
    a.set_title(f"Negotiated W-learning, best collection: {FIG3_STEPS} steps", fontsize=10)
    a.set_ylim(0, max(lengths) + 1)
    Ls = np.arange(1, 10)
    ours = np.array([hist.get(L, 0) for L in Ls], float)
    paper = np.array([PAPER_COMPETITION.get(L, 0) for L in Ls], float)
    b.bar(Ls - 0.2, ours / max(1, ours.sum()), 0.4, label="ours (evaluation)")
    b.bar(Ls + 0.2, paper / paper.sum(), 0.4, label="paper §8")
    b.set_xlabel("competition length")
    b.set_ylabel("share of steps")
    b.legend(fontsize=8)
    return _save(fig, path)


def leader_curve(history: pd.DataFrame) -> pd.Series:
    """Per generation g, the best genotype mean over all draws up to g (what the search ranks by).

    `history` has columns generation, r_d ... r_f, fitness (generations.csv).
    """
    genes = [c for c in history.columns if c.startswith("r_")]
    out = {}
    for g in sorted(history["generation"].unique()):
        upto = history[history["generation"] <= g]
        out[g] = upto.groupby(genes)["fitness"].mean().max()
    return pd.Series(out)


def search_curves(loaded: Loaded, path: Path) -> Path | None:
    panels = []
    for name, rec in loaded.records.items():
        csv = Path(rec.get("_folder", "")) / "generations.csv"
        if rec["kind"] == "evolve" and csv.is_file():
            history = pd.read_csv(csv)
            curves = history.groupby("generation")["fitness"].agg(["mean"])
            curves["leader"] = leader_curve(history)
            panels.append((name, curves, rec))
    if not panels:
        return None
    panels.sort(key=lambda p: ROW_ORDER.index(p[0]) if p[0] in ROW_ORDER else 99)
    cols = min(3, len(panels))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False, sharey=True, layout="constrained"
    )
    for ax, (name, g, rec) in zip(axes.flat, panels):
        ax.plot(g.index, g["leader"], label="leader's mean over its draws")
        ax.plot(g.index, g["mean"], label="generation mean")
        band = rec.get("search_best_ci")
        end = g.index.max() + 1
        if band:
            best = rec["search_best"]
            ax.errorbar([end], [best], yerr=[[best - band[0]], [band[1] - best]], fmt="o", color="C3", capsize=3)
            ax.plot([], [], "o", color="C3", label="pick's estimate [95% CI]")
        s = rec["summary"]
        lo, hi = s["ci95"]
        ax.errorbar(
            [end + 0.6],
            [s["score_per_100"]],
            yerr=[[s["score_per_100"] - lo], [hi - s["score_per_100"]]],
            fmt="s",
            color="k",
            capsize=3,
        )
        ax.plot([], [], "s", color="k", label="pick, held out [95% CI]")
        ax.set_title(METHODS[name].title, fontsize=9)
        ax.set_xlabel("generation")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_axis_off()
    axes[0, 0].set_ylabel("fitness (score per 100 steps)")
    axes[0, 0].legend(fontsize=7)
    return _save(fig, path)


def scores(loaded: Loaded, path: Path) -> Path | None:
    names = [n for n in ROW_ORDER if n in loaded.records]
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(8, 0.45 * len(names) + 1.2))
    y = np.arange(len(names))[::-1]
    for yi, name in zip(y, names):
        s = loaded.records[name]["summary"]
        low, high = s["ci95"]
        ax.errorbar(
            s["score_per_100"],
            yi,
            xerr=[[s["score_per_100"] - low], [high - s["score_per_100"]]],
            fmt="o",
            color="C0",
            capsize=3,
            label="ours, 95% CI" if yi == y[0] else None,
        )
        paper = METHODS[name].paper_score
        if paper is not None:
            ax.plot(
                paper,
                yi,
                "D",
                color="C3",
                label="paper" if name == names[0] or "paper" not in ax.get_legend_handles_labels()[1] else None,
            )
    ax.set_yticks(y, [METHODS[n].title for n in names], fontsize=8)
    ax.axvline(0, color="grey", lw=0.5)
    ax.set_xlabel("score per 100 steps")
    ax.legend(fontsize=8, loc="lower right")
    return _save(fig, path)


def write_figures(loaded: Loaded, out: Path) -> tuple[list[Path], list[str]]:
    """All four figures into `out`; returns (written, notes on the ones skipped)."""
    written, notes = [], []
    for name, make in (
        ("figure1_house.png", figure1),
        ("figure3_competition.png", figure3),
        ("search_curves.png", search_curves),
        ("scores.png", scores),
    ):
        path = make(loaded, Path(out) / name)
        if path is None:
            notes.append(f"{name}: skipped, its runs are missing")
        else:
            written.append(path)
    return written, notes


def map_figure(tidy: pd.DataFrame, calibration: pd.DataFrame, grid, path: Path) -> Path | None:
    """The map: per method a panel of its ratio to the cell's hand-coded, action noise down, (sliding,
    internal walls) across; a cell that did not land is hatched, one not yet run left blank. A bold
    number is above hand-coded by separated intervals, an italic one below."""
    if tidy.empty:
        return None
    methods = [m for m in ROW_ORDER if m in set(tidy.method) and m not in ("hand-coded", "random")]
    if not methods:
        return None
    noises = list(grid.axes["action_noise"])
    columns = [(s, w) for s in grid.axes["wall_slide"] for w in grid.axes["internal_walls"]]
    ncol = 3
    nrow = -(-len(methods) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.9 * nrow), squeeze=False)
    fig.subplots_adjust(hspace=0.6, wspace=0.3)
    cmap = plt.get_cmap("RdBu")
    norm = matplotlib.colors.TwoSlopeNorm(vmin=-1.0, vcenter=1.0, vmax=2.5)
    for ax, method in zip(axes.flat, methods):
        sub = tidy[tidy.method == method]
        grid_v = np.full((len(noises), len(columns)), np.nan)
        for r in sub.itertuples(index=False):
            i, j = noises.index(r.action_noise), columns.index((r.wall_slide, r.internal_walls))
            grid_v[i, j] = np.nan if pd.isna(r.ratio_to_hand_coded) else r.ratio_to_hand_coded
            text = "-" if pd.isna(r.ratio_to_hand_coded) else f"{r.ratio_to_hand_coded:.2f}"
            style = {"holds": ("bold", "normal"), "reversed": ("normal", "italic")}.get(r.above_hand_coded)
            weight, slant = style or ("normal", "normal")
            ax.text(j, i, text, ha="center", va="center", fontsize=7, weight=weight, style=slant)
        ax.imshow(np.clip(grid_v, -1.0, 2.5), cmap=cmap, norm=norm, aspect="auto")
        for r in calibration[calibration.landed == False].itertuples(index=False):  # noqa: E712
            j = columns.index((r.wall_slide, r.internal_walls))
            i = noises.index(r.action_noise)
            ax.add_patch(matplotlib.patches.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", lw=0))
        ax.set_title(METHODS[method].title, fontsize=8)
        ax.set_yticks(range(len(noises)), [f"{n:g}" for n in noises], fontsize=7)
        ax.set_xticks(
            range(len(columns)), [f"{'slide' if s else 'no slide'}\n{w} walls" for s, w in columns], fontsize=6
        )
        ax.set_ylabel("action noise", fontsize=7)
    for ax in list(axes.flat)[len(methods) :]:
        ax.axis("off")
    fig.suptitle(
        "Ratio to the cell's plain hand-coded program (calibrated to 8.6 in every cell); "
        "hatched: the calibration did not land",
        fontsize=9,
    )
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.6, label="ratio")
    return _save(fig, path)


def learning_curves(folder: Path, path: Path, references: dict | None = None) -> Path | None:
    """Every curve CSV under `folder` (`wl curve`): a panel per method, the held-out score against
    its checkpoints, a line per learning seed with its 95% interval as a band; `references`
    ({label: score}) are drawn as horizontal lines (the fixed programs in the same world)."""
    frames = [pd.read_csv(p) for p in sorted(Path(folder).glob("*.csv"))]
    frames = [f for f in frames if not f.empty and {"method", "checkpoint", "score"} <= set(f.columns)]
    if not frames:
        return None
    fig, axes = plt.subplots(1, len(frames), figsize=(4.6 * len(frames), 3.6), squeeze=False)
    for ax, frame in zip(axes[0], frames):
        method = frame.method.iloc[0]
        for seed, sub in frame.groupby("seed"):
            sub = sub.sort_values("checkpoint")
            line = ax.plot(sub.checkpoint, sub.score, marker="o", ms=3, lw=1.2, label=f"seed {seed}")[0]
            ax.fill_between(sub.checkpoint, sub.ci_low, sub.ci_high, color=line.get_color(), alpha=0.15, lw=0)
        for k, (label, value) in enumerate((references or {}).items()):
            ax.axhline(value, color="0.3", ls=("--", ":", "-.")[k % 3], lw=1, label=label)
        ax.set_title(METHODS[method].title, fontsize=9)
        ax.set_xlabel(f"{frame.unit.iloc[0]} of learning")
        ax.set_ylabel("held-out score per 100 steps")
        ax.legend(fontsize=6, loc="lower right")
    fig.suptitle("Learning curves: more experience should never make a net worse", fontsize=9)
    return _save(fig, path)


def runs_figures(by_world: dict, table: pd.DataFrame, pairs: pd.DataFrame, out: Path) -> list[Path]:
    """The across-runs figures (issue 23): runs_intervals.png (mean, IQM and median with 95%
    intervals per method and world, every run as a dot), runs_profiles.png (the fraction of runs
    above each score, per world) and runs_improvement.png (P(X > Y) with its interval for each of
    the paper's orderings, per world)."""
    from wlcli.results.claims import run_scores
    from wlcli.results.stats import performance_profile

    written = []
    worlds = list(dict.fromkeys(table.world))
    if not worlds:
        return written
    aggs = (("mean", "Mean"), ("iqm", "IQM"), ("median", "Median"))
    fig, axes = plt.subplots(
        len(worlds), 3, figsize=(12, 0.32 * len(ROW_ORDER) * len(worlds) + 1.0), squeeze=False, sharey="row"
    )
    for i, world in enumerate(worlds):
        sub = table[(table.world == world) & (table.method != "random")].reset_index(drop=True)  # -33: off the scale
        ys = np.arange(len(sub))[::-1]
        for j, (agg, label) in enumerate(aggs):
            ax = axes[i, j]
            for y, r in zip(ys, sub.itertuples(index=False)):
                lo, hi, pt = getattr(r, f"{agg}_lo"), getattr(r, f"{agg}_hi"), getattr(r, agg)
                ax.plot([lo, hi], [y, y], lw=6, color="tab:blue", alpha=0.45, solid_capstyle="butt")
                ax.plot([pt], [y], "|", color="k", ms=12)
                if j == 0:
                    xs = run_scores(by_world[world][r.method])
                    ax.plot(xs, np.full(xs.size, y) + 0.28, ".", color="0.35", ms=3)
            ax.axvline(0.0, color="0.8", lw=0.8)
            ax.set_title(f"{label} ({world})", fontsize=9)
            ax.tick_params(labelsize=7)
            if i == len(worlds) - 1:
                ax.set_xlabel("held-out score per 100 steps", fontsize=8)
        axes[i, 0].set_yticks(ys, [METHODS[m].title for m in sub.method], fontsize=7)
    fig.suptitle(
        "Across independent runs: aggregates with stratified-bootstrap 95% intervals (dots: the runs)", fontsize=9
    )
    fig.tight_layout()
    written.append(_save(fig, out / "runs_intervals.png"))

    main = [m for m in ROW_ORDER if m not in ("random", "hand-coded-plus", "agent-hierarchy", "q-table")]
    fig, axes = plt.subplots(1, len(worlds), figsize=(4.6 * len(worlds), 3.8), squeeze=False)
    for ax, world in zip(axes[0], worlds):
        runs = by_world[world]
        names = [m for m in main if m in runs]
        if not names:
            continue
        values = np.concatenate([run_scores(runs[m]) for m in names])
        tau = np.linspace(values.min() - 1.0, values.max() + 1.0, 200)
        for m in names:
            ax.plot(tau, performance_profile(run_scores(runs[m]), tau), lw=1.2, label=METHODS[m].title)
        ax.set_title(world, fontsize=9)
        ax.set_xlabel("score per 100 steps, tau", fontsize=8)
        ax.set_ylabel("fraction of runs with score > tau", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0, -1].legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle("Performance profiles across independent runs", fontsize=9)
    fig.tight_layout()
    written.append(_save(fig, out / "runs_profiles.png"))

    single = pairs[(pairs.verdict != "not run") & (pairs.claim == pairs.comparison)]
    if len(single):
        comps = list(dict.fromkeys(single.comparison))
        scopes = list(dict.fromkeys(single.world))
        fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(comps) + 1.2))
        height = 0.8 / max(1, len(scopes))
        for s, scope in enumerate(scopes):
            sub = single[single.world == scope].set_index("comparison")
            for c, comp in enumerate(comps):
                if comp not in sub.index:
                    continue
                r = sub.loc[comp]
                y = len(comps) - 1 - c + (s - (len(scopes) - 1) / 2) * height
                ax.plot(
                    [r.p_lo, r.p_hi],
                    [y, y],
                    lw=4,
                    color=f"C{s}",
                    alpha=0.6,
                    solid_capstyle="butt",
                    label=scope if c == 0 else None,
                )
                ax.plot([r.p_improve], [y], "o", color=f"C{s}", mec="k", ms=4)
        ax.axvline(0.5, color="0.4", ls="--", lw=0.8)
        ax.set_xlim(-0.04, 1.04)
        ax.set_yticks(range(len(comps))[::-1], comps, fontsize=7)
        ax.set_xlabel("P(X > Y) across runs, 95% interval", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
        ax.set_title("The paper's orderings: probability of improvement", fontsize=9)
        fig.tight_layout()
        written.append(_save(fig, out / "runs_improvement.png"))
    return written


MANY_WORLDS = 8
"""Beyond this many worlds the per-world panels of `runs_figures` cannot be read; `claims_map` draws them."""

VERDICT_MARK = {"holds": "+", "reversed": "-", "undecided": "?", "differs": "+", "not separated": "?",
                "too few runs": "", "not run": "n/a"}  # fmt: skip


def claims_grid(claims: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(P(X > Y), verdict), each worlds x the paper's single orderings, from claims.csv's rows, in their
    order; without the pooled world (`claims.ALL_WORLDS`) and the orderings that no world ran."""
    from wlcli.results.claims import ALL_WORLDS

    single = claims[(claims.comparisons == 1) & (claims.world != ALL_WORLDS)]
    ran = single.groupby("claim", sort=False).verdict.apply(lambda v: (v != "not run").any())
    single = single[single.claim.map(ran).astype(bool)]
    worlds, names = list(dict.fromkeys(single.world)), list(dict.fromkeys(single.claim))
    grid = single.pivot(index="world", columns="claim", values="p_improve").reindex(index=worlds, columns=names)
    verdict = single.pivot(index="world", columns="claim", values="verdict").reindex(index=worlds, columns=names)
    return grid, verdict


def claims_map(claims: pd.DataFrame, path: Path) -> Path | None:
    """runs_claims_map.png: worlds (rows) x the paper's single orderings (columns), each cell coloured
    by P(X > Y) across runs and marked by its verdict (+ holds, - reversed, ? undecided, blank: too few
    runs to decide, n/a: a method not run there); for many worlds, where `runs_figures`' panels are
    unreadable. The pooled world (`claims.ALL_WORLDS`) and orderings that no world ran are left out."""
    grid, verdict = claims_grid(claims)
    if grid.empty:
        return None
    worlds, names = list(grid.index), list(grid.columns)
    fig, ax = plt.subplots(figsize=(1.1 * len(names) + 3.0, 0.32 * len(worlds) + 1.6))
    image = ax.imshow(grid.to_numpy(dtype=float), cmap="RdBu", vmin=0.0, vmax=1.0, aspect="auto")
    for i in range(len(worlds)):
        for j in range(len(names)):
            mark = VERDICT_MARK.get(str(verdict.iat[i, j]), "")
            if mark:
                ax.text(j, i, mark, ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(worlds)), worlds, fontsize=7)
    fig.colorbar(image, ax=ax, label="P(X > Y) across runs")
    ax.set_title("The paper's orderings across runs, per world (+ holds, - reversed, ? undecided, blank: too few runs)",
                 fontsize=9)  # fmt: skip
    return _save(fig, path)


def run_strips(panels: list[tuple[str, dict[str, dict[str, np.ndarray]], str]], path: Path, title: str) -> Path:
    """One panel per (title, {group: {label: values across runs}}, y label): every run a dot, its mean a
    bar with the 95% stratified-bootstrap interval, the groups (worlds, or crowds whole and reduced)
    side by side in their own colours. The further-work experiments' figures (issue 24)."""
    from wlcli.results.stats import interval_estimate

    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.2), squeeze=False)
    for ax, (name, groups, ylabel) in zip(axes[0], panels, strict=True):
        labels = list(dict.fromkeys(label for g in groups.values() for label in g))
        width = 0.8 / max(1, len(groups))
        for gi, (group, by_label) in enumerate(groups.items()):
            colour = f"C{gi}"
            for li, label in enumerate(labels):
                x = np.asarray(by_label.get(label, []), float)
                if x.size == 0:
                    continue
                pos = li - 0.4 + width * (gi + 0.5)
                jitter = np.linspace(-width / 4, width / 4, x.size) if x.size > 1 else np.zeros(1)
                ax.plot(pos + jitter, x, "o", ms=3, color=colour, alpha=0.6)
                m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0), resamples=5000)
                ax.plot([pos - width / 3, pos + width / 3], [m, m], color=colour, lw=2)
                ax.plot([pos, pos], [lo, hi], color=colour, lw=1)
            ax.plot([], [], "o", color=colour, label=group)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(name)
        ax.set_ylabel(ylabel)
        ax.axhline(0, color="0.7", lw=0.8)
        if len(groups) > 1:
            ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
