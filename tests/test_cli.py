import subprocess
import sys

import numpy as np

from motionrnn.io.bvh import write_bvh


def motionrnn(*args):
    return subprocess.run([sys.executable, "-m", "motionrnn.cli", *args], capture_output=True, text=True)


def test_inspect_prints_frames_fps_joints_duration(tmp_path, chain_motion):
    write_bvh(chain_motion, tmp_path / "m.bvh")
    done = motionrnn("inspect", str(tmp_path / "m.bvh"), "--joints")
    assert done.returncode == 0, done.stderr
    assert "40 frames at 30 fps, 5 joints, 1.33 s" in done.stdout
    assert "hand  (parent: arm)" in done.stdout


def test_inspect_bad_input_is_one_line_exit_2(tmp_path):
    (tmp_path / "t.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    for path in (tmp_path / "t.bvh", tmp_path / "missing.bvh", tmp_path / "x.fbx"):
        path.touch(exist_ok=True) if path.suffix == ".fbx" else None
        done = motionrnn("inspect", str(path))
        assert done.returncode == 2
        assert str(path) in done.stderr and "Traceback" not in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1


def test_the_default_smooth_starts_without_torch(chain_motion, tmp_path):
    """The self-tuning path needs no model: the command does not pay torch's start-up (seconds)."""
    write_bvh(chain_motion, tmp_path / "a.bvh")
    code = ("import sys; from motionrnn.cli import main; "
            f"main(['smooth', {str(tmp_path / 'a.bvh')!r}, '-o', {str(tmp_path / 'out.bvh')!r}]); "
            "print('torch' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "False" and (tmp_path / "out.bvh").is_file()


def test_online_smoothing_takes_a_lag_in_frames_or_milliseconds(chain_motion, tmp_path):
    """--lag-ms is rounded to frames of the file's rate (100 ms at 30 fps: 3 frames), the report
    says the lag, and the output is the fixed-lag estimate, not the causal one."""
    import json

    from motionrnn.inference import smooth_motions_classical
    from motionrnn.io.bvh import read_bvh

    write_bvh(chain_motion, tmp_path / "a.bvh")
    done = motionrnn("smooth", str(tmp_path / "a.bvh"), "--online", "--lag-ms", "100", "-o", str(tmp_path / "out.bvh"),
                     "--report", str(tmp_path / "out.json"))
    assert done.returncode == 0, done.stderr
    assert "lag of 3 frames (100 ms" in done.stdout
    assert json.loads((tmp_path / "out.json").read_text())["lag_frames"] == 3
    view = read_bvh(tmp_path / "a.bvh")
    lagged = smooth_motions_classical(view, None, online=True, lag=3).motion.rotations
    causal = smooth_motions_classical(view, None, online=True).motion.rotations
    written = read_bvh(tmp_path / "out.bvh").rotations
    assert np.abs(np.abs(np.sum(written * lagged, -1)) - 1).max() < 1e-9  # the same rotations, as 6-digit Euler angles
    assert not np.allclose(lagged, causal)


def test_a_lag_needs_online_smoothing_by_the_self_tuning_smoother(chain_motion, tmp_path):
    write_bvh(chain_motion, tmp_path / "a.bvh")
    for extra, message in ((["--lag", "2"], "add --online"), (["--online", "--lag", "2", "--learned"], "causal"),
                           (["--online", "--lag", "2", "--lag-ms", "50"], "not allowed with")):
        done = motionrnn("smooth", str(tmp_path / "a.bvh"), *extra, "-o", str(tmp_path / "out.bvh"))
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, done.stderr
        assert not (tmp_path / "out.bvh").exists()


def test_output_to_a_closed_pipe_ends_quietly(chain_motion, tmp_path):
    """`motionrnn score ... | head -1`: the reader leaves early; no traceback, SIGPIPE's status."""
    write_bvh(chain_motion, tmp_path / "a.bvh")
    for args in (["score", str(tmp_path / "a.bvh"), str(tmp_path / "a.bvh"), "--json"],
                 ["inspect", "--joints", str(tmp_path / "a.bvh")]):
        reader = subprocess.Popen([sys.executable, "-m", "motionrnn.cli", *args], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE)
        reader.stdout.close()  # before the command writes a line
        _, err = reader.communicate()
        assert reader.returncode == 141 and b"Traceback" not in err and b"BrokenPipe" not in err, err


def test_the_systems_refusals_and_ctrl_c_are_one_line(chain_motion, tmp_path, monkeypatch, capsys):
    import errno

    import pytest

    import motionrnn.io.bvh as bvh
    from motionrnn.cli import main

    write_bvh(chain_motion, tmp_path / "a.bvh")
    args = ["smooth", str(tmp_path / "a.bvh"), "-o", str(tmp_path / "out.bvh")]
    for exc, status, said in ((OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out.bvh")), 1,
                               f"motionrnn: error: {tmp_path / 'out.bvh'}: No space left on device"),
                              (KeyboardInterrupt(), 130, "motionrnn: interrupted")):
        def refuse(*_, exc=exc):
            raise exc
        monkeypatch.setattr(bvh, "write_bvh", refuse)
        with pytest.raises(SystemExit) as stop:
            main(args)
        err = capsys.readouterr().err
        assert stop.value.code == status and err.strip().splitlines()[-1] == said, err


SIGTERM_MIDWAY = """
import os, signal, sys
import motionrnn.io.bvh as bvh
from motionrnn.cli import main
write = bvh.write_bvh
def killed_midway(motion, path, *args, **kwargs):
    write(motion, path, *args, **kwargs)  # the temporary file is written, not yet in place
    os.kill(os.getpid(), signal.SIGTERM)
bvh.write_bvh = killed_midway
main(sys.argv[1:])
"""


def test_sigterm_while_writing_leaves_no_temporary_file_and_the_old_output_intact(chain_motion, tmp_path):
    write_bvh(chain_motion, tmp_path / "a.bvh")
    (tmp_path / "out.bvh").write_text("the previous output\n")
    done = subprocess.run([sys.executable, "-c", SIGTERM_MIDWAY, "smooth", str(tmp_path / "a.bvh"), "-o",
                           str(tmp_path / "out.bvh")], capture_output=True, text=True)
    assert done.returncode == 143 and done.stderr.strip().endswith("motionrnn: terminated"), done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bvh", "out.bvh"]  # no hidden .out.bvh.*.tmp.bvh
    assert (tmp_path / "out.bvh").read_text() == "the previous output\n"


def test_extreme_values_leave_no_numpy_warnings_on_the_terminal(chain_motion, tmp_path):
    root = chain_motion.root_positions.copy()
    root[20] = 1e300  # one frame of a tracker gone mad
    write_bvh(chain_motion, tmp_path / "a.bvh")
    write_bvh(chain_motion.with_frames(chain_motion.rotations, root, chain_motion.fps), tmp_path / "b.bvh")
    done = motionrnn("smooth", str(tmp_path / "a.bvh"), str(tmp_path / "b.bvh"), "-o", str(tmp_path / "out.bvh"))
    assert done.returncode == 0 and "RuntimeWarning" not in done.stderr and "np." not in done.stderr, done.stderr


def test_the_cli_gives_back_the_callers_sigterm_handler(chain_motion, tmp_path):
    import signal

    from motionrnn.cli import main

    write_bvh(chain_motion, tmp_path / "a.bvh")
    before = signal.getsignal(signal.SIGTERM)
    main(["inspect", str(tmp_path / "a.bvh")])
    assert signal.getsignal(signal.SIGTERM) is before


def test_score_names_the_rates_and_prints_json_without_nan(chain_motion, tmp_path):
    import json

    from motionrnn.data.resample import resample

    write_bvh(chain_motion, tmp_path / "a.bvh")
    write_bvh(resample(chain_motion, 60.0), tmp_path / "fast.bvh")
    done = motionrnn("score", str(tmp_path / "fast.bvh"), str(tmp_path / "a.bvh"))
    assert done.returncode == 2 and "at 60 fps" in done.stderr and "at 30 fps" in done.stderr
    far = chain_motion.with_frames(chain_motion.rotations, chain_motion.root_positions + 1e300, chain_motion.fps)
    write_bvh(far, tmp_path / "far.bvh")
    done = motionrnn("score", str(tmp_path / "far.bvh"), str(tmp_path / "a.bvh"), "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)  # strict JSON: no Infinity, no NaN
    assert "Infinity" not in done.stdout and "NaN" not in done.stdout
    assert result["root_mm"] is None or np.isfinite(result["root_mm"])


def test_a_missing_input_is_named_before_a_missing_model_and_folders_are_no_files(chain_motion, tmp_path):
    write_bvh(chain_motion, tmp_path / "a.bvh")
    (tmp_path / "x.bvh").mkdir()
    done = motionrnn("predict", str(tmp_path / "missing.txt"), "--frames", "5", "--checkpoint",
                     str(tmp_path / "none.ckpt"), "-o", str(tmp_path / "p.bvh"))
    assert done.returncode == 2 and "missing.txt: no such file" in done.stderr
    done = motionrnn("inspect", str(tmp_path / "x.bvh"))
    assert done.returncode == 2 and "a folder, not a motion file" in done.stderr
    done = motionrnn("smooth", str(tmp_path / "a.bvh"), str(tmp_path / "a.bvh"), "--checkpoint", str(tmp_path),
                     "-o", str(tmp_path / "out.bvh"))
    assert done.returncode == 2 and "a folder, not a checkpoint" in done.stderr, done.stderr
    missing = tmp_path / "models" / "smoother_online" / "best.ckpt"  # where the pipeline puts it, not trained yet
    done = motionrnn("smooth", str(tmp_path / "a.bvh"), str(tmp_path / "a.bvh"), "--checkpoint", str(missing),
                     "-o", str(tmp_path / "out.bvh"))
    assert done.returncode == 2 and "dvc repro train@smoother_online" in done.stderr, done.stderr


def test_a_report_that_cannot_be_written_leaves_no_smoothed_file_and_an_old_one_intact(chain_motion, tmp_path,
                                                                                      monkeypatch, capsys):
    """--report and the output are written together: a disk that fills on the report keeps the
    output as it was (absent, or the old file)."""
    import errno
    import json

    import pytest

    from motionrnn.cli import main

    write_bvh(chain_motion, tmp_path / "a.bvh")
    out, report = tmp_path / "out.bvh", tmp_path / "out.json"
    real = json.dumps

    def full(*args, **kwargs):
        if kwargs.get("indent") == 2 and isinstance(args[0], dict) and "faults" in args[0]:
            raise OSError(errno.ENOSPC, "No space left on device", str(report))
        return real(*args, **kwargs)

    monkeypatch.setattr(json, "dumps", full)
    for before in (None, "an older take\n"):
        if before is not None:
            out.write_text(before)
        with pytest.raises(SystemExit) as stop:
            main(["smooth", str(tmp_path / "a.bvh"), "-o", str(out), "--report", str(report)])
        assert stop.value.code == 1 and "No space left on device" in capsys.readouterr().err
        assert (out.read_text() if out.exists() else None) == before and not report.exists()
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a.bvh"] + (["out.bvh"] if before else []))


NO_TORCH = """
import sys
from motionrnn.cli import main
try:
    main(sys.argv[1:])
except SystemExit as stop:
    print(stop.code, "torch" in sys.modules)
"""


def test_a_missing_model_is_said_before_torch_is_loaded(chain_motion, tmp_path):
    write_bvh(chain_motion, tmp_path / "a.bvh")
    for args in (["smooth", str(tmp_path / "a.bvh"), "--learned", "--checkpoint", str(tmp_path / "none.ckpt")],
                 ["predict", str(tmp_path / "a.bvh"), "--frames", "3", "--checkpoint", str(tmp_path / "none.ckpt")]):
        done = subprocess.run([sys.executable, "-c", NO_TORCH, *args, "-o", str(tmp_path / "out.bvh")],
                              capture_output=True, text=True)
        assert done.stdout.split() == ["2", "False"] and "no such checkpoint" in done.stderr, (done.stdout, done.stderr)
