"""The report of predictors trained by hand on a longer profile (e.g. `trainer=long`), as Hydra
sweeps of the experiment app over seeds: every job's best checkpoint and snapshots evaluated again
with the evaluate_predictor code, jobs grouped by cell type (and by any other setting in which
jobs of one cell differ), the mean over seeds beside the paper's Table 3 and the pipeline's own
rows, and the error against training time. Run after the sweeps, from the repository root:

    python -m motionrnn.pipeline.long_runs multirun/predictor_long --output reports/prediction/long

Writes table.md, all_actions.md, error_vs_horizon.png, training_curve.png (when the jobs kept
snapshots), metrics.json and README.md into the output folder.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.errors import ConfigError, UserError
from motionrnn.evaluation.h36m_protocol import HORIZONS_MS
from motionrnn.evaluation.prediction_report import (AVERAGE, ReportedTable, action_average, all_actions_table,
                                                    at_or_below, common_actions, merged_legend, plot_error_vs_horizon,
                                                    read_reported, spread_text, table3, table3_spread)
from motionrnn.evaluation.statistics import mean_std
from motionrnn.io.files import write_text
from motionrnn.markdown import pyplot, save_figure, table
from motionrnn.pipeline.long_training import PROGRESS
from motionrnn.pipeline.settings import Settings
from motionrnn.pipeline.training import flatten

# The 11-action average targets when the reported table holds no average of TARGET_METHOD's.
TARGET_METHOD = "HisRepItself"
GIVEN_TARGETS = {"80": 0.310, "160": 0.565, "320": 0.913, "400": 1.038}
GIVEN_SOURCE = f"issue 25, {TARGET_METHOD} 11-action average + 10 %"
TARGET_MARGIN = 1.10  # within 10 % of TARGET_METHOD's average
TABLE_MS = ("80", "160", "320", "400")  # the horizons of Table 3, the targets and the curve
CURVE_ACTION = "smoking"  # the action of the curve beside the average: where the paper's row is hardest
AGREE = 1e-3  # largest difference from a job's own metrics.json that counts as agreeing
HPARAM_SECTIONS = ("model", "predictor", "optim")
MODULE = "motionrnn.pipeline.long_runs"

Results = dict  # {action: {ms: error}}


@dataclass
class Job:
    """One finished sweep job: where it is, what it was told and what its training reported."""

    folder: Path
    overrides: list[str]
    config: dict  # .hydra/config.yaml
    hparams: dict  # best.ckpt's hyper_parameters
    train: dict  # reports/train/predictor.json
    snapshots: list[dict]  # models/predictor/snapshots/snapshots.jsonl
    own_metrics: dict | None  # reports/prediction/metrics.json, the job's own evaluation

    @property
    def seed(self) -> int:
        return int(self.config["seed"])

    @property
    def cell(self) -> str:
        return str(self.hparams["model"]["cell"])

    @property
    def models(self) -> Path:
        return self.folder / "models" / "predictor"

    @property
    def settings(self) -> dict[str, object]:
        """What decides the job's weights beside its seed: the checkpoint's model, predictor and
        optimiser settings, and the trainer section of the job's configuration."""
        return flatten({**{k: self.hparams[k] for k in HPARAM_SECTIONS}, "trainer": self.config["trainer"]})


def read_yaml(path: Path):
    import yaml

    return yaml.safe_load(path.read_text(encoding="utf-8"))


def checkpoint_hparams(path: Path) -> dict:
    import torch

    return torch.load(path, map_location="cpu", weights_only=False)["hyper_parameters"]


def read_jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.is_file() else []


def in_progress(models: Path, config: dict) -> dict:
    """What a run still training has done (its last.ckpt), in the training report's terms."""
    from motionrnn.pipeline.long_training import checkpoint_progress

    done = checkpoint_progress(models / "last.ckpt")
    if "error" in done:
        raise UserError(f"{models / 'last.ckpt'}: {done['error']}")
    return {"profile": config["trainer"]["profile"], "steps": done["steps"], "epochs": done["epochs"],
            "wall_s": done["wall_s"], "best_val_loss": done["best_val_loss"], "in_progress": True}


def read_job(folder: Path) -> Job:
    """A job's files; one still training (no training report yet) as far as its last.ckpt goes."""
    models, reports = folder / "models" / "predictor", folder / "reports"
    own, report = reports / "prediction" / "metrics.json", reports / "train" / "predictor.json"
    config = read_yaml(folder / ".hydra" / "config.yaml")
    return Job(folder, list(read_yaml(folder / ".hydra" / "overrides.yaml") or []), config,
               checkpoint_hparams(models / "best.ckpt"),
               json.loads(report.read_text()) if report.is_file() else in_progress(models, config),
               read_jsonl(models / "snapshots" / "snapshots.jsonl"),
               json.loads(own.read_text()) if own.is_file() and report.is_file() else None)


