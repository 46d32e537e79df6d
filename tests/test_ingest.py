import numpy as np
import pytest

from motionrnn.errors import ConfigError, UserError
from tests.fixtures import bvh_config, h36m_config, ingest, write_bvh_tree, write_h36m_tree


def test_h36m_lists_missing_files_and_reads_the_rest(tmp_path, rng):
    write_h36m_tree(tmp_path, rng, {"S1/walking_1": 20, "S1/walking_2": 30, "S5/walking_2": 25})
    result = ingest(h36m_config(tmp_path))
    assert [m.name for m in result.motions] == ["S1/walking_1", "S1/walking_2", "S5/walking_2"]
    assert result.missing_files == ["S5/walking_1"]
    assert result.motions[2].subject == "S5" and result.motions[2].action == "walking"
    for m in result.motions:  # unit length and sign-continuous
        assert np.allclose(np.linalg.norm(m.rotations, axis=-1), 1.0)
        assert np.all(np.sum(m.rotations[1:] * m.rotations[:-1], axis=-1) >= 0)


def test_bvh_joint_selection_and_unknown_joint(tmp_path, chain_motion):
    write_bvh_tree(tmp_path, chain_motion, {"01_01": 40, "01_02": 50}, fps=60)
    result = ingest(bvh_config(tmp_path, joints=["root", "spine", "arm", "hand"]))
    assert result.motions[0].skeleton.names == ("root", "spine", "arm", "hand")
    assert result.motions[0].subject == "1"
    with pytest.raises(ConfigError, match=r"toy\.joints.*'tail'"):
        ingest(bvh_config(tmp_path, joints=["root", "tail"]))


def test_bad_file_fails_or_is_skipped(tmp_path, chain_motion):
    write_bvh_tree(tmp_path, chain_motion, {"a": 40, "b": 40}, fps=30)
    text = (tmp_path / "b.bvh").read_text()
    (tmp_path / "b.bvh").write_text(text[: len(text) // 2])
    with pytest.raises(UserError, match="b.bvh"):
        ingest(bvh_config(tmp_path))
    cfg = dict(bvh_config(tmp_path), on_bad_file="skip")
    result = ingest(cfg)
    assert [m.name for m in result.motions] == ["a"]
    assert list(result.skipped_files) == [str(tmp_path / "b.bvh")]


def test_missing_folder_and_unknown_format(tmp_path):
    with pytest.raises(UserError, match="does not exist.*make link-data"):
        ingest(bvh_config(tmp_path / "nowhere"))
    with pytest.raises(ConfigError, match="format"):
        ingest(dict(bvh_config(tmp_path), format="fbx"))
    with pytest.raises(UserError, match="no files match"):
        ingest(bvh_config(tmp_path))
