import subprocess
import sys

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
