"""More of a user's mistakes and damaged or unusual files: each is a one-line error naming the
file, line or option, exit status 2, before any work, nothing written, inputs intact; or, for
valid but unusual input, a correct result."""

import gzip
import json
import pickle
import warnings

import numpy as np
import pytest

from motionrnn.cli import main
from motionrnn.errors import DataFormatError, UserError
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.io.files import read_text
from motionrnn.io.store import load_store, read_npz, save_store, write_npz
from motionrnn.io.views import NoisySet, NoisyView, load_noisy_set, save_noisy_set
from motionrnn.motion import Motion, Skeleton
from tests.fixtures import bvh_config, ingest
from tests.test_bad_inputs import files, no_work, refused, snapshot  # noqa: F401 (fixtures)
from tests.test_inference import recording


def option_refused(capsys, argv, option) -> str:
    """The CLI refuses an option's value: exit 2, one line on stderr naming the option."""
    with pytest.raises(SystemExit) as exit_info:
        main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"error: argument {option}" in err, err
    return err


# --- 1: render's GIF fallback for an MP4 without ffmpeg ----------------------------------------

@pytest.fixture
def no_ffmpeg(monkeypatch):
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)


def test_mp4_without_ffmpeg_does_not_replace_an_existing_gif(files, tmp_path, capsys, no_ffmpeg, no_work):
    (tmp_path / "out").mkdir()
    keep = tmp_path / "out" / "keep.gif"
    keep.write_bytes(b"the user's own GIF")
    before = snapshot(keep, files["a"])
    refused(capsys, ["render", files["a"], "-o", tmp_path / "out" / "keep.mp4"], keep, "ffmpeg")
    assert snapshot(keep, files["a"]) == before
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["keep.gif"]


def test_mp4_without_ffmpeg_checks_the_gif_path_it_writes(files, tmp_path, capsys, no_ffmpeg, no_work):
    (tmp_path / "out.gif").mkdir()  # the GIF written instead of out.mp4 would have to replace a folder
    refused(capsys, ["render", files["a"], "-o", tmp_path / "out.mp4"], tmp_path / "out.gif")


def test_mp4_without_ffmpeg_writes_the_gif_when_it_is_free(files, tmp_path, capsys, no_ffmpeg):
    main(["render", str(files["a"]), "-o", str(tmp_path / "take.mp4"), "--fps", "5"])
    assert f"{tmp_path / 'take.gif'}: 1 motion(s)" in capsys.readouterr().out
    assert (tmp_path / "take.gif").read_bytes()[:3] == b"GIF" and not (tmp_path / "take.mp4").exists()


# --- 2: motion stores and noisy view sets are checked when loaded ------------------------------

def _motions() -> list[Motion]:
    skeleton = Skeleton(["root", "spine", "head"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 1, 0]])
    still = np.tile([1.0, 0.0, 0.0, 0.0], (10, 3, 1))
    return [Motion(name, skeleton, still, np.zeros((10, 3)), 30.0, translations=np.zeros((10, 3, 3)))
            for name in ("first", "second")]


def _damaged(path, **arrays):
    """The arrays of the .npz at ``path`` with some replaced (None: removed), written back."""
    data = read_npz(path, "test file")
    data.update(arrays)
    write_npz(path, {k: v for k, v in data.items() if v is not None})


def _nan_at(array, index, value=np.nan):
    array = array.astype(np.float32)
    array[index] = value
    return array


STORE_DAMAGE = {
    "nan_rotation": (lambda d: {"rotations": _nan_at(d["rotations"], (13, 1, 2))},
                     "'rotations' holds NaN or infinite values (first in motion 'second', frame 3)"),
    "inf_root_position": (lambda d: {"root_positions": _nan_at(d["root_positions"], (2, 0), np.inf)},
                          "'root_positions' holds NaN"),
    "nan_offset": (lambda d: {"offsets": _nan_at(d["offsets"], (1, 2, 0))}, "'offsets' holds NaN"),
    "inf_translation": (lambda d: {"translations": _nan_at(d["translations"], (0, 1, 1), -np.inf)},
                        "'translations' holds NaN"),
    "inf_fps": (lambda d: {"fps": np.array([30.0, np.inf])},
                "'fps' holds NaN or infinite values (first in motion 'second')"),
    "no_joint_names": (lambda d: {"joint_names": None}, "lacks the array 'joint_names'"),
    "no_rotations": (lambda d: {"rotations": None}, "lacks the array 'rotations'"),
    "translations_without_flags": (lambda d: {"has_translations": None}, "lacks the array 'has_translations'"),
    "frame_start_not_from_0": (lambda d: {"frame_start": np.array([2, 10, 20])},
                               "'frame_start' must rise from 0 to 20"),
    "frame_start_falling": (lambda d: {"frame_start": np.array([0, 25, 20])}, "'frame_start'"),
    "frame_start_short": (lambda d: {"frame_start": np.array([0, 10, 15])}, "'frame_start'"),
    "frame_start_long": (lambda d: {"frame_start": np.array([0, 10, 25])}, "'frame_start'"),
    "one_offset_row": (lambda d: {"offsets": d["offsets"][:1]}, "'offsets' has shape (1, 3, 3), expected (2, 3, 3)"),
    "root_positions_short": (lambda d: {"root_positions": d["root_positions"][:15]}, "'root_positions' has shape"),
    "bad_parents": (lambda d: {"parents": np.array([-1, 2, 0])}, "every parent must precede its child"),
}


