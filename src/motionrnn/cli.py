"""The `motionrnn` command."""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
import warnings
from pathlib import Path

from motionrnn.errors import UserError
from motionrnn.io.files import check_output


def _inspect(args: argparse.Namespace) -> None:
    from motionrnn.io.readers import read_motion
    from motionrnn.io.store import load_store

    path = Path(args.file)
    if path.suffix == ".npz":
        motions, info = load_store(path)
        frames = sum(m.num_frames for m in motions)
        fps = sorted({m.fps for m in motions})
        print(f"{path}: motion store, {len(motions)} motions, {frames} frames, fps {', '.join(f'{f:g}' for f in fps)}, "
              f"{motions[0].skeleton.num_joints} joints, {sum(m.duration_s for m in motions):.2f} s")
        if info.get("missing_files"):
            print(f"missing source files: {', '.join(info['missing_files'])}")
        return
    motion = read_motion(path, asf=args.asf, fps=args.fps)
    print(f"{path}: {motion.num_frames} frames at {motion.fps:g} fps, {motion.skeleton.num_joints} joints, "
          f"{motion.duration_s:.2f} s")
    if args.joints:
        for name, parent in zip(motion.skeleton.names, motion.skeleton.parents):
            print(f"  {name}  (parent: {motion.skeleton.names[parent] if parent >= 0 else '-'})")


def _smooth(args: argparse.Namespace) -> None:
    import json

    from motionrnn import inference
    from motionrnn.io.readers import read_motion
    from contextlib import ExitStack

    from motionrnn.io.bvh import write_bvh
    from motionrnn.io.files import atomic_output

    learned = args.learned or args.checkpoint is not None
    if args.classical and learned:
        raise UserError("--classical smooths without a model: leave out --learned and --checkpoint")
    if args.offset is not None and args.view_b is None:
        raise UserError("--offset pairs two recordings: give view B too, or leave out --offset")
    lagged = args.lag is not None or args.lag_ms is not None
    if lagged and not args.online:
        raise UserError("--lag and --lag-ms set the latency of --online smoothing: add --online (offline, every "
                        "frame after each is used)")
    if lagged and learned:
        raise UserError("--lag and --lag-ms are the self-tuning smoother's: the learned online model is causal "
                        "(leave out --learned and --checkpoint)")
    views = (args.view_a,) if args.view_b is None else (args.view_a, args.view_b)
    checkpoint = args.checkpoint or (ONLINE_SMOOTHER if args.online else OFFLINE_SMOOTHER)
    out = check_output(args.output, (".bvh",), views + ((checkpoint,) if learned else ()))
    if args.report is not None:
        check_output(args.report, (".json",), views + (args.output,))
    if learned:
        from motionrnn.checkpoints import checked_path

        # before torch loads (seconds): a missing model is said at once; the kind of a missing
        # one, as refining.is_refiner tells it
        meant = "refiner" if Path(checkpoint).parent.name.startswith("refiner") else "smoother"
        checked_path(checkpoint, meant)
        from motionrnn import learned as models  # torch: only for a model
        from motionrnn import refining
    # which model: a given checkpoint's kind; else the refiner offline, the causal whole-pose model online
    if not learned:
        refiner = False
    elif args.checkpoint is not None:
        refiner = refining.is_refiner(checkpoint)
    else:
        refiner = not args.online
    if refiner:
        refining.check_offline(args.online)
        refined = refining.load_refiner(checkpoint)
    view_a, view_b = read_motion(args.view_a), None if args.view_b is None else read_motion(args.view_b)
    lag = args.lag if args.lag_ms is None else round(args.lag_ms * view_a.fps / 1000)
    note = None
    if refiner:
        note = refining.no_refinement_note(refined, view_a.fps)
        result = refining.smooth_motions(refined, view_a, view_b, args.offset)
    elif learned:
        trained = models.load_checkpoint(checkpoint, "smoother")
        note = _no_model_note(trained, view_a, view_b)
    if learned and not refiner and note is None:
        result = models.smooth_motions(trained, view_a, view_b, args.online, sys.stderr.isatty(), args.offset)
    elif not refiner:
        result = inference.smooth_motions_classical(view_a, view_b, args.online, args.offset, lag or 0)
    if result.method == "learned":
        what = f"the learned smoother ({checkpoint}, at its {trained.fps:g} fps) on its {len(trained.joint_names)} joints"
        if result.noise is not None:
            what += f", the self-tuning smoother on the other {len(result.noise_joints)}"
    elif result.method == "refiner":
        scale, rate = refined.scale_at(view_a.fps)
        what = (f"the refiner ({checkpoint}, its correction at scale {scale:g}, as validated at {rate:g} fps) over "
                "the self-tuning smoother, on every joint")
    else:
        one = view_b is None or (result.faults or {}).get("view_b") in ("copy", "frozen")
        what = "the self-tuning smoother on every joint, " + ("from view A alone" if one else "both views")
        if (result.faults or {}).get("view_a") == "frozen":
            what = "the self-tuning smoother on every joint, from view B alone"
    mode = "causally (each frame from the frames up to it)" if args.online else "offline"
    if lag:
        mode = f"online with a lag of {lag} frames ({1000 * lag / view_a.fps:.3g} ms: each frame from the frames up to {lag} after it)"
    details = None
    if args.report is not None:
        details = {"output": str(out), "views": list(views), "offset_frames": result.offset,
                   "frames": result.motion.num_frames,
                   "fps": result.motion.fps, "method": result.method, "online": args.online,
                   "lag_frames": (lag or 0) if args.online else None, "note": note,
                   "checkpoint": str(checkpoint) if result.method in ("learned", "refiner") else None,
                   "seconds": round(result.model_seconds, 4), "faults": result.faults,
                   "self_tuning": None if result.noise is None else
                   inference.noise_details(result.noise, result.noise_joints),
                   "positions": inference.position_details(result.positions)}
    # Both outputs or neither: each is written beside its place and moved there once both are whole.
    with ExitStack() as outputs:
        smoothed = outputs.enter_context(atomic_output(out))
        report = outputs.enter_context(atomic_output(args.report)) if details is not None else None
        write_bvh(result.motion, smoothed)
        if report is not None:
            report.write_text(json.dumps(details, indent=2) + "\n", encoding="utf-8")
    noise = f" ({inference.noise_summary(result.noise)})" if result.noise is not None else ""
    noise += f"; {inference.position_summary(result.positions)}"
    if note:
        print(f"motionrnn: note: {note}", file=sys.stderr)
    print(f"{out}: {result.motion.num_frames} frames at {result.motion.fps:g} fps; {what}{noise}, {mode}: "
          f"{result.model_frames / max(result.model_seconds, 1e-9):.0f} frames/s")