def finished(folder: Path) -> bool:
    return (folder / "reports/train/predictor.json").is_file()


def reportable(folder: Path) -> bool:
    """Finished, or training with a best checkpoint and a last one to say how far it got."""
    models = folder / "models" / "predictor"
    return (models / "best.ckpt").is_file() and (finished(folder) or (models / "last.ckpt").is_file())


def _job_number(folder: Path):
    return (0, int(folder.name), "") if folder.name.isdigit() else (1, 0, folder.name)


def find_jobs(sweep_dirs: list[Path]) -> tuple[list[Job], list[Path]]:
    """The jobs of the sweep folders that have a best checkpoint (finished or still training), in
    their order, and the job folders without one."""
    jobs, unfinished = [], []
    for sweep in sweep_dirs:
        if not Path(sweep).is_dir():
            raise UserError(f"{sweep}: no such sweep folder")
        for folder in sorted((p.parent.parent for p in Path(sweep).glob("*/.hydra/overrides.yaml")), key=_job_number):
            if reportable(folder):
                jobs.append(read_job(folder))
            else:
                unfinished.append(folder)
    if not jobs:
        raise UserError(f"no predictor job with a best checkpoint (models/predictor/best.ckpt) under "
                        f"{', '.join(map(str, sweep_dirs))}")
    return jobs, unfinished


def differing(jobs: list[Job]) -> list[str]:
    """The settings (Job.settings) whose values differ between ``jobs``."""
    keys = list(dict.fromkeys(k for j in jobs for k in j.settings))
    return [k for k in keys if len({json.dumps(j.settings.get(k)) for j in jobs}) > 1]


def hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h"


def group_label(cell: str, keys: list[str], jobs: list[Job]) -> str:
    """e.g. 'lstm (long, 3 seeds, 2.1 h each)'; the settings that set the group apart from the
    other jobs of its cell after the cell."""
    walls = sorted(hours(j.train["wall_s"]) for j in jobs)
    each = walls[0] if walls[0] == walls[-1] else f"{walls[0]}-{walls[-1]}"
    each += " each" if len(jobs) > 1 else ""
    profiles = "/".join(dict.fromkeys(str(j.config["trainer"]["profile"]) for j in jobs))
    extra = "".join(f", {k}={jobs[0].settings[k]}" for k in keys)
    training = sum(bool(j.train.get("in_progress")) for j in jobs)
    state = "" if not training else ", training" if training == len(jobs) else f", {training} training"
    return f"{cell}{extra} ({profiles}, {len(jobs)} seed{'s' if len(jobs) > 1 else ''}, {each}{state})"


def group_jobs(jobs: list[Job]) -> dict[str, list[Job]]:
    """Jobs by cell type, and within a cell by the values of the settings its jobs differ in, so
    that only seeds vary inside a group; each group under its label (group_label)."""
    groups: dict[str, list[Job]] = {}
    for cell in dict.fromkeys(j.cell for j in jobs):
        of_cell = [j for j in jobs if j.cell == cell]
        keys = differing(of_cell)
        subgroups: dict[str, list[Job]] = {}
        for job in of_cell:
            subgroups.setdefault(json.dumps([job.settings.get(k) for k in keys]), []).append(job)
        for members in subgroups.values():
            members = sorted(members, key=lambda j: j.seed)
            seeds = [j.seed for j in members]
            if len(set(seeds)) != len(seeds):
                raise UserError(f"jobs {', '.join(str(j.folder) for j in members)} share cell, settings and a seed")
            groups[group_label(cell, keys, members)] = members
    return groups


@dataclass
class Protocol:
    """The evaluate_predictor protocol on the test subject of the pipeline's resampled store."""

    motions: list
    actions: list[str]
    subject: str

    @classmethod
    def of(cls, settings: Settings) -> "Protocol":
        from motionrnn.io.store import load_store

        dataset = settings.prediction_dataset
        if dataset.actions is None or not isinstance(dataset.split.test, list) or not dataset.split.test:
            raise UserError("prediction_dataset: the prediction protocol needs Human3.6M's actions and a test subject")
        motions, _ = load_store(Path(settings.paths.resampled) / f"{dataset.name}.npz")
        return cls(motions, list(dataset.actions), str(dataset.split.test[0]))

    def run(self, name: str, predict) -> tuple[Results, list[str]]:
        """{action: {ms: error}} of one method, and the actions left out."""
        from motionrnn.evaluation.prediction import evaluate

        results, missing = evaluate(self.motions, {name: predict}, self.actions, subject=self.subject)
        return results[name], missing

    def checkpoint(self, path: Path) -> tuple[str, Results, list[str]]:
        """A predictor checkpoint's cell type, errors and the actions left out."""
        from motionrnn.pipeline.evaluate_prediction import load_predictor

        cell, predict = load_predictor(path)
        return (cell, *self.run(cell, predict))