@pytest.mark.parametrize("damage", list(STORE_DAMAGE))
def test_an_inconsistent_or_non_finite_store_is_one_line(tmp_path, capsys, damage):
    path = tmp_path / "store.npz"
    save_store(path, _motions())
    change, message = STORE_DAMAGE[damage]
    _damaged(path, **change(read_npz(path, "test file")))
    before = snapshot(path)
    with pytest.raises(DataFormatError, match="^" + str(path)):
        load_store(path)
    err = refused(capsys, ["inspect", path], path)
    assert message in err, err
    assert snapshot(path) == before


def test_a_valid_store_still_loads_exactly(tmp_path):
    save_store(tmp_path / "store.npz", _motions(), info={"note": 1})
    motions, info = load_store(tmp_path / "store.npz")
    assert [m.name for m in motions] == ["first", "second"] and info == {"note": 1}
    assert np.array_equal(motions[1].rotations, _motions()[1].rotations)


def _noisy_set(path):
    clean = [m.rotations for m in _motions()]
    view = NoisyView(clean[0], np.zeros((10, 3), dtype=bool), np.ones(10, dtype=bool),
                     {"bias": 1.0, "imprecision": 1.0, "lost": 1.0})
    save_noisy_set(path, NoisySet(["first", "second"], clean, [(view, view), (view, view)]))
    return read_npz(path, "test file")


@pytest.mark.parametrize("change, message", [
    (lambda d: {"clean": _nan_at(d["clean"], (12, 0, 0))},
     "'clean' holds NaN or infinite values (first in motion 'second', frame 2)"),
    (lambda d: {"rotations_b": _nan_at(d["rotations_b"], (0, 0, 0))}, "'rotations_b' holds NaN"),
    (lambda d: {"frame_start": np.array([0, 10, 30])}, "'frame_start' must rise from 0 to 20"),
    (lambda d: {"scales_a": d["scales_a"][:1]}, "'scales_a' has shape (1, 3), expected (2, 3)"),
    (lambda d: {"valid_a": d["valid_a"][:12]}, "'valid_a' has shape (12,), expected (20,)"),
], ids=["nan_clean", "nan_view", "frame_start", "scales", "valid"])
def test_an_inconsistent_or_non_finite_noisy_set_names_the_file(tmp_path, change, message):
    path = tmp_path / "test.npz"
    _damaged(path, **change(_noisy_set(path)))
    with pytest.raises(DataFormatError) as info:
        load_noisy_set(path)
    assert str(info.value).startswith(f"{path}: ") and message in str(info.value)


# --- 3: score ------------------------------------------------------------------------------------

@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "0"])
def test_score_unit_mm_must_be_finite_and_positive(files, capsys, no_work, value):
    option_refused(capsys, ["score", files["a"], files["b"], "--unit-mm", value], "--unit-mm")


def _no_constants(name):
    raise ValueError(f"not JSON: {name}")


@pytest.mark.parametrize("frames", [1, 2])
def test_score_of_one_or_two_frames_has_no_acceleration_error(tmp_path, capsys, frames):
    truth = recording(frames=frames)
    write_bvh(truth, tmp_path / "truth.bvh")
    write_bvh(truth, tmp_path / "same.bvh")
    main(["score", str(tmp_path / "same.bvh"), str(tmp_path / "truth.bvh"), "--json"])
    result = json.loads(capsys.readouterr().out, parse_constant=_no_constants)  # NaN is not JSON
    assert result["accel_error"] is None and result["mpjpe_mm"] < 1e-3 and result["frames"] == frames
    main(["score", str(tmp_path / "same.bvh"), str(tmp_path / "truth.bvh")])
    assert "acceleration error  n/a (needs 3 frames)" in capsys.readouterr().out


# --- 4: bounds of the CLI's options --------------------------------------------------------------

@pytest.mark.parametrize("command, option, value", [
    ("predict", "--frames", "1000000000"), ("predict", "--frames", "0"), ("predict", "--frames", "2.5"),
    ("render", "--fps", "1e9"), ("render", "--fps", "0"), ("render", "--fps", "-5"), ("render", "--fps", "nan"),
    ("render", "--frames", "0"), ("render", "--frames", "1000"),
    ("noisy", "--seed", "-1"), ("noisy", "--seed", "1.5"),
    ("inspect", "--fps", "inf"), ("inspect", "--fps", "0"),
])
def test_out_of_bounds_options_are_refused_before_any_work(files, tmp_path, capsys, no_work, command, option, value):
    out = tmp_path / ("out.png" if option == "--frames" and command == "render" else
                      "out.gif" if command == "render" else "out.bvh")
    argv = {
        "predict": ["predict", files["a"], "-o", out, "--checkpoint", files["predictor"]],
        "render": ["render", files["a"], "-o", out],
        "noisy": ["noisy", files["a"], "-o", out],
        "inspect": ["inspect", files["a"]],
    }[command]
    err = option_refused(capsys, [*argv, option, value], option)
    assert repr(value) in err
    assert not out.exists()


