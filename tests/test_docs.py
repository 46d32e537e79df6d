"""The documentation's commands run as written.

Every command in a ```bash / ```sh / ```shell / ```console block of README.md and docs/*.md (and
every command in inline code in a Markdown table row) is checked against the code it names:
`make` targets against the Makefile, `motionrnn` subcommands and options against
`motionrnn.cli.build_parser()`, `python -m` modules against importlib, `dvc repro` stages against
dvc.yaml (`name` or `name@item` of a foreach stage), `python benchmarks/*.py` files and their
options, and Hydra overrides (`trainer=smoke`, `+sweep=noise_cell`, `model.cell=gru`) against
conf/ and params.yaml. Also: README.md stays a front door (at most 12 KiB), relative links point
at existing files, and no measured result is typed into the docs (they link to reports/).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
README_MAX_BYTES = 12 * 1024
SHELL_LANGUAGES = {"bash", "sh", "shell", "console"}
# What a doc's shell block may run besides the commands checked below: anything else is most
# likely output pasted into a bash block (put it in a ```text block).
UNCHECKED_COMMANDS = {"source", "cd", "export", "ls", "cat", "pytest"}
# Hydra's own flags of the experiment app (the rest of its arguments are overrides).
HYDRA_FLAGS = {"-m", "--multirun", "-c", "--cfg", "-p", "--package", "-h", "--help", "--info", "-cp",
               "--config-path", "-cn", "--config-name", "-cd", "--config-dir", "--resolve"}
# Modules whose free arguments are Hydra overrides (composed or applied to params.yaml).
OVERRIDE_MODULES = {"motionrnn.pipeline.experiment", "motionrnn.pipeline.config", "motionrnn.pipeline.stages.train"}
# Top-level keys that exist only in the experiment app's configuration, not in params.yaml.
EXPERIMENT_KEYS = {"task", "experiment", "hydra", "noise_level"}
DVC_SUBCOMMANDS = {("repro",), ("exp", "run"), ("exp", "show"), ("exp", "apply"), ("exp", "branch"),
                   ("queue", "start"), ("metrics", "show"), ("status",), ("plots", "show")}


@dataclass(frozen=True)
class Command:
    doc: Path
    line: int
    text: str
    inline: bool  # inline code in a table row: names are checked, not a full parse

    @property
    def id(self) -> str:
        return f"{self.doc.relative_to(ROOT)}:{self.line}:{self.text[:60]}"


def shell_blocks(text: str):
    """(language, first line number, lines) of every fenced code block."""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        fence = re.match(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)", lines[i])
        if not fence:
            i += 1
            continue
        marker, language, start = fence[2], fence[3].lower(), i + 1
        i += 1
        body = []
        while i < len(lines) and not lines[i].strip().startswith(marker):
            body.append(lines[i])
            i += 1
        i += 1
        yield language, start + 1, body


def block_commands(doc: Path, language: str, first: int, body: list[str]):
    pending, at = "", first
    for offset, raw in enumerate(body):
        line = raw.rstrip()
        if language == "console" and not pending:
            if not line.lstrip().startswith("$ "):
                continue  # output
            line = line.lstrip()[2:]
        if not pending:
            at = first + offset
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        command = (pending + line).strip()
        pending = ""
        if command and not command.startswith("#"):
            yield Command(doc, at, command, inline=False)


def table_commands(doc: Path, text: str):
    starts = ("make ", "motionrnn ", "python ", "dvc ", "mlflow ")
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("|"):
            for span in re.findall(r"`([^`]+)`", line):
                if span.startswith(starts):
                    yield Command(doc, number, span, inline=True)


def all_commands() -> list[Command]:
    found = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for language, first, body in shell_blocks(text):
            if language in SHELL_LANGUAGES:
                found += block_commands(doc, language, first, body)
        found += table_commands(doc, text)
    return found


COMMANDS = all_commands()


def simple_commands(text: str) -> list[list[str]]:
    """The command's words, split at &&, ||, ; and |, comments dropped."""
    lexer = shlex.shlex(text, posix=True, punctuation_chars=";&|")
    lexer.whitespace_split = True
    lexer.commenters = "#"
    parts, current = [], []
    for token in lexer:
        if token in {"&&", "||", ";", "|", "&"}:
            parts.append(current)
            current = []
        else:
            current.append(token)
    parts.append(current)
    return [p for p in parts if p]