def difference(mine: Results, theirs: Results | None) -> float | None:
    """The largest difference between two evaluations over the cells of ``mine``."""
    if theirs is None:
        return None
    return max(abs(v - theirs[a][ms]) if a in theirs and ms in theirs[a] else math.inf
               for a, by_ms in mine.items() for ms, v in by_ms.items())


def evaluate_job(job: Job, protocol: Protocol) -> tuple[dict, list[str]]:
    """A job's facts and evaluations: its best.ckpt (and how far the job's own metrics.json is
    from it) and each snapshot, each with its average over the actions; and the missing actions."""
    cell, best, missing = protocol.checkpoint(job.models / "best.ckpt")
    snapshots = []
    for snap in job.snapshots:
        path = job.models / "snapshots" / snap["checkpoint"]
        if path.is_file():
            errors = protocol.checkpoint(path)[1]
            snapshots.append({**snap, "errors": errors, "average": action_average(errors)})
    facts = {"folder": str(job.folder), "seed": job.seed, "cell": cell, "overrides": job.overrides,
             "train": {k: job.train.get(k) for k in ("profile", "steps", "epochs", "wall_s", "best_val_loss",
                                                     "in_progress")},
             "best": best, "average": action_average(best),
             "own_metrics_max_difference": difference(best, (job.own_metrics or {}).get(cell)),
             "snapshots": snapshots}
    return facts, missing


def spread(runs: list[Results]) -> tuple[Results, Results]:
    """Per action and horizon the mean and the sample std (NaN for one run) over runs."""
    stats = mean_std([{(a, ms): v for a, by_ms in r.items() for ms, v in by_ms.items()} for r in runs])
    mean: Results = {}
    std: Results = {}
    for (a, ms), s in stats.items():
        mean.setdefault(a, {})[ms] = s["mean"]
        std.setdefault(a, {})[ms] = s["std"]
    return mean, std


def summarise_group(facts: list[dict], reported: ReportedTable, compare_with: list[str]) -> dict:
    """A group's mean and std over seeds of every cell and of the average over actions, and its
    cells at or below each compared reported row."""
    mean, std = spread([f["best"] for f in facts])
    average = mean_std([f["average"] for f in facts])
    return {"cell": facts[0]["cell"], "seeds": [f["seed"] for f in facts], "jobs": [f["folder"] for f in facts],
            "wall_s": [f["train"]["wall_s"] for f in facts], "steps": [f["train"]["steps"] for f in facts],
            "mean": mean, "std": std, "average": average,
            "at_or_below": {name: list(at_or_below(mean, reported.row(name))) for name in compare_with}}


def curve(facts: list[dict], series: list[str]) -> list[dict]:
    """The group's snapshots by step: each seed's wall time and errors (the average over actions,
    and the ``series`` actions at Table 3's horizons), and their mean and std over the seeds that
    have that step."""
    steps = sorted({s["step"] for f in facts for s in f["snapshots"]})
    points = []
    for step in steps:
        at = {f["seed"]: s for f in facts for s in f["snapshots"] if s["step"] == step}
        point = {"step": step, "seeds": list(at), "wall_h": {seed: s["wall_s"] / 3600 for seed, s in at.items()}}
        point["wall_h_mean"] = float(np.mean(list(point["wall_h"].values())))
        for name in [AVERAGE, *series]:
            per_seed = {seed: s["average"] if name == AVERAGE else s["errors"][name] for seed, s in at.items()}
            stats = mean_std([{ms: v[ms] for ms in TABLE_MS} for v in per_seed.values()])
            point[name] = {ms: {"per_seed": {seed: v[ms] for seed, v in per_seed.items()}, **stats[ms]}
                           for ms in TABLE_MS}
        points.append(point)
    return points


