"""The person in the loop: two maps, A and B, each felt in a short block; which felt better?

:func:`ask` runs the rounds. Each round the preference model (:mod:`adr.tune.preference`)
proposes a pair of points of the search space's unit cube; ``decode`` turns each into options
(``{"map_options": ..., "runtime_options": ...}``); ``run_block`` lets the person (or a
simulated participant) play a short block with each; ``judge`` says which felt better (``"a"``,
``"b"`` or ``"tie"``: a tie counts half a win each way, see the model). The first pair is the
start (the defaults) against the model's first proposal.

Which of the pair is shown first alternates between rounds (the current best first in even
rounds, the challenger first in odd ones), so a preference for the first or the last block felt
does not always favour the same map.

Every answered round is appended to ``OUT/ask.jsonl`` (the whole file rewritten atomically, so
a crash loses at most the round being played); running :func:`ask` again on the same ``OUT``
replays the log into the model and goes on. At the end ``OUT/recommended.json`` holds the
preferred options: the tried map the model rates highest, if the model is at least
``confidence`` sure (posterior probability) that it is better than the defaults; else the
defaults are kept (a preference the answers cannot tell from noise is not worth a change), and
the file says so. Nothing is written into the study
folder: the person's own map is left as it is, for the clinician to change or not.

For real blocks, :class:`TaskBlocks` runs each candidate as the ADR phase of a small session of
the task (its own folder under ``OUT/blocks``), headless or in a
:class:`adr.task.window.TaskWindow`; :func:`window_judge` asks the question on screen (keys
A / B / =) and :func:`terminal_judge` in the terminal.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.atomic import atomic_open
from adr.tune.preference import OUTCOMES, PreferenceModel

__all__ = [
    "ASK_LOG",
    "ASK_OPTIONS",
    "RECOMMENDED_FILE",
    "AskResult",
    "AskStopped",
    "Block",
    "Subspace",
    "TaskBlocks",
    "ask",
    "read_log",
    "simulated_blocks",
    "simulated_judge",
    "subspace",
    "terminal_judge",
    "window_judge",
]

ASK_LOG = "ask.jsonl"
RECOMMENDED_FILE = "recommended.json"
_FORMAT = "adr-tune-ask"
_CAVEAT = (
    "Chosen from the person's own answers to pairwise comparisons. The study folder and its "
    "map are unchanged; the clinician decides whether to use the recommendation."
)
_VERSION = 1

#: Options for a block: ``{"map_options": {...}, "runtime_options": {...}}``.
Options = Mapping[str, Any]


class AskStopped(Exception):
    """The person stopped (closed the window, Escape, end of input): the round is not logged."""


@dataclass(frozen=True)
class Block:
    """One block played with one candidate.

    Attributes:
        label: ``"A"`` or ``"B"``, as the person was told.
        score: the block's score (higher is better), when it has one.
        folder: where the block's session was kept, if anywhere.
        summary: a few plain numbers about the block for the log (completed, times).
    """

    label: str
    score: float | None = None
    folder: str | None = None
    summary: Mapping[str, Any] = field(default_factory=dict)


#: Plays one block: ``run_block(options, round, label) -> Block``.
RunBlock = Callable[[Options, int, str], Block]
#: Answers one round: ``judge(round, block_a, block_b) -> "a" | "b" | "tie"``.
Judge = Callable[[int, Block, Block], str]


@dataclass(frozen=True)
class AskResult:
    """What :func:`ask` did.

    Attributes:
        rounds: rounds answered in the log (this sitting and earlier ones).
        best: the recommended point of the unit cube; ``options`` decoded from it.
        preferred: the tried point the model rates highest (``best`` unless the defaults were
            kept); ``p_better``: the posterior probability that it beats the defaults.
        model: the preference model with every answer.
        stopped: why the sitting stopped early, else None.
        recommended: the recommendation file (None if stopped before the last round).
    """

    rounds: int
    best: NDArray[np.float64]
    options: dict[str, Any]
    preferred: NDArray[np.float64]
    p_better: float
    model: PreferenceModel
    stopped: str | None
    recommended: Path | None


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds")


def _plain(x: Any) -> Any:
    """JSON-ready copy (NumPy scalars and arrays to numbers and lists)."""
    return json.loads(
        json.dumps(x, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
    )


def _header(
    study: Path, dim: int, seed: int, start: NDArray[np.float64], model: dict[str, Any]
) -> dict[str, Any]:
    return {
        "format": _FORMAT,
        "version": _VERSION,
        "study": str(study),
        "dim": dim,
        "seed": seed,
        "start": start.tolist(),
        "model": model,
    }


def read_log(path: str | os.PathLike[str]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The header and the rounds of an ``ask.jsonl``.

    Raises:
        ValueError: a line that is not JSON, not a round, or out of order (file and line named).
    """
    p = Path(path)
    lines = p.read_text(encoding="utf-8").splitlines()
    if not lines:
        raise ValueError(f"{p}: empty; delete it to start again")
    records = []
    for n, line in enumerate(lines, 1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise ValueError(f"{p}: line {n} is not JSON ({e.msg})") from None
    header, rounds = records[0], records[1:]
    if not isinstance(header, dict) or header.get("format") != _FORMAT:
        raise ValueError(f"{p}: line 1 is not the header of an adr tune --ask log")
    if header.get("version") != _VERSION:
        raise ValueError(f"{p}: log version {header.get('version')!r}; this adr reads {_VERSION}")
    for n, r in enumerate(rounds, 2):
        if not isinstance(r, dict) or r.get("round") != n - 2:
            raise ValueError(f"{p}: line {n} is not round {n - 2}")
        if r.get("answer") not in OUTCOMES:
            raise ValueError(
                f"{p}: line {n}: answer {r.get('answer')!r} is not one of {', '.join(OUTCOMES)}"
            )
        for k in ("a", "b"):
            if not isinstance(r.get(k), list):
                raise ValueError(f"{p}: line {n}: {k!r} is missing or not a list of numbers")
    return header, rounds


def _write_log(path: Path, header: dict[str, Any], rounds: list[dict[str, Any]]) -> None:
    with atomic_open(path, "w", encoding="utf-8") as f:
        for record in (header, *rounds):
            f.write(json.dumps(record) + "\n")


def ask(
    study_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    decode: Callable[[NDArray[np.float64]], Options],
    start: ArrayLike,
    run_block: RunBlock,
    judge: Judge,
    rounds: int,
    seed: int = 0,
    snap: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    participant: str | None = None,
    model_options: Mapping[str, Any] | None = None,
    confidence: float = 0.8,
    report: Callable[[str], None] | None = None,
) -> AskResult:
    """Run (or resume) the pairwise preference rounds for one person.

    Args:
        study_dir: the person's study folder (only read, by ``run_block``; recorded in the log).
        out: the folder for the log, the blocks and the recommendation (not the study folder).
        decode: a point of the unit cube to the options of a block.
        start: the defaults, encoded in the unit cube: the first map of the first pair.
        run_block: plays a block with some options (see :data:`RunBlock`).
        judge: asks which of two blocks felt better (see :data:`Judge`).
        rounds: answered rounds to reach in all (a resumed log counts its rounds).
        seed: the model's seed (its proposals depend on it and the answers only).
        snap: the space's snapping of choice coordinates (:func:`adr.tune.space.snap`).
        participant: who, for the recommendation file.
        model_options: :class:`PreferenceModel` settings (lengthscale, variance, pool).
        confidence: recommend the preferred map only when the posterior probability that it
            beats the defaults is at least this; else recommend the defaults.
        report: called with a line of progress text per round.

    Returns:
        an :class:`AskResult`; ``stopped`` is set when ``run_block`` or ``judge`` raised
        :class:`AskStopped` (the rounds before it are logged; run again to resume).

    Raises:
        ValueError: bad arguments, ``out`` is the study folder, or a log in ``out`` that is
            damaged or was started for another study or with other settings (nothing written).
    """
    say = report or (lambda text: None)
    study = Path(study_dir).resolve()
    out_dir = Path(out).resolve()
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 1:
        raise ValueError(f"rounds must be a whole number >= 1, got {rounds!r}")
    if not 0.0 <= confidence <= 1.0:
        raise ValueError(f"confidence must be a probability in [0, 1], got {confidence!r}")
    if not study.is_dir():
        raise ValueError(f"{study}: no such study folder")
    if out_dir == study or study in out_dir.parents:
        raise ValueError(
            f"--out {out_dir} is inside the study folder {study}: the study folder is only read, "
            "so give another folder"
        )
    x0 = np.asarray(start, dtype=np.float64)
    if x0.ndim != 1 or x0.size < 1:
        raise ValueError(f"start must be a point of the unit cube (1-d), got shape {x0.shape}")
    settings = dict(model_options or {})
    model = PreferenceModel(x0.size, start=x0, seed=seed, snap=snap, **settings)
    header = _header(
        study,
        x0.size,
        seed,
        x0,
        {"lengthscale": model.lengthscale, "variance": model.variance, "pool": model.pool},
    )
    log_path = out_dir / ASK_LOG
    done: list[dict[str, Any]] = []
    if log_path.exists():
        old, done = read_log(log_path)
        diff = [k for k in header if old.get(k) != _plain(header[k])]
        if diff:
            raise ValueError(
                f"{log_path} was started with other settings ({', '.join(diff)} differ), so it "
                "cannot be resumed with these; use another --out folder"
            )
        for n, r in enumerate(done, 2):
            try:
                model.update(r["a"], r["b"], r["answer"])
            except ValueError as e:
                raise ValueError(f"{log_path}: line {n}: {e}") from None
        say(f"resuming {log_path}: {len(done)} rounds answered")
    out_dir.mkdir(parents=True, exist_ok=True)
    if not log_path.exists():
        _write_log(log_path, header, [])

    stopped = None
    while len(done) < rounds:
        k = len(done)
        best, challenger = model.propose()
        a, b = (best, challenger) if k % 2 == 0 else (challenger, best)
        opts_a, opts_b = _plain(dict(decode(a))), _plain(dict(decode(b)))
        try:
            block_a = run_block(opts_a, k, "A")
            block_b = run_block(opts_b, k, "B")
            answer = judge(k, block_a, block_b)
        except AskStopped as e:
            stopped = str(e) or "stopped"
            say(f"round {k + 1} stopped: {stopped}; run the same command to resume")
            break
        if answer not in OUTCOMES:
            raise ValueError(
                f"the judge answered {answer!r}; expected one of {', '.join(OUTCOMES)}"
            )
        model.update(a, b, answer)
        done.append(
            _plain(
                {
                    "round": k,
                    "a": a,
                    "b": b,
                    "options_a": opts_a,
                    "options_b": opts_b,
                    "incumbent": "a" if k % 2 == 0 else "b",
                    "answer": answer,
                    "score_a": block_a.score,
                    "score_b": block_b.score,
                    "block_a": block_a.summary,
                    "block_b": block_b.summary,
                    "folder_a": block_a.folder,
                    "folder_b": block_b.folder,
                    "answered": _now(),
                }
            )
        )
        _write_log(log_path, header, done)
        say(
            f"round {k + 1}/{rounds}: {'same' if answer == 'tie' else answer.upper()} preferred"
            + (
                f" (scores A {block_a.score:.3f}, B {block_b.score:.3f})"
                if block_a.score is not None and block_b.score is not None
                else ""
            )
        )

    preferred = model.best()
    same = np.array_equal(preferred, x0)
    p_better = 0.5 if same else float(model.prob_better([preferred], x0)[0])
    best = preferred if p_better >= confidence else x0
    options = _plain(dict(decode(best)))
    recommended = None
    if stopped is None:
        recommended = out_dir / RECOMMENDED_FILE
        from adr.tune.report import FORMAT

        record = {
            "format": FORMAT,
            "version": 1,
            "created": _now(),
            "study": str(study),
            "participant": participant,
            "map_options": options.get("map_options", {}),
            "runtime_options": options.get("runtime_options", {}),
            "defaults_kept": bool(same or p_better < confidence),
            "method": "pairwise preference (adr tune --ask): the person's answers",
            "rounds": len(done),
            "preferred": {"unit": preferred, **dict(decode(preferred))},
            "p_better_than_defaults": p_better,
            "confidence": confidence,
            "log": ASK_LOG,
            "note": _CAVEAT,
        }
        with atomic_open(recommended, "w", encoding="utf-8") as f:
            json.dump(_plain(record), f, indent=2)
            f.write("\n")
    return AskResult(len(done), best, options, preferred, p_better, model, stopped, recommended)


#: The options ``adr tune --ask`` asks about by default: a person can give a dozen or two
#: answers, too few to learn 13 options, so the few that change the feel most (tremor
#: smoothing, the gain cap and the response curve); the rest keep their defaults.
ASK_OPTIONS: tuple[str, ...] = ("smoothing", "max_gain", "gamma")


@dataclass(frozen=True)
class Subspace:
    """Some options of the tuner's space (:mod:`adr.tune.space`), the rest at their defaults.

    Attributes:
        names: the options asked about, one coordinate each.
        start: the defaults' point in this cube.
    """

    names: tuple[str, ...]
    start: NDArray[np.float64]
    _index: tuple[int, ...]

    def _full(self, v: ArrayLike) -> NDArray[np.float64]:
        from adr.tune import space

        pts = np.atleast_2d(np.asarray(v, dtype=np.float64))
        full = np.tile(space.defaults_point(), (len(pts), 1))
        full[:, list(self._index)] = pts
        return full

    def decode(self, v: ArrayLike) -> dict[str, Any]:
        """The options of point ``v``: ``{"map_options": ..., "runtime_options": ...}``."""
        from adr.tune import space

        return space.decode(self._full(v)[0]).as_dict()

    def snap(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Choice coordinates to their choice's centre (:func:`adr.tune.space.snap`)."""
        from adr.tune import space

        out = space.snap(self._full(v))[:, list(self._index)]
        return out.reshape(np.shape(v))


def subspace(names: Sequence[str] = ASK_OPTIONS) -> Subspace:
    """The options ``names`` of the tuner's space, the others at their defaults.

    Raises:
        ValueError: an option that is not in the space, or none, or one twice.
    """
    from adr.tune import space

    known = space.names()
    bad = [n for n in names if n not in known]
    if bad or not names or len(set(names)) != len(names):
        raise ValueError(
            f"options to ask about must be distinct names from {', '.join(known)}; got "
            f"{', '.join(names) or 'none'}"
        )
    index = tuple(known.index(n) for n in names)
    return Subspace(tuple(names), space.defaults_point()[list(index)], index)


# -- scoring and judges ------------------------------------------------------------------------


def simulated_judge(noise: float = 0.0, *, seed: int = 0, tie_within: float = 0.0) -> Judge:
    """A simulated person: prefers the block that scored better, each score felt with Gaussian
    noise of sd ``noise``; a felt difference within ``tie_within`` is "the same"."""
    rng = np.random.default_rng(seed)

    def judge(k: int, a: Block, b: Block) -> str:
        if a.score is None or b.score is None:
            raise ValueError("the simulated judge needs blocks with scores")
        d = a.score - b.score + rng.normal(0.0, noise) - rng.normal(0.0, noise)
        return "tie" if abs(d) <= tie_within else "a" if d > 0 else "b"

    return judge


_QUESTION = "Which felt better: A (the first block) or B (the second)?"
_ANSWERS = {"a": "a", "b": "b", "=": "tie", "same": "tie", "s": "tie"}


def terminal_judge(stdin: IO[str] | None = None, stdout: IO[str] | None = None) -> Judge:
    """Asks in the terminal: ``a``, ``b`` or ``=`` (the same). End of input stops the sitting."""

    def judge(k: int, a: Block, b: Block) -> str:
        inp = stdin or sys.stdin
        outp = stdout or sys.stderr
        while True:
            outp.write(f"Round {k + 1}. {_QUESTION} [a/b/=] ")
            outp.flush()
            line = inp.readline()
            if not line:
                raise AskStopped("no answer (end of input)")
            answer = _ANSWERS.get(line.strip().lower())
            if answer is not None:
                return answer
            outp.write("Please answer a, b or = (they felt the same).\n")

    return judge


def window_judge(window: Any, *, max_frames: int | None = None) -> Judge:
    """Asks on the task window's screen: key A, key B, or = (the same).

    Closing the window (or Escape) stops the sitting; so does ``max_frames`` frames without an
    answer (for tests).
    """
    from pyglet.window import key

    keys = {key.A: "a", key.B: "b", key.EQUAL: "tie", key.NUM_EQUAL: "tie"}

    def judge(k: int, a: Block, b: Block) -> str:
        answer: list[str] = []

        def on_key_press(symbol: int, modifiers: int) -> bool | None:
            if symbol in keys:
                answer.append(keys[symbol])
                return True  # handled: not also a press that leaves a break screen
            return None

        window.window.push_handlers(on_key_press=on_key_press)
        frames = 0
        try:
            while not answer:
                if window.window.has_exit:
                    raise AskStopped("the window was closed")
                if max_frames is not None and frames >= max_frames:
                    raise AskStopped(f"no answer after {max_frames} frames")
                window.wait_for_press(
                    f"Round {k + 1}. {_QUESTION}\n\nPress A, B, or = if they felt the same.",
                    max_frames=1,
                )
                frames += 1
        finally:
            window.window.remove_handlers(on_key_press=on_key_press)
        return answer[0]

    return judge


def _objective(trials: Mapping[str, NDArray[Any]], timeout: float) -> float:
    from adr.tune.objective import measure

    return measure(dict(trials), "ADR", timeout).objective


def simulated_blocks(
    person: Any,
    baseline: tuple[NDArray[np.float64], NDArray[np.float64]],
    *,
    settings: Any = None,
    seed: int = 0,
) -> RunBlock:
    """Blocks played by a simulated person (:func:`adr.tune.block.evaluate`): round k's two
    blocks use seed ``seed + k``, so they have the same targets and the same warmed-up person
    and differ in the options only. A map that cannot be built scores -inf (never preferred).

    Args:
        person: the :class:`adr.sim.ParticipantParams` who plays.
        baseline: the recorded baseline ``(xyz, t)`` the maps are built from
            (:func:`adr.tune.block.read_baseline`).
        settings: an :class:`adr.tune.block.BlockSettings` (block size, warm-up, trial rules).
    """
    from adr.tune.block import evaluate
    from adr.tune.space import Candidate

    def run(options: Options, k: int, label: str) -> Block:
        candidate = Candidate(
            dict(options.get("map_options", {})), dict(options.get("runtime_options", {}))
        )
        r = evaluate(person, baseline, candidate, seed + k, settings)
        summary: dict[str, Any] = {"seed": r.seed, "error": r.error}
        if r.measures is not None:
            summary.update(
                completion=r.measures.completion,
                time_to_first_reach=r.measures.time_to_first_reach,
                raw_path=r.measures.raw_path,
            )
        score = r.objective if r.measures is not None else -math.inf
        return Block(label, score=score, summary=summary)

    return run


# -- blocks of the task ------------------------------------------------------------------------


class TaskBlocks:
    """Plays each candidate as a short block of the task: the ADR phase of a small session in
    ``OUT/blocks/round-NNN-A`` (and ``-B``), with the map built from the study's baseline with
    the candidate's map options and run with its runtime options.

    Both blocks of a round show the same targets (the first ``targets`` of one presentation
    order, seeded by the round), so they differ in the map only. A block folder left by a round
    that was not answered is kept, renamed ``...-interrupted-N``, and the block is played again.

    Args:
        study_dir: the person's study folder (its ``session.json`` and baseline ticks are read).
        out: the folder of the ask log.
        source: ``source(round, label)`` gives the input source for a block (a person's
            joystick every time; a fresh simulated participant per block).
        targets: targets per block.
        window: a :class:`adr.task.window.TaskWindow` for real time; None runs headless.
        score: ``score(trials, timeout) -> float``; default the tuner's objective J
            (:mod:`adr.tune.objective`).
        seed: the first round's target seed (round k uses ``seed + k``).
    """

    def __init__(
        self,
        study_dir: str | os.PathLike[str],
        out: str | os.PathLike[str],
        source: Callable[[int, str], Any],
        *,
        targets: int = 15,
        window: Any = None,
        score: Callable[[Mapping[str, NDArray[Any]], float], float] | None = None,
        seed: int = 0,
    ) -> None:
        from adr.task import logs, read_ticks
        from adr.task.session import SESSION_FILE, baseline_samples

        self.study = Path(study_dir)
        session_path = self.study / SESSION_FILE
        if not session_path.exists():
            raise ValueError(f"{self.study}: no {SESSION_FILE}; give a study folder of adr task")
        record = logs.read_json(session_path)
        self.participant = str(record["participant"])
        self.rules = {
            k: record["options"][k]
            for k in (
                "position_tol",
                "size_tol",
                "hold",
                "timeout",
                "neutral_tol",
                "twist_neutral_tol",
            )
        }
        self.xyz, self.t = baseline_samples(read_ticks(str(self.study / logs.TICKS_FILE)))
        if len(self.t) == 0:
            raise ValueError(f"{self.study}: the baseline has no samples; finish it first")
        self.out = Path(out)
        self.source = source
        self.targets = targets
        self.window = window
        self.score = score or _objective
        self.seed = seed
        self._maps: dict[str, Any] = {}  # recent maps by their options, newest first

    def _fresh_folder(self, k: int, label: str) -> Path:
        folder = self.out / "blocks" / f"round-{k:03d}-{label}"
        if folder.exists():
            n = 1
            while folder.with_name(f"{folder.name}-interrupted-{n}").exists():
                n += 1
            folder.rename(folder.with_name(f"{folder.name}-interrupted-{n}"))
        return folder

    def __call__(self, options: Options, k: int, label: str) -> Block:
        import tempfile

        import adr
        from adr.runtime import Remapper
        from adr.task import Session, TaskOptions, read_trials, run_phase

        map_options = dict(options.get("map_options", {}))
        runtime_options = dict(options.get("runtime_options", {}))
        folder = self._fresh_folder(k, label)
        folder.mkdir(parents=True)
        key = json.dumps(map_options, sort_keys=True)
        if key not in self._maps:  # the incumbent comes back round after round
            self._maps = {key: adr.build_map(self.xyz, self.t, **map_options), **self._maps}
            while len(self._maps) > 8:
                self._maps.pop(next(reversed(self._maps)))
        remap = self._maps[key]
        task_options = TaskOptions(
            participant=self.participant,
            seed=self.seed + k,
            order=("ADR", "ADR_s"),
            training_targets=1,
            targets=self.targets,
            break_every=self.targets,
            map_options=map_options,
            **self.rules,
        )
        fd, tmp = tempfile.mkstemp(suffix=".npz", dir=self.out)
        os.close(fd)
        try:
            remap.save(tmp)
            with Session(
                folder, task_options, map_path=tmp, run={"input": "adr tune --ask", "block": label}
            ) as session:
                runner = run_phase(
                    session,
                    "ADR",
                    self.source(k, label),
                    headless=self.window is None,
                    window=self.window,
                    controller_factory=lambda cond, m: Remapper(remap, **runtime_options),
                )
                session.result = "completed" if runner.status == "finished" else "stopped"
        finally:
            os.unlink(tmp)
        if runner.status != "finished":
            raise AskStopped(runner.stop_reason or "the block stopped")
        from adr.task import logs

        trials = read_trials(str(folder / logs.TRIALS_FILE))
        summary = {
            "completed": int(np.sum(trials["completed"])),
            "targets": len(trials["completed"]),
            "median_time_to_first_reach": float(np.nanmedian(trials["time_to_first_reach"]))
            if np.any(np.isfinite(trials["time_to_first_reach"]))
            else None,
        }
        return Block(label, self.score(trials, float(self.rules["timeout"])), str(folder), summary)


# -- the command line (``adr tune STUDY_DIR --ask``) -------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``adr tune --ask`` (the tune command has ``--ask``, ``--out``, ``--seed``
    and ``--targets``, the targets of each block)."""
    from adr.cli import positive_int
    from adr.task.cli import add_joystick_arguments

    g = p.add_argument_group("pairwise preference (--ask)")
    g.add_argument(
        "--rounds", type=positive_int, default=12, help="pairs to compare in all (default 12)"
    )
    g.add_argument(
        "--ask-options",
        type=lambda text: tuple(n.strip() for n in text.split(",") if n.strip()),
        default=ASK_OPTIONS,
        metavar="NAME,...",
        help="the options the person chooses between, the rest at their defaults (default "
        + ",".join(ASK_OPTIONS)
        + ")",
    )
    g.add_argument(
        "--prompt",
        choices=("window", "terminal"),
        help="where the question is asked: on the task's screen (keys A, B, =) or in the "
        "terminal (default: the screen; the terminal when there is no display)",
    )
    g.add_argument(
        "--input",
        choices=("joystick", "mouse", "scripted"),
        default="joystick",
        help="what plays the blocks: the joystick (default), the mouse, or scripted (a "
        "stand-in, for a dry run; without a display it runs headless)",
    )
    add_joystick_arguments(g)
    g.add_argument("--fullscreen", action="store_true", help="use the whole screen")


def run_from_args(
    args: argparse.Namespace,
    *,
    study_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    participant: str | None = None,
    report: Callable[[str], None] = print,
) -> AskResult:
    """``adr tune STUDY_DIR --ask --out DIR``: opens the window (or falls back to the terminal
    when there is no display and the input can play headless), runs :func:`ask` with task
    blocks over the options ``args.ask_options`` (:func:`subspace`), closes everything, and
    writes ``map.npz`` beside ``recommended.json``: the map built with the recommendation from
    the study's baseline.

    Raises:
        RuntimeError: no display for an input that needs one (a joystick, the mouse) or for
            ``--prompt window``.
    """
    import adr
    from adr.task.cli import _open_source
    from adr.tune.block import read_baseline

    sub = subspace(args.ask_options)
    baseline = read_baseline(study_dir)
    window = None
    needs_window = args.input in ("joystick", "mouse") or args.prompt == "window"
    if needs_window or args.prompt is None:
        from adr.task.window import TaskWindow

        try:
            window = TaskWindow(fullscreen=args.fullscreen, caption="adr: which map felt better?")
        except RuntimeError as e:
            if needs_window:
                raise RuntimeError(
                    f"{e}; is there a display (DISPLAY)? The blocks of --input "
                    f"{args.input} and the on-screen question need one"
                ) from e
            report("no display: the blocks run headless, the question is asked here")
    source_args = argparse.Namespace(
        input=args.input,
        replay=None,
        headless=window is None,
        device=args.device,
        axes=args.axes,
        calibrate=0.0,
    )
    try:
        source, _ = _open_source(source_args, window)
        try:
            judge = (
                window_judge(window)
                if window is not None and args.prompt != "terminal"
                else terminal_judge()
            )
            blocks = TaskBlocks(
                study_dir, out, lambda k, label: source, targets=args.targets, window=window,
                seed=args.seed,
            )  # fmt: skip
            result = ask(
                study_dir,
                out,
                decode=sub.decode,
                start=sub.start,
                snap=sub.snap,
                run_block=blocks,
                judge=judge,
                rounds=args.rounds,
                seed=args.seed,
                participant=participant,
                report=report,
            )
        finally:
            source.close()
        if window is not None and not window.window.has_exit and result.stopped is None:
            window.wait_for_press("All done. Thank you!")
    finally:
        if window is not None:
            window.close()
    if result.recommended is not None:
        adr.build_map(*baseline, **result.options["map_options"]).save(str(Path(out) / "map.npz"))
        kept = np.array_equal(result.best, sub.start)
        report(
            f"after {result.rounds} rounds, P(preferred map beats the defaults) = "
            f"{result.p_better:.2f}: "
            + ("the defaults are kept" if kept else "the preferred options are recommended")
            + f" ({result.recommended})"
        )
    return result