# ---- what the commands are checked against -------------------------------------------------------

def makefile_targets() -> set[str]:
    targets = set()
    for line in (ROOT / "Makefile").read_text(encoding="utf-8").splitlines():
        match = re.match(r"^([A-Za-z0-9_.\-/$() ]+?)\s*:(?![=:])", line)
        if match and not line.startswith("\t"):
            targets.update(match[1].split())
    return targets


def dvc_stages() -> dict[str, set[str] | None]:
    """Stage name -> the keys of its foreach (None for a plain stage)."""
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    out: dict[str, set[str] | None] = {}
    for name, spec in stages.items():
        items = spec.get("foreach") if isinstance(spec, dict) else None
        if isinstance(items, dict):
            out[name] = {str(k) for k in items}
        elif isinstance(items, list):
            out[name] = {str(k) for k in items if not isinstance(k, (dict, list))}
        else:
            out[name] = None
    return out


def params() -> dict:
    return yaml.safe_load((ROOT / "params.yaml").read_text(encoding="utf-8"))


def module_source(module: str) -> str:
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
        return ""
    return Path(spec.origin).read_text(encoding="utf-8")


# ---- the checks ----------------------------------------------------------------------------------

def check_override(token: str, errors: list[str], params_only: bool = False) -> None:
    """A Hydra override names an existing group option, or an existing key."""
    match = re.match(r"^(~|\+\+|\+)?([\w./@-]+)=(.*)$", token)
    if not match:
        errors.append(f"{token!r}: not an override (KEY=VALUE)")
        return
    prefix, key, value = match[1] or "", match[2], match[3]
    group = CONF / key
    if "." not in key and group.is_dir() and not params_only:
        for option in value.split(","):
            if not (group / f"{option}.yaml").is_file():
                choices = sorted(p.stem for p in group.glob("*.yaml"))
                errors.append(f"{token!r}: no conf/{key}/{option}.yaml (options: {', '.join(choices)})")
        return
    if prefix == "+" and "." not in key:
        errors.append(f"{token!r}: conf/{key}/ is no config group")
        return
    if prefix:  # a new key (+a.b=...) or a deletion: nothing to look up
        return
    top, *rest = key.split(".")
    cfg = params()
    if top not in cfg:
        if top not in EXPERIMENT_KEYS or params_only:
            errors.append(f"{token!r}: {top!r} is neither a key of params.yaml nor a config group")
        return
    node = cfg[top]
    for i, part in enumerate(rest):
        if not isinstance(node, dict) or part not in node:
            errors.append(f"{token!r}: params.yaml has no key {'.'.join([top, *rest[:i + 1]])}")
            return
        node = node[part]


def check_make(words: list[str], errors: list[str]) -> None:
    targets = makefile_targets()
    named = [w for w in words[1:] if "=" not in w and not w.startswith("-")]
    if not named:
        errors.append("`make` without a target: name one")
    for target in named:
        if target not in targets:
            errors.append(f"make target {target!r} is not in the Makefile")
    for word in words[1:]:
        if word.startswith("PROFILE="):
            check_override("trainer=" + word.split("=", 1)[1], errors)
        if word.startswith("FPS="):
            check_override("resample.fps=" + word.split("=", 1)[1], errors)


def _subparsers(parser):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def check_motionrnn(words: list[str], errors: list[str], full_parse: bool) -> None:
    from motionrnn.cli import build_parser

    parser = build_parser()
    subs = _subparsers(parser)
    args = words[1:]
    if not args or args[0] not in subs:
        errors.append(f"motionrnn subcommand {args[0] if args else None!r} not in {sorted(subs)}")
        return
    sub = subs[args[0]]
    options = {s for action in sub._actions for s in action.option_strings}
    for word in args[1:]:
        if word.startswith("-") and len(word) > 1 and not re.match(r"^-\d", word):
            name = word.split("=", 1)[0]
            if name not in options:
                errors.append(f"`motionrnn {args[0]}` has no option {name} (it has {', '.join(sorted(options))})")
    if errors or not full_parse or {"-h", "--help"} & set(args):
        return
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            parser.parse_args(args)
    except SystemExit as exc:
        if exc.code:
            errors.append(f"motionrnn rejects the arguments: {stderr.getvalue().strip()}")