# --- 5: BVH files ----------------------------------------------------------------------------------

def _bvh_text(tmp_path) -> str:
    write_bvh(recording(frames=10), tmp_path / "plain.bvh")
    return (tmp_path / "plain.bvh").read_text()


@pytest.mark.parametrize("channels", ["Zrotation Zrotation Xrotation", "Zrotation Xrotation zrotation",
                                      "Xposition Yposition Xposition"])
def test_a_channel_listed_twice_is_refused_naming_the_line(tmp_path, capsys, channels):
    text = _bvh_text(tmp_path)
    line = text.splitlines().index("\t\tCHANNELS 3 Zrotation Yrotation Xrotation") + 1
    path = tmp_path / "twice.bvh"
    path.write_text(text.replace("CHANNELS 3 Zrotation Yrotation Xrotation", f"CHANNELS 3 {channels}", 1))
    refused(capsys, ["inspect", path], f"{path}:{line}:", "twice")


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    text = _bvh_text(tmp_path)
    (tmp_path / "bom.bvh").write_bytes(b"\xef\xbb\xbf" + text.encode())
    with_bom, plain = read_bvh(tmp_path / "bom.bvh"), read_bvh(tmp_path / "plain.bvh")
    assert np.array_equal(with_bom.rotations, plain.rotations) and with_bom.skeleton.same_topology(plain.skeleton)
    with gzip.open(tmp_path / "take.txt.gz", "wb") as f:  # read_text serves every reader, gzipped too
        f.write(b"\xef\xbb\xbf0.1,0.2\n")
    assert read_text(tmp_path / "take.txt.gz") == "0.1,0.2\n"


@pytest.mark.parametrize("frames_line, after, extra", [
    ("Frames: 10", "# exported by a tool\n", 1),
    ("Frames: 10", "\n\n0 1\ngarbage\n\n", 2),
    ("Frames: 8", "", 2),  # two frames more than declared
])
def test_lines_after_the_declared_frames_are_refused_naming_the_first(tmp_path, capsys, frames_line, after, extra):
    text = _bvh_text(tmp_path).replace("Frames: 10", frames_line) + after
    path = tmp_path / "extra.bvh"
    path.write_text(text)
    lines = text.splitlines()
    declared = int(frames_line.split()[1])
    past = lines.index("MOTION") + 3 + declared  # the index of the line after the declared frames
    first = next(i for i in range(past, len(lines)) if lines[i].strip()) + 1
    err = refused(capsys, ["inspect", path], f"{path}:{first}:",
                  f"{extra} line(s) after the last of the {declared} declared frames")
    assert "truncated" not in err


def test_trailing_blank_lines_are_fine(tmp_path):
    (tmp_path / "blank.bvh").write_text(_bvh_text(tmp_path) + "\n  \n\t\n")
    assert read_bvh(tmp_path / "blank.bvh").num_frames == 10


# --- 6: messages -----------------------------------------------------------------------------------

@pytest.mark.parametrize("joints", ["auto", "all"])
def test_a_folder_on_two_skeletons_names_the_two_files_and_their_joints(tmp_path, joints):
    take = recording(frames=20)
    write_bvh(take, tmp_path / "a.bvh")
    other = Skeleton([f"other_{n}" for n in take.skeleton.names], take.skeleton.parents, take.skeleton.offsets)
    write_bvh(Motion("b", other, take.rotations, take.root_positions, take.fps), tmp_path / "b.bvh")
    with pytest.raises(UserError) as info:
        ingest(dict(bvh_config(tmp_path, joints=joints, name="bvh_dir"), on_bad_file="skip"))
    message = str(info.value)
    assert f"{tmp_path / 'a.bvh'} and {tmp_path / 'b.bvh'} have different skeletons" in message, message
    assert "joints only in a: ['root'," in message and "joints only in b: ['other_root'," in message, message
    assert "bvh_dir.joints" in message


@pytest.mark.parametrize("content", [b"\x80" + np.random.default_rng(0).bytes(999), pickle.dumps({"a": 1})],
                         ids=["pickle_like_bytes", "pickle_of_a_dict"])
def test_a_pickle_that_is_no_checkpoint_gives_no_torch_warnings(files, tmp_path, capsys, content):
    ckpt = tmp_path / "x.ckpt"
    ckpt.write_bytes(content)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        refused(capsys, ["smooth", files["a"], files["b"], "-o", tmp_path / "out.bvh", "--checkpoint", ckpt],
                ckpt, "not a smoother checkpoint")
    assert [str(w.message) for w in caught] == []
    assert not (tmp_path / "out.bvh").exists()