def _no_model_note(trained, view_a, view_b) -> str | None:
    """Why the learned smoother cannot smooth these recordings (then the self-tuning one does),
    or None when it can."""
    missing = [n for n in trained.joint_names if n not in view_a.skeleton.names]
    if missing:
        return (f"{trained.path} was trained on another skeleton ({len(missing)} of its {len(trained.joint_names)} "
                f"joints are not in {view_a.metadata.get('source', view_a.name)}): the self-tuning smoother smooths "
                "every joint")
    if view_b is None:
        return "the learned smoother fuses two recordings: with one, the self-tuning smoother smooths every joint"
    return None


def _live(args: argparse.Namespace) -> None:
    from motionrnn import live

    live.main(args.lag or 0 if args.lag_ms is None else None, args.lag_ms, args.stall_s, args.views)


def _predict(args: argparse.Namespace) -> None:
    from motionrnn.checkpoints import checked_path
    from motionrnn.io.readers import read_motion
    from motionrnn.io.bvh import write_bvh

    out = check_output(args.output, (".bvh",), (args.motion, args.checkpoint))
    if not Path(args.motion).is_file():  # the input first: a missing model is the second thing to fix
        raise UserError(f"{args.motion}: {'a folder, not a motion file' if Path(args.motion).is_dir() else 'no such file'}")
    checked_path(args.checkpoint, "predictor")  # before torch loads (seconds)
    from motionrnn.learned import load_checkpoint, predict_motion

    trained = load_checkpoint(args.checkpoint, "predictor")
    motion = predict_motion(trained, read_motion(args.motion), args.frames)
    write_bvh(motion, out)
    print(f"{out}: {motion.num_frames - args.frames} observed + {args.frames} predicted frames at {motion.fps:g} fps")