def average_targets(reported: ReportedTable) -> tuple[dict[str, float], str, dict[str, float] | None]:
    """Targets for the average over actions at Table 3's horizons: TARGET_MARGIN x
    TARGET_METHOD's average where the reported table has it (columns average_<ms>), else the
    given ones; their source; and TARGET_METHOD's reported average (None where absent)."""
    columns = [ms for a, ms in reported.columns if a == AVERAGE and str(ms) in TABLE_MS]
    if TARGET_METHOD in reported.methods and columns:
        row = reported.row(TARGET_METHOD).cells
        published = {str(ms): row[(AVERAGE, ms)] for ms in columns}
        return ({ms: round(v * TARGET_MARGIN, 3) for ms, v in published.items()},
                f"{TARGET_METHOD}'s average in the reported table + {TARGET_MARGIN - 1:.0%}", published)
    return dict(GIVEN_TARGETS), f"given targets: {GIVEN_SOURCE}", None


def target_check(average: dict, targets: dict[str, float]) -> dict[str, dict]:
    """Per horizon the mean average over actions against its target, at the targets' three
    decimals; the gap is what remains above the target."""
    out = {}
    for ms, target in targets.items():
        mean = round(average[ms]["mean"], 3)
        out[ms] = {"mean": mean, "target": target, "met": mean <= target, "gap": round(max(mean - target, 0.0), 3)}
    return out


def pipeline_rows(settings: Settings) -> tuple[dict[str, Results], dict[str, dict]]:
    """The pipeline's own prediction results (paths.reports/prediction/metrics.json), each learned
    model labelled with the profile of the trainings of evaluation.predictors where they share one
    (reports/train/<folder>.json); and those trainings' facts by folder."""
    reports = Path(settings.paths.reports)
    path = reports / "prediction" / "metrics.json"
    if not path.is_file():
        return {}, {}
    facts = {}
    for folder in map(str, settings.evaluation.predictors):
        report = reports / "train" / f"{folder}.json"
        if report.is_file():
            train = json.loads(report.read_text())
            facts[folder] = {k: train.get(k) for k in ("profile", "steps", "wall_s")}
    profiles = {f["profile"] for f in facts.values()}
    profile = f" ({profiles.pop()})" if len(profiles) == 1 else ""
    rows = {name if name == "zero_velocity" else f"{name}{profile}": results
            for name, results in json.loads(path.read_text()).items()}
    return rows, facts


def sweep_command(sweep: Path) -> str:
    """The command that ran a sweep, from its multirun.yaml: the task overrides, then Hydra's."""
    path = Path(sweep) / "multirun.yaml"
    if not path.is_file():
        if (Path(sweep) / PROGRESS).is_file():  # a folder of long_training's runs
            return f"python -m motionrnn.pipeline.long_training --root {sweep}   # or: make long-runs"
        return f"# {Path(sweep).name}: no {path}, its command is unknown"
    hydra = read_yaml(path)["hydra"]
    overrides = [*hydra["overrides"]["task"], *(o for o in hydra["overrides"]["hydra"] if o != "hydra.mode=MULTIRUN")]
    return (f"cd {hydra['runtime']['cwd']} && python -m motionrnn.pipeline.experiment -m "
            + " ".join(shlex.quote(str(o)) for o in overrides))


def plot_training_curve(curves: dict[str, list[dict]], series: list[str], targets: dict[str, float],
                        reported: ReportedTable, compare_with: list[str], path: Path) -> None:
    """One panel per series (the average over actions, then each ``series`` action) and Table 3
    horizon: each seed's error against training wall time (thin), the mean (thick), the target
    lines; the top axis in steps (the first group's mean wall time per step)."""
    plt = pyplot()
    names = [AVERAGE, *series]
    fig, axes = plt.subplots(len(names), len(TABLE_MS), figsize=(4 * len(TABLE_MS), 3.2 * len(names)), squeeze=False)
    for row, name in zip(axes, names):
        for ax, ms in zip(row, TABLE_MS):
            for label, points in curves.items():
                _plot_group(ax, label, points, name, ms)
            _plot_targets(ax, name, ms, targets, reported, compare_with)
            ax.set_title(f"{'average over actions' if name == AVERAGE else name}, {ms} ms")
            ax.set_xlabel("training wall time (h)")
        row[0].set_ylabel("Euler angle error")
    first = next(iter(curves.values()))
    wall = [0.0] + [p["wall_h_mean"] for p in first]
    steps = [0.0] + [float(p["step"]) for p in first]
    for ax in axes[0]:
        ax.secondary_xaxis("top", functions=(lambda h: np.interp(h, wall, steps),
                                             lambda s: np.interp(s, steps, wall))).set_xlabel("steps")
    merged_legend(axes[0][-1], axes.flat)
    fig.tight_layout()
    save_figure(fig, path, bbox_inches="tight")