def check_python(words: list[str], errors: list[str]) -> None:
    args = words[1:]
    if args[:1] == ["-m"] and len(args) > 1:
        module, rest = args[1], args[2:]
        if importlib.util.find_spec(module) is None:
            errors.append(f"python -m {module}: no such module")
            return
        if not module.startswith("motionrnn"):
            return
        source = module_source(module)
        overrides = module in OVERRIDE_MODULES
        for word in rest:
            if word.startswith("-"):
                if module == "motionrnn.pipeline.experiment":
                    if word not in HYDRA_FLAGS:
                        errors.append(f"{module}: {word} is no Hydra flag")
                elif f'"{word.split("=", 1)[0]}"' not in source:
                    errors.append(f"{module} has no option {word}")
            elif "=" in word and overrides:
                check_override(word, errors, params_only=module == "motionrnn.pipeline.stages.train")
        return
    if args and args[0].endswith(".py"):
        script = ROOT / args[0]
        if not script.is_file():
            errors.append(f"{args[0]}: no such file")
            return
        source = script.read_text(encoding="utf-8")
        for word in args[1:]:
            if word.startswith("--") and f'"{word.split("=", 1)[0]}"' not in source:
                errors.append(f"{args[0]} has no option {word}")
        return
    errors.append(f"`{' '.join(words)}`: run a module (-m) or a file")


def check_dvc(words: list[str], errors: list[str]) -> None:
    args = words[1:]
    sub = next((s for s in sorted(DVC_SUBCOMMANDS, key=len, reverse=True) if tuple(args[:len(s)]) == s), None)
    if sub is None:
        errors.append(f"dvc {' '.join(args[:2])}: not a dvc command the docs are expected to use")
        return
    rest = args[len(sub):]
    if sub == ("repro",):
        stages = dvc_stages()
        for word in rest:
            if word.startswith("-"):
                continue
            name, at, item = word.partition("@")
            if name not in stages:
                errors.append(f"dvc repro {word}: no stage {name!r} in dvc.yaml")
            elif at and (stages[name] is None or item not in stages[name]):
                errors.append(f"dvc repro {word}: stage {name!r} has no foreach item {item!r}")
    if sub == ("exp", "run"):
        for i, word in enumerate(rest):
            if word in {"-S", "--set-param"} and i + 1 < len(rest):
                check_override(rest[i + 1], errors)


def check_mlflow(words: list[str], errors: list[str]) -> None:
    args = words[1:]
    if args[:1] != ["ui"] and args[:1] != ["server"]:
        errors.append(f"mlflow {args[:1]}: the docs use `mlflow ui`")
        return
    if "--backend-store-uri" in args:
        uri = args[args.index("--backend-store-uri") + 1]
        configured = params()["mlflow"]["tracking_uri"]
        if uri != configured:
            errors.append(f"mlflow ui --backend-store-uri {uri}: params.yaml's store is {configured}")


def check(command: Command) -> list[str]:
    errors: list[str] = []
    try:
        parts = simple_commands(command.text)
    except ValueError as exc:
        return [f"not a shell command ({exc})"]
    for words in parts:
        head = words[0]
        if head == "make":
            check_make(words, errors)
        elif head == "motionrnn":
            check_motionrnn(words, errors, full_parse=not command.inline)
        elif head in {"python", "python3"}:
            check_python(words, errors)
        elif head == "dvc":
            check_dvc(words, errors)
        elif head == "mlflow":
            check_mlflow(words, errors)
        elif head not in UNCHECKED_COMMANDS:
            errors.append(f"{head!r} is no command the docs run (output in a shell block? use ```text)")
    return errors


