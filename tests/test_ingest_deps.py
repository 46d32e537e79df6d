"""The ingest stage depends on every configured dataset's folder, so a changed folder reruns it."""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def test_ingest_deps_cover_every_configured_dataset_root():
    deps = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["ingest"]["deps"]
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    wanted = ["${paths.raw}", "${dataset.root}", "${prediction_dataset.root}", "${paths.test_root}"]
    assert [w for w in wanted if w not in deps] == []
    assert not [d for d in deps if str(d).startswith("data/raw")], "hard-coded raw folders go stale"
    # the extra datasets are covered by the dep on paths.raw
    raw = params["paths"]["raw"]
    for name, ds in (params.get("extra_datasets") or {}).items():
        for key in ("root", "index"):
            assert key not in ds or str(ds[key]).startswith(raw + "/"), f"extra_datasets.{name}.{key}"