def _plot_group(ax, label: str, points: list[dict], name: str, ms: str) -> None:
    seeds = list(dict.fromkeys(seed for p in points for seed in p["seeds"]))
    line, = ax.plot([p["wall_h_mean"] for p in points], [p[name][ms]["mean"] for p in points], lw=2, marker="o",
                    label=f"{label} mean")
    for seed in seeds:
        have = [p for p in points if seed in p["seeds"]]
        ax.plot([p["wall_h"][seed] for p in have], [p[name][ms]["per_seed"][seed] for p in have], lw=0.8,
                alpha=0.5, color=line.get_color())


def _plot_targets(ax, name: str, ms: str, targets: dict[str, float], reported: ReportedTable,
                  compare_with: list[str]) -> None:
    if name == AVERAGE and ms in targets:
        ax.axhline(targets[ms], color="black", ls="--", lw=1, label="target")
    for style, method in zip(("--", ":", "-."), compare_with):
        value = reported.row(method).cells.get((name, int(ms)))
        if value is not None:
            ax.axhline(value, color="gray", ls=style, lw=1, label=f"{method} (reported)")


# ---- the written report ----


def seeds_text(seeds: list) -> str:
    return f"seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}"


def average_table(groups: dict[str, dict], targets: dict[str, float], target_source: str,
                  published: dict[str, float] | None, n_actions: int) -> str:
    """Per long group the average over actions at every horizon, mean ± std over seeds; then the
    targets (and TARGET_METHOD's reported average where the table has it)."""
    rows = [[label, seeds_text(g["seeds"])] + [spread_text(g["average"][str(h)]["mean"], g["average"][str(h)]["std"])
                                              for h in HORIZONS_MS] for label, g in groups.items()]
    if published:
        rows.append([f"{TARGET_METHOD} (reported)", ""] + [f"{published[str(h)]:.3f}" if str(h) in published else ""
                                                         for h in HORIZONS_MS])
    rows.append([f"target ({target_source})", ""] + [f"≤ {targets[str(h)]:.3f}" if str(h) in targets else ""
                                                     for h in HORIZONS_MS])
    return table([f"average of {n_actions} actions", "runs"] + [f"{h} ms" for h in HORIZONS_MS], rows)


def reported_note(reported: ReportedTable, published: dict[str, float] | None, table_path: Path) -> str:
    if published:
        return f"{TARGET_METHOD}'s average over actions is read from {table_path}."
    return (f"{table_path} has no average over actions for any method (its rows: {', '.join(reported.methods)}; "
            f"its actions: {', '.join(reported.actions)}), and no {TARGET_METHOD} row: the reported averages are "
            "left out, and the targets are the given ones.")


def curve_table(points: list[dict], series: list[str]) -> str:
    """Per snapshot step one row per seed and a mean ± std row: wall time and the errors of the
    average over actions and each ``series`` action at Table 3's horizons."""
    names = [AVERAGE, *series]
    header = ["step", "seed", "wall time (h)"] + [f"{'average' if n == AVERAGE else n} {ms}" for n in names
                                                  for ms in TABLE_MS]
    rows = []
    for p in points:
        for seed in p["seeds"]:
            rows.append([str(p["step"]), str(seed), f"{p['wall_h'][seed]:.2f}"]
                        + [f"{p[n][ms]['per_seed'][seed]:.3f}" for n in names for ms in TABLE_MS])
        rows.append([f"**{p['step']}**", f"mean of {len(p['seeds'])}", f"{p['wall_h_mean']:.2f}"]
                    + [spread_text(p[n][ms]["mean"], p[n][ms]["std"]) for n in names for ms in TABLE_MS])
    return table(header, rows)


def settings_table(groups: dict[str, list[Job]]) -> str:
    """The settings of each group (the first job's: the jobs of a group share them), from the
    checkpoints' hparams and the jobs' .hydra/config.yaml."""
    first = {label: jobs[0].settings for label, jobs in groups.items()}
    keys = list(dict.fromkeys(k for s in first.values() for k in s))
    return table(["setting", *first], [[f"`{k}`", *(str(s.get(k, "")) for s in first.values())] for k in keys])


def jobs_table(facts: list[dict]) -> str:
    header = ["job", "seed", "cell", "profile", "steps", "epochs", "wall time (h)", "best val loss", "snapshots",
              "job's own metrics.json"]
    rows = []
    for f in facts:
        t, d = f["train"], f["own_metrics_max_difference"]
        own = "absent" if d is None else f"{'agrees' if d <= AGREE else 'DIFFERS'} (max difference {d:.4f})"
        steps = f"{t['steps']} (training)" if t.get("in_progress") else str(t["steps"])
        rows.append([f"`{f['folder']}`", str(f["seed"]), f["cell"], str(t["profile"]), steps,
                     str(t["epochs"]), f"{t['wall_s'] / 3600:.2f}", f"{t['best_val_loss']:.4f}",
                     str(len(f["snapshots"])), own])
    return table(header, rows)