def _render(args: argparse.Namespace) -> None:
    from motionrnn.io.readers import read_motion
    from motionrnn.render import ANIMATION_SUFFIXES, STILL_SUFFIXES, animate, animation_path, still_strip

    stills = args.frames is not None
    # The file really written (an MP4 without ffmpeg is a GIF) is the one to check, inputs included.
    check_output(args.output if stills else animation_path(args.output),
                 STILL_SUFFIXES if stills else ANIMATION_SUFFIXES, tuple(args.files))
    labels = args.labels.split(",") if args.labels else [Path(f).stem for f in args.files]
    if len(labels) != len(args.files):
        raise UserError(f"--labels names {len(labels)} motions, {len(args.files)} files were given")
    motions = [read_motion(f) for f in args.files]
    if stills:
        written = still_strip(motions, labels, args.output, args.frames, args.up)
    else:
        written = animate(motions, labels, args.output, args.fps, args.up)
    print(f"{written}: {len(motions)} motion(s)")


def _noisy(args: argparse.Namespace) -> None:
    from motionrnn.inference import synthetic_recording
    from motionrnn.io.readers import read_motion
    from motionrnn.io.bvh import write_bvh

    out = check_output(args.output, (".bvh",), (args.motion,))
    write_bvh(synthetic_recording(read_motion(args.motion), args.seed), out)
    print(f"{out}: a noisy recording of {args.motion} (paper noise, seed {args.seed})")


def _score(args: argparse.Namespace) -> None:
    import json

    from motionrnn.io.readers import read_motion
    from motionrnn.scoring import format_score, score

    from motionrnn.units import file_unit

    joints = [name.strip() for name in args.joints.split(",") if name.strip()] if args.joints else None
    estimate, truth = read_motion(args.estimate), read_motion(args.truth)
    unit = file_unit(truth.skeleton) if args.unit_mm is None else None  # told from the truth's skeleton
    result = score(estimate, truth, joints, args.unit_mm if unit is None else unit.mm)
    if unit is not None:  # said once the files are known to be comparable
        print(f"motionrnn: {unit.describe()} with --unit-mm", file=sys.stderr)
    # JSON has no NaN or infinity (a root at 1e300, a unit of 1e308 mm): such a value is null
    finite = {k: v if not isinstance(v, float) or math.isfinite(v) else None for k, v in result.items()}
    print(json.dumps(finite, indent=2, allow_nan=False) if args.json else format_score(result))


# The pipeline's two smoothers (dvc.yaml: train@smoother, train@smoother_online).
# --learned: the refiner offline (any skeleton and rate); online, the causal whole-pose model
OFFLINE_SMOOTHER, ONLINE_SMOOTHER = "models/refiner/best.ckpt", "models/smoother_online/best.ckpt"

# Bounds of the options that size the work: beyond them a command runs for hours or fills memory.
MAX_PREDICTED_FRAMES = 100_000  # over an hour at 25 fps, predicted one frame after another
MAX_RENDER_FPS = 240.0  # above any screen's; the motions are resampled to it up front (1e9 fps: gigabytes)
MAX_STILLS = 200  # 1.3 inches of figure each: a 260-inch strip