# ---- the tests -----------------------------------------------------------------------------------

def test_the_docs_show_commands_of_every_kind():
    """The parser finds the commands (a broken fence or parser would pass every check vacuously)."""
    assert len(COMMANDS) >= 60, f"only {len(COMMANDS)} commands found in {[d.name for d in DOCS]}"
    heads = {}
    for command in COMMANDS:
        for words in simple_commands(command.text):
            key = " ".join(words[:2]) if words[0] in {"python", "dvc"} else words[0]
            heads[key] = heads.get(key, 0) + 1
    for kind in ("make", "motionrnn", "python -m", "dvc repro", "dvc exp", "mlflow"):
        assert heads.get(kind, 0) >= 1, f"no `{kind}` command found: {heads}"
    readme = [c for c in COMMANDS if c.doc.name == "README.md"]
    assert {"make repro", "make test"} <= {c.text.split("#")[0].strip() for c in readme}
    assert any(c.text.startswith("make own-data BVH=") for c in readme)
    assert all((ROOT / "docs" / name).is_file() for name in
               ("animators.md", "pipeline.md", "training.md", "experiments.md", "architecture.md", "development.md"))


@pytest.mark.parametrize("command", COMMANDS, ids=[c.id for c in COMMANDS])
def test_documented_command_runs_as_written(command):
    errors = check(command)
    assert not errors, f"{command.id}: {command.text}\n  " + "\n  ".join(errors)


def test_the_checks_catch_wrong_commands():
    doc = ROOT / "README.md"
    wrong = ["make nosuchtarget", "motionrnn smoothe a.bvh b.bvh -o c.bvh",
             "motionrnn smooth a.bvh -o c.bvh --fast",
             "motionrnn predict m.bvh --frames N -o out.bvh", "python -m motionrnn.nosuchmodule",
             "dvc repro nosuchstage", "dvc repro ingest@item", "python benchmarks/nosuch.py",
             "python -m motionrnn.pipeline.experiment -m +sweep=nosuchsweep", "make own-data BVH=x PROFILE=nosuch",
             "python -m motionrnn.pipeline.config trainer=nosuch", "python -m motionrnn.pipeline.config model.nosuchkey=1",
             "python -m motionrnn.pipeline.stages.ablation --nosuchoption x", "data/raw -> /somewhere"]
    for text in wrong:
        assert check(Command(doc, 1, text, inline=False)), f"{text!r} passed the checks"
    right = ["make test", "motionrnn score a.bvh b.bvh --json", "dvc repro ingest",
             "python -m motionrnn.pipeline.experiment -m +sweep=noise_cell trainer=sweep hydra/launcher=parallel"]
    for text in right:
        assert not check(Command(doc, 1, text, inline=False)), f"{text!r} failed the checks"


def test_readme_is_a_front_door():
    size = len((ROOT / "README.md").read_bytes())
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes, more than {README_MAX_BYTES}: move detail to docs/"


def test_relative_links_point_at_files():
    """Links to reports/ are left alone: the pipeline writes those files."""
    missing = []
    for doc in DOCS:
        for target in re.findall(r"\]\(([^)\s]+)\)", doc.read_text(encoding="utf-8")):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue
            path = (doc.parent / target.split("#")[0]).resolve()
            if ROOT / "reports" in path.parents:
                continue
            if not path.exists():
                missing.append(f"{doc.name}: {target}")
    assert not missing, f"links to missing files: {missing}"


# Measured results belong in reports/ (generated), not typed into the docs.
MEASURED = re.compile(r"\d\s?%|\d\s*frames/s|\d\s*(?:µs|ms per|s per step|minutes?\b|hours?\b)"
                      r"|\b\d+(?:\.\d+)?× real time")


def test_no_measured_results_typed_into_the_docs():
    found = []
    for doc in DOCS:
        for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
            prose = re.sub(r"`[^`]*`", "", line)  # commands and keys may hold numbers
            if MEASURED.search(prose):
                found.append(f"{doc.name}:{number}: {line.strip()}")
    assert not found, "measured numbers in the docs (link to reports/ instead):\n" + "\n".join(found)