def done_when(groups: dict[str, dict], compare_with: list[str], target_source: str) -> list[str]:
    """The checks, from the data: cells at or below each compared row, and the average over
    actions against the targets with the remaining gap."""
    lines = []
    for label, g in groups.items():
        counts = " and ".join(f"at or below {name}'s in {k} of {n}" for name, (k, n) in g["at_or_below"].items())
        lines.append(f"- `{label}`, mean over {seeds_text(g['seeds'])} at two decimals: {counts} measured cells.")
        checks = g["targets"]
        met = all(c["met"] for c in checks.values())
        lines.append(f"  - average over actions against the targets ({target_source}): "
                     + ("met at every horizon" if met else "not met") + "; "
                     + "; ".join(f"{ms} ms {c['mean']:.3f} {'≤' if c['met'] else '>'} {c['target']:.3f}"
                                 + ("" if c["met"] else f" (gap {c['gap']:.3f})") for ms, c in checks.items()) + ".")
    return lines


def pipeline_note(facts: dict[str, dict], baseline: float | None) -> str:
    """Where the pipeline's rows come from, and whether this evaluation's test windows are its."""
    trainings = "; ".join(f"`{folder}`: {f['profile']}, {f['steps']} steps, {hours(f['wall_s'])}"
                          for folder, f in facts.items())
    same = ("" if baseline is None else f" The zero-velocity baseline evaluated here differs from that file's by at "
            f"most {baseline:.4f}: {'the same test windows' if baseline <= AGREE else 'NOT the same test windows'}.")
    return ("The pipeline's rows are its committed `reports/prediction/metrics.json` (`make repro`; trainings "
            f"in `reports/train/`: {trainings or 'none found'}).{same}")


def progress_table(sweep_dirs: list[Path]) -> str | None:
    """The runs' progress file (long_training's progress.json) of each folder that has one, as a table."""
    rows = []
    for sweep in sweep_dirs:
        path = Path(sweep) / PROGRESS
        if path.is_file():
            progress = json.loads(path.read_text())
            for r in progress["runs"]:
                loss = r.get("best_val_loss")
                rows.append([f"`{Path(sweep) / r['run']}`", "finished" if r["finished"] else "training",
                             str(r.get("steps", "?")), str(r.get("steps_left", "?")),
                             "" if loss is None else f"{loss:.4f}",
                             "" if r.get("wall_s") is None else f"{r['wall_s'] / 3600:.2f}"])
    return table(["run", "state", "steps", "steps left", "best val loss", "wall time (h)"], rows) if rows else None


def readme(c: dict) -> str:
    """README.md from the report's parts (report() gathers them)."""
    lines = ["# Predictors trained longer, by hand", "",
             "Written by the report command below from the sweep folders; every number comes from the runs.", "",
             "## How the runs were made", "", "```bash", *c["sweep_commands"], c["report_command"], "```", "",
             "Each sweep ran in the folder of its `cd` (Hydra's `runtime.cwd`, from the sweep's `multirun.yaml`) with "
             "that folder's code (in a copy of the repository: `PYTHONPATH=<copy>/src`). Each job's `best.ckpt` "
             "(lowest validation loss) and snapshots were evaluated again here by the evaluate_predictor protocol on "
             f"{c['subject']} ({c['n_actions']} actions; missing: {', '.join(c['missing']) or 'none'}).", "",
             c["pipeline_note"], "", "### Settings (checkpoints' hparams and the jobs' `.hydra/config.yaml`)", "",
             c["settings_table"], "### Jobs (`reports/train/predictor.json` of each, or its `last.ckpt` while it trains)", "", c["jobs_table"]]
    if c["unfinished"]:
        lines += ["Left out, no best checkpoint yet: " + ", ".join(f"`{u}`" for u in c["unfinished"]) + ".", ""]
    if c["training"]:
        lines += ["Still training (`make long-runs` resumes them; the rows are their best checkpoint so far, the "
                  "jobs table's steps and hours are their `last.ckpt`'s): "
                  + ", ".join(f"`{t}`" for t in c["training"]) + ".", ""]
    if c["progress"]:
        lines += ["### Progress (`progress.json`, as `make long-runs` last wrote it)", "", c["progress"]]
    lines += ["## Done-when checks", "", *c["done_when"], "", "## Table 3 (table.md)", "", c["table"],
              "## Average over actions (all_actions.md)", "", c["average_table"], c["reported_note"], ""]
    if c["curve_tables"]:
        lines += ["## Error against training time (training_curve.png)", ""]
        for label, curve_md in c["curve_tables"].items():
            lines += [f"### {label}", "", curve_md]
    else:
        lines += ["## Error against training time", "", "No job kept snapshots (`trainer.snapshot_every_n_steps`): "
                  "no training curve.", ""]
    figures = "`error_vs_horizon.png` and `training_curve.png`" if c["curve_tables"] else "`error_vs_horizon.png`"
    lines += [f"Figures: {figures}. Every number: `metrics.json`."]
    return "\n".join(lines) + "\n"


