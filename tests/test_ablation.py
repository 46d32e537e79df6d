"""Ablation tables and figures from job records (no MLflow, no training), and the smoother_design
sweep's variants as composed configurations."""

import pytest
import yaml

from motionrnn.pipeline.config import compose
from motionrnn.pipeline.ablation import Job, markdown_report, parse_overrides, plot_ablation, swept_keys, sweep_order
from motionrnn.pipeline.settings import as_dict, parse
from tests.conftest import ROOT

CONF = ROOT / "conf"


def jobs():
    out = []
    for level in ("0.5", "1", "2"):
        for cell, offset in (("lstm", 0.0), ("gru", 0.1)):
            for seed, jitter in (("0", -0.01), ("1", 0.01)):
                out.append(Job({"noise_level": level, "model.cell": cell, "seed": seed, "trainer": "smoke"}, "smoother",
                               cell, "FINISHED", {"l1": float(level) + offset + jitter, "view_mean_l1": 2 * float(level)}))
    out.append(Job({"noise_level": "4", "model.cell": "lstm", "seed": "0", "trainer": "smoke"}, "smoother", "lstm",
                   "FAILED", {}, "ConfigError: config key 'noise.p': a probability must lie in [0, 1]\nmore"))
    return out


def test_parse_overrides_strips_hydra_prefixes():
    assert parse_overrides("+sweep=noise_cell noise_level=0.5 ~foo=1") == {"sweep": "noise_cell", "noise_level": "0.5",
                                                                            "foo": "1"}


def test_only_keys_that_vary_are_swept():
    assert swept_keys(jobs()) == ["noise_level", "model.cell", "seed"]


def test_report_has_one_row_per_configuration_with_mean_and_spread_over_seeds():
    text = markdown_report("demo", jobs(), ["header line"], "demo.png")
    rows = [line for line in text.splitlines() if line.startswith("| smoother")]
    assert len(rows) == 6  # 3 levels x 2 cells; seeds pooled
    assert rows[0].startswith("| smoother | 0.5 | gru | 2 | 0.6 ± 0.014 |")  # mean 0.6, sample std 0.01 * sqrt(2)
    assert "Seeds per configuration: 2 (cells: mean ± sample standard deviation over seeds)" in text
    assert "## Jobs that did not finish (1)" in text and "noise.p" in text and "more" not in text
    assert "header line" in text and "(demo.png)" in text


def test_the_legend_explains_the_columns_of_the_tasks_the_report_holds():
    predictor = [Job({"seed": "0"}, "predictor", "lstm", "FINISHED", {"euler_80ms": 0.3, "train_steps": 10})]
    text = markdown_report("p", predictor, [], "p.png")
    assert "`euler_<ms>ms`" in text and "`train_steps`" in text and "dead_noise_ratio" not in text
    text = markdown_report("s", jobs(), [], "s.png")
    assert "dead_noise_ratio" in text and "euler_" not in text