def _number(kind: type, low: float, high: float = math.inf, low_open: bool = False):
    """An argparse type: a finite ``kind`` (int or float) in [low, high], or (low, high] with
    ``low_open``, so that a bad value is refused before any work."""
    bounds = f"{'>' if low_open else '>='} {low:g}" + (f" and <= {high:g}" if high < math.inf else "")

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = None
        # NaN fails every comparison; inf is refused even without an upper bound.
        if value is None or not ((low < value if low_open else low <= value) and value <= high and value != math.inf):
            raise argparse.ArgumentTypeError(f"must be {'an integer' if kind is int else 'a number'} {bounds}, "
                                             f"got {text!r}")
        return value

    return parse


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        """One line and exit status 2, as every user error (argparse would print the usage first)."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="motionrnn", description="Human-motion predictor and smoother tools")
    sub = parser.add_subparsers(dest="command", required=True)
    inspect = sub.add_parser("inspect", help="print a motion file's frames, fps, joints and duration")
    inspect.add_argument("file", help=".bvh, .amc, Human3.6M .txt/.txt.gz, or a motion store .npz")
    inspect.add_argument("--asf", help="skeleton for an .amc file (default: <subject>.asf beside it)")
    inspect.add_argument("--fps", type=_number(float, 0, low_open=True),
                         help="frame rate of an .amc file (default 120)")
    inspect.add_argument("--joints", action="store_true", help="also list the joints and their parents")
    inspect.set_defaults(func=_inspect)

    smooth = sub.add_parser("smooth", help="smooth one or two recordings of one performance into one BVH")
    smooth.add_argument("view_a", help="first recording (.bvh); its hierarchy and frame rate are kept")
    smooth.add_argument("view_b", nargs="?", help="second recording, on the same skeleton (optional: one recording "
                                                  "is smoothed alone)")
    smooth.add_argument("-o", "--output", required=True, help="the smoothed .bvh to write")
    smooth.add_argument("--online", action="store_true",
                        help="causal: each frame from the frames up to it, as a live capture")
    lag = smooth.add_mutually_exclusive_group()
    lag.add_argument("--lag", type=_number(int, 0), metavar="FRAMES",
                     help="with --online: each frame from the frames up to FRAMES after it (the fixed-lag smoother: "
                          "FRAMES of latency; 0, the default: causal)")
    lag.add_argument("--lag-ms", type=_number(float, 0), metavar="MS",
                     help="with --online: the lag in milliseconds, rounded to whole frames of the file's rate")
    smooth.add_argument("--classical", action="store_true",
                        help="the self-tuning smoother (the default): its noise levels estimated from the recordings, "
                             "per joint, at their own frame rate; any skeleton")
    smooth.add_argument("--learned", action="store_true",
                        help=f"the pipeline's trained smoother: the refiner ({OFFLINE_SMOOTHER}: the self-tuning "
                             "estimate corrected by a network shared by every joint, at the file's rate; any "
                             f"skeleton), or with --online the causal model ({ONLINE_SMOOTHER}) on its joints, the "
                             "self-tuning smoother for the others or for every joint when the file lacks the model's")
    smooth.add_argument("--checkpoint", help="a trained smoother to use instead (implies --learned): a refiner, or "
                                             "a whole-pose model such as models/smoother/best.ckpt (the paper's form)")
    smooth.add_argument("--offset", type=int, metavar="FRAMES",
                        help="view B's frame that shows view A's first (negative: view A's frame -FRAMES shows B's "
                             "first; 0: frame for frame); default: the lag at which the recordings agree clearly best, "
                             "else 0")
    smooth.add_argument("--report", help="also write what was done to this .json: method, model, per joint the "
                                         "estimated noise levels")
    smooth.set_defaults(func=_smooth)

    live = sub.add_parser("live", help="smooth a BVH stream as it arrives: header and frame rows on standard "
                                       "input, smoothed rows on standard output, each a few frames later")
    lag = live.add_mutually_exclusive_group()
    lag.add_argument("--lag", type=_number(int, 0), default=None, metavar="FRAMES",
                     help="each frame from the frames up to FRAMES after it, written when they have arrived "
                          "(default 0: causal)")
    lag.add_argument("--lag-ms", type=_number(float, 0), metavar="MS",
                     help="the lag in milliseconds, rounded to whole frames of the stream's rate")
    live.add_argument("--stall-s", type=_number(float, 0, low_open=True), default=1.0, metavar="SECONDS",
                      help="say so on standard error when no input came for this long (default %(default)s)")
    live.add_argument("--views", type=int, choices=(1, 2), default=1,
                      help="2: two recordings of one performance on one hierarchy, their rows alternating after the "
                           "header (view A's frame, then view B's), fused into one smoothed stream (default 1)")
    live.set_defaults(func=_live)

    predict = sub.add_parser("predict", help="continue a motion with the trained predictor")
    predict.add_argument("motion", help="Human3.6M .txt/.txt.gz or .bvh on the predictor's skeleton")
    predict.add_argument("--frames", type=_number(int, 1, MAX_PREDICTED_FRAMES), required=True,
                         help=f"frames to predict, at the model's frame rate (at most {MAX_PREDICTED_FRAMES}: the "
                              "model predicts one frame after another, and far ahead its guesses mean little)")
    predict.add_argument("-o", "--output", required=True, help="the .bvh to write: observed + predicted frames")
    predict.add_argument("--checkpoint", default="models/predictor/best.ckpt", help="trained predictor (default: %(default)s)")
    predict.set_defaults(func=_predict)

    render = sub.add_parser("render", help="stick-figure animation of motions side by side")
    render.add_argument("files", nargs="+", help="motion files (.bvh, .amc, Human3.6M .txt)")
    render.add_argument("-o", "--output", required=True, help=".gif or .mp4 (MP4 needs ffmpeg), or .png with --frames")
    render.add_argument("--frames", type=_number(int, 1, MAX_STILLS),
                        help=f"instead of an animation, a .png strip of this many stills (at most {MAX_STILLS})")
    render.add_argument("--labels", help="comma-separated titles (default: the file names)")
    render.add_argument("--fps", type=_number(float, 0, MAX_RENDER_FPS, low_open=True), default=25.0,
                        help=f"frame rate of the animation, at most {MAX_RENDER_FPS:g} (default: %(default)s)")
    render.add_argument("--up", choices=("y", "z"), default="y", help="the vertical axis (BVH: y, the default)")
    render.set_defaults(func=_render)

    noisy = sub.add_parser("noisy", help="a synthetic noisy recording of a clean motion, to try `smooth`")
    noisy.add_argument("motion", help="a clean motion file")
    noisy.add_argument("-o", "--output", required=True, help="the noisy .bvh to write")
    noisy.add_argument("--seed", type=_number(int, 0), default=0,
                       help="noise seed, a non-negative integer: two seeds give two recordings")
    noisy.set_defaults(func=_noisy)

    score = sub.add_parser("score", help="L1, geodesic, MPJPE and acceleration error of a motion against its truth")
    score.add_argument("estimate", help="the estimated motion (.bvh, e.g. `motionrnn smooth`'s output)")
    score.add_argument("truth", help="the ground truth, same skeleton, frame count and frame rate")
    score.add_argument("--joints", help="comma-separated joints to score (default: all)")
    score.add_argument("--json", action="store_true", help="print the metrics as JSON")
    score.add_argument("--unit-mm", type=_number(float, 0, low_open=True), default=None,
                       help="millimetres per file length unit (default: told from the truth's skeleton, a person "
                            "1-2.5 m across at rest; else 10, centimetres)")
    score.set_defaults(func=_score)
    return parser


class Terminated(BaseException):
    """SIGTERM as an exception (like KeyboardInterrupt, not an Exception that a handler could
    swallow), so that io.files.atomic_output removes its temporary file on the way out."""


def _terminate(signum, frame):
    raise Terminated


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="motionrnn: warning: %(message)s")
    on_main = threading.current_thread() is threading.main_thread()  # only there may a handler be set
    previous = signal.signal(signal.SIGTERM, _terminate) if on_main else None
    try:
        with warnings.catch_warnings():
            # numpy's overflow and invalid-value warnings on extreme inputs (a root at 1e300): such
            # values are gated or refused with their own message, the arithmetic's echo is noise
            warnings.simplefilter("ignore", RuntimeWarning)
            args.func(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
    except UserError as exc:
        print(f"motionrnn: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except BrokenPipeError:  # the reader went away (`motionrnn score a b | head -1`): nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at interpreter exit
        sys.exit(141)  # as a program killed by SIGPIPE reports it to the shell
    except KeyboardInterrupt:  # Ctrl-C: outputs are written whole or not at all (io.files.atomic_output)
        print("motionrnn: interrupted", file=sys.stderr)
        sys.exit(130)
    except Terminated:  # kill, a job scheduler's stop: the same, with SIGTERM's status
        print("motionrnn: terminated", file=sys.stderr)
        sys.exit(143)
    except OSError as exc:  # the system said no: a full disk, a file-size limit, a name too long, an immutable file
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"motionrnn: error: {where}{exc.strerror or exc}", file=sys.stderr)
        sys.exit(1)
    finally:
        if on_main:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    main()