def to_json(value):
    """A value as strict JSON: NaN (the std of one run) and infinities as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    return value


def evaluate_jobs(jobs: list[Job], protocol: Protocol) -> tuple[dict[Path, dict], list[str]]:
    facts, missing = {}, []
    for job in jobs:
        facts[job.folder], missing = evaluate_job(job, protocol)
        print(f"{job.folder}: seed {job.seed}, {job.cell}, best.ckpt and {len(facts[job.folder]['snapshots'])} "
              "snapshots evaluated")
    return facts, missing


@dataclass
class Runs:
    """Everything the report shows, gathered by ``gather``."""

    reported: ReportedTable
    compare_with: list[str]
    groups: dict[str, list[Job]]  # label -> its jobs
    jobs: list[dict]  # evaluate_job's facts, in the jobs' order
    summaries: dict[str, dict]  # label -> summarise_group (with its target checks)
    curves: dict[str, list[dict]]  # label -> curve, for the groups with snapshots
    series: list[str]  # the actions of the curve beside the average
    targets: dict[str, float]
    target_source: str
    published: dict[str, float] | None  # TARGET_METHOD's reported average
    pipeline: dict[str, Results]  # pipeline_rows
    pipeline_training: dict[str, dict]
    baseline: float | None  # zero velocity here against the pipeline's
    missing: list[str]
    subject: str
    unfinished: list[Path]

    @property
    def results(self) -> dict[str, Results]:
        """The measured rows: each group's mean over seeds, then the pipeline's rows."""
        return {**{label: g["mean"] for label, g in self.summaries.items()}, **self.pipeline}

    def metrics(self) -> dict:
        """metrics.json: every number of the report."""
        return to_json({"subject": self.subject, "missing": self.missing, "groups": self.summaries,
                        "curves": self.curves, "targets": {"values": self.targets, "source": self.target_source},
                        "reported_average": self.published, "pipeline": self.pipeline,
                        "pipeline_training": self.pipeline_training, "pipeline_zero_velocity_difference": self.baseline,
                        "jobs": self.jobs, "unfinished": [str(u) for u in self.unfinished]})


def reported_table(settings: Settings) -> tuple[ReportedTable, list[str]]:
    """paths.paper_table3 and the rows of it that evaluation.compare_with names."""
    path = Path(settings.paths.paper_table3)
    if not path.is_file():
        raise ConfigError("paths.paper_table3", f"{path}: no such file")
    reported = read_reported(path)
    compare_with = [str(n) for n in settings.evaluation.compare_with]
    for name in compare_with:
        if name not in reported.methods:
            raise ConfigError("evaluation.compare_with", f"{name!r} is not a method of {path} {reported.methods}")
    return reported, compare_with


def gather(sweep_dirs: list[Path], settings: Settings) -> Runs:
    """Find the sweeps' finished jobs, evaluate them, and summarise them by group."""
    from motionrnn.evaluation.prediction import zero_velocity

    reported, compare_with = reported_table(settings)
    jobs, unfinished = find_jobs(sweep_dirs)
    groups = group_jobs(jobs)
    protocol = Protocol.of(settings)
    facts, missing = evaluate_jobs(jobs, protocol)
    by_group = {label: [facts[j.folder] for j in members] for label, members in groups.items()}
    summaries = {label: summarise_group(f, reported, compare_with) for label, f in by_group.items()}
    targets, target_source, published = average_targets(reported)
    for g in summaries.values():
        g["targets"] = target_check(g["average"], targets)
    series = [CURVE_ACTION] if all(CURVE_ACTION in f["best"] for f in facts.values()) else []
    curves = {label: curve(f, series) for label, f in by_group.items() if any(x["snapshots"] for x in f)}
    pipeline, training = pipeline_rows(settings)
    baseline = difference(protocol.run("zero_velocity", zero_velocity)[0], pipeline.get("zero_velocity"))
    return Runs(reported, compare_with, groups, list(facts.values()), summaries, curves, series, targets,
                target_source, published, pipeline, training, baseline, missing, protocol.subject, unfinished)