def test_figure_is_written(tmp_path):
    plot_ablation(jobs(), tmp_path / "fig.png")
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("cells", [("lstm",), ("lstm", "gru")])
def test_figure_without_a_numeric_swept_value(tmp_path, cells):
    runs = [Job({"task": task, "model.cell": c}, task, c, "FINISHED", {"l1": 1.0, "euler_400ms": 0.5})
            for task in ("smoother", "predictor") for c in cells]
    plot_ablation(runs, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").is_file()


def variant_jobs():
    """The smoother_design sweep's shape: variants swept in a non-alphabetical order, two seeds."""
    out = []
    for rank, variant in enumerate(("paper_form", "residual", "gate", "default")):
        for seed in ("0", "1"):
            metrics = {"l1": 1.0 - 0.1 * rank, "realistic_l1": 2.0 - 0.1 * rank, "view_mean_l1": 1.5,
                       "dead_noise_ratio": 1.2, "realistic_view_mean_l1": 2.5, "geodesic_deg": 9.0}
            out.append(Job({"sweep": "smoother_design", "smoother_variant": variant, "seed": seed}, "smoother", "lstm",
                           "FINISHED", metrics))
    return out


def test_rows_follow_the_sweeps_order_of_values_and_columns_group_the_noise_forms(tmp_path):
    order = sweep_order({"smoother_variant": "paper_form,residual,gate,default", "+seed": "0,1"})
    assert order == {"smoother_variant": ["paper_form", "residual", "gate", "default"], "seed": ["0", "1"]}
    text = markdown_report("smoother_design", variant_jobs(), [], "f.png", order)
    lines = text.splitlines()
    rows = [line.split(" | ")[1] for line in lines if line.startswith("| smoother")]
    assert rows == ["paper_form", "residual", "gate", "default"]  # not alphabetical
    header = next(line for line in lines if line.startswith("| task"))
    assert header == ("| task | smoother_variant | seeds | l1 | geodesic_deg | view_mean_l1 | realistic_l1 | "
                      "realistic_view_mean_l1 | dead_noise_ratio |")
    assert "| smoother | paper_form | 2 | 1 ± 0 |" in text and "`realistic_*`" in text
    # Without the sweep's order (an older parent run): sorted, as before.
    unordered = [line.split(" | ")[1] for line in markdown_report("s", variant_jobs(), [], "f.png").splitlines()
                 if line.startswith("| smoother")]
    assert unordered == sorted(unordered)
    plot_ablation(variant_jobs(), tmp_path / "fig.png", order)
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"


def design_variants() -> list[str]:
    sweep = yaml.safe_load((CONF / "sweep" / "smoother_design.yaml").read_text())
    return sweep["hydra"]["sweeper"]["params"]["smoother_variant"].split(",")


def leaves(section: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in section.items():
        if isinstance(value, dict):
            out.update(leaves(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@pytest.mark.slow
def test_smoother_design_runs_from_the_papers_form_to_the_default_one_choice_a_row():
    variants = design_variants()
    assert sorted(variants) == sorted(p.stem for p in (CONF / "smoother_variant").glob("*.yaml"))
    rows = []
    for variant in variants:
        settings = parse(compose(["+sweep=smoother_design", f"smoother_variant={variant}"], conf_dir=CONF,
                                 config_name="experiment"))  # every variant parses
        assert settings.task == "smoother" and settings.experiment.name == "smoother_design"
        rows.append(leaves(as_dict(settings.smoother)))
    paper = {"fusion": "none", "features": False, "loss": "l1", "fresh_noise": False, "base": "none", "taps": [0, -1],
             "bidirectional": False, "position_weight": 0, "acceleration_weight": 0, "augment.mirror": 0,
             "augment.speed": [1, 1], "augment.heading": False}
    assert variants[0] == "paper_form" and {k: rows[0][k] for k in paper} == paper
    assert variants[-1] == "default"
    assert rows[-1] == leaves(as_dict(parse(compose(conf_dir=CONF)).smoother))  # the last row is the default
    for before, after, name in zip(rows, rows[1:], variants[1:]):
        changed = [k for k in after if after[k] != before[k]]
        assert len(changed) == 1, f"{name} changes {changed}"


@pytest.mark.slow
def test_predictor_design_rows_each_change_one_key_of_the_default():
    sweep = yaml.safe_load((CONF / "sweep" / "predictor_design.yaml").read_text())
    variants = sweep["hydra"]["sweeper"]["params"]["predictor_variant"].split(",")
    assert sorted(variants) == sorted(p.stem for p in (CONF / "predictor_variant").glob("*.yaml"))
    assert variants[0] == "default"

    def row(variant):
        settings = parse(compose(["+sweep=predictor_design", f"predictor_variant={variant}"], conf_dir=CONF,
                                 config_name="experiment"))
        assert settings.task == "predictor" and settings.experiment.name == "predictor_design"
        return leaves({"predictor": as_dict(settings.predictor), "model": as_dict(settings.model),
                       "optim": as_dict(settings.optim), "trainer": as_dict(settings.trainer)})

    default = row("default")
    defaults = parse(compose(conf_dir=CONF))
    assert default == leaves({"predictor": as_dict(defaults.predictor), "model": as_dict(defaults.model),
                              "optim": as_dict(defaults.optim), "trainer": as_dict(defaults.trainer)})
    for variant in variants[1:]:
        changed = [k for k, v in row(variant).items() if v != default[k]]
        assert len(changed) == 1, f"{variant} changes {changed}"


def test_prediction_cells_are_mean_and_spread_over_jobs():
    from motionrnn.pipeline.ablation import prediction_cells

    def job(walking, other):
        metrics = {f"test_euler/lstm/walking/{ms}": walking * k for k, ms in enumerate(("80", "160", "320", "400"), 1)}
        metrics.update({f"test_euler/lstm/posing/{ms}": other for ms in ("80", "160", "320", "400")})
        metrics["test_euler/zero_velocity/walking/80"] = 99.0  # another method: ignored
        return metrics

    text = prediction_cells([job(0.2, 1.0), job(0.4, 1.0)], "lstm", ["# t"])
    assert "| walking | 0.300 ± 0.141 | 0.600 ± 0.283 | 0.900 ± 0.424 | 1.200 ± 0.566 |" in text
    assert "eating" not in text  # no job evaluated it
    assert "| average of 2 actions | 0.650 ± 0.071 |" in text