def table_md(r: Runs) -> tuple[str, str]:
    """table.md (Table 3 with every row, then mean ± std over seeds) and table.csv."""
    md, csv_text = table3(r.results, r.missing, r.reported, r.compare_with, r.subject)
    runs = {label: (g["mean"], g["std"], seeds_text(g["seeds"])) for label, g in r.summaries.items()}
    note = (f"\nEuler-angle error on {r.subject} (Martinez et al. 2017 protocol, 8 windows per action); the rows "
            "of the long runs: the mean over seeds of each job's best.ckpt. Actions without both sub-sequences: "
            f"{', '.join(r.missing) or 'none'}. Cells at or below: of the cells a measured row shares with that "
            "reported row, those whose error is at most the reported one as the table prints both (two decimals).\n")
    spread_md = table3_spread(runs, r.reported, r.missing, r.subject)
    return md + note + "\n### Mean ± sample std over seeds\n\n" + spread_md, csv_text


def write_figures(r: Runs, out: Path) -> None:
    bands = {label: {**g["std"], AVERAGE: {ms: s["std"] for ms, s in g["average"].items()}}
             for label, g in r.summaries.items()}
    plot_error_vs_horizon(r.results, r.reported, out / "error_vs_horizon.png", bands=bands, average=True,
                          targets={AVERAGE: r.targets})
    if r.curves:
        plot_training_curve(r.curves, r.series, r.targets, r.reported, r.compare_with, out / "training_curve.png")
    else:
        (out / "training_curve.png").unlink(missing_ok=True)  # a stale figure of other runs


def write_report(r: Runs, out: Path, sweep_dirs: list[Path], table_path: Path, command: str) -> list[str]:
    """Write every file of the report into ``out``; returns the done-when lines."""
    n_actions = len(common_actions(r.results))
    table_text, csv_text = table_md(r)
    average = average_table(r.summaries, r.targets, r.target_source, r.published, n_actions)
    note = reported_note(r.reported, r.published, table_path)
    write_text(out / "table.md", table_text)
    write_text(out / "table.csv", csv_text)
    write_text(out / "all_actions.md", all_actions_table(r.results) + "\n### Mean ± sample std over seeds\n\n"
               + average + "\n" + note + "\n")
    write_figures(r, out)
    write_text(out / "metrics.json", json.dumps(r.metrics(), indent=2) + "\n")
    checks = done_when(r.summaries, r.compare_with, r.target_source)
    write_text(out / "README.md", readme({
        "sweep_commands": [sweep_command(Path(s)) for s in sweep_dirs], "report_command": command,
        "subject": r.subject, "n_actions": n_actions, "missing": r.missing,
        "pipeline_note": pipeline_note(r.pipeline_training, r.baseline), "settings_table": settings_table(r.groups),
        "jobs_table": jobs_table(r.jobs), "unfinished": r.unfinished,
        "training": [j["folder"] for j in r.jobs if j["train"].get("in_progress")],
        "progress": progress_table(sweep_dirs), "done_when": checks, "table": table_text,
        "average_table": average, "reported_note": note,
        "curve_tables": {label: curve_table(points, r.series) for label, points in r.curves.items()}}))
    return checks


def report(sweep_dirs: list[Path], output: Path, settings: Settings, command: str) -> dict:
    """Evaluate the sweeps' jobs and write the report into ``output``; returns metrics.json's content."""
    runs = gather(sweep_dirs, settings)
    print("\n".join(write_report(runs, Path(output), sweep_dirs, Path(settings.paths.paper_table3), command)))
    return runs.metrics()


def main(argv: list[str] | None = None) -> None:
    import sys

    import torch

    from motionrnn.pipeline.config import DEFAULT_PARAMS, load_settings

    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweeps", nargs="+", type=Path,
                        help="sweep folders (hydra.sweep.dir), e.g. multirun/predictor_long")
    parser.add_argument("--output", type=Path, required=True, help="the report folder, e.g. reports/prediction/long")
    parser.add_argument("--params", type=Path, default=DEFAULT_PARAMS,
                        help="the pipeline's parameters (default %(default)s)")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads for the evaluations (default %(default)s)")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    report(args.sweeps, args.output, load_settings(args.params), shlex.join(["python", "-m", MODULE, *argv]))


if __name__ == "__main__":
    from motionrnn.pipeline.stages import run_stage

    run_stage(main)
